// Internal: the state of one SQP solve (run_sqp, run_least_violation) and the steps of its
// iteration, in free functions over that state (docs/solver-posture.md, "Code structure of the optimisers").
//
//   sqp.cpp        the loop: start, one iteration (QP step, merit, line search, accept / reject),
//                  the convergence tests, finish (best feasible iterate, warm-start outputs)
//   sqp_model.cpp  the QP's model: Gauss–Newton Hessian, guided-point curvature, damped-BFGS
//                  correction, the QP solve and the elastic (restoration) QP
#pragma once

#include <chrono>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "solver/manikin/data.hpp"
#include "solver/posture/internal/optimizers.hpp"
#include "solver/posture/internal/posture_evaluator.hpp"
#include "solver/posture/qp_solver.hpp"

namespace marionette::posture::detail {

using Clock = std::chrono::steady_clock;

struct Budget {
  Clock::time_point start = Clock::now();
  double limit = 10.0;
  bool exceeded() const { return std::chrono::duration<double>(Clock::now() - start).count() > limit; }
};

// Everything one SQP solve carries from iteration to iteration, and its preallocated workspace.
// least-violation mode (row_weights given): objective ε f + Σ w c² over the soft rows (w > 0),
// rows with w < 0 kept as hard equalities, rows with w == 0 dropped.
struct SqpState {
  SqpState(PostureEvaluator& evaluator, const Eigen::VectorXd* row_weights, double epsilon, const SqpOptions& options);

  PostureEvaluator& ev;
  const SqpOptions& options;
  const SolverSettings& settings;
  const bool lv;  // least-violation mode
  const Eigen::VectorXd* row_weights;
  const double epsilon;  // least-violation mode: the objective's weight
  const int n;           // variables
  const Eigen::VectorXd eq_tol, in_tol;
  OptimizerOutcome out;
  Budget budget;

  // Which equality rows the QP keeps as equalities, and the soft rows' weights.
  std::vector<int> hard;
  Eigen::VectorXd soft;
  bool all_hard = true;
  int n_hard = 0;

  DenseQpSolver qp;
  std::vector<int> last_active_rows;  // of the last QP step that was not a restoration step
  // The QP: min ½ dᵀHd + gᵀd, A_hard d = b_eq, A_in d >= b_in, lo <= d <= hi.
  Eigen::MatrixXd H, A_hard;
  Eigen::VectorXd g, d, lo, hi, z_trial, b_eq, c_hard, b_in;
  Eigen::MatrixXd Hr;  // the elastic QP's
  Eigen::VectorXd gr, b_elastic;
  Eigen::VectorXd b_soc_eq, b_soc_in, inequality0, d_soc, z_soc;  // the second-order correction's
  const Eigen::MatrixXd no_rows;
  const Eigen::VectorXd no_values;
  // Step bound per variable (scaled units): 0.5 rad per joint and contact variable; the root
  // translations by the clearance influence distance, so that a step cannot carry the body
  // through an obstacle it does not yet see (pairs beyond that distance are inactive).
  Eigen::VectorXd trust;
  double damping = 1e-6;       // Levenberg damping μ of the model
  double rho = 1.0;            // the L1 merit's penalty
  Eigen::VectorXd lambda_in;   // inequality multipliers of the last QP step (not restoration)
  manikin::Matrix6Xd frame_J;  // add_guided_curvature's workspace
  Eigen::Matrix3Xd point_J;

  // Damped-BFGS correction S of the Gauss–Newton model (Powell's damping; Nocedal & Wright
  // §18.3, structured as in Dennis–Gay–Welsch): the model is B = H_GN(z) + S, S is updated so
  // that B after the update meets the secant condition B s = ỹ of the Lagrangian's gradient,
  // s the accepted step, y = ∇L(z + s, λ) − ∇L(z, λ) with the multipliers λ of the QP that gave
  // the step. The Gauss–Newton part is recomputed exactly at every iterate; S carries only what
  // it leaves out: Σ λ ∇²c of the equalities and inequalities (the balance rows are bilinear in
  // the joint angles and the contact forces, the COM moment and the hand loads' moments curved
  // in q) and the residuals' second derivatives. Not in least-violation mode (its objective
  // has no multipliers of those rows) and not after a restoration step.
  bool quasi_newton = false;
  bool resume_after_restoration = false;  // the correction ended by a restoration step, to resume
  Eigen::MatrixXd S, B;
  Eigen::VectorXd z_old, qn_s, qn_y, Bs, y_damped, g_prev, lambda_eq_step, lambda_in_step;
  Eigen::MatrixXd A_eq_prev, A_in_prev;
  Eigen::MatrixXd H_gauss_newton;  // the model without S, kept while S is applied
  bool corrected = false;          // this iteration's model includes S
  bool qn_pending = false;         // an accepted QP step whose (s, y) is not yet in S
  bool qn_deferred = false;        // far from feasible: no correction until the constraints are met
  bool warm_model = false;         // S from SqpOptions::initial_model at the first iteration
  Eigen::MatrixXd B_used;          // the last corrected model (without the Levenberg damping)

  // The best feasible iterate (lowest cost; the start included): a solve that wanders off a
  // feasible start into a region its linear model cannot get back out of (a large first step
  // over curved rows, then a restoration phase stuck at a minimum of the violation: family_loads
  // without feedback, female95's grasp lock) returns it instead of failing.
  std::vector<double> lv_objective;  // least-violation mode: the objective after each accepted step
  Eigen::VectorXd best_z;
  double best_cost = std::numeric_limits<double>::infinity();
};

// One iteration's QP step as the merit function sees it.
struct SqpStep {
  int it = 0;
  bool restoration = false;               // an elastic step (judged on the violation alone)
  double f0 = 0.0, v0 = 0.0, phi0 = 0.0;  // objective, violation and merit at z
  double slope = 0.0;                     // directional derivative of the merit along d
  double alpha = 1.0;                     // the line search's step length
  bool accepted = false;
};

// sqp.cpp
OptimizerOutcome sqp(PostureEvaluator& ev, Eigen::VectorXd& z, const Eigen::VectorXd* row_weights, double epsilon,
                     const SqpOptions& options);
double objective(const SqpState& st);
double violation(const SqpState& st);
bool hard_feasible(const SqpState& st);

// sqp_model.cpp
// The QP's model at z: A_hard, c_hard, H (Gauss–Newton, least-violation terms, guided curvature,
// the damped-BFGS correction) and g.
void build_model(SqpState& st);
// The QP step d at z (H with the Levenberg damping, the bounds within the trust region); drops
// the correction and solves again when the corrected model is not positive definite.
QpStatus solve_qp_step(SqpState& st, const Eigen::VectorXd& z, int it);
// The elastic step after a QP without solution; ends (or pauses) the correction.
QpStatus solve_restoration_qp(SqpState& st);
// Drops the correction S (Gauss–Newton, accumulated anew), counted as a reset.
void drop_correction(SqpState& st);

}  // namespace marionette::posture::detail
