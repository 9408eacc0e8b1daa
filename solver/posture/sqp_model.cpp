// The SQP's QP model and step (solver/posture/internal/sqp_state.hpp): the Gauss–Newton Hessian with the
// guided points' curvature, the damped-BFGS correction, the QP solve and the elastic QP.
#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "solver/manikin/kinematics.hpp"
#include "solver/posture/internal/sqp_state.hpp"

namespace marionette::posture::detail {

namespace {

// Curvature of the guided-point rows g = (tol² − |e|²) / (2 tol L), e = p − guide: their Hessian
// is −(J_pᵀ J_p + Σ e_k ∇²e_k) / (tol L). The Gauss–Newton part, weighted by the row's QP
// multiplier λ ≥ 0, is the row's share of the Lagrangian Hessian, + λ J_pᵀ J_p / (tol L), positive
// semi-definite. Without it the QP's linear model of a disc constraint is exact only radially: a
// foot sliding round the rim of its step disc, or the gaze point round its cone, went off the
// disc by s² / (2 tol) per step s, the full steps were rejected and the solve crept along the
// rim until the iteration limit (hose_assembly, wiring_harness).
void add_guided_curvature(PostureEvaluator& ev, const Eigen::VectorXd& lambda, manikin::Matrix6Xd& J,
                          Eigen::Matrix3Xd& Jp, Eigen::MatrixXd& H) {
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

void gather_hard(SqpState& st) {
  const PostureEvaluator& ev = st.ev;
  if (st.all_hard) {
    st.A_hard = ev.equality_jacobian;
    st.c_hard = ev.equality;
    return;
  }
  for (int i = 0; i < st.n_hard; ++i) {
    st.A_hard.row(i) = ev.equality_jacobian.row(st.hard[static_cast<std::size_t>(i)]);
    st.c_hard[i] = ev.equality[st.hard[static_cast<std::size_t>(i)]];
  }
}

// The damped-BFGS update of S with the last accepted step's pair (s, y), at this iterate's H_GN.
void quasi_newton_update(SqpState& st) {
  st.B = st.H + st.S;
  st.Bs.noalias() = st.B * st.qn_s;
  const double sBs = st.qn_s.dot(st.Bs);
  const double sy = st.qn_s.dot(st.qn_y);
  // Powell: keep sᵀỹ >= 0.2 sᵀBs, so that the update keeps B positive definite.
  const double theta = sy >= 0.2 * sBs ? 1.0 : 0.8 * sBs / (sBs - sy);
  st.y_damped = theta * st.qn_y + (1.0 - theta) * st.Bs;
  const double sy_damped = st.qn_s.dot(st.y_damped);
  if (sBs > 1e-14 * st.qn_s.squaredNorm() * std::max(1.0, st.B.diagonal().cwiseAbs().maxCoeff()) && sy_damped > 0.0) {
    st.B.noalias() -= (st.Bs / sBs) * st.Bs.transpose();
    st.B.noalias() += (st.y_damped / sy_damped) * st.y_damped.transpose();
    st.S = st.B - st.H;
    ++st.out.quasi_newton_updates;
  }
}

// H += S (when S is not zero), and the gradient and Jacobians at z for the next pair's y.
void apply_correction(SqpState& st) {
  st.corrected = false;
  if (st.warm_model) {
    st.warm_model = false;
    st.S = *st.options.initial_model - st.H;
  }
  if (!st.quasi_newton) return;
  if (st.qn_pending) {
    st.qn_pending = false;
    quasi_newton_update(st);
  }
  st.corrected = !st.S.isZero(0.0);
  if (st.corrected) {
    st.H_gauss_newton = st.H;
    st.H += st.S;
    st.B_used = st.H;
  } else {
    st.B_used.resize(0, 0);
  }
  st.g_prev = st.ev.gradient;
  st.A_eq_prev = st.ev.equality_jacobian;
  st.A_in_prev = st.ev.inequality_jacobian;
}

}  // namespace

void build_model(SqpState& st) {
  PostureEvaluator& ev = st.ev;
  gather_hard(st);
  // Gauss–Newton model.
  ev.gauss_newton_hessian(st.H);
  st.g = ev.gradient;
  if (st.lv) {
    st.H *= st.epsilon;
    st.g *= st.epsilon;
    st.H.noalias() += 2.0 * ev.equality_jacobian.transpose() * st.soft.asDiagonal() * ev.equality_jacobian;
    st.g.noalias() += 2.0 * ev.equality_jacobian.transpose() * st.soft.cwiseProduct(ev.equality);
  }
  add_guided_curvature(ev, st.lambda_in, st.frame_J, st.point_J, st.H);
  apply_correction(st);
}

void drop_correction(SqpState& st) {
  st.S.setZero();
  st.B_used.resize(0, 0);
  ++st.out.quasi_newton_resets;
}

QpStatus solve_qp_step(SqpState& st, const Eigen::VectorXd& z, int it) {
  PostureEvaluator& ev = st.ev;
  st.H.diagonal().array() += st.damping;
  st.lo = (ev.lower_bounds() - z).cwiseMax(-st.trust);
  st.hi = (ev.upper_bounds() - z).cwiseMin(st.trust);
  st.b_in = -ev.inequality;
  st.inequality0 = ev.inequality;
  st.b_eq = -st.c_hard;
  QpStatus status = st.qp.solve(st.H, st.g, st.A_hard, st.b_eq, ev.inequality_jacobian, st.b_in, st.lo, st.hi, st.d);
  if (st.corrected && status == QpStatus::not_positive_definite) {
    // The Gauss–Newton part moved with z: H_GN(z) + S + μI (H_GN is only semi-definite, the
    // damping μ makes it definite) lost definiteness — the QP's Cholesky factorisation says so.
    // The correction is dropped (pure Gauss–Newton again, accumulated anew).
    drop_correction(st);
    trace_line(st.options, "   qn reset: not positive definite (it %d)", it);
    st.corrected = false;
    st.H = st.H_gauss_newton;
    st.H.diagonal().array() += st.damping;
    status = st.qp.solve(st.H, st.g, st.A_hard, st.b_eq, ev.inequality_jacobian, st.b_in, st.lo, st.hi, st.d);
  }
  if (st.corrected && st.options.check_hessian) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(st.H, Eigen::EigenvaluesOnly);
    st.out.min_model_eigenvalue = std::min(st.out.min_model_eigenvalue, eig.eigenvalues()[0]);
  }
  return status;
}

QpStatus solve_restoration_qp(SqpState& st) {
  PostureEvaluator& ev = st.ev;
  // The linearisation has no solution within the step bound (far target, singular arm, an
  // obstacle or guided point the linear model cannot clear in one step): an elastic step
  // instead (Sl1QP-like). It minimises the squared residual of the hard equalities and of the
  // violated inequalities (plus a little of the objective) subject to the satisfied
  // inequalities staying satisfied and the violated ones not getting worse — d = 0 is
  // feasible, so this QP always has a solution. The merit still decides.
  st.Hr = 1e-3 * st.H;
  st.Hr.noalias() += 2.0 * st.A_hard.transpose() * st.A_hard;
  st.gr = 1e-3 * st.g;
  st.gr.noalias() += 2.0 * st.A_hard.transpose() * st.c_hard;
  for (int r = 0; r < ev.inequalities(); ++r) {
    if (ev.inequality[r] >= 0.0) {
      st.b_elastic[r] = st.b_in[r];
      continue;
    }
    st.b_elastic[r] = 0.0;
    const auto a = ev.inequality_jacobian.row(r);
    st.Hr.noalias() += 2.0 * a.transpose() * a;
    st.gr.noalias() += (2.0 * ev.inequality[r]) * a.transpose();
  }
  st.Hr.diagonal().array() += st.damping;
  const QpStatus status =
      st.qp.solve(st.Hr, st.gr, st.no_rows, st.no_values, ev.inequality_jacobian, st.b_elastic, st.lo, st.hi, st.d);
  ++st.out.restoration_steps;
  if (st.quasi_newton) {
    // A solve that needs an elastic step stays pure Gauss–Newton from here (docs/decisions.md:
    // the correction across restoration steps led sliding_ring's frame 4 to another local optimum).
    st.quasi_newton = false;
    st.qn_pending = false;
    st.S.setZero();
    // After a short restoration phase (at most 2 elastic steps) the correction resumes, from
    // zero, once an iterate is within 0.01 of feasible (docs/decisions.md: hose_sweep's
    // right-hand lock under the 4 MPa hose).
    st.resume_after_restoration = true;
  }
  return status;
}

}  // namespace marionette::posture::detail
