// The coupled executor's planned approach (docs/planning.md): when the straight motion of a hand
// is blocked (a grasp's reach, a held clip moved to a pose or snapped, a palm going to its support
// point), solver/planning plans the hand's way round the obstacles from the posture the motion got
// to, with this frame's posture problem (feet, other hand, clearance) as the projection; the
// plan's guides become the operation's next frames (reach_step, motion_plan_step, support_step),
// each solved like any other frame, the cable's loads included.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "runtime/executor/internal/executor_impl.hpp"
#include "solver/planning/approach_planner.hpp"

namespace marionette::runtime {

namespace {

std::string explain(const posture::PostureResult& r) {
  std::string why;
  for (const posture::Infeasibility& inf : r.infeasibility) why += (why.empty() ? "" : "; ") + inf.explanation;
  return why.empty() ? r.message : why;
}

// Empty when the grip reaches the target without any obstacle (clearance off), else why not: the
// reach shortfall of the body with its feet where they are (balance off as well), and what
// balance adds to it. Costs one solve, two when the target is out of reach.
std::string beyond_reach(const manikin::ManikinModel& model, const planning::ApproachProblem& ap) {
  posture::PostureProblem open = ap.problem;
  open.clearance.enabled = false;
  open.guided_points[ap.hand_point].guide = ap.to;
  open.guided_points[ap.hand_point].tolerance = 1e-3;
  posture::PostureSolver solver(model);
  const posture::PostureResult balanced = solver.solve(open, ap.start);
  if (balanced.ok()) return "";
  open.balance = false;
  const posture::PostureResult unbalanced = solver.solve(open, ap.start);
  if (!unbalanced.ok())
    return "the target is beyond reach without any obstacle too (" + explain(unbalanced) +
           ", even without balance): no approach round obstacles can help, so none was planned";
  return "the target is beyond reach without any obstacle too: the hand gets there only out of balance (" +
         explain(balanced) + "), so no approach round obstacles was planned";
}

// The point guided_points[point] of `p` whose frame and label are these.
std::optional<std::size_t> find_guided(const posture::PostureProblem& p, const std::string& frame,
                                       const std::string& label) {
  for (std::size_t i = 0; i < p.guided_points.size(); ++i)
    if (p.guided_points[i].frame == frame && p.guided_points[i].label == label) return i;
  return std::nullopt;
}

}  // namespace

// The plan itself, for any hand goal: a true limit is refused (beyond_reach), else the planner's
// path becomes st.approach (one guide per solve of the planner's check) and the note.
std::string AssemblyExecutor::Impl::plan_hand(const manikin::ManikinModel& model, planning::ApproachProblem& ap,
                                              const std::string& what, const std::string& direct_failure,
                                              std::string& note) {
  // A target beyond reach with no obstacle at all is a true limit: say so, plan nothing.
  if (std::string limit = beyond_reach(model, ap); !limit.empty()) return direct_failure + "; " + limit;

  planning::ApproachSettings settings;
  settings.guide_tolerance = kApproachGuideTolerance;
  const planning::ApproachPlan plan = planning::plan_approach(model, ap, settings);
  if (!plan.found)
    return "the straight " + what + " is blocked (" + direct_failure + "), and the approach planner found " +
           plan.message;

  // One frame per solve of the planner's check: each segment cut into pieces of at most the
  // planner's check resolution, so the frames replay the solves that proved the path.
  st.approach.assign(1, ap.from);
  for (std::size_t i = 1; i < plan.waypoints.size(); ++i) {
    const Vector3d a = plan.waypoints[i - 1].point, c = plan.waypoints[i].point;
    const int n = std::max(1, static_cast<int>(std::ceil((c - a).norm() / settings.check_resolution - 1e-9)));
    for (int j = 1; j <= n; ++j)
      st.approach.push_back(j == n ? c : Vector3d(a + (static_cast<double>(j) / n) * (c - a)));
  }
  note = "the straight " + what + " was blocked (" + direct_failure + "): " + plan.message + ", " +
         std::to_string(st.approach.size() - 1) + " frames round the obstacles";
  return "";
}

// Manikin m's posture problem of this frame as `probe` poses it (the moving point guided at the
// target), from its current posture, the planned point going from `from` to `to`.
planning::ApproachProblem AssemblyExecutor::Impl::approach_problem(std::size_t m, const Step& probe,
                                                                   const Vector3d& from, const Vector3d& to) {
  bool any_gaze = false;
  coupling::ManikinPart part = make_part(m, probe, false, any_gaze, std::string());
  free_axis_targets.clear();
  planning::ApproachProblem ap;
  ap.problem = std::move(part.problem);
  ap.start = std::move(part.start);
  ap.from = from;
  ap.to = to;
  return ap;
}

std::string AssemblyExecutor::Impl::plan_reach(const std::string& direct_failure, std::string& note) {
  if (st.reaches.size() != 1)
    return direct_failure +
           " (both hands reach at once: no approach is planned for two hands; grasp with one "
           "hand, then the other)";
  const Reach& reach = st.reaches.front();
  const std::size_t m = static_cast<std::size_t>(reach.manikin);
  const manikin::ManikinModel& model = *models[m];
  Body& b = st.bodies[m];
  manikin::ManikinData data(model);
  manikin::forward_kinematics(model, data, b.q);
  const Vector3d from = frame_pose(model, data, grip_frame(reach.hand)).translation();

  // This frame's posture problem with the grip guided to the target (the planner moves the guide).
  Step probe;
  probe.last = false;
  probe.reach.emplace_back(reach, reach.to);
  probe.reach_tolerance = kApproachGuideTolerance;
  planning::ApproachProblem ap = approach_problem(m, probe, from, reach.to.translation());
  const std::optional<std::size_t> point =
      find_guided(ap.problem, grip_frame(reach.hand), hand_label(reach.manikin, reach.hand));
  if (!point) return direct_failure;
  ap.hand_point = *point;
  // The frame at the clip: the grip frame exactly (add_reach without a tolerance).
  Step exact = probe;
  exact.reach_tolerance = 0.0;
  bool any_gaze = false;
  ap.at_target = make_part(m, exact, false, any_gaze, std::string()).problem;
  free_axis_targets.clear();

  if (std::string why = plan_hand(model, ap, "reach", direct_failure, note); !why.empty()) return why;
  st.approach_first = st.step_index + 1;
  // The guides, the frame at the clip, the lock.
  st.steps = st.step_index + static_cast<int>(st.approach.size()) - 1 + 2;
  return "";
}

// `support HAND on SURFACE at P`: the palm's way round the obstacles to its hover point above P.
std::string AssemblyExecutor::Impl::plan_support(const std::string& direct_failure, std::string& note) {
  const std::size_t m = static_cast<std::size_t>(st.support_manikin);
  const int h = st.support_hand;
  const manikin::ManikinModel& model = *models[m];
  const Vector3d hover = support_hover();
  Step probe;
  probe.last = false;
  probe.palm_guides.push_back({st.support_manikin, h, hover, kApproachGuideTolerance});
  planning::ApproachProblem ap = approach_problem(m, probe, st.palm_at_block, hover);
  const std::optional<std::size_t> point =
      find_guided(ap.problem, palm_frame(h), hand_label(st.support_manikin, h) + " to its support");
  if (!point) return direct_failure;
  ap.hand_point = *point;
  // The frame at the hover point: the palm within 5 mm of it (support_step's last approach frame).
  ap.at_target = ap.problem;
  ap.at_target->guided_points[*point].tolerance = kSupportHoverTolerance;
  if (std::string why = plan_hand(model, ap, "approach of the palm", direct_failure, note); !why.empty()) return why;
  st.approach_first = st.step_index + 1;
  // The guides, the frame at the hover point, the support.
  st.steps = st.step_index + static_cast<int>(st.approach.size()) - 1 + 2;
  return "";
}

// `move CLIP to ...` and `snap CLIP into ...` of a clip one hand holds: the clip's way round the
// obstacles. The planner moves the clip point; its two axis points (solve_once's guided points of
// a clip within a tolerance) follow it with the orientation approach_orientation() gives there.
std::string AssemblyExecutor::Impl::plan_motion(const std::string& direct_failure, std::string& note) {
  if (!st.moved) return direct_failure;
  const auto hs = holders(*st.moved);
  if (hs.size() != 1)
    return direct_failure + (hs.empty() ? std::string()
                                        : std::string(" (the clip is held by two hands: no approach is planned for "
                                                      "two hands)"));
  const auto [mi, h] = hs.front();
  const std::size_t m = static_cast<std::size_t>(mi);
  const Hold& hold = st.bodies[m].hands[static_cast<std::size_t>(h)];
  if (freedom_of(hold) != posture::RotationFreedom::none)
    return direct_failure + " (the clip is held `free about` an axis: no approach is planned for it)";
  const manikin::ManikinModel& model = *models[m];
  const int n = net(*st.moved);
  const Isometry3d now = clip_runtime_pose(n);
  st.approach_rotation_from = now.linear();
  st.approach_span = (st.to.translation() - now.translation()).norm();

  // This frame's problem (the hand holding the clip where it is), with the grip's frame target
  // replaced by the clip's three guided points.
  Step probe;
  probe.last = false;
  planning::ApproachProblem ap = approach_problem(m, probe, now.translation(), st.to.translation());
  posture::PostureProblem& p = ap.problem;
  const std::string label = hand_label(mi, h);
  std::size_t target = p.frame_targets.size();
  for (std::size_t i = 0; i < p.frame_targets.size(); ++i)
    if (p.frame_targets[i].frame == grip_frame(h) && p.frame_targets[i].label == label) target = i;
  if (target == p.frame_targets.size()) return direct_failure;
  const Isometry3d c2g = clip_to_grip(hold);
  ap.at_target = p;
  ap.at_target->frame_targets[target].target = st.to * c2g;
  p.frame_targets.erase(p.frame_targets.begin() + static_cast<std::ptrdiff_t>(target));
  const Isometry3d g2c = c2g.inverse();
  ap.hand_point = p.guided_points.size();
  for (const Vector3d& o : clip_axis_points())
    p.guided_points.push_back({"clip", grip_frame(h), g2c * o, st.to * o, kApproachGuideTolerance});
  const std::size_t first = ap.hand_point;
  ap.place = [this, first](const Vector3d& point, posture::PostureProblem& problem) {
    const Isometry3d pose = iso(approach_orientation(point), point);
    const std::array<Vector3d, 3> o = clip_axis_points();
    for (std::size_t k = 1; k < o.size(); ++k) problem.guided_points[first + k].guide = pose * o[k];
  };
  if (std::string why = plan_hand(model, ap, "motion", direct_failure, note); !why.empty()) return why;
  st.approach_first = st.step_index + 1;
  // The guides, then the frame at the target.
  st.steps = st.step_index + static_cast<int>(st.approach.size()) - 1 + 1;
  return "";
}

void AssemblyExecutor::Impl::via_approach(const Vector3d& from, const Vector3d& to) {
  const double resolution = planning::ApproachSettings{}.check_resolution;
  st.approach.assign(1, from);
  st.approach_leg.assign(1, 0);
  std::vector<Vector3d> corners = st.via;
  corners.push_back(to);
  for (std::size_t leg = 0; leg < corners.size(); ++leg) {
    const Vector3d a = st.approach.back(), c = corners[leg];
    const int n = std::max(1, static_cast<int>(std::ceil((c - a).norm() / resolution - 1e-9)));
    for (int j = 1; j <= n; ++j) {
      st.approach.push_back(j == n ? c : Vector3d(a + (static_cast<double>(j) / n) * (c - a)));
      st.approach_leg.push_back(leg);
    }
  }
  st.approach_first = 1;
  st.approach_tried = true;  // the user's way: nothing is planned
}

std::string AssemblyExecutor::Impl::via_failure(int frame, const std::string& why) const {
  if (st.via.empty() || frame < st.approach_first) return why;
  const std::size_t i = static_cast<std::size_t>(frame - st.approach_first) + 1;
  if (i >= st.approach_leg.size() || st.approach_leg[i] >= st.via.size()) return why;
  const std::size_t leg = st.approach_leg[i];
  const Vector3d& v = st.via[leg];
  return "via point " + std::to_string(leg + 1) + " of " + std::to_string(st.via.size()) + ", (" + num(v.x(), 3) +
         ", " + num(v.y(), 3) + ", " + num(v.z(), 3) + ") m, cannot be reached" +
         (i + 1 < st.approach_leg.size() && st.approach_leg[i + 1] == leg ? " (on the way to it)" : "") + ": " + why;
}

// A planned motion's clip orientation at `point`: from the orientation where the straight motion
// was blocked to the target's, by how much closer to the target the point is (a function of the
// point alone, so the planner's solves and the runtime's frames agree).
Matrix3d AssemblyExecutor::Impl::approach_orientation(const Vector3d& point) const {
  const double u =
      st.approach_span > 0 ? std::clamp(1.0 - (point - st.to.translation()).norm() / st.approach_span, 0.0, 1.0) : 1.0;
  return Eigen::Quaterniond(st.approach_rotation_from).slerp(u, Eigen::Quaterniond(st.to.linear())).toRotationMatrix();
}

}  // namespace marionette::runtime
