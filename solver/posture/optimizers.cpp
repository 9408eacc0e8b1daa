#include "solver/posture/optimizers.hpp"

#include <nlopt.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "solver/manikin/kinematics.hpp"
#include "solver/posture/qp_solver.hpp"

namespace marionette::posture::detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The previous frame's quasi-Newton model is used only from a start this close to feasible (L1
// violation of the merit, scaled units: 0.1 ≈ 17 cm of target distance summed over the rows for a
// 1.75 m manikin). A frame-to-frame step of a guided motion starts at 0.005–0.01; a start far
// from feasible (sliding_ring's frame 4 at 0.6, a restoration phase) is another problem, where
// the carried curvature led to another local optimum (comfort 4.73 instead of 0.77). Measured
// over the seven examples: limits 0.05, 0.1 and 0.2 gave 21 550, 21 428 and 21 841 posture
// iterations (cold: 23 284).
constexpr double kWarmModelViolation = 0.1;

double row_tolerance(RowKind kind, const SolverSettings& s, double length) {
  switch (kind) {
    case RowKind::position:
    case RowKind::length: return s.position_tolerance / length;
    case RowKind::angle: return s.angle_tolerance;
    case RowKind::force:
    case RowKind::moment: return s.force_tolerance;
  }
  return s.position_tolerance / length;
}

Eigen::VectorXd tolerances(const std::vector<RowGroup>& groups, int rows, const SolverSettings& s, double length) {
  Eigen::VectorXd tol(rows);
  for (const RowGroup& g : groups) tol.segment(g.first, g.count).setConstant(row_tolerance(g.kind, s, length));
  return tol;
}

using Clock = std::chrono::steady_clock;

struct Budget {
  Clock::time_point start = Clock::now();
  double limit = 10.0;
  bool exceeded() const { return std::chrono::duration<double>(Clock::now() - start).count() > limit; }
};

void clamp_into_bounds(const PostureEvaluator& ev, Eigen::VectorXd& z) {
  z = z.cwiseMax(ev.lower_bounds()).cwiseMin(ev.upper_bounds());
}

// Curvature of the guided-point rows g = (tol² − |e|²) / (2 tol L), e = p − guide: their Hessian
// is −(J_pᵀ J_p + Σ e_k ∇²e_k) / (tol L). The Gauss–Newton part, weighted by the row's QP
// multiplier λ ≥ 0, is the row's share of the Lagrangian Hessian, + λ J_pᵀ J_p / (tol L), positive
// semi-definite. Without it the QP's linear model of a disc constraint is exact only radially: a
// foot sliding round the rim of its step disc, or the gaze point round its cone, went off the
// disc by s² / (2 tol) per step s, the full steps were rejected and the solve crept along the
// rim until the iteration limit (hose_assembly, wiring_harness).
void add_guided_curvature(PostureEvaluator& ev, const Eigen::VectorXd& lambda, manikin::Matrix6Xd& J, Eigen::Matrix3Xd& Jp,
                          Eigen::MatrixXd& H) {
  const manikin::ManikinModel& model = ev.model();
  const int nq = model.dof();
  const double L = ev.length_scale();
  for (const RowGroup& grp : ev.inequality_groups()) {
    if (grp.category != RowCategory::guided || grp.source < 0) continue;
    const double lam = lambda.size() == ev.inequalities() ? lambda[grp.first] : 0.0;
    if (!(lam > 0.0)) continue;
    const CompiledGuided& gp = ev.problem().guided[static_cast<std::size_t>(grp.source)];
    manikin::compute_frame_jacobian(model, ev.data, gp.frame, J);
    const Eigen::Vector3d arm = ev.data.frame_rotation[static_cast<std::size_t>(gp.frame)] * gp.offset;
    Jp.resize(3, nq);  // no-op after the first call: J and Jp are the SQP's workspace
    for (int i = 0; i < nq; ++i) {
      const Eigen::Vector3d w = J.col(i).tail<3>();
      Jp.col(i) = J.col(i).head<3>() + w.cross(arm);
      if (model.joint_type(i) == manikin::JointType::Prismatic) Jp.col(i) *= L;
    }
    H.topLeftCorner(nq, nq).noalias() += (lam / (gp.tolerance * L)) * (Jp.transpose() * Jp);
  }
}

// The SQP of both modes. least_violation: objective ε f + Σ w c² over the soft rows (w > 0),
// rows with w < 0 kept as hard equalities, rows with w == 0 dropped.
OptimizerOutcome sqp(PostureEvaluator& ev, Eigen::VectorXd& z, const Eigen::VectorXd* row_weights, double epsilon,
                     const SqpOptions& options) {
  const SolverSettings& settings = ev.problem().settings;
  const bool lv = row_weights != nullptr;
  const int n = ev.variables();
  const Eigen::VectorXd eq_tol = equality_tolerances(ev);
  const Eigen::VectorXd in_tol = inequality_tolerances(ev);
  static const bool trace = std::getenv("MARIONETTE_POSTURE_TRACE") != nullptr;
  OptimizerOutcome out;
  Budget budget;
  budget.limit = settings.wall_time_limit;
  clamp_into_bounds(ev, z);

  // Which equality rows the QP keeps as equalities.
  std::vector<int> hard;
  Eigen::VectorXd soft = Eigen::VectorXd::Zero(ev.equalities());
  for (int r = 0; r < ev.equalities(); ++r) {
    if (!lv || (*row_weights)[r] < 0.0) hard.push_back(r);
    if (lv) soft[r] = std::max((*row_weights)[r], 0.0);
  }
  const bool all_hard = static_cast<int>(hard.size()) == ev.equalities();
  const int n_hard = static_cast<int>(hard.size());

  DenseQpSolver qp;
  qp.guess_active_set = options.guess_active_set;
  if (options.initial_active_rows != nullptr) qp.guess_active_rows(*options.initial_active_rows, n, ev.inequalities());
  std::vector<int> last_active_rows;  // of the last QP step that was not a restoration step
  Eigen::MatrixXd H(n, n), A_hard(n_hard, n);
  Eigen::VectorXd g(n), d(n), lo(n), hi(n), z_trial(n), b_eq(n_hard), c_hard(n_hard), b_in;
  Eigen::MatrixXd Hr(n, n);
  Eigen::VectorXd gr(n), b_elastic(ev.inequalities());
  Eigen::VectorXd b_soc_eq(n_hard), b_soc_in(ev.inequalities()), inequality0(ev.inequalities()), d_soc(n), z_soc(n);
  const Eigen::MatrixXd no_rows(0, n);
  const Eigen::VectorXd no_values(0);
  // Step bound per variable (scaled units): 0.5 rad per joint and contact variable; the root
  // translations by the clearance influence distance, so that a step cannot carry the body
  // through an obstacle it does not yet see (pairs beyond that distance are inactive).
  Eigen::VectorXd trust = Eigen::VectorXd::Constant(n, 0.5);
  trust.head<3>().setConstant(std::min(0.5, ev.problem().clearance.influence_distance / ev.length_scale()));
  double damping = 1e-6;
  double rho = 1.0;
  Eigen::VectorXd lambda_in;  // inequality multipliers of the last QP step (not restoration)
  manikin::Matrix6Xd frame_J(6, ev.model().dof());
  Eigen::Matrix3Xd point_J(3, ev.model().dof());
  // Damped-BFGS correction S of the Gauss–Newton model (Powell's damping; Nocedal & Wright
  // §18.3, structured as in Dennis–Gay–Welsch): the model is B = H_GN(z) + S, S is updated so
  // that B after the update meets the secant condition B s = ỹ of the Lagrangian's gradient,
  // s the accepted step, y = ∇L(z + s, λ) − ∇L(z, λ) with the multipliers λ of the QP that gave
  // the step. The Gauss–Newton part is recomputed exactly at every iterate; S carries only what
  // it leaves out: Σ λ ∇²c of the equalities and inequalities (the balance rows are bilinear in
  // the joint angles and the contact forces, the COM moment and the hand loads' moments curved
  // in q) and the residuals' second derivatives. Not in least-violation mode (its objective
  // has no multipliers of those rows) and not after a restoration step.
  bool quasi_newton = options.quasi_newton && !lv;
  bool resume_after_restoration = false;  // the correction ended by a restoration step, to resume

  Eigen::MatrixXd S, B;
  Eigen::VectorXd z_old(n), qn_s(n), qn_y(n), Bs(n), y_damped(n), g_prev(n), lambda_eq_step, lambda_in_step;
  Eigen::MatrixXd A_eq_prev, A_in_prev;
  Eigen::MatrixXd H_gauss_newton;  // the model without S, kept while S is applied
  bool corrected = false;          // this iteration's model includes S
  bool qn_pending = false;  // an accepted QP step whose (s, y) is not yet in S
  bool qn_deferred = false;  // far from feasible: no correction until the constraints are met
  if (quasi_newton) S.setZero(n, n);

  const auto gather_hard = [&]() {
    if (all_hard) {
      A_hard = ev.equality_jacobian;
      c_hard = ev.equality;
    } else {
      for (int i = 0; i < n_hard; ++i) {
        A_hard.row(i) = ev.equality_jacobian.row(hard[static_cast<std::size_t>(i)]);
        c_hard[i] = ev.equality[hard[static_cast<std::size_t>(i)]];
      }
    }
  };
  const auto objective = [&]() {
    if (!lv) return ev.cost;
    return epsilon * ev.cost + ev.equality.cwiseAbs2().dot(soft);
  };
  // The L1 violation of the merit function, the inequalities with a dead band of half their
  // tolerance: a violation the convergence test accepts is not worth a cut step. Without it an
  // iterate feasible to 1e-9 rejected every full step that moved a curved inequality by 1e-9
  // (rho × 1e-9 outweighing the cost decrease) and crept on at alpha = 1e-4 until the iteration
  // limit (wiring_harness' support frame). The equalities keep the plain |c|: the QP step meets
  // their linearisation, and with a band its decrease of a small residual no longer counted in
  // the slope, so that the step looked like an ascent and the line search failed at a feasible
  // point (GraspRegression.TwoHandGraspAlongAForwardHoseConverges).
  const auto violation = [&]() {
    double v = 0.0;
    for (int r = 0; r < ev.inequalities(); ++r) v += std::max(0.0, -ev.inequality[r] - 0.5 * in_tol[r]);
    for (int r : hard) v += std::abs(ev.equality[r]);
    return v;
  };
  const auto hard_feasible = [&]() {
    for (int r : hard)
      if (std::abs(ev.equality[r]) > eq_tol[r]) return false;
    for (int r = 0; r < ev.inequalities(); ++r)
      if (ev.inequality[r] < -in_tol[r]) return false;
    return true;
  };

  if (!ev.evaluate(z, true)) {
    out.note = "manikin evaluation failed";
    return out;
  }
  ++out.evaluations;
  // A cold start (the L1 violation of the start above 1 in scaled units, e.g. neutral standing
  // with the hands 0.4 m from their targets: 3.9) or a restoration step defers the correction until
  // an iterate meets the constraints: curvature learnt on the long early steps made the later ones
  // fail the line search (from neutral, two hand targets: 87 iterations with it, 15 without,
  // 17 deferred; that start also takes an elastic step first, which now ends the correction: 15).
  if (quasi_newton && violation() > 1.0) qn_deferred = true;
  // A warm model: the previous frame's B (a similar problem a small step away; S = B − H_GN(z0)
  // at the first iteration), so that the first steps already have the curvature Gauss–Newton
  // leaves out (the hand loads' large torque residuals, the balance rows' multipliers). Not from
  // a start far from feasible, where it was learnt for another posture. B is carried, not S: B was
  // positive definite where it was used, while H_GN(z0) + S of the next problem often is not (the
  // hose at 10 MPa: 50 of 59 warm starts).
  bool warm_model = quasi_newton && violation() <= kWarmModelViolation && options.initial_model != nullptr && options.initial_model->rows() == n &&
                    options.initial_model->cols() == n && options.initial_model->allFinite();
  Eigen::MatrixXd B_used;  // the last corrected model (without the Levenberg damping)
  // The best feasible iterate (lowest cost; the start included): a solve that wanders off a
  // feasible start into a region its linear model cannot get back out of (a large first step
  // over curved rows, then a restoration phase stuck at a minimum of the violation: family_loads
  // without feedback, female95's grasp lock) returns it instead of failing.
  std::vector<double> lv_objective;  // least-violation mode: the objective after each accepted step
  if (lv) lv_objective.reserve(static_cast<std::size_t>(settings.max_iterations));
  Eigen::VectorXd best_z;
  double best_cost = std::numeric_limits<double>::infinity();
  const auto remember_if_feasible = [&]() {
    if (!lv && ev.cost < best_cost && hard_feasible()) {
      best_cost = ev.cost;
      best_z = z;
    }
  };
  remember_if_feasible();
  const int max_iterations = settings.max_iterations;
  for (int it = 0; it < max_iterations; ++it) {
    if (budget.exceeded()) {
      out.wall_time_limit_hit = true;
      out.note = "wall-time safety net hit";
      break;
    }
    out.iterations = it + 1;
    gather_hard();
    // Gauss–Newton model.
    ev.gauss_newton_hessian(H);
    g = ev.gradient;
    if (lv) {
      H *= epsilon;
      g *= epsilon;
      H.noalias() += 2.0 * ev.equality_jacobian.transpose() * soft.asDiagonal() * ev.equality_jacobian;
      g.noalias() += 2.0 * ev.equality_jacobian.transpose() * soft.cwiseProduct(ev.equality);
    }
    add_guided_curvature(ev, lambda_in, frame_J, point_J, H);
    corrected = false;
    if (warm_model) {
      warm_model = false;
      S = *options.initial_model - H;
    }
    if (quasi_newton) {
      if (qn_pending) {
        qn_pending = false;
        B = H + S;
        Bs.noalias() = B * qn_s;
        const double sBs = qn_s.dot(Bs);
        const double sy = qn_s.dot(qn_y);
        // Powell: keep sᵀỹ >= 0.2 sᵀBs, so that the update keeps B positive definite.
        const double theta = sy >= 0.2 * sBs ? 1.0 : 0.8 * sBs / (sBs - sy);
        y_damped = theta * qn_y + (1.0 - theta) * Bs;
        const double sy_damped = qn_s.dot(y_damped);
        if (sBs > 1e-14 * qn_s.squaredNorm() * std::max(1.0, B.diagonal().cwiseAbs().maxCoeff()) && sy_damped > 0.0) {
          B.noalias() -= (Bs / sBs) * Bs.transpose();
          B.noalias() += (y_damped / sy_damped) * y_damped.transpose();
          S = B - H;
          ++out.quasi_newton_updates;
        }
      }
      corrected = !S.isZero(0.0);
      if (corrected) {
        H_gauss_newton = H;
        H += S;
        B_used = H;
      } else {
        B_used.resize(0, 0);
      }
      g_prev = ev.gradient;
      A_eq_prev = ev.equality_jacobian;
      A_in_prev = ev.inequality_jacobian;
    }
    H.diagonal().array() += damping;
    lo = (ev.lower_bounds() - z).cwiseMax(-trust);
    hi = (ev.upper_bounds() - z).cwiseMin(trust);
    b_in = -ev.inequality;
    inequality0 = ev.inequality;
    b_eq = -c_hard;
    QpStatus status = qp.solve(H, g, A_hard, b_eq, ev.inequality_jacobian, b_in, lo, hi, d);
    if (corrected && status == QpStatus::not_positive_definite) {
      // The Gauss–Newton part moved with z: H_GN(z) + S + μI (H_GN is only semi-definite, the
      // damping μ makes it definite) lost definiteness — the QP's Cholesky factorisation says so.
      // The correction is dropped (pure Gauss–Newton again, accumulated anew).
      S.setZero();
      ++out.quasi_newton_resets;
      if (trace) std::fprintf(stderr, "   qn reset: not positive definite (it %d)\n", it);
      corrected = false;
      H = H_gauss_newton;
      B_used.resize(0, 0);
      H.diagonal().array() += damping;
      status = qp.solve(H, g, A_hard, b_eq, ev.inequality_jacobian, b_in, lo, hi, d);
    }
    if (corrected && options.check_hessian) {
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H, Eigen::EigenvaluesOnly);
      out.min_model_eigenvalue = std::min(out.min_model_eigenvalue, eig.eigenvalues()[0]);
    }
    bool restoration = false;
    if (status != QpStatus::optimal) {
      // The linearisation has no solution within the step bound (far target, singular arm, an
      // obstacle or guided point the linear model cannot clear in one step): an elastic step
      // instead (Sl1QP-like). It minimises the squared residual of the hard equalities and of the
      // violated inequalities (plus a little of the objective) subject to the satisfied
      // inequalities staying satisfied and the violated ones not getting worse — d = 0 is
      // feasible, so this QP always has a solution. The merit below still decides.
      Hr = 1e-3 * H;
      Hr.noalias() += 2.0 * A_hard.transpose() * A_hard;
      gr = 1e-3 * g;
      gr.noalias() += 2.0 * A_hard.transpose() * c_hard;
      for (int r = 0; r < ev.inequalities(); ++r) {
        if (ev.inequality[r] >= 0.0) {
          b_elastic[r] = b_in[r];
          continue;
        }
        b_elastic[r] = 0.0;
        const auto a = ev.inequality_jacobian.row(r);
        Hr.noalias() += 2.0 * a.transpose() * a;
        gr.noalias() += (2.0 * ev.inequality[r]) * a.transpose();
      }
      Hr.diagonal().array() += damping;
      status = qp.solve(Hr, gr, no_rows, no_values, ev.inequality_jacobian, b_elastic, lo, hi, d);
      restoration = true;
      ++out.restoration_steps;
      if (quasi_newton) {
        // A solve that needs an elastic step stays pure Gauss–Newton from here: measured on
        // sliding_ring's frame 4 (a start 0.6 from feasible, 11 restoration steps), where the
        // correction used between and after the restoration steps ended in another local optimum
        // (comfort 4.73 instead of 0.77, and the next ~20 frames followed it).
        quasi_newton = false;
        qn_pending = false;
        S.setZero();
        // After a short restoration phase (at most 2 elastic steps) the correction resumes, from
        // zero, once an iterate is within 0.01 of feasible: hose_sweep's right-hand lock under the
        // 4 MPa hose (one elastic step) crept on in a Gauss–Newton zig-zag to the 200-iteration
        // limit; resumed, it converges in 18. sliding_ring's frame 4 (11 elastic steps) stays
        // Gauss–Newton: resumed, it ended in the 4.73 optimum again.
        resume_after_restoration = true;
      }

    }
    if (status != QpStatus::optimal) {
      if (trace) {
        std::fprintf(stderr, "sqp%s it %d QP failed (%d)%s\n", lv ? "(lv)" : "", it, static_cast<int>(status), restoration ? " restoration" : "");
        for (const auto& gr : ev.inequality_groups()) {
          const double v = ev.inequality.segment(gr.first, gr.count).minCoeff();
          if (v < 0) std::fprintf(stderr, "   violated %s %.3e\n", gr.name.c_str(), v);
        }
      }
      out.note = status == QpStatus::dependent_equalities
                     ? "linearised equality constraints are dependent (singular posture or redundant constraints)"
                     : "the linearised constraints have no solution within the step bound";
      out.qp_infeasible = true;
      break;
    }
    if (!restoration) {
      lambda_in = qp.inequality_multipliers();
      last_active_rows = qp.active_rows();
    }
    if (quasi_newton && !restoration) {
      lambda_eq_step = qp.equality_multipliers();
      lambda_in_step = qp.inequality_multipliers();
    }
    out.inequality_multipliers = qp.inequality_multipliers();
    out.bound_multipliers = qp.bound_multipliers();
    double lambda_max = 0.0;
    if (!restoration && qp.equality_multipliers().size() > 0)
      lambda_max = qp.equality_multipliers().cwiseAbs().maxCoeff();
    if (qp.inequality_multipliers().size() > 0)
      lambda_max = std::max(lambda_max, qp.inequality_multipliers().maxCoeff());
    // The penalty must exceed the multipliers of this QP; an elastic (restoration) QP has other
    // multipliers (of its own least-squares objective, often 1e3-1e5 times larger), which made
    // the penalty huge for the rest of the solve and the steps microscopic.
    if (!restoration) rho = std::max(rho, 1.5 * lambda_max + 1e-3);

    const double f0 = objective();
    const double v0 = violation();
    // A restoration step is judged on the violation alone (a feasibility phase).
    const auto merit = [&]() { return restoration ? violation() + 1e-6 * objective() : objective() + rho * violation(); };
    const double phi0 = restoration ? v0 + 1e-6 * f0 : f0 + rho * v0;
    // Directional derivative of the merit (≤ -dᵀHd for a QP step that meets the linearisation).
    // An elastic step reduces the linearised violation only partly: use that reduction.
    double slope = g.dot(d) - rho * v0;
    if (restoration) {
      // The linearised violation, measured as violation() measures it.
      const Eigen::VectorXd c_lin = c_hard + A_hard * d;
      const Eigen::VectorXd g_lin = ev.inequality + ev.inequality_jacobian * d;
      double v_lin = 0.0;
      for (int i = 0; i < n_hard; ++i) v_lin += std::abs(c_lin[i]);
      for (int r = 0; r < ev.inequalities(); ++r) v_lin += std::max(0.0, -g_lin[r] - 0.5 * in_tol[r]);
      slope = -(v0 - v_lin);
    }
    // Stationary within tolerance (the test of a rejected step below, made before the line search
    // when the QP step is no descent of the merit): such a step is accepted only by rounding, after
    // ~20 halvings, each an evaluation with every clearance query. Measured on wiring_harness:
    // 68 of 106 solves ended that way.
    if (!restoration && slope >= 0.0 && hard_feasible() &&
        std::abs(g.dot(d)) <= settings.optimality_tolerance * std::max(1.0, std::abs(f0))) {
      if (trace) std::fprintf(stderr, "sqp it %d stationary before the line search: slope %.3e g.d %.3e f %.9g\n", it, slope, g.dot(d), f0);
      out.converged = true;
      break;
    }
    double alpha = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < 30; ++ls) {
      z_trial = z + alpha * d;
      clamp_into_bounds(ev, z_trial);
      if (ev.evaluate(z_trial, false)) {
        ++out.evaluations;
        const double phi = merit();
        if (phi <= phi0 + 1e-4 * alpha * std::min(slope, 0.0)) {
          accepted = true;
          break;
        }
        if (trace && alpha == 1.0 && !restoration) {
          // Which rows the linear model predicted worst over the rejected full step.
          const Eigen::VectorXd ein = ev.inequality - (inequality0 + ev.inequality_jacobian * d);
          for (const auto& grp : ev.inequality_groups()) {
            const double e = ein.segment(grp.first, grp.count).cwiseMin(0.0).cwiseAbs().maxCoeff();
            if (e > 1e-3 * d.cwiseAbs().maxCoeff()) std::fprintf(stderr, "   model error %s %.2e\n", grp.name.c_str(), e);
          }
          for (const auto& grp : ev.equality_groups()) {
            const double e = ev.equality.segment(grp.first, grp.count).cwiseAbs().sum();
            if (e > 1e-6) std::fprintf(stderr, "   trial equality %s |c|1 %.2e\n", grp.name.c_str(), e);
          }
          std::fprintf(stderr, "   phi %.9g phi0 %.9g f %.9g viol %.3e slope %.3e\n", phi, phi0, objective(), violation(), slope);
        }
        if (alpha == 1.0 && !restoration) {
          // Second-order correction against the Maratos effect (curved constraints: hand
          // orientation, guided points, clearance): the same QP with the constraint values
          // corrected to those at the trial point, c(z) + A d -> c(z + d), for the hard
          // equalities and the inequalities alike (Fletcher's SOC; Nocedal & Wright §18.3).
          for (int i = 0; i < n_hard; ++i)
            b_soc_eq[i] = b_eq[i] - (ev.equality[hard[static_cast<std::size_t>(i)]] - c_hard[i] - A_hard.row(i).dot(d));
          b_soc_in = b_in - (ev.inequality - inequality0 - ev.inequality_jacobian * d);
          if (qp.solve(H, g, A_hard, b_soc_eq, ev.inequality_jacobian, b_soc_in, lo, hi, d_soc) == QpStatus::optimal) {
            z_soc = z + d_soc;
            clamp_into_bounds(ev, z_soc);
            if (ev.evaluate(z_soc, false)) {
              ++out.evaluations;
              const double phi_soc = merit();
              if (phi_soc <= phi0 + 1e-4 * std::min(slope, 0.0)) {
                z_trial = z_soc;
                accepted = true;
                ++out.second_order_corrections;
                break;
              }
            }
          }
        }
      }
      alpha *= 0.5;
    }
    if (trace) {
      Eigen::Index largest = 0;
      const double d_max = d.cwiseAbs().maxCoeff(&largest);
      std::fprintf(stderr, "sqp%s it %d f %.9g viol %.3e |d| %.3e (%s) alpha %.3g damping %.1e rho %.2g%s%s\n",
                   lv ? "(lv)" : "", it, f0, v0, d_max, ev.variable_name(static_cast<int>(largest)).c_str(), accepted ? alpha : 0.0,
                   damping, rho, restoration ? " restoration" : "", accepted ? "" : " rejected");
    }
    if (!accepted) {
      // No decrease along the QP direction: more damping (a shorter, steeper step) next time.
      ev.evaluate(z, true);
      ++out.evaluations;
      // Stationary within tolerance: at a point that meets the constraints within their
      // tolerances, a rejected QP step that is no descent of the merit and changes the cost by
      // less than the optimality tolerance only moves a within-tolerance inequality onto its exact
      // boundary (which the merit's dead band does not reward). More damping would only shorten it:
      // measured on wiring_harness' support frame, 12 rejected iterations up to damping 1e6, then
      // "line search failed" at this same feasible point.
      if (!restoration && slope >= 0.0 && hard_feasible() &&
          std::abs(g.dot(d)) <= settings.optimality_tolerance * std::max(1.0, std::abs(f0))) {
        if (trace) std::fprintf(stderr, "sqp it %d stationary: slope %.3e g.d %.3e f %.9g\n", it, slope, g.dot(d), f0);
        out.converged = true;
        break;
      }
      damping = std::max(10.0 * damping, 1e-4);
      if (quasi_newton && !S.isZero(0.0)) {
        S.setZero();  // the corrected model was trusted too far: Gauss–Newton, accumulated anew
        B_used.resize(0, 0);
        ++out.quasi_newton_resets;
        if (trace) std::fprintf(stderr, "   qn reset: rejected step\n");
      }
      if (damping > 1e6) {
        out.note = restoration ? "no step reduces the constraint violation" : "line search failed";
        out.qp_infeasible = restoration;
        break;
      }
      continue;
    }
    const double step = (z_trial - z).cwiseAbs().maxCoeff();
    if (quasi_newton) z_old = z;
    z = z_trial;
    if (!ev.evaluate(z, true)) {
      out.note = "manikin evaluation failed";
      break;
    }
    ++out.evaluations;
    remember_if_feasible();
    if (qn_deferred && hard_feasible()) qn_deferred = false;
    if (quasi_newton && !restoration && !qn_deferred) {
      // y = ∇L(z + s) − ∇L(z) at the step's multipliers, ∇L = ∇f − A_eqᵀ λ_eq − A_inᵀ λ_in
      // (the bounds are linear: no curvature).
      qn_s = z - z_old;
      qn_y = ev.gradient - g_prev;
      if (lambda_eq_step.size() == ev.equalities()) qn_y.noalias() -= (ev.equality_jacobian - A_eq_prev).transpose() * lambda_eq_step;
      if (lambda_in_step.size() == ev.inequalities()) qn_y.noalias() -= (ev.inequality_jacobian - A_in_prev).transpose() * lambda_in_step;
      qn_pending = true;
    }
    // Resumed after this step's pair would have been formed: the first pair is the next step's,
    // whose z_old, g_prev and Jacobians the next iteration records (this one did not).
    if (resume_after_restoration && !restoration && violation() <= 0.01 && out.restoration_steps <= 2) {
      resume_after_restoration = false;
      quasi_newton = true;
      S.setZero();
      qn_pending = false;
    }
    // Levenberg–Marquardt-like: a step the line search had to cut means the Gauss–Newton model
    // was trusted too far (large residuals, curvature of the constraints).
    // A step the line search had to cut also drops the correction (accumulated anew from here).
    if (quasi_newton && alpha < 0.25 && !S.isZero(0.0)) {
      S.setZero();
      B_used.resize(0, 0);
      ++out.quasi_newton_resets;
      if (trace) std::fprintf(stderr, "   qn reset: cut step\n");
    }
    if (alpha < 0.25)
      damping = std::min(1e3, std::max(10.0 * damping, 1e-6));
    else if (alpha == 1.0)
      damping = std::max(1e-9, damping * 0.3);
    const double f1 = objective();
    const double tol = settings.optimality_tolerance;
    // A least-violation solve has no scale of its own (its objective goes to zero when a feasible
    // point exists): it stops when the relative decrease stalls.
    const double decrease_tol = lv ? 1e-12 : 1e-4 * tol;
    if (restoration) {
      if (violation() > 0.999 * v0 && step < 1e-9) {
        out.note = "stuck at a minimum of the constraint violation";
        out.qp_infeasible = true;
        break;
      }
    } else if (hard_feasible() &&
               (step < 1e-2 * tol || d.cwiseAbs().maxCoeff() < 1e-1 * tol ||
                (alpha == 1.0 && std::abs(f0 - f1) <= decrease_tol * (lv ? std::abs(f1) : std::max(1.0, std::abs(f1)))))) {
      out.converged = true;
      break;
    } else if (lv) {
      // The soft rows met within their tolerances: the least violation is zero, reached. (Before,
      // the solve went on minimising ε·comfort at a feasible point until the iteration limit:
      // every rescue in the examples took 200 iterations, feasible after 8.)
      bool met = hard_feasible();
      for (int r = 0; r < ev.equalities() && met; ++r) met = soft[r] == 0.0 || std::abs(ev.equality[r]) <= eq_tol[r];
      // Or the violation has stalled: less than 0.1 % decrease over the last 10 accepted steps (the
      // least violation of an infeasible problem, known well enough to explain it; the hose at
      // 10 MPa in hose_sweep crept on by 1e-6 per step for 150 steps to the limit).
      lv_objective.push_back(f1);
      const std::size_t k = lv_objective.size();
      const bool stalled = k > 10 && f1 > (1.0 - 1e-3) * lv_objective[k - 11];
      if (met || stalled) {
        if (trace) std::fprintf(stderr, "sqp(lv) it %d stops: %s\n", it, met ? "the soft rows are met" : "stalled");
        out.converged = true;
        break;
      }
    }
  }
  if (!lv) out.feasible = feasible(ev, eq_tol, in_tol);
  if (!lv && !out.converged && !out.feasible && best_z.size() == n) {
    z = best_z;
    if (ev.evaluate(z, true)) {
      ++out.evaluations;
      out.feasible = feasible(ev, eq_tol, in_tol);
      out.returned_best_feasible = out.feasible;
      if (out.feasible) {
        out.qp_infeasible = false;
        out.note = (out.note.empty() ? std::string("no progress") : out.note) + "; the best feasible iterate is returned";
      }
    }
  }
  if (trace && !out.converged) {
    for (const auto& grp : ev.inequality_groups()) {
      const double v = ev.inequality.segment(grp.first, grp.count).minCoeff();
      if (v < -in_tol[grp.first]) std::fprintf(stderr, "   end: violated %s %.3e\n", grp.name.c_str(), v);
    }
    for (const auto& grp : ev.equality_groups()) {
      const double v = ev.equality.segment(grp.first, grp.count).cwiseAbs().maxCoeff();
      if (v > eq_tol[grp.first]) std::fprintf(stderr, "   end: equality %s off by %.3e\n", grp.name.c_str(), v);
    }
  }
  if (out.iterations >= max_iterations && !out.converged && out.note.empty()) out.note = "iteration limit";
  if (quasi_newton && out.converged && out.feasible && B_used.rows() == n) out.quasi_newton_model = std::move(B_used);
  if (out.converged && out.feasible) out.active_rows = std::move(last_active_rows);
  return out;
}

struct NloptContext {
  PostureEvaluator* ev = nullptr;
  Eigen::VectorXd last;
  bool has_last = false;
  bool last_had_derivatives = false;
  int evaluations = 0;
  bool failed = false;
};

void ensure_evaluated(NloptContext& c, unsigned n, const double* x, bool derivatives) {
  Eigen::Map<const Eigen::VectorXd> xv(x, static_cast<Eigen::Index>(n));
  if (c.has_last && (!derivatives || c.last_had_derivatives) && c.last == xv) return;
  c.last = xv;
  c.has_last = true;
  c.last_had_derivatives = derivatives;
  if (!c.ev->evaluate(c.last, derivatives)) c.failed = true;
  ++c.evaluations;
}

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<NloptContext*>(data);
  ensure_evaluated(c, n, x, grad != nullptr);
  if (grad) Eigen::Map<Eigen::VectorXd>(grad, static_cast<Eigen::Index>(n)) = c.ev->gradient;
  return c.ev->cost;
}

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void nlopt_equalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<NloptContext*>(data);
  ensure_evaluated(c, n, x, grad != nullptr);
  Eigen::Map<Eigen::VectorXd>(result, static_cast<Eigen::Index>(m)) = c.ev->equality;
  if (grad) Eigen::Map<RowMajor>(grad, m, n) = c.ev->equality_jacobian;
}

void nlopt_inequalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<NloptContext*>(data);
  ensure_evaluated(c, n, x, grad != nullptr);
  // NLopt's convention is fc(x) <= 0.
  Eigen::Map<Eigen::VectorXd>(result, static_cast<Eigen::Index>(m)) = -c.ev->inequality;
  if (grad) Eigen::Map<RowMajor>(grad, m, n) = -c.ev->inequality_jacobian;
}

}  // namespace

Eigen::VectorXd equality_tolerances(const PostureEvaluator& ev) {
  return tolerances(ev.equality_groups(), ev.equalities(), ev.problem().settings, ev.length_scale());
}

Eigen::VectorXd inequality_tolerances(const PostureEvaluator& ev) {
  return tolerances(ev.inequality_groups(), ev.inequalities(), ev.problem().settings, ev.length_scale());
}

bool feasible(const PostureEvaluator& ev, const Eigen::VectorXd& eq_tol, const Eigen::VectorXd& in_tol,
              double* worst_equality, double* worst_inequality) {
  double we = 0.0, wi = 0.0;
  bool ok = true;
  for (int r = 0; r < ev.equalities(); ++r) {
    we = std::max(we, std::abs(ev.equality[r]));
    if (std::abs(ev.equality[r]) > eq_tol[r]) ok = false;
  }
  for (int r = 0; r < ev.inequalities(); ++r) {
    wi = std::max(wi, -ev.inequality[r]);
    if (ev.inequality[r] < -in_tol[r]) ok = false;
  }
  if (worst_equality) *worst_equality = we;
  if (worst_inequality) *worst_inequality = std::max(0.0, wi);
  return ok;
}

OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z) { return run_sqp(evaluator, z, nullptr); }

OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z, const Eigen::MatrixXd* initial_model,
                         const std::vector<int>* initial_active_rows) {
  // MARIONETTE_POSTURE_QUASI_NEWTON=0: pure Gauss–Newton (A/B measurements);
  // MARIONETTE_POSTURE_WARM_CORRECTION=0: every solve starts its correction from zero.
  static const bool gauss_newton_only = [] {
    const char* v = std::getenv("MARIONETTE_POSTURE_QUASI_NEWTON");
    return v != nullptr && std::string(v) == "0";
  }();
  static const bool cold_correction = [] {
    const char* v = std::getenv("MARIONETTE_POSTURE_WARM_CORRECTION");
    return v != nullptr && std::string(v) == "0";
  }();
  static const bool no_qp_guess = [] {
    const char* v = std::getenv("MARIONETTE_POSTURE_QP_GUESS");
    return v != nullptr && std::string(v) == "0";
  }();
  SqpOptions options;
  options.quasi_newton = !gauss_newton_only;
  if (!cold_correction) options.initial_model = initial_model;
  options.guess_active_set = !no_qp_guess;
  if (!no_qp_guess) options.initial_active_rows = initial_active_rows;
  return sqp(evaluator, z, nullptr, 1.0, options);
}

OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z, const SqpOptions& options) {
  return sqp(evaluator, z, nullptr, 1.0, options);
}

OptimizerOutcome run_least_violation(PostureEvaluator& evaluator, Eigen::VectorXd& z,
                                     const Eigen::VectorXd& row_weights, double comfort_weight) {
  return sqp(evaluator, z, &row_weights, comfort_weight, SqpOptions{});
}

OptimizerOutcome run_slsqp(PostureEvaluator& ev, Eigen::VectorXd& z) {
  const SolverSettings& settings = ev.problem().settings;
  const unsigned n = static_cast<unsigned>(ev.variables());
  OptimizerOutcome out;
  clamp_into_bounds(ev, z);
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, n);
  if (!opt) {
    out.note = "nlopt_create failed";
    return out;
  }
  NloptContext context;
  context.ev = &ev;
  std::vector<double> lo(ev.lower_bounds().data(), ev.lower_bounds().data() + n);
  std::vector<double> hi(ev.upper_bounds().data(), ev.upper_bounds().data() + n);
  for (unsigned i = 0; i < n; ++i) {
    if (!std::isfinite(lo[i])) lo[i] = -HUGE_VAL;
    if (!std::isfinite(hi[i])) hi[i] = HUGE_VAL;
  }
  nlopt_set_lower_bounds(opt, lo.data());
  nlopt_set_upper_bounds(opt, hi.data());
  nlopt_set_min_objective(opt, nlopt_objective, &context);
  const Eigen::VectorXd eq_tol = equality_tolerances(ev);
  const Eigen::VectorXd in_tol = inequality_tolerances(ev);
  // NLopt stops when its own tolerance is met; ask for a tenth of ours, then check ourselves.
  const Eigen::VectorXd eq_tol_nlopt = 0.1 * eq_tol;
  const Eigen::VectorXd in_tol_nlopt = 0.1 * in_tol;
  if (ev.equalities() > 0)
    nlopt_add_equality_mconstraint(opt, static_cast<unsigned>(ev.equalities()), nlopt_equalities, &context,
                                   eq_tol_nlopt.data());
  if (ev.inequalities() > 0)
    nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(ev.inequalities()), nlopt_inequalities, &context,
                                     in_tol_nlopt.data());
  nlopt_set_ftol_rel(opt, settings.optimality_tolerance * settings.optimality_tolerance);
  nlopt_set_xtol_rel(opt, 1e-12);
  nlopt_set_maxeval(opt, 10 * settings.max_iterations);
  nlopt_set_maxtime(opt, settings.wall_time_limit);
  std::vector<double> x(z.data(), z.data() + n);
  double f = 0.0;
  const nlopt_result r = nlopt_optimize(opt, x.data(), &f);
  nlopt_destroy(opt);
  z = Eigen::Map<Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(n));
  ev.evaluate(z, true);
  out.evaluations = context.evaluations + 1;
  out.iterations = context.evaluations;
  out.wall_time_limit_hit = r == NLOPT_MAXTIME_REACHED;
  // NLopt may report success with constraints still violated (nlopt#552): check ourselves.
  out.feasible = feasible(ev, eq_tol, in_tol);
  out.converged = out.feasible && r > 0 && r != NLOPT_MAXEVAL_REACHED && r != NLOPT_MAXTIME_REACHED;
  out.note = std::string("nlopt result ") + nlopt_result_to_string(r);
  if (r == NLOPT_ROUNDOFF_LIMITED && out.feasible) out.converged = true;
  return out;
}

}  // namespace marionette::posture::detail
