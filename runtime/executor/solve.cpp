// The coupled executor's frame solving: the retries around one coupled solve (solve_once) — sliding
// feet without their step bound, a two-hand clip within the path tolerance, a `free about` hand
// that rolled away from its clip point, a gaze that could not be kept.
#include <algorithm>

#include "runtime/executor/internal/executor_impl.hpp"

namespace marionette::runtime {

NextResult AssemblyExecutor::Impl::solve(const Step& step, Frame& frame) {
  // The cable's friction frame ends with the last accepted frame (its anchors and normal forces
  // are where this frame's friction starts); logged, so a restore replays it.
  if (cable) {
    cable->commit_friction_frame();
    st.cable_log.push_back({coupling::CableCall::Kind::commit_friction, {}, {}, {}});
  }
  if (std::string e = sync_marks(); !e.empty()) return {NextKind::failed, e};
  bool sliding = false;
  for (const Body& b : st.bodies) sliding = sliding || b.feet_sliding;
  const bool retried = sliding && step.bound_steps;
  // The step bound of sliding feet is a wish (no walking model): a frame that is infeasible with
  // it is solved again with the feet free to go anywhere on the floor. The bounded attempt is not
  // explained (the posture solver's infeasibility stages: the hose at 10 MPa in hose_sweep spent
  // 250 of its lock frame's 650 iterations on them); when the free feet fail too, theirs is.
  Step bounded = step;
  bounded.explain_infeasibility = !retried;
  NextResult r = solve_two_hands(bounded, frame);
  if (r.kind != NextKind::failed || !retried) return r;
  Step free_feet = step;
  free_feet.bound_steps = false;
  Frame f = blank_frame(frame);
  NextResult r2 = solve_two_hands(free_feet, f);
  if (r2.kind == NextKind::failed) {
    r2.message += beyond_the_feet();
    frame = std::move(f);
    return r2;
  }
  f.notes.push_back("the feet stepped further than " + num(std::max(kFootStep, kFootSpeed * step.dt) * 1000, 3) +
                    " mm in this frame (infeasible within that step: " + r.message + ")");
  frame = std::move(f);
  return r2;
}

// Where the operation takes a hand (the grip's final target, the support point, a held clip's
// target) when that lies beyond what the body spans from the feet: appended to a failure of
// sliding feet (a support 5 m away read only "no balanced posture"). Empty otherwise.
std::string AssemblyExecutor::Impl::beyond_the_feet() const {
  struct Goal {
    int manikin, hand;
    Vector3d point;
  };
  std::vector<Goal> goals;
  if (st.kind == OpKind::reach)
    for (const Reach& r : st.reaches) goals.push_back({r.manikin, r.hand, r.to.translation()});
  if (st.kind == OpKind::support) goals.push_back({st.support_manikin, st.support_hand, st.support.point});
  if (st.kind == OpKind::motion && st.moved)
    for (const auto& [m, h] : holders(*st.moved)) goals.push_back({m, h, st.to.translation()});
  for (const Goal& g : goals) {
    const manikin::ManikinModel& model = *models[static_cast<std::size_t>(g.manikin)];
    const Body& b = st.bodies[static_cast<std::size_t>(g.manikin)];
    if (!b.feet_sliding) continue;
    double span = 0.0;
    Vector3d feet = Vector3d::Zero();
    for (int f = 0; f < 2; ++f) {
      const FootPlace& fp = b.feet[static_cast<std::size_t>(f)];
      feet +=
          0.5 * Vector3d(fp.x, fp.y, b.foot_floor[static_cast<std::size_t>(f)].value_or(scene->floor_z.value_or(0.0)));
      span = std::max(span, model.max_frame_distance(model.frame_index(sole_frame(f)).value(),
                                                     model.frame_index(grip_frame(g.hand)).value()));
    }
    const double d = (g.point - feet).norm();
    const double height = g.point.z() - feet.z();
    const std::string goal = "; the " + hand_label(g.manikin, g.hand) + "'s goal is ";
    if (height > span)
      return goal + num(height, 3) + " m above the feet, more than the " + num(span, 3) +
             " m the body spans from them: no stance on this floor reaches it (the sliding feet only move the manikin "
             "along the floor)";
    if (d > span)
      return goal + num(d, 3) + " m from the feet, more than the " + num(span, 3) +
             " m the body spans from them: the sliding feet carry the manikin towards it frame by frame (there is no "
             "walking model), and from here no posture was found; bring the manikin closer first (`support left_foot "
             "on floor at ...`, `support right_foot on floor at ...`)";
  }
  return "";
}

NextResult AssemblyExecutor::Impl::solve_two_hands(const Step& step, Frame& frame) {
  NextResult r = solve_rolling(step, frame);
  if (r.kind != NextKind::failed || !step.moved || step.tolerance <= 0 || step.relax_two_hands) return r;
  const auto hs = holders(*step.moved);
  if (hs.size() < 2) return r;
  // A clip held by two hands follows the path exactly (solve_once), because the posture problem
  // has no "rigid between two hands" constraint. When that is infeasible, the path tolerance is
  // used in two stages: (1) each hand may take the clip within the tolerance (the hands may then
  // disagree about its pose); (2) the clip pose halfway between the two hands' versions, brought
  // back within the tolerance of the path point, is the exact target of both hands. Only a frame
  // that failed pays for this.
  const State before = state_without_log();
  const auto give_up = [&] {
    restore_keeping_log(before);
    write_cable_poses();
    return r;
  };
  Step relaxed = step;
  relaxed.relax_two_hands = true;
  Frame probe = blank_frame(frame);
  if (solve_rolling(relaxed, probe).kind == NextKind::failed) return give_up();
  double offset = 0.0, angle = 0.0;
  const Isometry3d between = between_the_hands(hs, step, offset, angle);
  restore_keeping_log(before);
  write_cable_poses();
  Step shifted = step;
  shifted.path_target = step.clip_target;
  shifted.clip_target = between;
  Frame f = blank_frame(frame);
  NextResult r2 = solve_rolling(shifted, f);
  if (r2.kind == NextKind::failed) return give_up();
  f.notes.push_back("both hands take " + scene->clip_name(*step.moved) + " " + num(offset * 1000, 3) + " mm and " +
                    num(angle * 180 / 3.14159265358979323846, 3) +
                    " deg off the path (within the tolerance): on the path exactly it was infeasible (" + r.message +
                    ")");
  frame = std::move(f);
  return r2;
}

Isometry3d AssemblyExecutor::Impl::between_the_hands(const std::vector<std::pair<int, int>>& hs, const Step& step,
                                                     double& offset, double& angle_off) const {
  std::vector<Isometry3d> versions;
  for (const auto& [m, h] : hs) {
    const manikin::ManikinModel& model = *models[static_cast<std::size_t>(m)];
    manikin::ManikinData data(model);
    manikin::forward_kinematics(model, data, st.bodies[static_cast<std::size_t>(m)].q);
    const Isometry3d grip = frame_pose(model, data, grip_frame(h));
    versions.push_back(
        grip * clip_to_grip(st.bodies[static_cast<std::size_t>(m)].hands[static_cast<std::size_t>(h)]).inverse());
  }
  Vector3d p = Vector3d::Zero();
  for (const Isometry3d& v : versions) p += v.translation() / static_cast<double>(versions.size());
  Eigen::Quaterniond q(versions[0].linear());
  for (std::size_t i = 1; i < versions.size(); ++i)
    q = q.slerp(1.0 / static_cast<double>(i + 1), Eigen::Quaterniond(versions[i].linear()));
  // Back within the tolerance: the position within it, the orientation within tolerance / lever
  // (the lever of the one-hand guided axis points, solve_once).
  const Isometry3d& target = step.clip_target;
  Vector3d d = p - target.translation();
  if (d.norm() > step.tolerance) d *= step.tolerance / d.norm();
  const Eigen::Quaterniond q0(target.linear());
  const double angle = q0.angularDistance(q), max_angle = step.tolerance / kGuideLever;
  if (angle > max_angle) q = q0.slerp(max_angle / angle, q);
  offset = d.norm();
  angle_off = q0.angularDistance(q);
  return iso(q.toRotationMatrix(), target.translation() + d);
}

NextResult AssemblyExecutor::Impl::solve_rolling(const Step& step, Frame& frame) {
  // A hand that holds a clip `free about` an axis turns about the axis through the clip point
  // (free_axis_grip_target): when the posture rolled the hand within the frame, the clip point
  // left its target; solve the frame again from the new roll (at most twice; the roll changes
  // little from one frame to the next, so this is rare). The cable log keeps every call of the
  // discarded attempts, so a restore replays the solver's state exactly.
  constexpr double kClipPointTolerance = 2e-4;  // m
  bool any_free = false;
  for (const Body& b : st.bodies)
    for (const Hold& hold : b.hands) any_free = any_free || (hold.active && hold.free_axis);
  for (const auto& [reach, target] : step.reach) any_free = any_free || reach.hold.free_axis.has_value();
  if (!any_free) return solve_with_gaze(step, frame);
  const State before = state_without_log();
  roll_hint.assign(st.bodies.size(), Eigen::VectorXd());
  NextResult r;
  for (int attempt = 0;; ++attempt) {
    free_axis_targets.clear();
    Frame f = blank_frame(frame);
    r = solve_with_gaze(step, f);
    const double error = r.kind != NextKind::failed ? free_axis_error() : 0.0;
    if (r.kind == NextKind::failed || error <= kClipPointTolerance || attempt == 2) {
      frame = std::move(f);
      if (error > kClipPointTolerance)
        frame.notes.push_back("a clip held `free about` an axis is " + num(error * 1000, 3) +
                              " mm from its target (the hand kept rolling)");
      break;
    }
    for (std::size_t m = 0; m < st.bodies.size(); ++m) roll_hint[m] = st.bodies[m].q;
    restore_keeping_log(before);
  }
  roll_hint.clear();
  return r;
}

double AssemblyExecutor::Impl::free_axis_error() const {
  double e = 0.0;
  for (const FreeAxisTarget& t : free_axis_targets) {
    const manikin::ManikinModel& model = *models[static_cast<std::size_t>(t.manikin)];
    manikin::ManikinData data(model);
    manikin::forward_kinematics(model, data, st.bodies[static_cast<std::size_t>(t.manikin)].q);
    const std::size_t f = static_cast<std::size_t>(model.frame_index(grip_frame(t.hand)).value());
    e = std::max(e, (data.frame_position[f] + data.frame_rotation[f] * t.clip_in_grip - t.target).norm());
  }
  return e;
}

// The grip target of a hand that holds a clip `free about` an axis (a grip axis, `freedom`) with
// the clip at `clip_rt`: the hand may turn about the axis THROUGH THE CLIP POINT, so the clip
// stays at its target whatever roll the posture chooses. The posture solver's frame target turns
// about the grip origin instead; the target therefore starts from the roll the hand has now
// (`q`): grip orientation = nominal · Rot_axis(roll), grip origin = clip point + R_grip·gripᵀ·offset.
// When the posture changes the roll within the frame the clip point moves by |Δroll|·(offset
// normal to the axis); solve() then solves the frame again from the new roll.
Isometry3d AssemblyExecutor::Impl::free_axis_grip_target(int m, int h, const Hold& hold, const Isometry3d& clip_rt,
                                                         posture::RotationFreedom freedom,
                                                         const Eigen::VectorXd& q) const {
  const Isometry3d nominal = clip_rt * clip_to_grip(hold);
  const int axis = freedom == posture::RotationFreedom::about_x   ? 0
                   : freedom == posture::RotationFreedom::about_y ? 1
                                                                  : 2;
  const manikin::ManikinModel& model = *models[static_cast<std::size_t>(m)];
  manikin::ManikinData data(model);
  manikin::forward_kinematics(model, data, q);
  const Matrix3d hand = data.frame_rotation[static_cast<std::size_t>(model.frame_index(grip_frame(h)).value())];
  // Twist of the hand's orientation relative to the nominal grip about the free axis.
  const Eigen::Quaterniond rel(nominal.linear().transpose() * hand);
  const double roll = 2.0 * std::atan2(rel.vec()[axis], rel.w());
  const Matrix3d R = nominal.linear() * Eigen::AngleAxisd(roll, Vector3d::Unit(axis)).toRotationMatrix();
  return iso(R, clip_rt.translation() + R * hold.grip.transpose() * ev(hold.offset));
}

NextResult AssemblyExecutor::Impl::solve_with_gaze(const Step& step, Frame& frame) {
  bool gaze_failed = false;
  NextResult r = solve_once(step, frame, true, gaze_failed);
  if (r.kind == NextKind::failed && gaze_failed) {
    // The gaze is a wish, not a constraint of the task: without it the frame may be feasible.
    Frame retry = blank_frame(frame);
    bool unused = false;
    NextResult r2 = solve_once(step, retry, false, unused);
    if (r2.kind != NextKind::failed) {
      retry.notes.push_back("the gaze target could not be kept in view in this frame");
      frame = std::move(retry);
      return r2;
    }
  }
  return r;
}

}  // namespace marionette::runtime
