#include "solver/coupling/coupled_frame.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "solver/coupling/internal/scene_workspace.hpp"
#include "solver/manikin/data.hpp"
#include "solver/manikin/kinematics.hpp"
#include "solver/posture/so3.hpp"

namespace marionette::coupling {

using posture::left_jacobian_inverse;
using posture::log_so3;
using posture::skew;

double process_cpu_seconds() {
  timespec t{};
  if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t) != 0) return 0.0;
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

Eigen::Isometry3d to_isometry(const cable::Pose& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pose.orientation.normalized().toRotationMatrix();
  T.translation() = pose.position;
  return T;
}

cable::Pose to_cable_pose(const Eigen::Isometry3d& pose) {
  cable::Pose p;
  p.position = pose.translation();
  p.orientation = Eigen::Quaterniond(pose.linear()).normalized();
  return p;
}

HeldClipWrench::HeldClipWrench(const Eigen::Isometry3d& reference, const Vector6d& clip_on_cable,
                               const Matrix6d& stiffness, const Eigen::Isometry3d& hand_to_clip, double share)
    : reference_(reference), w0_(clip_on_cable), k_(stiffness), hand_to_clip_(hand_to_clip), share_(share) {}

posture::AppliedWrench HeldClipWrench::wrench(const Eigen::Isometry3d& frame_pose, posture::Matrix6d* jacobian) const {
  const Eigen::Isometry3d clip = frame_pose * hand_to_clip_;
  const Eigen::Vector3d r = clip.translation() - frame_pose.translation();
  const Eigen::Vector3d phi = log_so3(clip.linear() * reference_.linear().transpose());
  Vector6d delta;
  delta << clip.translation() - reference_.translation(), phi;
  const Vector6d w_cable = w0_ + k_ * delta;  // clip on cable, torque about the clip point
  const Eigen::Vector3d force = -share_ * w_cable.head<3>();
  const Eigen::Vector3d torque_clip = -share_ * w_cable.tail<3>();
  posture::AppliedWrench out;
  out.force = force;
  out.torque = torque_clip + r.cross(force);
  if (jacobian != nullptr) {
    // Clip twist from hand twist: dp_c = dp_h - [r]x dphi_h, dphi_c = dphi_h; dDelta_rot = J_l^-1 dphi_c.
    Matrix6d B = Matrix6d::Zero();
    B.block<3, 3>(0, 0).setIdentity();
    B.block<3, 3>(0, 3) = -skew(r);
    B.block<3, 3>(3, 3) = left_jacobian_inverse(phi);
    const Matrix6d dw_cable = -share_ * k_ * B;  // d (force, torque about clip) applied to the hand
    Matrix6d A = Matrix6d::Identity();
    A.block<3, 3>(3, 0) = skew(r);  // torque about the hand origin: tau_c + r x F
    Matrix6d J = A * dw_cable;
    // dr = -[r]x dphi_h:  d(r x F) = dr x F = -[F]x dr = [F]x [r]x dphi_h
    J.block<3, 3>(3, 3) += skew(force) * skew(r);
    *jacobian = J;
  }
  return out;
}

CoupledFrameSolver::CoupledFrameSolver(cable::CableSolver& cable, posture::PostureSolver& posture)
    : cable_(&cable), posture_(&posture) {}

namespace {

using scene::FixedPoint;
using scene::Holder;
using Tables = SceneWorkspace::Tables;

Vector6d as_vector(const cable::ClipWrench& w) {
  Vector6d v;
  v << w.force, w.torque;
  return v;
}

std::string format(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

// A cable's name for the record ("#k" when it has none).
std::string cable_name(const cable::CableSolver& cable, int k) {
  const std::vector<cable::CableSpec>& cables = cable.model().spec().cables;
  if (k >= 0 && static_cast<std::size_t>(k) < cables.size() && !cables[static_cast<std::size_t>(k)].name.empty())
    return cables[static_cast<std::size_t>(k)].name;
  return "#" + std::to_string(k);
}

// The pose change from `from` to `to` (translation, rotation vector).
Vector6d pose_delta(const Eigen::Isometry3d& to, const Eigen::Isometry3d& from) {
  Vector6d delta;
  delta << to.translation() - from.translation(), log_so3(to.linear() * from.linear().transpose());
  return delta;
}

bool feels_cable(const CouplingSettings& settings, const ManikinPart& part) {
  if (!settings.feedback) return false;
  for (const HeldClip& h : part.held)
    if (h.loaded) return true;
  return false;
}

// A hand whose frame is prescribed completely (a frame target without rotation freedom) at the
// pose the cable was solved at ends there (Δ = 0 at the solution, whatever K), so its posture
// gets the constant wrench: the same fixed point, a simpler problem for the optimiser, and no
// stiffness to compute when every loaded hand is such (the hose held in two hands).
bool prescribed(const ManikinPart& part, const Holder& h, const FixedPoint& fp) {
  const HeldClip& held = part.held[h.held];
  for (const posture::FrameTarget& ft : part.problem.frame_targets)
    if (ft.frame == held.hand_frame && ft.rotation == posture::RotationFreedom::none &&
        (ft.target * held.hand_to_clip)
            .translation()
            .isApprox(fp.poses[static_cast<std::size_t>(h.slot)].translation(), 1e-12))
      return true;
  return false;
}

FixedPoint start_fixed_point(Tables& w, const cable::CableSolver& cable, const std::vector<ManikinPart>& parts) {
  FixedPoint fp;
  fp.poses.resize(w.slots.size());
  for (std::size_t k = 0; k < w.slots.size(); ++k) fp.poses[k] = to_isometry(cable.pose(w.slots[k].handle));
  for (const ManikinPart& part : parts) fp.starts.push_back(part.start);
  fp.last_model.resize(parts.size());
  for (std::size_t t = 0; t < parts.size(); ++t) fp.last_model[t].resize(parts[t].held.size());
  fp.used_K.assign(w.slots.size(), Matrix6d::Zero());
  fp.body_loads.resize(parts.size());
  fp.used_body_loads.resize(parts.size());
  // The body where the manikin is now (its last posture), for the first cable solve.
  for (std::size_t t = 0; t < parts.size(); ++t) {
    if (parts[t].body.empty()) continue;
    fp.any_body = true;
    const manikin::ManikinModel& model = parts[t].solver->model();
    const posture::PostureStart& st = parts[t].start;
    if (st.previous_configuration.size() == model.dof())
      manikin::forward_kinematics(model, w.data[t], st.previous_configuration);
    else if (st.configuration.size() == model.dof())
      manikin::forward_kinematics(model, w.data[t], st.configuration);
    else
      manikin::forward_kinematics(model, w.data[t], model.neutral_configuration());
  }
  return fp;
}

// Body contact (docs/coupling.md, "Body contact"). The capsules of every part's body where its
// posture (w.data) puts them, in the cable's contact shapes; a capsule that did not move is not
// touched (no call, no log entry). false with result.message on a failure.
bool pose_body(const Tables& w, const std::vector<ManikinPart>& parts, cable::CableSolver& cable, CableLog* log,
               CoupledSceneResult& result) {
  for (std::size_t t = 0; t < parts.size(); ++t) {
    const manikin::ManikinModel& model = parts[t].solver->model();
    for (const BodyShape& b : parts[t].body) {
      const manikin::Capsule& c = model.capsules()[static_cast<std::size_t>(b.capsule)];
      const auto l = static_cast<std::size_t>(c.link);
      const Eigen::Matrix3d& R = w.data[t].link_rotation[l];
      const Eigen::Vector3d& o = w.data[t].link_position[l];
      const Eigen::Vector3d a = o + R * c.a, e = o + R * c.b;
      const geometry::Shape& now = cable.model().spec().contact.shapes[static_cast<std::size_t>(b.shape)];
      if (now.from == a && now.to == e && now.radius == c.radius) continue;
      const geometry::Shape moved = geometry::Shape::capsule(a, e, c.radius);
      if (log) {
        CableCall call;
        call.kind = CableCall::Kind::set_shape;
        call.shape = b.shape;
        call.geometry = moved;
        log->push_back(std::move(call));
      }
      if (auto err = cable.set_contact_shape(b.shape, moved)) {
        result.message = "cable: " + err->message;
        return false;
      }
    }
  }
  return true;
}

// The cable's contact forces on every part's body capsules, summed per capsule and cable into
// fp.body_loads (the point in the link frame of the posture the cable was solved at).
void collect_body_loads(const Tables& w, const std::vector<ManikinPart>& parts, const cable::CableSolver& cable,
                        FixedPoint& fp) {
  for (auto& loads : fp.body_loads) loads.clear();
  if (!fp.any_body) return;
  const std::size_t nshapes = cable.model().spec().contact.shapes.size();
  std::vector<std::pair<int, int>> owner(nshapes, {-1, -1});  // shape -> (part, body entry)
  for (std::size_t t = 0; t < parts.size(); ++t)
    for (std::size_t i = 0; i < parts[t].body.size(); ++i) {
      const int j = parts[t].body[i].shape;
      if (j >= 0 && static_cast<std::size_t>(j) < nshapes)
        owner[static_cast<std::size_t>(j)] = {static_cast<int>(t), static_cast<int>(i)};
    }
  struct Sum {
    double weight = 0.0;
    Eigen::Vector3d weighted_point = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
  };
  std::vector<std::vector<Sum>> sums(parts.size());
  for (const cable::ContactForce& f : cable.contact_forces()) {
    const auto [t, i] = owner[static_cast<std::size_t>(f.shape)];
    if (t < 0) continue;
    const BodyShape& b = parts[static_cast<std::size_t>(t)].body[static_cast<std::size_t>(i)];
    std::vector<BodyContactLoad>& loads = fp.body_loads[static_cast<std::size_t>(t)];
    std::size_t k = 0;
    while (k < loads.size() && !(loads[k].capsule == b.capsule && loads[k].cable == f.cable)) ++k;
    if (k == loads.size()) {
      loads.push_back({});
      loads[k].capsule = b.capsule;
      loads[k].shape = b.shape;
      loads[k].cable = f.cable;
      sums[static_cast<std::size_t>(t)].resize(loads.size());
    }
    const Eigen::Vector3d force = -f.force();  // on the body
    BodyContactLoad& load = loads[k];
    Sum& sum = sums[static_cast<std::size_t>(t)][k];
    ++load.contacts;
    load.force += force;
    load.normal_force -= f.normal_force * f.normal;
    sum.weight += force.norm();
    sum.weighted_point += force.norm() * f.point;
    sum.moment += f.point.cross(force);
    if (load.contacts == 1) load.point = f.point;
  }
  for (std::size_t t = 0; t < parts.size(); ++t) {
    const manikin::ManikinModel& model = parts[t].solver->model();
    for (std::size_t k = 0; k < fp.body_loads[t].size(); ++k) {
      BodyContactLoad& load = fp.body_loads[t][k];
      const Sum& sum = sums[t][k];
      if (sum.weight > 0.0) load.point = sum.weighted_point / sum.weight;
      load.torque = sum.moment - load.point.cross(load.force);
      const auto l = static_cast<std::size_t>(model.capsules()[static_cast<std::size_t>(load.capsule)].link);
      load.offset = w.data[t].link_rotation[l].transpose() * (load.point - w.data[t].link_position[l]);
    }
  }
}

// How far the body loads of the last cable solve are from those the postures balanced: the
// largest relative change of a load's force and of its moment about its link's origin (both at
// the posture now); a load that appeared or vanished counts as a change of 1.
double body_load_change(const Tables& w, const FixedPoint& fp, const std::vector<ManikinPart>& parts,
                        const CouplingSettings& settings) {
  double change = 0.0;
  for (std::size_t t = 0; t < parts.size(); ++t) {
    const manikin::ManikinModel& model = parts[t].solver->model();
    const std::vector<BodyContactLoad>& now = fp.body_loads[t];
    const std::vector<BodyContactLoad>& used = fp.used_body_loads[t];
    auto moment = [&](const BodyContactLoad& load) {
      const auto l = static_cast<std::size_t>(model.capsules()[static_cast<std::size_t>(load.capsule)].link);
      return Eigen::Vector3d((w.data[t].link_rotation[l] * load.offset).cross(load.force) + load.torque);
    };
    for (const BodyContactLoad& a : now) {
      const BodyContactLoad* b = nullptr;
      for (const BodyContactLoad& u : used)
        if (u.capsule == a.capsule && u.cable == a.cable) b = &u;
      if (b == nullptr) return 1.0;
      const Eigen::Vector3d ma = moment(a);
      change = std::max({change, (a.force - b->force).norm() / (a.force.norm() + settings.force_floor),
                         (ma - moment(*b)).norm() / (ma.norm() + settings.torque_floor)});
    }
    for (const BodyContactLoad& u : used) {
      bool found = false;
      for (const BodyContactLoad& a : now) found = found || (u.capsule == a.capsule && u.cable == a.cable);
      if (!found) return 1.0;
    }
  }
  return change;
}

// 0. The hands left the clips within the pose tolerance of where the cable was solved: the
// cable's wrench there is W + K·Δ to first order; when K·Δ is within the wrench tolerance too,
// the fixed point holds without solving the cable again (the cable stays at the poses of the
// last solve, at most the pose tolerance from the hands').
bool confirmed_by_stiffness(const Tables& w, const FixedPoint& fp, cable::CableSolver& cable,
                            const std::vector<ManikinPart>& parts, const CouplingSettings& settings, CableLog* log,
                            CoupledSceneResult& result) {
  if (!(fp.have_posture && settings.feedback && fp.residual <= 1.0 && fp.last_K.size() > 0)) return false;
  // K knows nothing of the body under the cable: no cable on the body, and the body moved to the
  // new postures still reaching no part of the network (the equilibrium is then exactly the same).
  if (fp.any_body && (fp.body_active() || !pose_body(w, parts, cable, log, result) || !cable.at_equilibrium()))
    return false;
  Eigen::VectorXd delta(6 * static_cast<Eigen::Index>(w.slots.size()));
  for (std::size_t k = 0; k < w.slots.size(); ++k)
    delta.segment<6>(6 * static_cast<Eigen::Index>(k)) = pose_delta(fp.poses[k], fp.previous_pose[k]);
  const Eigen::VectorXd dw = fp.last_K * delta;
  double dwrench = 0.0;
  for (std::size_t k = 0; k < w.slots.size(); ++k) {
    const Eigen::Index o = 6 * static_cast<Eigen::Index>(k);
    dwrench =
        std::max({dwrench, dw.segment<3>(o).norm() / (fp.previous_wrench[k].head<3>().norm() + settings.force_floor),
                  dw.segment<3>(o + 3).norm() / (fp.previous_wrench[k].tail<3>().norm() + settings.torque_floor)});
  }
  if (dwrench > 0.5 * settings.relative_wrench_tolerance) return false;  // (half: the neglected O(Δ²) and the floors)
  result.pose_change = fp.residual * settings.position_tolerance;
  result.wrench_change = dwrench;
  result.pose_change_history.push_back(result.pose_change);
  result.converged = true;
  return true;
}

// 1. Cable at the current clip poses. Without feedback the posture does not use the cable's
// wrench, so the cable is solved once, at the poses the hands take (not first at the old ones).
// false with result.message on a failure.
bool solve_cable(const Tables& w, FixedPoint& fp, cable::CableSolver& cable, const std::vector<ManikinPart>& parts,
                 const CouplingSettings& settings, CableLog* log, CoupledSceneResult& result) {
  fp.wrench.assign(w.slots.size(), Vector6d::Zero());
  if (!(settings.feedback || fp.have_posture || w.slots.empty())) return true;
  for (std::size_t k = 0; k < w.slots.size(); ++k) {
    if (log) log->push_back({CableCall::Kind::set_pose, w.slots[k].handle, to_cable_pose(fp.poses[k]), {}});
    if (auto e = cable.set_pose(w.slots[k].handle, to_cable_pose(fp.poses[k]))) {
      result.message = "cable: " + e->message;
      return false;
    }
  }
  if (fp.any_body && !pose_body(w, parts, cable, log, result)) return false;
  if (log) log->push_back({CableCall::Kind::solve, {}, {}, {}});
  const double cable_start = process_cpu_seconds();
  result.cable = cable.solve();
  result.cable_cpu_time += process_cpu_seconds() - cable_start;
  ++result.cable_solves;
  result.cable_iterations += result.cable.iterations;
  if (!result.cable.ok()) {
    result.message =
        std::string("cable solve failed (") + cable::to_string(result.cable.status) + "): " + result.cable.message;
    return false;
  }
  for (std::size_t k = 0; k < w.slots.size(); ++k) fp.wrench[k] = as_vector(cable.handle_wrench(w.slots[k].handle));
  collect_body_loads(w, parts, cable, fp);
  return true;
}

// 2. Converged? The two solvers agree: the cable is solved where the hands hold the clips
// (within the pose tolerance), and its wrench there is the one the postures balanced — their
// model W + K·Δ about the last solve, evaluated at the new poses — within the relative wrench
// tolerance (docs/coupling.md: why not two successive wrenches). true: the iteration ends.
bool agreed(const Tables& w, FixedPoint& fp, const std::vector<ManikinPart>& parts, const CouplingSettings& settings,
            bool last_iteration, CoupledSceneResult& result) {
  if (!fp.have_posture) return false;
  double dpose = 0.0, dwrench = 0.0;
  dpose = settings.feedback ? fp.offset : fp.residual;
  for (std::size_t k = 0; k < w.slots.size(); ++k) {
    const Vector6d delta = pose_delta(fp.poses[k], fp.previous_pose[k]);
    const Vector6d predicted = fp.previous_wrench[k] + fp.used_K[k] * delta;
    const Vector6d& wk = fp.wrench[k];
    const double df = (wk.head<3>() - predicted.head<3>()).norm() / (wk.head<3>().norm() + settings.force_floor);
    const double dt = (wk.tail<3>() - predicted.tail<3>()).norm() / (wk.tail<3>().norm() + settings.torque_floor);
    dwrench = std::max({dwrench, df, dt});
  }
  result.pose_change = fp.residual * settings.position_tolerance;
  result.wrench_change = dwrench;
  result.pose_change_history.push_back(result.pose_change);
  fp.body_change = fp.any_body ? body_load_change(w, fp, parts, settings) : 0.0;
  result.body_load_change = fp.body_change;
  if ((dpose <= 1.0 && dwrench <= settings.relative_wrench_tolerance &&
       fp.body_change <= settings.relative_body_load_tolerance) ||
      !settings.feedback) {
    result.converged = true;
    return true;
  }
  if (!last_iteration) return false;
  if (settings.acceptable_position > 0 && dpose * settings.position_tolerance <= settings.acceptable_position &&
      dwrench <= settings.acceptable_wrench && fp.body_change <= settings.acceptable_wrench) {
    result.converged = true;
    result.tight = false;
  }
  return true;
}

// 3a. The stiffness K of the held clips, when a loaded hand is not prescribed at its clip pose
// or step 0 is to confirm the fixed point. Every loaded hand prescribed: the postures take the
// constant wrench, but K is still formed for step 0, which then confirms the fixed point instead
// of solving the cable again; K comes from the factorisation the solve left (back
// substitutions), a fraction of a cable solve. false with result.message on a failure.
bool form_stiffness(const Tables& w, FixedPoint& fp, cable::CableSolver& cable, const std::vector<ManikinPart>& parts,
                    const CouplingSettings& settings, CableLog* log, CoupledSceneResult& result) {
  bool need_k = false, loaded = false;
  std::vector<char> slot_prescribed(w.slots.size(), 0);
  for (std::size_t t = 0; t < parts.size(); ++t)
    for (const Holder& h : w.holders[t]) {
      const bool p = prescribed(parts[t], h, fp);
      if (p) slot_prescribed[static_cast<std::size_t>(h.slot)] = 1;
      need_k = need_k || (parts[t].held[h.held].loaded && !p);
      loaded = loaded || parts[t].held[h.held].loaded;
    }
  const Eigen::Index n6 = 6 * static_cast<Eigen::Index>(w.slots.size());
  fp.K = Eigen::MatrixXd::Zero(n6, n6);
  fp.last_K.resize(0, 0);  // the skip of step 0 needs this iteration's K
  const bool k_for_skip = !need_k && loaded && settings.skip_confirming_solve;
  if (settings.feedback && settings.exact_stiffness && !w.slots.empty() && (need_k || k_for_skip)) {
    if (log) log->push_back({CableCall::Kind::stiffness, {}, {}, w.handles});
    const double stiffness_start = process_cpu_seconds();
    auto k = cable.stiffness(w.handles);
    result.cable_cpu_time += process_cpu_seconds() - stiffness_start;
    if (!k) {
      result.message = "cable stiffness: " + k.error().message;
      return false;
    }
    fp.K = k.value();
    fp.last_K = fp.K;
  }
  for (std::size_t k = 0; k < w.slots.size(); ++k)
    fp.used_K[k] = settings.feedback && fp.last_K.size() > 0 && !slot_prescribed[k]
                       ? fp.K.block<6, 6>(6 * static_cast<Eigen::Index>(k), 6 * static_cast<Eigen::Index>(k)).eval()
                       : Matrix6d::Zero().eval();
  return true;
}

// Part t's problem with the cable modelled as -(W + K·Δ) on its loaded hands.
posture::PostureProblem problem_with_cable(const Tables& w, FixedPoint& fp, const cable::CableSolver& cable,
                                           const std::vector<ManikinPart>& parts, std::size_t t,
                                           const CouplingSettings& settings) {
  posture::PostureProblem p = parts[t].problem;
  if (!settings.feedback) return p;
  for (const Holder& h : w.holders[t]) {
    const HeldClip& held = parts[t].held[h.held];
    if (!held.loaded) continue;
    const int s = h.slot;
    const Matrix6d Kss = prescribed(parts[t], h, fp) ? Matrix6d::Zero().eval() : fp.K.block<6, 6>(6 * s, 6 * s).eval();
    posture::ExternalLoad load;
    load.label = "cable at " + held.hand_frame;
    load.frame = held.hand_frame;
    load.kind = "clip";
    load.source = held.source;
    auto m =
        std::make_shared<HeldClipWrench>(fp.poses[static_cast<std::size_t>(s)], fp.wrench[static_cast<std::size_t>(s)],
                                         Kss, held.hand_to_clip, held.share);
    fp.last_model[t][h.held] = m;
    load.model = m;
    p.loads.push_back(std::move(load));
  }
  // The cable lying on the body: its contact forces of the last cable solve on their links, as
  // point loads fixed on the links (the lagged loads of the fixed point, no stiffness).
  const manikin::ManikinModel& model = parts[t].solver->model();
  for (const BodyContactLoad& b : fp.body_loads[t]) {
    posture::ExternalLoad load;
    load.link = model.link_name(model.capsules()[static_cast<std::size_t>(b.capsule)].link);
    load.source = cable_name(cable, b.cable);
    load.label = load.source + " on " + load.link;
    load.kind = "cable_contact";
    load.offset = b.offset;
    load.constant.force = b.force;
    load.constant.torque = b.torque;
    p.loads.push_back(std::move(load));
  }
  return p;
}

// 3b. The posture solves with the linearised cable; false with result.message (and the failed
// manikin) when a posture is not usable.
bool solve_postures(Tables& w, FixedPoint& fp, const cable::CableSolver& cable, const std::vector<ManikinPart>& parts,
                    const CouplingSettings& settings, CoupledSceneResult& result) {
  for (std::size_t t = 0; t < parts.size(); ++t) {
    // A manikin that does not feel the cable has the same posture in every iteration.
    const bool body = settings.feedback && (!fp.body_loads[t].empty() || !fp.used_body_loads[t].empty());
    if (fp.have_posture && !feels_cable(settings, parts[t]) && !body) continue;
    const posture::PostureProblem p = problem_with_cable(w, fp, cable, parts, t, settings);
    ManikinOutcome& out = result.manikins[t];
    const double posture_start = process_cpu_seconds();
    out.posture = parts[t].solver->solve(p, fp.starts[t]);
    result.posture_cpu_time += process_cpu_seconds() - posture_start;
    result.posture_iterations += out.posture.iterations;
    ++out.solves;
    // A feasible posture at the optimiser's iteration cap is used (its constraints hold; only the
    // comfort optimum is not certified); infeasible and invalid problems stop the frame.
    const bool usable = out.posture.ok() ||
                        (out.posture.status == posture::PostureStatus::not_converged &&
                         out.posture.max_equality_violation <= 1e-6 && out.posture.max_inequality_violation <= 1e-6);
    if (!usable) {
      result.message = posture::failure_text(out.posture);
      result.failed_manikin = static_cast<int>(t);
      return false;
    }
    fp.starts[t] = posture::warm_start(out.posture);
    fp.starts[t].previous_configuration = parts[t].start.previous_configuration;
    manikin::forward_kinematics(parts[t].solver->model(), w.data[t], out.posture.configuration);
    if (settings.feedback) fp.used_body_loads[t] = fp.body_loads[t];
  }
  return true;
}

// 4. New clip poses from the hands, under-relaxed when the iteration does not contract
// (docs/coupling.md: the relaxation rule). K = 0 is the plain Gauss–Seidel sweep kept for
// comparison: never relaxed.
void update_clip_poses(const Tables& w, FixedPoint& fp, const std::vector<ManikinPart>& parts,
                       const CouplingSettings& settings) {
  fp.residual = 0.0;
  std::vector<Eigen::Isometry3d> from_hands(w.slots.size());
  for (std::size_t k = 0; k < w.slots.size(); ++k) {
    const scene::HandleSlot& s = w.slots[k];
    from_hands[k] = w.hand_pose(s.part, s.frame) * parts[s.part].held[s.held].hand_to_clip;
    const double dp = (from_hands[k].translation() - fp.poses[k].translation()).norm();
    const double da = log_so3(from_hands[k].linear() * fp.poses[k].linear().transpose()).norm();
    fp.residual = std::max({fp.residual, dp / settings.position_tolerance, da / settings.angle_tolerance});
  }
  if (settings.exact_stiffness && fp.residual > fp.previous_residual && fp.residual > 1.0)
    fp.relaxation = std::max(0.125, 0.5 * fp.relaxation);
  else if (fp.residual < 0.9 * fp.previous_residual)
    fp.relaxation = std::min(1.0, 2.0 * fp.relaxation);
  fp.previous_residual = fp.residual;
  fp.offset = 0.0;
  for (std::size_t k = 0; k < w.slots.size(); ++k) {
    if (fp.relaxation >= 1.0 || !settings.feedback) {
      fp.poses[k] = from_hands[k];
      continue;
    }
    const Eigen::Quaterniond a(fp.poses[k].linear()), b(from_hands[k].linear());
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = a.slerp(fp.relaxation, b).toRotationMatrix();
    T.translation() = (1.0 - fp.relaxation) * fp.poses[k].translation() + fp.relaxation * from_hands[k].translation();
    fp.poses[k] = T;
    fp.offset =
        std::max({fp.offset, (from_hands[k].translation() - T.translation()).norm() / settings.position_tolerance,
                  log_so3(from_hands[k].linear() * T.linear().transpose()).norm() / settings.angle_tolerance});
  }
}

enum class StepResult { iterate, done, failed };

// One iteration of the fixed point: steps 0-4.
StepResult fixed_point_step(Tables& w, FixedPoint& fp, cable::CableSolver& cable, const std::vector<ManikinPart>& parts,
                            const CouplingSettings& settings, CableLog* log, bool last_iteration,
                            CoupledSceneResult& result) {
  if (confirmed_by_stiffness(w, fp, cable, parts, settings, log, result)) return StepResult::done;
  if (!solve_cable(w, fp, cable, parts, settings, log, result)) return StepResult::failed;
  if (agreed(w, fp, parts, settings, last_iteration, result)) return StepResult::done;
  if (!form_stiffness(w, fp, cable, parts, settings, log, result)) return StepResult::failed;
  if (!solve_postures(w, fp, cable, parts, settings, result)) return StepResult::failed;
  ++result.iterations;
  fp.have_posture = true;
  fp.previous_pose = fp.poses;
  fp.previous_wrench = fp.wrench;
  update_clip_poses(w, fp, parts, settings);
  // Nothing held: one posture solve is the fixed point, unless the cable lies on a body (its loads
  // and the body's pose are then iterated to agreement).
  if (w.slots.empty() && !(settings.feedback && fp.body_active())) {
    result.converged = true;
    return StepResult::done;
  }
  return StepResult::iterate;
}

// Report, from the final postures and the cable at the final clip poses.
void report(const Tables& w, const FixedPoint& fp, const cable::CableSolver& cable,
            const std::vector<ManikinPart>& parts, const CouplingSettings& settings, CoupledSceneResult& result) {
  for (std::size_t t = 0; t < parts.size(); ++t) {
    for (const Holder& h : w.holders[t]) {
      const HeldClip& held = parts[t].held[h.held];
      HeldClipResult r;
      r.held = held;
      r.clip_pose = fp.poses[static_cast<std::size_t>(h.slot)];
      r.on_cable = cable.handle_wrench(held.handle);
      // The load the posture solve applied (its linearisation about the previous clip pose).
      if (settings.feedback && held.loaded && fp.last_model[t][h.held])
        r.on_hand = fp.last_model[t][h.held]->wrench(w.hand_pose(t, h.frame), nullptr);
      result.manikins[t].held.push_back(r);
    }
    result.manikins[t].body_loads = fp.body_loads[t];
  }
  if (!result.converged && result.message.empty())
    result.message =
        "coupling did not converge after " + std::to_string(result.iterations) + " iterations: clip pose change " +
        format(result.pose_change) + " m, relative wrench change " + format(result.wrench_change) +
        (fp.any_body ? ", relative change of the cable's loads on the body " + format(fp.body_change) : std::string()) +
        " (tolerances " + format(settings.position_tolerance) + " m, " + format(settings.relative_wrench_tolerance) +
        ")";
}

}  // namespace

void replay(cable::CableSolver& cable, const CableLog& log) {
  for (const CableCall& c : log) {
    switch (c.kind) {
      case CableCall::Kind::set_pose: cable.set_pose(c.handle, c.pose); break;
      case CableCall::Kind::solve: cable.solve(); break;
      case CableCall::Kind::stiffness: (void)cable.stiffness(c.handles); break;
      case CableCall::Kind::set_holding: (void)cable.set_holding(c.handle.index, c.free, c.clip, c.clip_type); break;
      case CableCall::Kind::commit_friction: cable.commit_friction_frame(); break;
      case CableCall::Kind::set_shape: (void)cable.set_contact_shape(c.shape, c.geometry); break;
    }
  }
}

CoupledSceneResult solve_scene(SceneWorkspace& workspace, cable::CableSolver& cable,
                               const std::vector<ManikinPart>& parts, const CouplingSettings& settings, CableLog* log) {
  CoupledSceneResult result;
  result.manikins.resize(parts.size());
  Result<Tables*> prepared = workspace.prepare(parts);
  if (!prepared) {
    result.message = prepared.error().message;
    if (const auto unknown = unknown_hand_frame(parts)) result.failed_manikin = static_cast<int>(unknown->part);
    return result;
  }
  Tables* const w = prepared.value();
  FixedPoint fp = start_fixed_point(*w, cable, parts);
  for (int it = 0; it <= settings.max_iterations; ++it) {
    const StepResult r = fixed_point_step(*w, fp, cable, parts, settings, log, it == settings.max_iterations, result);
    if (r == StepResult::failed) return result;
    if (r == StepResult::done) break;
  }
  report(*w, fp, cable, parts, settings, result);
  return result;
}

CoupledSceneResult solve_scene(cable::CableSolver& cable, const std::vector<ManikinPart>& parts,
                               const CouplingSettings& settings, CableLog* log) {
  SceneWorkspace workspace;
  return solve_scene(workspace, cable, parts, settings, log);
}

CoupledFrameResult CoupledFrameSolver::solve(const posture::PostureProblem& problem, const std::vector<HeldClip>& held,
                                             const posture::PostureStart& start, const CouplingSettings& settings) {
  std::vector<ManikinPart> parts(1);
  parts[0].solver = posture_;
  parts[0].problem = problem;
  parts[0].held = held;
  parts[0].start = start;
  CoupledSceneResult s = solve_scene(workspace_, *cable_, parts, settings);
  CoupledFrameResult result;
  result.converged = s.converged;
  result.message = std::move(s.message);
  result.iterations = s.iterations;
  result.cable_iterations = s.cable_iterations;
  result.posture_iterations = s.posture_iterations;
  result.pose_change = s.pose_change;
  result.wrench_change = s.wrench_change;
  result.pose_change_history = std::move(s.pose_change_history);
  result.cable = std::move(s.cable);
  result.posture = std::move(s.manikins[0].posture);
  result.held = std::move(s.manikins[0].held);
  return result;
}

}  // namespace marionette::coupling
