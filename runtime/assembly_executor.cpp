// The coupled executor's entry points: prepare, begin (dispatched to the operation's Impl::begin overload), next
// (to its step_*), snapshot and restore. The parts are in runtime/executor/ (docs/architecture.md,
// "adding an instruction").
#include "runtime/assembly_executor.hpp"

#include <chrono>

#include "runtime/executor/internal/executor_impl.hpp"

namespace marionette::runtime {

namespace {

class StateSnapshot final : public ExecutorSnapshot {
 public:
  explicit StateSnapshot(State s) : state(std::move(s)) {}
  std::unique_ptr<ExecutorSnapshot> clone() const override { return std::make_unique<StateSnapshot>(state); }
  State state;
};

}  // namespace

AssemblyExecutor::AssemblyExecutor(AssemblyExecutorOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
}
AssemblyExecutor::~AssemblyExecutor() = default;

PrepareResult AssemblyExecutor::prepare(const Scene& scene) {
  // Everything prepare() builds is built from nothing, also the second time: the REPL's `undo`
  // back to before the first instruction restores a run that has not prepared yet, and the
  // next step prepares again (adding the obstacles to the old collision world failed with
  // "obstacle name 'panel_left' is used twice"; the manikins were added a second time too).
  AssemblyExecutorOptions options = std::move(impl_->options);
  impl_ = std::make_unique<Impl>();
  impl_->options = std::move(options);
  PrepareResult r;
  r.message = impl_->prepare(scene, r.layout);
  r.ok = r.message.empty();
  if (r.ok) impl_->initial = impl_->st;
  return r;
}

// What every operation begins with: no step taken yet, the run's feedback and feet, nothing reached,
// moved or warned about, no manikin involved.
void AssemblyExecutor::Impl::begin_common(const Operation& operation, const ExecutionContext& context) {
  st.op = operation;
  st.step_index = 0;
  st.feedback = context.state.feedback;
  for (std::size_t m = 0; m < st.bodies.size() && m < context.state.manikins.size(); ++m)
    st.bodies[m].feet_sliding = context.state.manikins[m].feet_sliding;
  st.last_force = -1.0;
  st.warned_through.clear();
  st.moved.reset();
  st.reaches.clear();
  st.involved.assign(st.bodies.size(), 0);
}

BeginResult AssemblyExecutor::begin(const Operation& operation, const ExecutionContext& context) {
  Impl& I = *impl_;
  I.begin_common(operation, context);
  // The operation family's Impl::begin overload (runtime/executor/internal/executor_impl.hpp).
  return std::visit([&](const auto& k) { return I.begin(k, context); }, operation.kind);
}

NextResult AssemblyExecutor::next(Frame& frame, const ExecutionContext& context) {
  Impl& I = *impl_;
  State& st = I.st;
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = coupling::process_cpu_seconds();
  NextResult r;
  switch (st.kind) {
    case OpKind::none:
    case OpKind::instant: st.kind = OpKind::none; return {NextKind::done, ""};
    case OpKind::single: r = I.step_single(frame); break;
    case OpKind::release: r = I.step_release(frame); break;
    case OpKind::support: r = I.step_support(frame); break;
    case OpKind::reach: r = I.step_reach(frame, context); break;
    case OpKind::motion: {
      std::optional<NextResult> m = I.step_motion(frame, context);
      if (!m) return next(frame, context);  // the frame again with a smaller step
      r = std::move(*m);
      break;
    }
  }
  frame.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  frame.cpu_time = coupling::process_cpu_seconds() - cpu0;
  if (r.kind == NextKind::last_frame || r.kind == NextKind::failed) st.kind = OpKind::none;
  return r;
}

std::unique_ptr<ExecutorSnapshot> AssemblyExecutor::snapshot() const {
  return std::make_unique<StateSnapshot>(impl_->st);
}

void AssemblyExecutor::restore(const ExecutorSnapshot& snapshot) {
  const auto* s = dynamic_cast<const StateSnapshot*>(&snapshot);
  if (s == nullptr) return;
  Impl& I = *impl_;
  I.st = s->state;
  I.rebuild_cable();
}

}  // namespace marionette::runtime
