// The cable solver's envelope LDLT against dense linear algebra: factors, solves, inertia and a
// zero pivot, on banded matrices with full rows at the end (the arrow the cable DOFs make).
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "solver/cable/internal/envelope_ldlt.hpp"

using marionette::cable::EnvelopeLdlt;

namespace {

// A symmetric n x n matrix: band of half-width `band`, the last `arrow` rows coupled to a few
// scattered columns, random entries; diagonally dominant by `shift` (or indefinite if negative).
Eigen::MatrixXd arrow_matrix(int n, int band, int arrow, double shift, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n - arrow; ++i)
    for (int j = std::max(0, i - band); j < i; ++j)
      if (u(rng) > -0.6) A(i, j) = A(j, i) = u(rng);
  for (int i = n - arrow; i < n; ++i)
    for (int j = 0; j < i; ++j)
      if (u(rng) > 0.8 || j >= n - arrow) A(i, j) = A(j, i) = u(rng);
  for (int i = 0; i < n; ++i) A(i, i) = (shift >= 0.0 ? 1.0 : -1.0) * (std::abs(shift) + A.row(i).cwiseAbs().sum());
  return A;
}

Eigen::SparseMatrix<double> lower_of(const Eigen::MatrixXd& A) {
  Eigen::SparseMatrix<double> S = A.sparseView();
  Eigen::SparseMatrix<double> L = S.triangularView<Eigen::Lower>();
  // The diagonal stored even where it is zero (as the cable solver's pattern does).
  for (int i = 0; i < A.rows(); ++i) L.coeffRef(i, i) += 0.0;
  L.makeCompressed();
  return L;
}

}  // namespace

TEST(EnvelopeLdlt, SolvesASymmetricPositiveDefiniteArrowMatrix) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Eigen::MatrixXd A = arrow_matrix(120, 11, 6, 0.5, seed);
    const Eigen::SparseMatrix<double> L = lower_of(A);
    EnvelopeLdlt f;
    f.analyze_pattern(L);
    ASSERT_TRUE(f.factorize(L));
    EXPECT_TRUE(f.ok());
    EXPECT_TRUE((f.pivots().array() > 0.0).all());
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(120, -1.0, 2.0);
    const Eigen::VectorXd x = f.solve(b);
    EXPECT_LT((A * x - b).norm(), 1e-12 * b.norm() * A.norm()) << "seed " << seed;
    const Eigen::MatrixXd B = Eigen::MatrixXd::Random(120, 4);
    const Eigen::MatrixXd X = f.solve_matrix(B);
    EXPECT_LT((A * X - B).norm(), 1e-12 * B.norm() * A.norm());
    // The pivots are those of the dense LDLT without pivoting: D_i = det(A_1..i) / det(A_1..i-1).
    Eigen::LLT<Eigen::MatrixXd> llt(A);
    const Eigen::VectorXd dense_pivots = llt.matrixLLT().diagonal().array().square();
    EXPECT_LT((f.pivots() - dense_pivots).cwiseAbs().maxCoeff(), 1e-12 * dense_pivots.maxCoeff());
  }
}

TEST(EnvelopeLdlt, HoldsOnlyTheEnvelope) {
  const Eigen::MatrixXd A = arrow_matrix(200, 8, 3, 1.0, 7);
  const Eigen::SparseMatrix<double> L = lower_of(A);
  EnvelopeLdlt f;
  f.analyze_pattern(L);
  Eigen::Index envelope = 0;
  for (int i = 0; i < 200; ++i) {
    int first = i;
    for (int j = 0; j < i; ++j)
      if (A(i, j) != 0.0) {
        first = j;
        break;
      }
    envelope += i - first;
  }
  EXPECT_EQ(f.envelope_size(), envelope);
  EXPECT_LT(f.envelope_size(), 200 * 8 + 3 * 200);
}

TEST(EnvelopeLdlt, CountsTheNegativePivotsOfAnIndefiniteMatrix) {
  // A = diag(+,-) blocks congruent: Sylvester's law of inertia, the pivots' signs are A's.
  Eigen::MatrixXd A = arrow_matrix(60, 5, 2, 0.5, 3);
  for (int i = 10; i < 17; ++i) A(i, i) = -A(i, i) - 5.0;  // strongly negative diagonal entries
  const Eigen::SparseMatrix<double> L = lower_of(A);
  EnvelopeLdlt f;
  f.analyze_pattern(L);
  ASSERT_TRUE(f.factorize(L));
  const int negative = static_cast<int>((f.pivots().array() < 0.0).count());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  EXPECT_EQ(negative, static_cast<int>((eig.eigenvalues().array() < 0.0).count()));
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(60);
  EXPECT_LT((A * f.solve(b) - b).norm(), 1e-10);
}

TEST(EnvelopeLdlt, APivotDirectionHasThePivotAsItsCurvature) {
  Eigen::MatrixXd A = arrow_matrix(80, 6, 3, 0.5, 11);
  for (int i = 30; i < 33; ++i) A(i, i) = -A(i, i) - 4.0;
  const Eigen::SparseMatrix<double> L = lower_of(A);
  EnvelopeLdlt f;
  f.analyze_pattern(L);
  ASSERT_TRUE(f.factorize(L));
  int checked = 0;
  for (int i = 0; i < 80; ++i) {
    const Eigen::VectorXd d = f.pivot_direction(i);
    EXPECT_NEAR(d.dot(A * d), f.pivots()[i], 1e-10 * std::abs(f.pivots()[i])) << "pivot " << i;
    EXPECT_DOUBLE_EQ(d[i], 1.0);
    if (f.pivots()[i] < 0.0) ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(EnvelopeLdlt, ReportsAZeroPivot) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(4, 4);
  A(2, 2) = 0.0;
  const Eigen::SparseMatrix<double> L = lower_of(A);
  EnvelopeLdlt f;
  f.analyze_pattern(L);
  EXPECT_FALSE(f.factorize(L));
  EXPECT_FALSE(f.ok());
  A(2, 2) = 3.0;  // the same pattern, now regular: factorised again from the values
  const Eigen::SparseMatrix<double> L2 = lower_of(A);
  EXPECT_TRUE(f.factorize(L2));
  EXPECT_DOUBLE_EQ(f.pivots()[2], 3.0);
}
