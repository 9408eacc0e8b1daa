// LDLT within the envelope (docs/solver-cable.md, "Linear algebra").
#include "solver/cable/internal/envelope_ldlt.hpp"

#include <algorithm>
#include <cassert>

namespace marionette::cable {

namespace {

constexpr Eigen::Index kDiagonal = -1;
constexpr Eigen::Index kAboveDiagonal = -2;

}  // namespace

void EnvelopeLdlt::analyze_pattern(const Eigen::SparseMatrix<double>& lower) {
  assert(lower.rows() == lower.cols());
  n_ = static_cast<int>(lower.rows());
  first_.resize(n_);
  for (int i = 0; i < n_; ++i) first_[i] = i;
  for (int j = 0; j < n_; ++j)
    for (Eigen::SparseMatrix<double>::InnerIterator it(lower, j); it; ++it) {
      const int i = static_cast<int>(it.row());
      if (i > j) first_[i] = std::min(first_[i], j);
    }
  row_start_.resize(static_cast<std::size_t>(n_) + 1);
  Eigen::Index offset = 0;
  for (int i = 0; i < n_; ++i) {
    row_start_[i] = offset;
    offset += i - first_[i];
  }
  row_start_[n_] = offset;
  values_.assign(static_cast<std::size_t>(offset), 0.0);
  input_slot_.clear();
  input_slot_.reserve(static_cast<std::size_t>(lower.nonZeros()));
  for (int j = 0; j < n_; ++j)
    for (Eigen::SparseMatrix<double>::InnerIterator it(lower, j); it; ++it) {
      const int i = static_cast<int>(it.row());
      input_slot_.push_back(i == j ? kDiagonal : i > j ? row_start_[i] + (j - first_[i]) : kAboveDiagonal);
    }
  d_.setZero(n_);
  ok_ = false;
}

bool EnvelopeLdlt::factorize(const Eigen::SparseMatrix<double>& lower, bool positive_definite) {
  assert(lower.rows() == n_ && lower.isCompressed() &&
         static_cast<std::size_t>(lower.nonZeros()) == input_slot_.size());
  std::fill(values_.begin(), values_.end(), 0.0);
  d_.setZero(n_);
  const int* outer = lower.outerIndexPtr();
  const double* value = lower.valuePtr();
  for (int j = 0; j < n_; ++j)
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      const Eigen::Index slot = input_slot_[static_cast<std::size_t>(k)];
      if (slot == kDiagonal)
        d_[j] = value[k];
      else if (slot >= 0)
        values_[static_cast<std::size_t>(slot)] = value[k];
    }
  double* const L = values_.data();
  double* const d = d_.data();
  inverse_pivots_.resize(static_cast<std::size_t>(n_));
  double* const dinv = inverse_pivots_.data();
  ok_ = false;
  // Short rows (a cable's band is a few DOFs wide): plain loops. Row i's entry for column j is
  // row[j - fi] (pointers stay inside the rows).
  for (int i = 0; i < n_; ++i) {
    const int fi = first_[i];
    const int len = i - fi;
    double* const row = L + row_start_[i];  // A(i, j), then u_j = L(i, j) D(j), then L(i, j)
    for (int t = 0; t < len; ++t) {
      // A(i, j) = sum_{k < j} u_k L(j, k) + u_j, the sum over both envelopes' overlap.
      const int j = fi + t;
      const int k0 = std::max(fi, first_[j]);
      const double* const a = row + (k0 - fi);
      const double* const b = L + row_start_[j] + (k0 - first_[j]);
      double s = row[t];
      for (int k = 0; k < j - k0; ++k) s -= a[k] * b[k];
      row[t] = s;
    }
    double di = d[i];
    for (int t = 0; t < len; ++t) {
      const double u = row[t];
      const double l = u * dinv[fi + t];
      di -= u * l;
      row[t] = l;
    }
    if (di == 0.0) return false;  // a zero pivot: singular (or a singular leading minor)
    if (positive_definite && !(di > 0.0)) return false;
    d[i] = di;
    dinv[i] = 1.0 / di;
  }
  ok_ = true;
  return true;
}

void EnvelopeLdlt::solve_in_place(double* x) const {
  const double* const L = values_.data();
  for (int i = 0; i < n_; ++i) {
    const double* const row = L + row_start_[i];
    const double* const xs = x + first_[i];
    double s = x[i];
    for (int t = 0; t < i - first_[i]; ++t) s -= row[t] * xs[t];
    x[i] = s;
  }
  for (int i = 0; i < n_; ++i) x[i] /= d_[i];
  for (int i = n_ - 1; i >= 0; --i) {
    const double* const row = L + row_start_[i];
    double* const xs = x + first_[i];
    const double xi = x[i];
    for (int t = 0; t < i - first_[i]; ++t) xs[t] -= row[t] * xi;
  }
}

Eigen::VectorXd EnvelopeLdlt::pivot_direction(int i) const {
  assert(i >= 0 && i < n_);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n_);
  x[i] = 1.0;
  const double* const L = values_.data();
  for (int r = i; r >= 0; --r) {  // rows below i do not reach column i's unknowns: x_r = 0 there
    const double xr = x[r];
    if (xr == 0.0) continue;
    const double* const row = L + row_start_[r];
    double* const xs = x.data() + first_[r];
    for (int t = 0; t < r - first_[r]; ++t) xs[t] -= row[t] * xr;
  }
  return x;
}

void EnvelopeLdlt::solve_in_place(Eigen::VectorXd& x) const {
  assert(x.size() == n_);
  solve_in_place(x.data());
}

Eigen::VectorXd EnvelopeLdlt::solve(const Eigen::Ref<const Eigen::VectorXd>& b) const {
  assert(b.size() == n_);
  Eigen::VectorXd x = b;
  solve_in_place(x.data());
  return x;
}

Eigen::MatrixXd EnvelopeLdlt::solve_matrix(const Eigen::MatrixXd& B) const {
  assert(B.rows() == n_);
  Eigen::MatrixXd X = B;
  for (Eigen::Index c = 0; c < X.cols(); ++c) solve_in_place(X.col(c).data());
  return X;
}

}  // namespace marionette::cable
