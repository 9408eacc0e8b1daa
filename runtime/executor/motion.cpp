// The coupled executor's `move` (along a path, to a target) and `snap`: the clip's target per frame
// with an adaptive step (halved after a large change of the cable force, grown back when it is
// small). A clip no hand holds moves as a prescribed motion.
#include <algorithm>
#include <cmath>

#include "runtime/executor/internal/executor_impl.hpp"

namespace marionette::runtime {

// What every motion begins with: the moved clip, where it starts.
std::string AssemblyExecutor::Impl::begin_motion(const ClipRef& clip, const ExecutionContext& context) {
  if (std::string e = check_clip(clip, context.scene); !e.empty()) return e;
  const int n = net(clip);
  // A clip no hand holds moves as a prescribed motion (a fixture or gripper moves it): it
  // follows the path or target exactly and no manikin takes part. A mark moved so stays
  // where the motion leaves it (held by what moved it).
  for (const auto& [m, h] : holders(clip)) st.involved.at(static_cast<std::size_t>(m)) = 1;
  if (const int g = clip_group[static_cast<std::size_t>(n)];
      g >= 0 && group_mark[static_cast<std::size_t>(g)] && holders(clip).empty())
    st.mark_fixed[static_cast<std::size_t>(g)] = 1;
  st.kind = OpKind::motion;
  st.moved = clip;
  st.from = clip_runtime_pose(n);
  st.to = st.from;
  st.path.reset();
  st.snap_force = 0.0;
  st.snap_fixture = -1;
  st.approach.clear();
  st.approach_first = 0;
  st.approach_tried = false;
  st.via.clear();
  return "";
}

// A distance within kStepCountSlack steps of a whole number of steps takes that number: the clip
// starts where the last frame's solves left it, which may be up to the coupling's pose tolerance
// (1e-6 m) from the nominal point; ceil() of 3.0000001 gave hose_sweep's 3 cm lift a fourth frame
// in some rows and not in others.
void AssemblyExecutor::Impl::motion_steps(std::optional<int> steps) {
  const int nominal =
      steps ? *steps : std::max(1, static_cast<int>(std::ceil(st.path_length / options.step_length - kStepCountSlack)));
  st.steps = nominal;
  st.u = 0.0;
  st.du_max = 1.0 / nominal;
  st.du = st.du_max;
}

BeginResult AssemblyExecutor::Impl::begin(const MoveAlongOp& k, const ExecutionContext& context) {
  if (std::string e = begin_motion(k.clip, context); !e.empty()) return begin_failed(e);
  st.path = k.path;
  st.path_length = k.path->length();
  st.to.translation() = ev(k.path->end());
  const Tolerance tol = k.tolerance.value_or(Tolerance{0.0, 0.0});
  st.tol_from = tol.from;
  st.tol_to = tol.to;
  const double gap = (ev(k.path->start()) - st.from.translation()).norm();
  if (gap > 0.02 + tol.from)
    return begin_failed("the path starts " + num(gap * 1000, 3) + " mm from " + context.scene.clip_name(k.clip) +
                        "; move it to the path start first");
  motion_steps(k.steps);
  return {};
}

BeginResult AssemblyExecutor::Impl::begin(const MoveToOp& k, const ExecutionContext& context) {
  if (std::string e = begin_motion(k.clip, context); !e.empty()) return begin_failed(e);
  st.to.translation() = ev(k.position);
  if (k.orientation) st.to.linear() = em(*k.orientation);
  const Tolerance tol = k.tolerance.value_or(Tolerance{0.0, 0.0});
  st.tol_from = tol.from;
  st.tol_to = tol.to;
  st.path_length = (st.to.translation() - st.from.translation()).norm();
  motion_steps(k.steps);
  if (!k.via.empty()) {
    // `via`: the clip guided through the points in order (each within the planner's guide
    // tolerance, turned as approach_orientation says), then to the target.
    for (const Vec3& v : k.via) st.via.push_back(ev(v));
    via_approach(st.from.translation(), st.to.translation());
    st.approach_rotation_from = st.from.linear();
    st.approach_span = st.path_length;
    st.steps = static_cast<int>(st.approach.size()) - 1 + 1;
  }
  return {};
}

BeginResult AssemblyExecutor::Impl::begin(const SnapOp& k, const ExecutionContext& context) {
  if (std::string e = begin_motion(k.clip, context); !e.empty()) return begin_failed(e);
  const FixtureSpec& fx = context.scene.fixtures.at(k.fixture);
  st.to.translation() = ev(fx.position);
  if (fx.dir) st.to.linear() = frame_from(ev(*fx.dir), fx.up ? std::optional<Vector3d>(ev(*fx.up)) : std::nullopt);
  st.tol_from = st.tol_to = 0.0;
  st.path_length = (st.to.translation() - st.from.translation()).norm();
  st.snap_force = k.force;
  st.snap_over = k.over;
  st.snap_fixture = static_cast<int>(k.fixture);
  motion_steps(std::nullopt);
  return {};
}

// A planned motion's frame (plan_motion): frame approach_first + i guides the clip to
// st.approach[i + 1] (within the planner's guide tolerance, turned as approach_orientation says),
// the frame after the last guide puts it at the target. The snap force acts over the last
// `over` m of the planned path, along its last segment.
Step AssemblyExecutor::Impl::motion_plan_step() const {
  Step step;
  const int k = st.step_index + 1;
  const std::size_t i = static_cast<std::size_t>(k - st.approach_first) + 1;
  step.parameter = static_cast<double>(k) / st.steps;
  step.last = i >= st.approach.size();
  step.moved = st.moved;
  const Vector3d p = step.last ? st.to.translation() : st.approach[i];
  step.clip_target = step.last ? st.to : iso(approach_orientation(p), p);
  step.tolerance = step.last ? st.tol_to : kApproachGuideTolerance;
  step.dt = (p - st.approach[std::min(i, st.approach.size()) - 1]).norm() / options.speed;
  if (st.snap_fixture >= 0) {
    double remaining = (st.to.translation() - st.approach.back()).norm();
    for (std::size_t j = i + 1; j < st.approach.size(); ++j) remaining += (st.approach[j] - st.approach[j - 1]).norm();
    const std::size_t n = st.approach.size();
    const Vector3d dir = n >= 2 ? Vector3d(st.approach[n - 1] - st.approach[n - 2]).normalized()
                                : Vector3d(st.to.translation() - st.from.translation()).normalized();
    if (step.last || remaining < st.snap_over + 1e-12) step.snap_force = -st.snap_force * dir;
  }
  return step;
}

std::optional<NextResult> AssemblyExecutor::Impl::step_motion(Frame& frame, const ExecutionContext& context) {
  if (!st.approach.empty()) {
    const Step step = motion_plan_step();
    NextResult r = solve(step, frame);
    if (r.kind == NextKind::failed) {
      r.message = via_failure(st.step_index + 1, r.message);
      return r;
    }
    finish_motion_frame(step, frame, context);
    return r;
  }
  // Adaptive step: halve after a large change of the cable force, grow back when it is small.
  Step step;
  const double u = std::min(1.0, st.u + st.du);
  step.parameter = u;
  step.last = u >= 1.0 - 1e-12;
  step.moved = st.moved;
  if (st.path) {
    const double s = u * st.path_length;
    step.clip_target = iso(st.from.linear(), ev(st.path->point_at(s)));
  } else {
    step.clip_target = interpolate(st.from, st.to, u);
  }
  step.tolerance = st.tol_from + (st.tol_to - st.tol_from) * u;
  const double remaining = (1.0 - u) * st.path_length;
  if (st.snap_fixture >= 0 && remaining < st.snap_over + 1e-12) {
    const Vector3d dir = (st.to.translation() - st.from.translation()).normalized();
    step.snap_force = -st.snap_force * dir;
  }
  step.dt = st.du * st.path_length / options.speed;
  NextResult r = solve(step, frame);
  if (r.kind == NextKind::failed && st.du > st.du_max / 8) {
    st.du /= 2;  // retry with a smaller step before giving up
    frame.notes.clear();
    return std::nullopt;
  }
  if (r.kind == NextKind::failed && !st.path && !st.approach_tried) {
    // The straight motion of a held clip is blocked here (the hand carrying it into a box over
    // its rim): plan an approach round the obstacles from this frame on, as a grasp does.
    st.approach_tried = true;
    std::string note;
    const std::string why = plan_motion(r.message, note);
    if (!why.empty()) return NextResult{NextKind::failed, why};
    Frame planned = blank_frame(frame);
    const Step first = motion_plan_step();
    NextResult r2 = solve(first, planned);
    planned.notes.push_back(note);
    frame = std::move(planned);
    if (r2.kind != NextKind::failed) finish_motion_frame(first, frame, context);
    return r2;
  }
  if (r.kind == NextKind::failed) return r;
  double F = 0;
  if (const ClipFrame* cf = frame.clip(*st.moved); cf && cf->wrench) F = norm(cf->wrench->force);
  if (st.last_force >= 0) {
    const double change = std::abs(F - st.last_force);
    if (change > 0.2 * std::max(F, st.last_force) + 5.0)
      st.du = std::max(st.du / 2, st.du_max / 8);
    else if (change < 0.05 * std::max(F, st.last_force) + 0.5)
      st.du = std::min(st.du * 1.5, st.du_max);
  }
  st.last_force = F;
  st.u = u;
  finish_motion_frame(step, frame, context);
  return r;
}

// After a solved motion frame: the snap's clip fixed at the last one; the next frame.
void AssemblyExecutor::Impl::finish_motion_frame(const Step& step, Frame& frame, const ExecutionContext& context) {
  if (step.last && st.snap_fixture >= 0) {
    st.snapped[static_cast<std::size_t>(net(*st.moved))] = st.snap_fixture;
    frame.notes.push_back("clip fixed to fixture " +
                          context.scene.fixtures.at(static_cast<std::size_t>(st.snap_fixture)).name);
  }
  ++st.step_index;
}

}  // namespace marionette::runtime
