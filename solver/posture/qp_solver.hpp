// Dense strictly convex QP by the dual active-set method of Goldfarb & Idnani (1983):
//   minimise ½ xᵀ H x + gᵀ x   subject to   A_eq x = b_eq,   A_in x >= b_in,   lo <= x <= hi.
// H must be symmetric positive definite. The method starts from the unconstrained minimum and
// adds violated constraints one at a time, so it needs no feasible start and detects
// infeasibility. Bounds are handled as constraints with unit normals (checked in O(1) each).
// Workspace is kept between calls: same sizes = no allocation.
//
// The equalities are taken in one block (block_equalities, the default): with H = L Lᵀ and the
// Householder QR  L⁻¹ A_eqᵀ = Q [R; 0], the equality-constrained minimum and its multipliers
// follow from two triangular solves, and the factors Goldfarb–Idnani keep (J = L⁻ᵀ Q, R) are
// formed only when an inequality or bound must be added. This is the factorisation that adding
// the equalities one at a time by Givens rotations builds (the same R up to row signs, so the
// same dependence test), at a fraction of the cost; a posture QP rarely adds an inequality.
// block_equalities = false keeps the one-at-a-time method (the reference for tests). The two
// agree to round-off (random QPs: 1e-10; every QP of examples/hose_assembly: x to 3e-11, multipliers
// to 4e-13 relative) except in one degenerate case: an equality whose step direction is tiny
// (|z|² <= 1e-14) yet above the dependence test is skipped (left unmet) one at a time but met by
// the block phase. A posture-sized QP without active inequalities: ~50 µs CPU in blocks, ~200 µs
// one at a time (bench BM_DenseQp, 65 unknowns, 30 equalities, 70 rows; machine loaded).
// Same H and A_eq as the previous call (the SQP's second-order correction): factors reused, the
// Cholesky factor and QR and also J and R of the inequality phase (bit-identical results). With
// the same A_in too, the previous solution's active set is tried first: with the new right-hand
// sides its equality-constrained minimum takes O(n²) from the final factors, and when it meets
// the KKT conditions (multipliers >= 0, every other row satisfied) it is the optimum, the unique
// one of a strictly convex QP, found without the active-set iterations (to round-off the point
// the full method finds). Otherwise the full method runs.
//
// A new QP of the same shape (the SQP's next iteration: new H, A_eq, A_in) whose equality-
// constrained minimum violates a row first tries the inequalities and bounds active at the last
// call's solution (guess_active_set, or a guess given by guess_active_rows): taken as equalities
// next to A_eq — the equality phase's QR extended by the guessed columns only (a block update) —
// the candidate is accepted only if it meets the KKT conditions (the guessed rows' multipliers
// >= 0, every other row satisfied to the same 1e-11 the full method stops at), which make it the
// unique optimum. Otherwise the working set is corrected (rows with a negative multiplier out,
// violated rows in) and tried again, at most six sets in all, then the full method runs. This
// skips forming J = L⁻ᵀQ (an n³ product, ~1 M instructions at n = 65) and adding the rows one at
// a time, which a QP with an active friction cone or joint limit otherwise pays at every SQP
// iteration. The solution agrees with the full method's to round-off (not bit for bit).
#pragma once

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

namespace marionette::posture {

// not_positive_definite: H has no Cholesky factor (the QP is not strictly convex); nothing solved.
enum class QpStatus { optimal, infeasible, dependent_equalities, iteration_limit, not_positive_definite };

class DenseQpSolver {
 public:
  QpStatus solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A_eq,
                 const Eigen::VectorXd& b_eq, const Eigen::MatrixXd& A_in, const Eigen::VectorXd& b_in,
                 const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::VectorXd& x);

  // Multipliers after `optimal` (>= 0 for inequalities; sign convention: ∇f = Aᵀ λ).
  const Eigen::VectorXd& equality_multipliers() const { return lambda_eq_; }
  const Eigen::VectorXd& inequality_multipliers() const { return lambda_in_; }
  const Eigen::VectorXd& bound_multipliers() const { return lambda_bound_; }  // + lower, - upper
  int iterations() const { return iterations_; }
  // The last call's solution came from the guessed active set (see above).
  bool solved_on_guessed_active_set() const { return solved_on_guess_; }
  // The inequalities and bounds active at the last optimal solution, as offsets: inequality row i
  // is i, the lower bound of variable j is n_in + 2j, its upper bound n_in + 2j + 1 (independent
  // of the number of equalities). Empty after a call that did not end optimal.
  std::vector<int> active_rows() const;
  // Seeds the guess of the next call (e.g. the active rows of the previous frame's last QP):
  // used when that call has n unknowns and n_in inequality rows.
  void guess_active_rows(const std::vector<int>& rows, int n, int n_in);
  int max_iterations = 2000;
  bool block_equalities = true;
  bool guess_active_set = true;  // false: the full method from the equality phase every time

 private:
  // Constraint k: k < n_eq equality rows; then inequality rows; then 2 n bound rows (lower i at
  // n_eq + n_in + 2i, upper at +1).
  void normal(int k, Eigen::VectorXd& out) const;
  double slack(int k, const Eigen::VectorXd& x) const;  // a·x - b (>= 0 feasible)
  double rhs(int k) const;                              // b of constraint k (as normal(k): -hi for an upper bound)
  bool add_constraint(Eigen::VectorXd& d);
  void delete_constraint(int position);
  // Block equality phase: x and u for the equalities; false when they are dependent.
  // reuse: L and the QR are those of the last call (same H and A_eq).
  bool solve_equalities(const Eigen::VectorXd& g, Eigen::VectorXd& x, bool reuse);
  // J = L⁻ᵀ Q and R from the block equality phase, for the inequality phase.
  void form_factors();
  // solve()'s phases: the problem's pointers and sizes; the active-set workspace emptied; the step
  // directions d, z, r of constraint k; the equalities added one at a time (block_equalities =
  // false; false when they are dependent); the most violated inactive inequality or bound at x
  // (-1: none); that row added to the active set (optimal: added; else the status to return).
  void bind(const Eigen::MatrixXd& A_eq, const Eigen::VectorXd& b_eq, const Eigen::MatrixXd& A_in,
            const Eigen::VectorXd& b_in, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, int n);
  void reset_workspace();
  void step_directions(int k);
  bool add_equalities_one_at_a_time(const Eigen::VectorXd& g, Eigen::VectorXd& x);
  int most_violated(const Eigen::VectorXd& x);
  QpStatus add_violated(int ip, Eigen::VectorXd& x);

  const Eigen::MatrixXd* A_eq_ = nullptr;
  const Eigen::VectorXd* b_eq_ = nullptr;
  const Eigen::MatrixXd* A_in_ = nullptr;
  const Eigen::VectorXd* b_in_ = nullptr;
  const Eigen::VectorXd* lo_ = nullptr;
  const Eigen::VectorXd* hi_ = nullptr;
  int n_ = 0, n_eq_ = 0, n_in_ = 0;

  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr_;
  Eigen::MatrixXd M_;  // L⁻¹ A_eqᵀ
  Eigen::VectorXd w_, y_, slack_in_;
  bool factors_ready_ = false;
  // H and A_eq of the last block-phase call whose factors llt_ and qr_ still hold.
  Eigen::MatrixXd cached_H_, cached_A_eq_;
  bool cache_valid_ = false;
  Eigen::MatrixXd J_, R_;
  // J and R as form_factors made them for the cached H and A_eq (before any inequality was
  // added): a second-order correction QP copies them instead of forming them again.
  Eigen::MatrixXd cached_J_, cached_R_;
  bool factors_cached_ = false;
  // The last call ended optimal with an inequality phase (J, R, active set of its solution), and
  // its A_in: a call with the same H, A_eq and A_in first tries that active set (see solve).
  bool last_active_set_valid_ = false;
  Eigen::MatrixXd cached_A_in_;
  Eigen::VectorXd active_rhs_, active_y_, active_w_, active_u_, active_x_;
  // x and the multipliers from the last active set with the new right-hand sides; false when
  // that point is not the optimum (a multiplier < 0 or an inactive row violated).
  bool solve_on_last_active_set(const Eigen::VectorXd& g, Eigen::VectorXd& x);
  // The guessed active set taken as equalities, after solve_equalities (its factors and w_);
  // true and x when a working set (the guess or one of at most five corrections) meets the KKT
  // conditions.
  bool solve_on_guessed_active_set(Eigen::VectorXd& x);
  // The inequalities and bounds below -1e-11 at x, except those marked in skip (empty: none):
  // their number, or 1 at the first one when out is null; otherwise their indices k into out.
  int violated_rows(const Eigen::VectorXd& x, const std::vector<char>& skip, std::vector<int>* out);
  void remember_active_set();
  std::vector<int> guess_;  // active rows as in active_rows(), for a QP of n guess_n_, n_in guess_n_in_
  std::vector<int> guess_work_, guess_next_;
  int guess_n_ = -1, guess_n_in_ = -1;
  bool solved_on_guess_ = false;
  bool last_optimal_ = false;  // the last call ended optimal (a failed call keeps the guess it had)
  Eigen::MatrixXd guess_M_, guess_R_;
  Eigen::HouseholderQR<Eigen::MatrixXd> guess_qr_;
  Eigen::VectorXd guess_rhs_, guess_y_, guess_u_, guess_x_;
  std::vector<char> guess_mark_;
  void collect_multipliers();
  Eigen::VectorXd d_, z_, r_, u_, np_;
  std::vector<int> active_;
  std::vector<char> is_active_, excluded_;
  int iq_ = 0;
  double r_norm_ = 1.0;
  int iterations_ = 0;
  Eigen::VectorXd lambda_eq_, lambda_in_, lambda_bound_;
};

}  // namespace marionette::posture
