// The coupled executor's one-frame and no-frame operations: `wait` and `look at` (one frame, as a
// support without `at` and a foot on a surface: OpKind::single), `feedback`, `feet` and `reset`
// (no frame of their own: OpKind::instant).
#include "runtime/executor/internal/executor_impl.hpp"

namespace marionette::runtime {

BeginResult AssemblyExecutor::Impl::begin(const WaitOp& k, const ExecutionContext&) {
  st.involved.assign(st.bodies.size(), 1);
  st.kind = OpKind::single;
  st.wait = k.duration;
  return {};
}

BeginResult AssemblyExecutor::Impl::begin(const LookAtOp& k, const ExecutionContext&) {
  for (std::size_t m = 0; m < st.bodies.size(); ++m)
    if (!k.manikin || *k.manikin == m) {
      st.involved[m] = 1;
      st.bodies[m].gaze = ev(k.point);
    }
  st.kind = OpKind::single;
  st.wait = 0.0;
  return {};
}

BeginResult AssemblyExecutor::Impl::begin(const FeedbackOp& k, const ExecutionContext&) {
  st.feedback = k.on;
  st.kind = OpKind::instant;
  return {};
}

BeginResult AssemblyExecutor::Impl::begin(const FeetOp& k, const ExecutionContext&) {
  for (Body& b : st.bodies) b.feet_sliding = k.sliding;
  st.kind = OpKind::instant;
  return {};
}

// Everything as after prepare() — postures (cold: the next solve starts without a warm start, as
// the first one did), feet, grasps, supports, snaps, gaze, the cable shapes — except the clock. The
// next operation's first frame shows the reset scene.
BeginResult AssemblyExecutor::Impl::begin(const ResetOp&, const ExecutionContext&) {
  const double time = st.time;
  Operation operation = std::move(st.op);  // begin_common's
  st = initial;
  rebuild_cable();
  st.time = time;
  st.op = std::move(operation);
  st.involved.assign(st.bodies.size(), 0);
  st.kind = OpKind::instant;
  return {};
}

// The one frame of a `wait` (its duration), a `look at`, a support without `at` or a foot.
NextResult AssemblyExecutor::Impl::step_single(Frame& frame) {
  Step step;
  step.dt = std::holds_alternative<WaitOp>(st.op.kind) ? st.wait : 0.1;
  step.last = true;
  return solve(step, frame);
}

}  // namespace marionette::runtime
