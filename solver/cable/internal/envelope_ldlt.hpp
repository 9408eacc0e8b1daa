// LDLT of the cable solver's sparse symmetric Newton matrix within its envelope (profile), in
// the natural order (internal to the cable solver; docs/solver-cable.md, "Linear algebra").
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace marionette::cable {

/// A = L D L^T without pivoting, row i of L held densely from the first column row i of A has an
/// entry in (its envelope) up to the diagonal. The cable DOFs are numbered along each cable with
/// the sliding and body DOFs last, so A is banded with a few full rows at the end (an arrow): no
/// fill falls outside the envelope, and the factorisation is one short dot product per entry.
/// Without pivoting, as the simplicial LDLT it replaces: an indefinite matrix may give negative
/// pivots (their count is the matrix's inertia when every leading minor is non-singular) or a zero
/// pivot (`factorize` returns false).
class EnvelopeLdlt {
 public:
  /// The envelope of `lower` (the lower triangle of A, column-major, the diagonal stored).
  void analyze_pattern(const Eigen::SparseMatrix<double>& lower);
  /// Factorises a matrix with the pattern given to `analyze_pattern`. False on a zero pivot.
  bool factorize(const Eigen::SparseMatrix<double>& lower) { return factorize(lower, false); }
  /// The same, stopped at the first pivot that is not positive (false: A is not positive definite).
  bool factorize_positive_definite(const Eigen::SparseMatrix<double>& lower) { return factorize(lower, true); }
  [[nodiscard]] bool ok() const { return ok_; }
  /// The pivots D (valid after a successful factorize).
  [[nodiscard]] const Eigen::VectorXd& pivots() const { return d_; }
  /// Entries held in L's envelope (below the diagonal).
  [[nodiscard]] Eigen::Index envelope_size() const { return static_cast<Eigen::Index>(values_.size()); }
  /// A^{-1} b.
  [[nodiscard]] Eigen::VectorXd solve(const Eigen::Ref<const Eigen::VectorXd>& b) const;
  /// x := A^{-1} x (no allocation).
  void solve_in_place(Eigen::VectorXd& x) const;
  /// d with L^T d = e_i: where pivot i is negative, d^T A d = D_i < 0 (a direction of negative
  /// curvature of A).
  [[nodiscard]] Eigen::VectorXd pivot_direction(int i) const;
  /// A^{-1} B, column by column.
  [[nodiscard]] Eigen::MatrixXd solve_matrix(const Eigen::MatrixXd& B) const;

 private:
  bool factorize(const Eigen::SparseMatrix<double>& lower, bool positive_definite);
  void solve_in_place(double* x) const;

  int n_ = 0;
  std::vector<int> first_;                ///< first column of row i's envelope (<= i)
  std::vector<Eigen::Index> row_start_;   ///< offset of row i's entries in values_
  std::vector<double> values_;            ///< L(i, first_i .. i-1), row after row
  std::vector<Eigen::Index> input_slot_;  ///< per stored entry of A: its place in values_, -1: diagonal
  Eigen::VectorXd d_;
  std::vector<double> inverse_pivots_;
  bool ok_ = false;
};

}  // namespace marionette::cable
