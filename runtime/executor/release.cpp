// The coupled executor's `release`: the hand lets go gradually; over the release frames the load it
// felt falls linearly to zero while the hand is free.
#include "runtime/executor/internal/executor_impl.hpp"

namespace marionette::runtime {

// The hand lets go gradually: over the release frames the load it felt falls linearly to zero
// while the hand is free, so a manikin that leaned into a push can stand up again (one frame when
// the hand felt nothing).
BeginResult AssemblyExecutor::Impl::begin(const ReleaseOp& k, const ExecutionContext& context) {
  const std::size_t m = k.hand.manikin;
  st.involved.at(m) = 1;
  st.kind = OpKind::release;
  st.easing.clear();
  const manikin::ManikinModel& model = *models[m];
  manikin::ManikinData data(model);
  manikin::forward_kinematics(model, data, st.bodies[m].q);
  for (int h = 0; h < 2; ++h)
    if (k.hand.hand == Hand::both || hand_index(k.hand.hand) == h) {
      Hold& hold = st.bodies[m].hands[static_cast<std::size_t>(h)];
      if (hold.active && cable && st.feedback && st.snapped[static_cast<std::size_t>(net(hold.clip))] < 0) {
        const int n = net(hold.clip);
        const cable::ClipWrench w = cable->handle_wrench(handle_of(n));
        const double share = 1.0 / static_cast<double>(holders(hold.clip).size());
        const int f = model.frame_index(grip_frame(h)).value();
        const Vector3d r = w.point - data.frame_position[static_cast<std::size_t>(f)];
        EasingLoad e;
        e.manikin = static_cast<int>(m);
        e.hand = h;
        e.source = context.scene.clip_name(hold.clip);
        e.force = -share * w.force;
        e.torque = -share * w.torque + r.cross(e.force);
        st.easing.push_back(e);
      }
      hold.active = false;
      st.bodies[m].supports[static_cast<std::size_t>(h)].active = false;
    }
  st.steps = st.easing.empty() ? 1 : options.release_frames;
  return {};
}

NextResult AssemblyExecutor::Impl::step_release(Frame& frame) {
  Step step;
  const int k = st.step_index + 1;
  step.parameter = static_cast<double>(k) / st.steps;
  step.last = k >= st.steps;
  step.dt = 0.1;
  step.release_scale = 1.0 - step.parameter;
  NextResult r = solve(step, frame);
  ++st.step_index;
  return r;
}

}  // namespace marionette::runtime
