// Internal: the two optimisers over a PostureEvaluator, and the least-violation solve that
// explains an infeasible problem. The SQP: sqp_state.hpp, sqp.cpp, sqp_model.cpp; NLopt SLSQP:
// nlopt_optimizer.cpp.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solver/posture/internal/posture_evaluator.hpp"

namespace marionette::posture::detail {

struct OptimizerOutcome {
  bool converged = false;      // feasible within tolerance and stationary
  bool feasible = false;       // constraints within tolerance at the returned point
  bool qp_infeasible = false;  // a linearisation had no solution (likely an infeasible problem)
  bool wall_time_limit_hit = false;
  int iterations = 0;
  int evaluations = 0;
  int restoration_steps = 0;
  int second_order_corrections = 0;     // steps accepted after a second-order correction
  int quasi_newton_updates = 0;         // damped-BFGS corrections of the Hessian model made
  int quasi_newton_resets = 0;          // corrections dropped (model not positive definite, or a cut step)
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

// Receives one line of the optimiser's trace (no trailing newline).
using TraceSink = std::function<void(const std::string& line)>;

// Options of run_sqp; the defaults are the solver's behaviour. The switches other than the
// defaults are for A/B measurements (docs/solver-posture.md, "Options").
struct SqpOptions {
  // Correct the Gauss–Newton model by damped BFGS on the Lagrangian's gradient (the curvature of
  // the constraints, e.g. the bilinear balance rows, that Gauss–Newton leaves out). false: pure
  // Gauss–Newton (docs/decisions.md has the measurement).
  bool quasi_newton = true;
  bool check_hessian = false;  // record min_model_eigenvalue (an eigen-decomposition per update)
  // A correction S to start from (OptimizerOutcome::quasi_newton_model of the previous frame's
  // solve) instead of zero; ignored unless n × n and finite, and dropped at a cold start.
  const Eigen::MatrixXd* initial_model = nullptr;
  // false: initial_model is ignored, every solve starts its correction from zero.
  bool warm_correction = true;
  // The first QP's guess of its active set (OptimizerOutcome::active_rows of the previous frame's
  // solve); the QP accepts a guess only as its KKT conditions allow (solver/posture/qp_solver.hpp).
  const std::vector<int>* initial_active_rows = nullptr;
  // false: every QP from its equality phase, initial_active_rows ignored.
  bool guess_active_set = true;
  // The iteration trace (step, merit, line search, resets, why a QP failed); null: none (and no
  // formatting cost).
  TraceSink trace;
};

// Eigen SQP, Gauss–Newton Hessian (optionally with a damped-BFGS correction). z is the start
// (clamped into the bounds) and the result.
OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z, const SqpOptions& options = {});
// NLopt SLSQP through the C API (nlopt_optimizer.cpp); the result is re-checked for feasibility
// (nlopt#552).
OptimizerOutcome run_slsqp(PostureEvaluator& evaluator, Eigen::VectorXd& z);
// minimise Σ w_r c_r(z)² + ε·cost subject to the inequalities and bounds (SQP iterations).
// `row_weights` has one weight per equality row: > 0 soft, 0 dropped, < 0 kept as a hard equality.
OptimizerOutcome run_least_violation(PostureEvaluator& evaluator, Eigen::VectorXd& z,
                                     const Eigen::VectorXd& row_weights, double comfort_weight);

// A printf-formatted line to options.trace (nothing, and no formatting, when it is null).
void trace_line(const SqpOptions& options, const char* format, ...) __attribute__((format(printf, 2, 3)));

// z into the evaluator's bounds.
void clamp_into_bounds(const PostureEvaluator& evaluator, Eigen::VectorXd& z);

}  // namespace marionette::posture::detail
