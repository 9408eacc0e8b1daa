// The SQP loop (solver/posture/internal/sqp_state.hpp): start, iterations, convergence tests, finish.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <utility>

#include "solver/posture/internal/sqp_state.hpp"

namespace marionette::posture::detail {

namespace {

// The previous frame's quasi-Newton model is used only from a start this close to feasible (L1
// violation of the merit, scaled units: 0.1 ≈ 17 cm of target distance summed over the rows for a
// 1.75 m manikin). A frame-to-frame step of a guided motion starts at 0.005–0.01; a start far
// from feasible (a restoration phase) is another problem, where the carried curvature led to
// another local optimum (docs/decisions.md).
constexpr double kWarmModelViolation = 0.1;

enum class Next { iterate, stop };

}  // namespace

SqpState::SqpState(PostureEvaluator& evaluator, const Eigen::VectorXd* weights, double eps, const SqpOptions& opts)
    : ev(evaluator),
      options(opts),
      settings(evaluator.problem().settings),
      lv(weights != nullptr),
      row_weights(weights),
      epsilon(eps),
      n(evaluator.variables()),
      eq_tol(equality_tolerances(evaluator)),
      in_tol(inequality_tolerances(evaluator)),
      no_rows(0, evaluator.variables()),
      no_values(0) {
  budget.limit = settings.wall_time_limit;
  soft = Eigen::VectorXd::Zero(ev.equalities());
  for (int r = 0; r < ev.equalities(); ++r) {
    if (!lv || (*row_weights)[r] < 0.0) hard.push_back(r);
    if (lv) soft[r] = std::max((*row_weights)[r], 0.0);
  }
  all_hard = static_cast<int>(hard.size()) == ev.equalities();
  n_hard = static_cast<int>(hard.size());
  qp.guess_active_set = options.guess_active_set;
  if (options.guess_active_set && options.initial_active_rows != nullptr)
    qp.guess_active_rows(*options.initial_active_rows, n, ev.inequalities());
  H.resize(n, n);
  A_hard.resize(n_hard, n);
  Hr.resize(n, n);
  for (Eigen::VectorXd* v : {&g, &d, &lo, &hi, &z_trial, &gr, &d_soc, &z_soc}) v->resize(n);
  for (Eigen::VectorXd* v : {&b_eq, &c_hard, &b_soc_eq}) v->resize(n_hard);
  for (Eigen::VectorXd* v : {&b_elastic, &b_soc_in, &inequality0}) v->resize(ev.inequalities());
  trust = Eigen::VectorXd::Constant(n, 0.5);
  trust.head<3>().setConstant(std::min(0.5, ev.problem().clearance.influence_distance / ev.length_scale()));
  frame_J.resize(6, ev.model().dof());
  point_J.resize(3, ev.model().dof());
  quasi_newton = options.quasi_newton && !lv;
  for (Eigen::VectorXd* v : {&z_old, &qn_s, &qn_y, &Bs, &y_damped, &g_prev}) v->resize(n);
  if (quasi_newton) S.setZero(n, n);
  if (lv) lv_objective.reserve(static_cast<std::size_t>(settings.max_iterations));
}

double objective(const SqpState& st) {
  if (!st.lv) return st.ev.cost;
  return st.epsilon * st.ev.cost + st.ev.equality.cwiseAbs2().dot(st.soft);
}

// The L1 violation of the merit function, the inequalities with a dead band of half their
// tolerance: a violation the convergence test accepts is not worth a cut step. Without it an
// iterate feasible to 1e-9 rejected every full step that moved a curved inequality by 1e-9
// (rho × 1e-9 outweighing the cost decrease) and crept on at alpha = 1e-4 until the iteration
// limit (wiring_harness' support frame). The equalities keep the plain |c|: the QP step meets
// their linearisation, and with a band its decrease of a small residual no longer counted in
// the slope, so that the step looked like an ascent and the line search failed at a feasible
// point (GraspRegression.TwoHandGraspAlongAForwardHoseConverges).
double violation(const SqpState& st) {
  const PostureEvaluator& ev = st.ev;
  double v = 0.0;
  for (int r = 0; r < ev.inequalities(); ++r) v += std::max(0.0, -ev.inequality[r] - 0.5 * st.in_tol[r]);
  for (int r : st.hard) v += std::abs(ev.equality[r]);
  return v;
}

bool hard_feasible(const SqpState& st) {
  const PostureEvaluator& ev = st.ev;
  for (int r : st.hard)
    if (std::abs(ev.equality[r]) > st.eq_tol[r]) return false;
  for (int r = 0; r < ev.inequalities(); ++r)
    if (ev.inequality[r] < -st.in_tol[r]) return false;
  return true;
}

namespace {

void remember_if_feasible(SqpState& st, const Eigen::VectorXd& z) {
  if (!st.lv && st.ev.cost < st.best_cost && hard_feasible(st)) {
    st.best_cost = st.ev.cost;
    st.best_z = z;
  }
}

// At the start (evaluated at z): when the correction waits, and whether the warm model applies.
void start_correction(SqpState& st) {
  // A cold start (the L1 violation of the start above 1 in scaled units, e.g. neutral standing
  // with the hands 0.4 m from their targets: 3.9) or a restoration step defers the correction
  // until an iterate meets the constraints: curvature learnt on the long early steps made the
  // later ones fail the line search (docs/decisions.md).
  if (st.quasi_newton && violation(st) > 1.0) st.qn_deferred = true;
  // A warm model: the previous frame's B (a similar problem a small step away; S = B − H_GN(z0)
  // at the first iteration), so that the first steps already have the curvature Gauss–Newton
  // leaves out (the hand loads' large torque residuals, the balance rows' multipliers). Not from
  // a start far from feasible, where it was learnt for another posture. B is carried, not S: B was
  // positive definite where it was used, while H_GN(z0) + S of the next problem often is not
  // (docs/decisions.md).
  const Eigen::MatrixXd* model = st.options.warm_correction ? st.options.initial_model : nullptr;
  st.warm_model = st.quasi_newton && violation(st) <= kWarmModelViolation && model != nullptr &&
                  model->rows() == st.n && model->cols() == st.n && model->allFinite();
}

void trace_violated_groups(const SqpState& st, int it, QpStatus status, bool restoration) {
  const PostureEvaluator& ev = st.ev;
  trace_line(st.options, "sqp%s it %d QP failed (%d)%s", st.lv ? "(lv)" : "", it, static_cast<int>(status),
             restoration ? " restoration" : "");
  for (const auto& gr : ev.inequality_groups()) {
    const double v = ev.inequality.segment(gr.first, gr.count).minCoeff();
    if (v < 0) trace_line(st.options, "   violated %s %.3e", gr.name.c_str(), v);
  }
}

// The QP's multipliers: kept for the guided curvature, the correction's y and the outcome; the
// merit's penalty raised above them.
void take_multipliers(SqpState& st, bool restoration) {
  const DenseQpSolver& qp = st.qp;
  if (!restoration) {
    st.lambda_in = qp.inequality_multipliers();
    st.last_active_rows = qp.active_rows();
  }
  if (st.quasi_newton && !restoration) {
    st.lambda_eq_step = qp.equality_multipliers();
    st.lambda_in_step = qp.inequality_multipliers();
  }
  st.out.inequality_multipliers = qp.inequality_multipliers();
  st.out.bound_multipliers = qp.bound_multipliers();
  double lambda_max = 0.0;
  if (!restoration && qp.equality_multipliers().size() > 0)
    lambda_max = qp.equality_multipliers().cwiseAbs().maxCoeff();
  if (qp.inequality_multipliers().size() > 0) lambda_max = std::max(lambda_max, qp.inequality_multipliers().maxCoeff());
  // The penalty must exceed the multipliers of this QP; an elastic (restoration) QP has other
  // multipliers (of its own least-squares objective, often 1e3-1e5 times larger), which made
  // the penalty huge for the rest of the solve and the steps microscopic.
  if (!restoration) st.rho = std::max(st.rho, 1.5 * lambda_max + 1e-3);
}

// Objective, violation, merit and the merit's slope along d at z.
void measure_step(const SqpState& st, SqpStep& step) {
  const PostureEvaluator& ev = st.ev;
  step.f0 = objective(st);
  step.v0 = violation(st);
  // A restoration step is judged on the violation alone (a feasibility phase).
  step.phi0 = step.restoration ? step.v0 + 1e-6 * step.f0 : step.f0 + st.rho * step.v0;
  // Directional derivative of the merit (≤ -dᵀHd for a QP step that meets the linearisation).
  // An elastic step reduces the linearised violation only partly: use that reduction.
  step.slope = st.g.dot(st.d) - st.rho * step.v0;
  if (!step.restoration) return;
  // The linearised violation, measured as violation() measures it.
  const Eigen::VectorXd c_lin = st.c_hard + st.A_hard * st.d;
  const Eigen::VectorXd g_lin = ev.inequality + ev.inequality_jacobian * st.d;
  double v_lin = 0.0;
  for (int i = 0; i < st.n_hard; ++i) v_lin += std::abs(c_lin[i]);
  for (int r = 0; r < ev.inequalities(); ++r) v_lin += std::max(0.0, -g_lin[r] - 0.5 * st.in_tol[r]);
  step.slope = -(step.v0 - v_lin);
}

double merit(const SqpState& st, bool restoration) {
  return restoration ? violation(st) + 1e-6 * objective(st) : objective(st) + st.rho * violation(st);
}

// Stationary within tolerance: at a point that meets the constraints within their tolerances, a
// QP step that is no descent of the merit and changes the cost by less than the optimality
// tolerance only moves a within-tolerance inequality onto its exact boundary (which the merit's
// dead band does not reward). Tested before the line search (such a step is accepted only by
// rounding, after ~20 halvings, each an evaluation with every clearance query) and again after a
// rejected step (more damping would only shorten it); docs/decisions.md.
bool stationary(const SqpState& st, const SqpStep& step, const char* when) {
  const bool at_rest = !step.restoration && step.slope >= 0.0 && hard_feasible(st) &&
                       std::abs(st.g.dot(st.d)) <= st.settings.optimality_tolerance * std::max(1.0, std::abs(step.f0));
  if (!at_rest) return false;
  trace_line(st.options, "sqp it %d stationary%s: slope %.3e g.d %.3e f %.9g", step.it, when, step.slope,
             st.g.dot(st.d), step.f0);
  return true;
}

// Which rows the linear model predicted worst over the rejected full step (trace only).
void trace_model_error(const SqpState& st, const SqpStep& step, double phi) {
  const PostureEvaluator& ev = st.ev;
  const Eigen::VectorXd ein = ev.inequality - (st.inequality0 + ev.inequality_jacobian * st.d);
  for (const auto& grp : ev.inequality_groups()) {
    const double e = ein.segment(grp.first, grp.count).cwiseMin(0.0).cwiseAbs().maxCoeff();
    if (e > 1e-3 * st.d.cwiseAbs().maxCoeff()) trace_line(st.options, "   model error %s %.2e", grp.name.c_str(), e);
  }
  for (const auto& grp : ev.equality_groups()) {
    const double e = ev.equality.segment(grp.first, grp.count).cwiseAbs().sum();
    if (e > 1e-6) trace_line(st.options, "   trial equality %s |c|1 %.2e", grp.name.c_str(), e);
  }
  trace_line(st.options, "   phi %.9g phi0 %.9g f %.9g viol %.3e slope %.3e", phi, step.phi0, objective(st),
             violation(st), step.slope);
}

// Second-order correction against the Maratos effect (curved constraints: hand orientation,
// guided points, clearance): the same QP with the constraint values corrected to those at the
// trial point, c(z) + A d -> c(z + d), for the hard equalities and the inequalities alike
// (Fletcher's SOC; Nocedal & Wright §18.3). Called with the evaluator at the rejected full step.
bool second_order_correction(SqpState& st, const Eigen::VectorXd& z, const SqpStep& step) {
  PostureEvaluator& ev = st.ev;
  for (int i = 0; i < st.n_hard; ++i)
    st.b_soc_eq[i] =
        st.b_eq[i] - (ev.equality[st.hard[static_cast<std::size_t>(i)]] - st.c_hard[i] - st.A_hard.row(i).dot(st.d));
  st.b_soc_in = st.b_in - (ev.inequality - st.inequality0 - ev.inequality_jacobian * st.d);
  if (st.qp.solve(st.H, st.g, st.A_hard, st.b_soc_eq, ev.inequality_jacobian, st.b_soc_in, st.lo, st.hi, st.d_soc) !=
      QpStatus::optimal)
    return false;
  st.z_soc = z + st.d_soc;
  clamp_into_bounds(ev, st.z_soc);
  if (!ev.evaluate(st.z_soc, false)) return false;
  ++st.out.evaluations;
  const double phi_soc = merit(st, step.restoration);
  if (!(phi_soc <= step.phi0 + 1e-4 * std::min(step.slope, 0.0))) return false;
  st.z_trial = st.z_soc;
  ++st.out.second_order_corrections;
  return true;
}

// Backtracking on the merit (Armijo), the full step with a second-order correction.
void line_search(SqpState& st, const Eigen::VectorXd& z, SqpStep& step) {
  PostureEvaluator& ev = st.ev;
  step.alpha = 1.0;
  step.accepted = false;
  for (int ls = 0; ls < 30; ++ls) {
    st.z_trial = z + step.alpha * st.d;
    clamp_into_bounds(ev, st.z_trial);
    if (ev.evaluate(st.z_trial, false)) {
      ++st.out.evaluations;
      const double phi = merit(st, step.restoration);
      if (phi <= step.phi0 + 1e-4 * step.alpha * std::min(step.slope, 0.0)) {
        step.accepted = true;
        return;
      }
      if (st.options.trace && step.alpha == 1.0 && !step.restoration) trace_model_error(st, step, phi);
      if (step.alpha == 1.0 && !step.restoration && second_order_correction(st, z, step)) {
        step.accepted = true;
        return;
      }
    }
    step.alpha *= 0.5;
  }
}

void trace_iteration(const SqpState& st, const SqpStep& step) {
  if (!st.options.trace) return;
  Eigen::Index largest = 0;
  const double d_max = st.d.cwiseAbs().maxCoeff(&largest);
  trace_line(st.options, "sqp%s it %d f %.9g viol %.3e |d| %.3e (%s) alpha %.3g damping %.1e rho %.2g%s%s",
             st.lv ? "(lv)" : "", step.it, step.f0, step.v0, d_max,
             st.ev.variable_name(static_cast<int>(largest)).c_str(), step.accepted ? step.alpha : 0.0, st.damping,
             st.rho, step.restoration ? " restoration" : "", step.accepted ? "" : " rejected");
}

// No decrease along the QP direction: more damping (a shorter, steeper step) next time.
Next reject_step(SqpState& st, const Eigen::VectorXd& z, const SqpStep& step) {
  st.ev.evaluate(z, true);
  ++st.out.evaluations;
  if (stationary(st, step, "")) {
    st.out.converged = true;
    return Next::stop;
  }
  st.damping = std::max(10.0 * st.damping, 1e-4);
  if (st.quasi_newton && !st.S.isZero(0.0)) {
    drop_correction(st);  // the corrected model was trusted too far: Gauss–Newton, accumulated anew
    trace_line(st.options, "   qn reset: rejected step");
  }
  if (st.damping > 1e6) {
    st.out.note = step.restoration ? "no step reduces the constraint violation" : "line search failed";
    st.out.qp_infeasible = step.restoration;
    return Next::stop;
  }
  return Next::iterate;
}

// The correction after an accepted step: its (s, y) pair, the resumption after a restoration
// phase, the reset after a cut step.
void update_correction_after_step(SqpState& st, const Eigen::VectorXd& z, const SqpStep& step) {
  PostureEvaluator& ev = st.ev;
  if (st.qn_deferred && hard_feasible(st)) st.qn_deferred = false;
  if (st.quasi_newton && !step.restoration && !st.qn_deferred) {
    // y = ∇L(z + s) − ∇L(z) at the step's multipliers, ∇L = ∇f − A_eqᵀ λ_eq − A_inᵀ λ_in
    // (the bounds are linear: no curvature).
    st.qn_s = z - st.z_old;
    st.qn_y = ev.gradient - st.g_prev;
    if (st.lambda_eq_step.size() == ev.equalities())
      st.qn_y.noalias() -= (ev.equality_jacobian - st.A_eq_prev).transpose() * st.lambda_eq_step;
    if (st.lambda_in_step.size() == ev.inequalities())
      st.qn_y.noalias() -= (ev.inequality_jacobian - st.A_in_prev).transpose() * st.lambda_in_step;
    st.qn_pending = true;
  }
  // Resumed after this step's pair would have been formed: the first pair is the next step's,
  // whose z_old, g_prev and Jacobians the next iteration records (this one did not).
  if (st.resume_after_restoration && !step.restoration && violation(st) <= 0.01 && st.out.restoration_steps <= 2) {
    st.resume_after_restoration = false;
    st.quasi_newton = true;
    st.S.setZero();
    st.qn_pending = false;
  }
  // A step the line search had to cut also drops the correction (accumulated anew from here).
  if (st.quasi_newton && step.alpha < 0.25 && !st.S.isZero(0.0)) {
    drop_correction(st);
    trace_line(st.options, "   qn reset: cut step");
  }
}

// Least-violation mode: the soft rows met within their tolerances (the least violation is zero,
// reached), or the violation stalled: less than 0.1 % decrease over the last 10 accepted steps
// (the least violation of an infeasible problem, known well enough to explain it).
bool least_violation_done(SqpState& st, int it, double f1) {
  const PostureEvaluator& ev = st.ev;
  bool met = hard_feasible(st);
  for (int r = 0; r < ev.equalities() && met; ++r) met = st.soft[r] == 0.0 || std::abs(ev.equality[r]) <= st.eq_tol[r];
  st.lv_objective.push_back(f1);
  const std::size_t k = st.lv_objective.size();
  const bool stalled = k > 10 && f1 > (1.0 - 1e-3) * st.lv_objective[k - 11];
  if (!met && !stalled) return false;
  trace_line(st.options, "sqp(lv) it %d stops: %s", it, met ? "the soft rows are met" : "stalled");
  return true;
}

// The convergence tests after an accepted step of length `moved` (max norm).
Next test_convergence(SqpState& st, const SqpStep& step, double moved) {
  const double f1 = objective(st);
  const double tol = st.settings.optimality_tolerance;
  // A least-violation solve has no scale of its own (its objective goes to zero when a feasible
  // point exists): it stops when the relative decrease stalls.
  const double decrease_tol = st.lv ? 1e-12 : 1e-4 * tol;
  if (step.restoration) {
    if (violation(st) > 0.999 * step.v0 && moved < 1e-9) {
      st.out.note = "stuck at a minimum of the constraint violation";
      st.out.qp_infeasible = true;
      return Next::stop;
    }
  } else if (hard_feasible(st) &&
             (moved < 1e-2 * tol || st.d.cwiseAbs().maxCoeff() < 1e-1 * tol ||
              (step.alpha == 1.0 &&
               std::abs(step.f0 - f1) <= decrease_tol * (st.lv ? std::abs(f1) : std::max(1.0, std::abs(f1)))))) {
    st.out.converged = true;
    return Next::stop;
  } else if (st.lv && least_violation_done(st, step.it, f1)) {
    st.out.converged = true;
    return Next::stop;
  }
  return Next::iterate;
}

Next accept_step(SqpState& st, Eigen::VectorXd& z, const SqpStep& step) {
  const double moved = (st.z_trial - z).cwiseAbs().maxCoeff();
  if (st.quasi_newton) st.z_old = z;
  z = st.z_trial;
  if (!st.ev.evaluate(z, true)) {
    st.out.note = "manikin evaluation failed";
    return Next::stop;
  }
  ++st.out.evaluations;
  remember_if_feasible(st, z);
  update_correction_after_step(st, z, step);
  // Levenberg–Marquardt-like: a step the line search had to cut means the Gauss–Newton model
  // was trusted too far (large residuals, curvature of the constraints).
  if (step.alpha < 0.25)
    st.damping = std::min(1e3, std::max(10.0 * st.damping, 1e-6));
  else if (step.alpha == 1.0)
    st.damping = std::max(1e-9, st.damping * 0.3);
  return test_convergence(st, step, moved);
}

Next iterate(SqpState& st, Eigen::VectorXd& z, int it) {
  build_model(st);
  SqpStep step;
  step.it = it;
  QpStatus status = solve_qp_step(st, z, it);
  if (status != QpStatus::optimal) {
    status = solve_restoration_qp(st);
    step.restoration = true;
  }
  if (status != QpStatus::optimal) {
    if (st.options.trace) trace_violated_groups(st, it, status, step.restoration);
    st.out.note = status == QpStatus::dependent_equalities
                      ? "linearised equality constraints are dependent (singular posture or redundant constraints)"
                      : "the linearised constraints have no solution within the step bound";
    st.out.qp_infeasible = true;
    return Next::stop;
  }
  take_multipliers(st, step.restoration);
  measure_step(st, step);
  if (stationary(st, step, " before the line search")) {
    st.out.converged = true;
    return Next::stop;
  }
  line_search(st, z, step);
  trace_iteration(st, step);
  return step.accepted ? accept_step(st, z, step) : reject_step(st, z, step);
}

// After the loop: feasibility, the best feasible iterate of a failed solve, the warm-start outputs.
void finish(SqpState& st, Eigen::VectorXd& z) {
  PostureEvaluator& ev = st.ev;
  OptimizerOutcome& out = st.out;
  if (!st.lv) out.feasible = feasible(ev, st.eq_tol, st.in_tol);
  if (!st.lv && !out.converged && !out.feasible && st.best_z.size() == st.n) {
    z = st.best_z;
    if (ev.evaluate(z, true)) {
      ++out.evaluations;
      out.feasible = feasible(ev, st.eq_tol, st.in_tol);
      out.returned_best_feasible = out.feasible;
      if (out.feasible) {
        out.qp_infeasible = false;
        out.note =
            (out.note.empty() ? std::string("no progress") : out.note) + "; the best feasible iterate is returned";
      }
    }
  }
  if (st.options.trace && !out.converged) {
    for (const auto& grp : ev.inequality_groups()) {
      const double v = ev.inequality.segment(grp.first, grp.count).minCoeff();
      if (v < -st.in_tol[grp.first]) trace_line(st.options, "   end: violated %s %.3e", grp.name.c_str(), v);
    }
    for (const auto& grp : ev.equality_groups()) {
      const double v = ev.equality.segment(grp.first, grp.count).cwiseAbs().maxCoeff();
      if (v > st.eq_tol[grp.first]) trace_line(st.options, "   end: equality %s off by %.3e", grp.name.c_str(), v);
    }
  }
  if (out.iterations >= st.settings.max_iterations && !out.converged && out.note.empty()) out.note = "iteration limit";
  if (st.quasi_newton && out.converged && out.feasible && st.B_used.rows() == st.n)
    out.quasi_newton_model = std::move(st.B_used);
  if (out.converged && out.feasible) out.active_rows = std::move(st.last_active_rows);
}

}  // namespace

OptimizerOutcome sqp(PostureEvaluator& ev, Eigen::VectorXd& z, const Eigen::VectorXd* row_weights, double epsilon,
                     const SqpOptions& options) {
  SqpState st(ev, row_weights, epsilon, options);
  clamp_into_bounds(ev, z);
  if (!ev.evaluate(z, true)) {
    st.out.note = "manikin evaluation failed";
    return std::move(st.out);
  }
  ++st.out.evaluations;
  start_correction(st);
  remember_if_feasible(st, z);
  for (int it = 0; it < st.settings.max_iterations; ++it) {
    if (st.budget.exceeded()) {
      st.out.wall_time_limit_hit = true;
      st.out.note = "wall-time safety net hit";
      break;
    }
    st.out.iterations = it + 1;
    if (iterate(st, z, it) == Next::stop) break;
  }
  finish(st, z);
  return std::move(st.out);
}

}  // namespace marionette::posture::detail
