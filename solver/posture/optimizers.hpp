// Internal: the two optimisers over a PostureEvaluator, and the least-violation solve that
// explains an infeasible problem.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solver/posture/posture_evaluator.hpp"

namespace marionette::posture::detail {

struct OptimizerOutcome {
  bool converged = false;       // feasible within tolerance and stationary
  bool feasible = false;        // constraints within tolerance at the returned point
  bool qp_infeasible = false;   // a linearisation had no solution (likely an infeasible problem)
  bool wall_time_limit_hit = false;
  int iterations = 0;
  int evaluations = 0;
  int restoration_steps = 0;
  int second_order_corrections = 0;  // steps accepted after a second-order correction
  int quasi_newton_updates = 0;      // damped-BFGS corrections of the Hessian model made
  int quasi_newton_resets = 0;       // corrections dropped (model not positive definite, or a cut step)
  bool returned_best_feasible = false;  // the solve failed from a feasible start: its best feasible iterate
  // With SqpOptions::check_hessian: the smallest eigenvalue of the corrected model over the solve
  // (Gauss–Newton part + correction + Levenberg damping, the QP's matrix); +inf when never corrected.
  double min_model_eigenvalue = std::numeric_limits<double>::infinity();
  std::string note;
  // Multipliers of the last QP (>= 0): which inequalities and bounds hold the solution back.
  Eigen::VectorXd inequality_multipliers;
  Eigen::VectorXd bound_multipliers;  // + lower, - upper
  // The damped-BFGS correction S at the end of a converged solve (scaled variables, n × n), for
  // SqpOptions::initial_model of the next, similar solve; empty when there is none.
  Eigen::MatrixXd quasi_newton_model;
  // The inequalities and bounds active at the last QP step of a converged solve
  // (DenseQpSolver::active_rows), for SqpOptions::initial_active_rows of the next, similar solve.
  std::vector<int> active_rows;
};

// Per-row tolerances in scaled units, from the solver settings.
Eigen::VectorXd equality_tolerances(const PostureEvaluator& evaluator);
Eigen::VectorXd inequality_tolerances(const PostureEvaluator& evaluator);
// True when the last evaluation meets every equality and inequality within tolerance.
bool feasible(const PostureEvaluator& evaluator, const Eigen::VectorXd& eq_tol, const Eigen::VectorXd& in_tol,
              double* worst_equality = nullptr, double* worst_inequality = nullptr);

struct SqpOptions {
  // Correct the Gauss–Newton model by damped BFGS on the Lagrangian's gradient (the curvature of
  // the constraints, e.g. the bilinear balance rows, that Gauss–Newton leaves out). On by default
  // (the feedback overhead: hose_assembly 1744 -> 747 posture iterations with feedback, see
  // docs/solver-posture.md); run_sqp(ev, z) leaves it out when MARIONETTE_POSTURE_QUASI_NEWTON=0
  // is set (pure Gauss–Newton, for A/B measurements).
  bool quasi_newton = true;
  bool check_hessian = false;  // record min_model_eigenvalue (an eigen-decomposition per update)
  // A correction S to start from (OptimizerOutcome::quasi_newton_model of the previous frame's
  // solve) instead of zero; ignored unless n × n and finite, and dropped at a cold start.
  const Eigen::MatrixXd* initial_model = nullptr;
  // The first QP's guess of its active set (OptimizerOutcome::active_rows of the previous frame's
  // solve); the QP accepts a guess only as its KKT conditions allow (solver/posture/qp_solver.hpp).
  const std::vector<int>* initial_active_rows = nullptr;
  bool guess_active_set = true;  // false: every QP from its equality phase (A/B measurements)
};

// Eigen SQP, Gauss–Newton Hessian (optionally with a damped-BFGS correction). z is the start
// (clamped into the bounds) and the result.
OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z);
// The same, starting the correction from initial_model (may be null or empty).
// MARIONETTE_POSTURE_QP_GUESS=0 turns the QP's active-set guess off (A/B measurements).
OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z, const Eigen::MatrixXd* initial_model,
                         const std::vector<int>* initial_active_rows = nullptr);
OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z, const SqpOptions& options);
// NLopt SLSQP through the C API; the result is re-checked for feasibility (nlopt#552).
OptimizerOutcome run_slsqp(PostureEvaluator& evaluator, Eigen::VectorXd& z);
// minimise Σ w_r c_r(z)² + ε·cost subject to the inequalities and bounds (SQP iterations).
// `row_weights` has one weight per equality row: > 0 soft, 0 dropped, < 0 kept as a hard equality.
OptimizerOutcome run_least_violation(PostureEvaluator& evaluator, Eigen::VectorXd& z,
                                     const Eigen::VectorXd& row_weights, double comfort_weight);

}  // namespace marionette::posture::detail
