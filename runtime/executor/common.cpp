// The coupled executor's shared helpers (conversions, frames, formatting) and the Impl's queries and
// cable state: who holds what, the marks held or free, the cable log (runtime/executor/internal/executor_impl.hpp).
#include <algorithm>
#include <sstream>

#include "runtime/executor/internal/executor_impl.hpp"

namespace marionette::runtime::exec {

Matrix3d em(const Rotation& r) {
  Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  return m;
}
Rotation rm(const Matrix3d& m) {
  Rotation r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[static_cast<std::size_t>(3 * i + j)] = m(i, j);
  return r;
}
Matrix3d runtime_to_cable() {
  Matrix3d M;
  M << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  return M;
}
// Orthonormal frame with x = dir and z as close to `up` as possible.
Matrix3d frame_from(Vector3d dir, std::optional<Vector3d> up) {
  dir.normalize();
  Vector3d u = up ? *up : Vector3d::UnitZ();
  if (std::abs(u.dot(dir)) > 0.99) u = std::abs(dir.z()) < 0.9 ? Vector3d::UnitZ() : Vector3d::UnitY();
  u = (u - u.dot(dir) * dir).normalized();
  Matrix3d R;
  R.col(0) = dir;
  R.col(1) = u.cross(dir);
  R.col(2) = u;
  return R;
}
Matrix3d grip_in_clip(int h) {
  Matrix3d R;
  if (h == 1)
    R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  else
    R << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  return R;
}
std::string num(double v, int precision) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}
Isometry3d interpolate(const Isometry3d& a, const Isometry3d& b, double u) {
  Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  return iso(qa.slerp(u, qb).toRotationMatrix(), (1 - u) * a.translation() + u * b.translation());
}
Isometry3d frame_pose(const manikin::ManikinModel& model, const manikin::ManikinData& data, const char* frame) {
  const int f = model.frame_index(frame).value();
  return iso(data.frame_rotation[static_cast<std::size_t>(f)], data.frame_position[static_cast<std::size_t>(f)]);
}

std::array<FootPlace, 2> sole_places(const manikin::ManikinModel& model, const manikin::ManikinData& data) {
  std::array<FootPlace, 2> feet{};
  for (int f = 0; f < 2; ++f) {
    const int fi = model.frame_index(sole_frame(f)).value();
    const Vector3d p = data.frame_position[static_cast<std::size_t>(fi)];
    const Vector3d x = data.frame_rotation[static_cast<std::size_t>(fi)].col(0);
    feet[static_cast<std::size_t>(f)] = {p.x(), p.y(), std::atan2(x.y(), x.x())};
  }
  return feet;
}

Pose mark_pose(const cable::CableShape& sh, double at) {
  std::size_t e = 0;
  while (e + 2 < sh.arc_length.size() && sh.arc_length[e + 1] < at) ++e;
  const double span = sh.arc_length[e + 1] - sh.arc_length[e];
  const double u = span > 0 ? std::clamp((at - sh.arc_length[e]) / span, 0.0, 1.0) : 0.0;
  const Vector3d x = (1 - u) * sh.nodes[e] + u * sh.nodes[e + 1];
  return Pose{rv(x), rm(sh.frames[e].toRotationMatrix() * runtime_to_cable())};
}

}  // namespace marionette::runtime::exec

namespace marionette::runtime {

std::string AssemblyExecutor::Impl::hand_label(int m, int h) const {
  std::string s = h == 1 ? "left hand" : "right hand";
  return models.size() > 1 ? scene->manikins[static_cast<std::size_t>(m)].name + " " + s : s;
}

posture::RotationFreedom AssemblyExecutor::Impl::freedom_of(const Hold& hold) {
  if (!hold.free_axis) return posture::RotationFreedom::none;
  const Vector3d a = hold.grip.transpose() * ev(*hold.free_axis);
  for (int axis = 0; axis < 3; ++axis)
    if (std::abs(a[axis]) > 0.999)
      return axis == 0   ? posture::RotationFreedom::about_x
             : axis == 1 ? posture::RotationFreedom::about_y
                         : posture::RotationFreedom::about_z;
  return posture::RotationFreedom::none;
}

bool AssemblyExecutor::Impl::is_held(const ClipRef& c) const {
  for (const Body& b : st.bodies)
    for (const Hold& hold : b.hands)
      if (hold.active && hold.clip == c) return true;
  return false;
}

std::vector<std::pair<int, int>> AssemblyExecutor::Impl::holders(const ClipRef& c) const {
  std::vector<std::pair<int, int>> out;
  for (std::size_t m = 0; m < st.bodies.size(); ++m)
    for (int h = 0; h < 2; ++h) {
      const Hold& hold = st.bodies[m].hands[static_cast<std::size_t>(h)];
      if (hold.active && hold.clip == c) out.emplace_back(static_cast<int>(m), h);
    }
  return out;
}

std::string AssemblyExecutor::Impl::check_clip(const ClipRef& c, const Scene& s) const {
  const int n = net(c);
  if (n < 0)
    return "clip " + s.clip_name(c) +
           " is a mark without a pose that no grasp, snap or move of the script names, so the cable network was built "
           "without it: name it in the script (or give it a pose)";
  const int g = clip_group[static_cast<std::size_t>(n)];
  if (g >= 0 && group_free[static_cast<std::size_t>(g)] && !group_mark[static_cast<std::size_t>(g)])
    return "clip " + s.clip_name(c) + " belongs to the free clip group " +
           s.clip_groups.at(static_cast<std::size_t>(g)).name +
           ", whose pose the cable solves for: a hand cannot hold it";
  return "";
}

void AssemblyExecutor::Impl::read_cable_poses() {
  for (std::size_t g = 0; g < st.group_poses.size(); ++g) st.group_poses[g] = cable->group_pose(static_cast<int>(g));
  for (std::size_t i = 0; i < st.clip_poses.size(); ++i) {
    const int g = clip_group[i];
    st.clip_poses[i] = g < 0
                           ? cable->pose(cable::Handle::clip(static_cast<int>(i)))
                           : coupling::to_cable_pose(
                                 coupling::to_isometry(st.group_poses[static_cast<std::size_t>(g)]) * clip_in_group[i]);
  }
}

void AssemblyExecutor::Impl::set_cable_pose(const cable::Handle& h, const cable::Pose& pose) {
  st.cable_log.push_back({coupling::CableCall::Kind::set_pose, h, pose, {}});
  cable->set_pose(h, pose);
}

void AssemblyExecutor::Impl::write_cable_poses() {
  for (std::size_t i = 0; i < st.clip_poses.size(); ++i)
    if (clip_group[i] < 0) set_cable_pose(cable::Handle::clip(static_cast<int>(i)), st.clip_poses[i]);
  for (std::size_t g = 0; g < st.group_poses.size(); ++g)
    if (!cable->model().spec().groups[g].free)
      set_cable_pose(cable::Handle::group(static_cast<int>(g)), st.group_poses[g]);
}

// A mark is held (its group prescribed, its clip of the declared type) while a hand holds it,
// once it is snapped into a fixture, and once a prescribed motion moved it; otherwise it is free
// on the cable. Brought in line before every frame's solve (a grasp holds from its last frame,
// a release lets go from its first).
std::string AssemblyExecutor::Impl::sync_marks() {
  if (!cable) return "";
  for (std::size_t g = 0; g < group_mark.size(); ++g) {
    if (!group_mark[g]) continue;
    const ClipRef c = *group_mark[g];
    const int n = net(c);
    const bool held = is_held(c) || st.snapped[static_cast<std::size_t>(n)] >= 0 || st.mark_fixed[g] ||
                      (st.kind == OpKind::motion && st.moved && *st.moved == c);
    if (held == !cable->model().spec().groups[g].free) continue;
    // Held: prescribed where it is, of the declared type; let go: free, fixed on its body turned to
    // the clip's frame (cable::CableSolver::set_holding, one rebuild).
    const coupling::CableCall call{coupling::CableCall::Kind::set_holding,
                                   cable::Handle::group(static_cast<int>(g)),
                                   {},
                                   {},
                                   !held,
                                   n,
                                   held ? mark_type[static_cast<std::size_t>(n)] : cable::ClipType::Fixed};
    if (auto e = cable->set_holding(static_cast<int>(g), call.free, n, call.clip_type))
      return std::string(held ? "taking hold of " : "letting go of ") + scene->clip_name(c) + ": " + e->message;
    st.cable_log.push_back(call);
    st.group_poses[g] = cable->group_pose(static_cast<int>(g));
  }
  return "";
}

void AssemblyExecutor::Impl::rebuild_cable() {
  if (!cable || !cable_model) return;
  auto solver = cable::CableSolver::create(*cable_model);
  if (!solver) return;  // cannot happen: the same model was accepted by prepare()
  cable = std::make_unique<cable::CableSolver>(std::move(solver.value()));
  cable->set_explicit_friction_frames(true);
  cable->solve();
  coupling::replay(*cable, st.cable_log);
}

State AssemblyExecutor::Impl::state_without_log() {
  coupling::CableLog log = std::move(st.cable_log);
  State s = st;
  st.cable_log = std::move(log);
  return s;
}

void AssemblyExecutor::Impl::restore_keeping_log(const State& s) {
  coupling::CableLog log = std::move(st.cable_log);
  st = s;
  st.cable_log = std::move(log);
}

}  // namespace marionette::runtime
