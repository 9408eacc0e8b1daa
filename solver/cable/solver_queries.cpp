// CableSolver: results (wrenches, stiffness, shape, weight) of the current state.
#include <algorithm>
#include <cmath>

#include "solver/cable/internal/solver_detail.hpp"
#include "solver/cable/internal/solver_impl.hpp"
#include "solver/cable/rotation.hpp"

namespace marionette::cable {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using namespace solver_detail;

std::vector<ClipWrench> CableSolver::clip_wrenches() const {
  const Impl& im = *impl_;
  std::vector<ClipWrench> out(im.model.spec().clips.size());
  if (!im.parts.empty()) {
    std::vector<std::vector<ClipWrench>> part(im.parts.size());
    for (size_t p = 0; p < im.parts.size(); ++p) part[p] = im.parts[p].clip_wrenches();
    for (size_t c = 0; c < out.size(); ++c) out[c] = part[im.clip_part[c]][im.clip_local[c]];
    return out;
  }
  for (size_t c = 0; c < out.size(); ++c) {
    const int n = im.model.clip_nodes()[c];
    out[c].point = im.cur.x[n];
    out[c].force = im.raw_grad_node[n];
    out[c].torque = im.raw_grad_frame[im.clip_frame[c]];
  }
  return out;
}

ClipWrench CableSolver::handle_wrench(Handle h) const {
  ClipWrench w;
  if (!impl_->parts.empty()) {
    if (handle_error(impl_->model.spec(), h)) return w;
    const auto [p, local] = part_handle(*impl_, h);
    return impl_->parts[p].handle_wrench(local);
  }
  auto b = handle_body(*impl_, h);
  if (!b) return w;
  const Body& body = impl_->bodies[b.value()];
  w.point = impl_->cur.P[b.value()];
  w.force = impl_->grad.segment<3>(body.dof);
  w.torque = impl_->grad.segment<3>(body.dof + 3);
  return w;
}

Result<Eigen::MatrixXd> CableSolver::stiffness(const std::vector<Handle>& handles) {
  Impl& im = *impl_;
  if (im.report.status != SolveStatus::Converged)
    return Error{"stiffness needs a converged equilibrium (last solve: " + std::string(to_string(im.report.status)) +
                 ")"};
  if (!im.parts.empty()) {
    // Parts do not interact: the blocks between handles of different parts are zero, the others
    // are those of each part's own stiffness (computed only for the parts asked for).
    const int n = static_cast<int>(handles.size());
    std::vector<std::pair<int, Handle>> ph;
    for (const Handle& h : handles) {
      if (auto e = handle_error(im.model.spec(), h)) return *e;
      ph.push_back(part_handle(im, h));
    }
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(6 * n, 6 * n);
    for (size_t p = 0; p < im.parts.size(); ++p) {
      std::vector<int> at;
      std::vector<Handle> local;
      for (int i = 0; i < n; ++i)
        if (ph[i].first == static_cast<int>(p)) {
          at.push_back(i);
          local.push_back(ph[i].second);
        }
      if (at.empty()) continue;
      auto Kp = im.parts[p].stiffness(local);
      if (!Kp) return Kp.error();
      for (size_t a = 0; a < at.size(); ++a)
        for (size_t b = 0; b < at.size(); ++b)
          out.block<6, 6>(6 * at[a], 6 * at[b]) = Kp->block<6, 6>(6 * static_cast<int>(a), 6 * static_cast<int>(b));
    }
    return out;
  }
  std::vector<int> hb;
  for (const Handle& h : handles) {
    auto b = handle_body(im, h);
    if (!b) return b.error();
    hb.push_back(b.value());
  }
  if (!im.K_cached) {
    // Every prescribed body's block at once (nc right-hand sides), kept until the state moves.
    if (im.nf > 0 && !im.factor_valid) {
      im.assemble(im.cur);
      im.factor_valid = im.ldlt.factorize(im.H);
      if (!im.factor_valid) return Error{"the reduced Hessian at the equilibrium is singular"};
    }
    im.K_cache = im.Hcc;
    Eigen::MatrixXd& K = im.K_cache;
    if (im.nf > 0 && im.nc > 0) {
      const Eigen::MatrixXd X = im.ldlt.solve_matrix(im.Hfc);
      K.noalias() -= im.Hfc.transpose() * X;
    }
    // d(torque)/d(rotation) of the physical torque: the exp-chart Hessian minus 1/2 [tau]x.
    for (const Body& b : im.bodies) {
      if (!b.prescribed) continue;
      const int i = b.dof - im.nf;
      K.block<3, 3>(i + 3, i + 3) -= 0.5 * skew(im.grad.segment<3>(b.dof + 3));
    }
    im.K_cached = true;
  }
  const Eigen::MatrixXd& K = im.K_cache;
  const int n = static_cast<int>(hb.size());
  Eigen::MatrixXd out(6 * n, 6 * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      out.block<6, 6>(6 * i, 6 * j) = K.block<6, 6>(im.bodies[hb[i]].dof - im.nf, im.bodies[hb[j]].dof - im.nf);
  return out;
}

CableShape CableSolver::shape(int cable) const {
  const Impl& im = *impl_;
  CableShape s;
  if (cable < 0 || cable >= static_cast<int>(im.model.cables().size())) return s;
  if (!im.parts.empty()) return im.parts[im.cable_part[cable]].shape(im.cable_local[cable]);
  const CableMesh& cm = im.model.cables()[cable];
  for (int i = 0; i < cm.nodes; ++i) s.nodes.push_back(im.cur.x[cm.first_node + i]);
  s.arc_length.push_back(0.0);
  for (int i = 0; i < cm.edges; ++i) {
    const int e = cm.first_edge + i;
    const double l = im.rest_length(im.cur, e);
    s.arc_length.push_back(s.arc_length.back() + l);
    s.frames.push_back(im.cur.q[e]);
    const CableSegment& seg = im.interval_segment(im.model.edge_interval()[e]);
    StretchInput in;
    in.xa = im.cur.x[cm.first_node + i];
    in.xb = im.cur.x[cm.first_node + i + 1];
    in.R = im.cur.q[e].toRotationMatrix();
    in.rest_length = l;
    in.stiffness = Vector3d(seg.stiffness.shear_1, seg.stiffness.shear_2, seg.stiffness.stretch);
    in.natural_strain = seg.natural_strain;
    s.strain.push_back(stretch_strain(in));
  }
  s.curvature.assign(cm.nodes, Vector3d::Zero());
  for (int i = 1; i + 1 < cm.nodes; ++i) {
    const int e = cm.first_edge + i;
    s.curvature[i] =
        darboux_vector(im.cur.q[e - 1], im.cur.q[e], im.rest_length(im.cur, e - 1), im.rest_length(im.cur, e));
  }
  return s;
}

double CableSolver::clip_arc_length(int clip) const {
  const Impl& im = *impl_;
  if (clip < 0 || clip >= static_cast<int>(im.model.clip_points().size())) return 0.0;
  if (!im.parts.empty()) return im.parts[im.clip_part[clip]].clip_arc_length(im.clip_local[clip]);
  return im.cur.s[im.model.clip_points()[clip]];
}

Pose CableSolver::group_pose(int group) const {
  const Impl& im = *impl_;
  if (group < 0 || group >= static_cast<int>(im.model.spec().groups.size())) return Pose{};
  if (!im.parts.empty()) return im.parts[im.group_part[group]].group_pose(im.group_local[group]);
  const int b = im.group_body[group];
  return Pose{im.cur.P[b], im.cur.R[b]};
}

Vector3d CableSolver::total_weight() const {
  const Impl& im = *impl_;
  const Vector3d g = im.model.spec().gravity;
  Vector3d w = Vector3d::Zero();
  if (!im.parts.empty()) {
    for (const CableSolver& p : im.parts) w += p.total_weight();
    return w;
  }
  for (int e = 0; e < im.model.total_edges(); ++e)
    w += im.interval_segment(im.model.edge_interval()[e]).stiffness.linear_density * im.rest_length(im.cur, e) * g;
  for (const Body& b : im.bodies)
    if (!b.prescribed) w += b.mass * g;
  return w;
}

Vector3d CableSolver::weight_moment() const {
  const Impl& im = *impl_;
  const Vector3d g = im.model.spec().gravity;
  Vector3d m = Vector3d::Zero();
  if (!im.parts.empty()) {
    for (const CableSolver& p : im.parts) m += p.weight_moment();
    return m;
  }
  for (const CableMesh& cm : im.model.cables())
    for (int i = 0; i < cm.edges; ++i) {
      const int e = cm.first_edge + i;
      const double mass =
          im.interval_segment(im.model.edge_interval()[e]).stiffness.linear_density * im.rest_length(im.cur, e);
      const Vector3d mid = 0.5 * (im.cur.x[cm.first_node + i] + im.cur.x[cm.first_node + i + 1]);
      m += mid.cross(mass * g);
    }
  for (size_t b = 0; b < im.bodies.size(); ++b)
    if (!im.bodies[b].prescribed)
      m += (im.cur.P[b] + im.cur.R[b] * im.bodies[b].center_of_mass).cross(im.bodies[b].mass * g);
  return m;
}

double CableSolver::energy() const {
  if (impl_->parts.empty()) return impl_->evaluate_energy(impl_->cur);
  double e = 0.0;
  for (const CableSolver& p : impl_->parts) e += p.energy();
  return e;
}
int CableSolver::free_dofs() const {
  int n = impl_->nf;
  for (const CableSolver& p : impl_->parts) n += p.free_dofs();
  return n;
}
int CableSolver::components() const { return impl_->parts.empty() ? 1 : static_cast<int>(impl_->parts.size()); }
int CableSolver::component_of_cable(int cable) const {
  if (cable < 0 || cable >= static_cast<int>(impl_->model.spec().cables.size())) return -1;
  return impl_->parts.empty() ? 0 : impl_->cable_part[cable];
}
const SolveReport& CableSolver::component_report(int component) const {
  if (impl_->parts.empty() || component < 0 || component >= static_cast<int>(impl_->parts.size())) return impl_->report;
  return impl_->parts[component].last_report();
}

}  // namespace marionette::cable
