// Cold starts: equilibrium from the initial guess alone (no previous solution) for hard clip
// configurations. Each solve must converge to the normal tolerance, be a stable minimum, and
// satisfy the global balance of the cable (sum of clip forces + weight = 0, sum of moments = 0).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "solver/cable/builders.hpp"
#include "solver/cable/solver.hpp"

using namespace marionette::cable;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Clip pose with d3 = dir and d1 as close to `up` as possible.
Pose clip_pose(const Vector3d& p, const Vector3d& dir, const Vector3d& up) {
  const Vector3d d3 = dir.normalized();
  const Vector3d d1 = (up - up.dot(d3) * d3).normalized();
  Eigen::Matrix3d R;
  R.col(0) = d1;
  R.col(1) = d3.cross(d1);
  R.col(2) = d3;
  return Pose{p, Eigen::Quaterniond(R)};
}

struct Balance {
  double force = 0.0;
  double moment = 0.0;
};

Balance balance(const CableSolver& s) {
  const NetworkSpec& spec = s.model().spec();
  Vector3d F = s.total_weight();
  Vector3d M = s.weight_moment();
  double fs = F.norm();
  double ms = M.norm();
  auto add = [&](const ClipWrench& w) {
    F += w.force;
    M += w.torque + w.point.cross(w.force);
    fs += w.force.norm();
    ms += w.torque.norm() + w.point.cross(w.force).norm();
  };
  for (size_t c = 0; c < spec.clips.size(); ++c)
    if (spec.clips[c].group < 0) add(s.handle_wrench(Handle::clip(static_cast<int>(c))));
  for (size_t g = 0; g < spec.groups.size(); ++g)
    if (!spec.groups[g].free) add(s.handle_wrench(Handle::group(static_cast<int>(g))));
  return {F.norm() / fs, M.norm() / ms};
}

// The charging cable of examples/family_loads.task (effective stiffnesses given directly).
EffectiveStiffness ev_cable() { return make_stiffness(2e5, 0.6, 0.6, 0.4, 0.5); }

// Solves cold, checks convergence, stability and balance; returns the report.
SolveReport solve_cold(const NetworkSpec& net, const char* name) {
  auto model = CableModel::create(net);
  EXPECT_TRUE(model.ok()) << (model.ok() ? "" : model.error().message);
  if (!model.ok()) return {};
  auto solver = CableSolver::create(std::move(model.value()));
  EXPECT_TRUE(solver.ok());
  if (!solver.ok()) return {};
  CableSolver& s = solver.value();
  const SolveReport r = s.solve();
  std::printf("[cold] %-28s %-10s iterations %4d substeps %2d residual %.2e negative %d\n", name,
              to_string(r.status), r.iterations, r.substeps, r.residual, r.negative_eigenvalues);
  EXPECT_TRUE(r.ok()) << name << ": " << r.message;
  if (!r.ok()) return r;
  EXPECT_LE(r.residual, s.options().relative_tolerance * 1.0001) << name;
  EXPECT_TRUE(r.stable) << name << ": " << r.negative_eigenvalues << " negative eigenvalues";
  EXPECT_EQ(r.negative_eigenvalues, 0) << name;
  const Balance b = balance(s);
  EXPECT_LT(b.force, 1e-9) << name;
  EXPECT_LT(b.moment, 1e-9) << name;
  // Deterministic: a second solver from the same input ends in the same state, bit for bit.
  auto again = CableSolver::create(CableModel::create(net).value());
  const SolveReport r2 = again.value().solve();
  EXPECT_EQ(r2.iterations, r.iterations) << name;
  EXPECT_EQ(again.value().energy(), s.energy()) << name;
  return r;
}

NetworkSpec two_clip(double L, const EffectiveStiffness& k, int elements, const Pose& a, const Pose& b) {
  NetworkSpec net;
  net.cables.push_back(uniform_cable("c", L, k, elements));
  net.clips.push_back(make_clip("a", 0, 0.0, ClipType::Fixed, a));
  net.clips.push_back(make_clip("b", 0, L, ClipType::Fixed, b));
  return net;
}

}  // namespace

TEST(ColdStart, FamilyLoadsLoopBetweenCloseOpposedClips) {
  // issue #6: root at s = 0 pointing up, plug at s = 1.6 pointing down, ends 0.22 m apart: the
  // cable forms a loop about 0.7 m high.
  const NetworkSpec net = two_clip(1.6, ev_cable(), 40, clip_pose({0.55, -0.05, 0.90}, Vector3d::UnitZ(), Vector3d::UnitX()),
                                   clip_pose({0.35, -0.02, 1.00}, -Vector3d::UnitZ(), -Vector3d::UnitY()));
  const SolveReport r = solve_cold(net, "family_loads (brief)");
  ASSERT_TRUE(r.ok());
}

TEST(ColdStart, FamilyLoadsExampleStation) {
  // The station as written in examples/family_loads.task: root out of the pedestal's side (-x),
  // plug hanging on its hook (+z), the U hangs below.
  const NetworkSpec net = two_clip(1.6, ev_cable(), 40, clip_pose({0.45, -0.05, 0.80}, -Vector3d::UnitX(), Vector3d::UnitZ()),
                                   clip_pose({0.35, -0.02, 1.00}, Vector3d::UnitZ(), -Vector3d::UnitY()));
  ASSERT_TRUE(solve_cold(net, "family_loads (example)").ok());
}

TEST(ColdStart, CloseEndsOpposedDirections) {
  // Ends closer than 20 % of the length, tangents opposed, in several orientations w.r.t. gravity.
  const Vector3d dirs[] = {Vector3d::UnitX(), Vector3d::UnitZ(), -Vector3d::UnitZ(), Vector3d(1, 1, 0).normalized()};
  int i = 0;
  for (const Vector3d& d : dirs) {
    const Vector3d side = d.cross(Vector3d(0.3, 0.2, 0.9)).normalized();
    const NetworkSpec net = two_clip(1.5, make_stiffness(1e5, 0.05, 0.05, 0.04, 0.2), 50,
                                     clip_pose({0, 0, 1.0}, d, side), clip_pose(Vector3d(0, 0, 1.0) + 0.25 * side, -d, side));
    const std::string name = "close opposed #" + std::to_string(i++);
    ASSERT_TRUE(solve_cold(net, name.c_str()).ok());
  }
}

TEST(ColdStart, CloseEndsSameDirection) {
  // Ends 0.1 m apart along the common direction but 1.2 m of cable: a loop (or a figure) forms.
  const NetworkSpec net = two_clip(1.2, make_stiffness(1e5, 0.05, 0.05, 0.04, 0.2), 48,
                                   clip_pose({0, 0, 1.0}, Vector3d::UnitX(), Vector3d::UnitZ()),
                                   clip_pose({0.1, 0, 1.0}, Vector3d::UnitX(), Vector3d::UnitZ()));
  ASSERT_TRUE(solve_cold(net, "close same direction").ok());
}

TEST(ColdStart, TwistBetweenClips) {
  // The end clip rolled by 170 deg about the cable axis (close to the ambiguous half turn) and a
  // cable with a natural twist of 360 deg between the clips: the guess distributes the roll
  // mismatch plus the natural twist.
  {
    const double roll = 170.0 * kPi / 180.0;
    const NetworkSpec net = two_clip(1.0, make_stiffness(1e5, 0.05, 0.05, 0.04, 0.2), 40,
                                     clip_pose({0, 0, 1}, Vector3d::UnitX(), Vector3d::UnitZ()),
                                     clip_pose({0.7, 0, 1}, Vector3d::UnitX(), Vector3d(0, -std::sin(roll), std::cos(roll))));
    ASSERT_TRUE(solve_cold(net, "roll 170 deg").ok());
  }
  {
    NetworkSpec net = two_clip(1.0, make_stiffness(1e5, 0.05, 0.05, 0.04, 0.2), 40,
                               clip_pose({0, 0, 1}, Vector3d::UnitX(), Vector3d::UnitZ()),
                               clip_pose({0.6, 0.1, 0.9}, Vector3d::UnitX(), Vector3d::UnitZ()));
    net.cables[0].segments[0].natural_curvature = Vector3d(0, 0, 2 * kPi / 1.0);
    ASSERT_TRUE(solve_cold(net, "natural twist 360 deg").ok());
  }
}

TEST(ColdStart, LongCableSaggingUnderGravity) {
  // 6 m of a soft, heavy cable between two clips 4 m apart at the same height.
  const NetworkSpec net = two_clip(6.0, make_stiffness(5e4, 0.02, 0.02, 0.015, 0.8), 120,
                                   clip_pose({0, 0, 2.0}, Vector3d::UnitX(), Vector3d::UnitZ()),
                                   clip_pose({4.0, 0, 2.0}, Vector3d::UnitX(), Vector3d::UnitZ()));
  ASSERT_TRUE(solve_cold(net, "long sagging").ok());
}

TEST(ColdStart, MultiSegmentHarnessThroughThreeClips) {
  // Three segments of different stiffness, a middle fixed clip and a ball clip; the last two
  // clips are close together with opposed directions.
  NetworkSpec net;
  CableSpec c;
  c.name = "harness";
  c.elements = 60;
  const EffectiveStiffness ks[] = {make_stiffness(1e5, 0.08, 0.08, 0.06, 0.3), make_stiffness(5e4, 0.01, 0.01, 0.008, 0.1),
                                   make_stiffness(1e5, 0.2, 0.2, 0.15, 0.4)};
  for (int i = 0; i < 3; ++i) {
    CableSegment seg;
    seg.length = 0.6;
    seg.stiffness = ks[i];
    c.segments.push_back(seg);
  }
  net.cables.push_back(c);
  net.clips.push_back(make_clip("a", 0, 0.0, ClipType::Fixed, clip_pose({0, 0, 1.2}, Vector3d::UnitZ(), Vector3d::UnitX())));
  net.clips.push_back(make_clip("b", 0, 0.9, ClipType::Fixed, clip_pose({0.3, 0.1, 1.0}, -Vector3d::UnitZ(), Vector3d::UnitX())));
  net.clips.push_back(make_clip("c", 0, 1.5, ClipType::Ball, pose_with_direction({0.45, 0.1, 1.05}, Vector3d::UnitX())));
  net.clips.push_back(make_clip("d", 0, 0.6 + 0.6 + 0.6, ClipType::Ring, pose_with_direction({0.5, 0.12, 1.1}, -Vector3d::UnitX())));
  ASSERT_TRUE(solve_cold(net, "multi-segment harness").ok());
}

TEST(ColdStart, SlidingRingBetweenCloseClips) {
  // A sliding ring between two fixed ends that are close together: the material redistributes
  // through the ring.
  NetworkSpec net;
  net.cables.push_back(uniform_cable("c", 2.0, make_stiffness(1e5, 0.02, 0.02, 0.015, 0.3), 60));
  net.clips.push_back(make_clip("a", 0, 0.0, ClipType::Fixed, clip_pose({0, 0, 1.0}, Vector3d::UnitZ(), Vector3d::UnitX())));
  net.clips.push_back(make_clip("ring", 0, 0.8, ClipType::Ring, pose_with_direction({0.3, 0, 1.4}, Vector3d::UnitX()), true));
  net.clips.push_back(make_clip("b", 0, 2.0, ClipType::Fixed, clip_pose({0.25, 0.05, 1.0}, -Vector3d::UnitZ(), Vector3d::UnitX())));
  ASSERT_TRUE(solve_cold(net, "sliding ring").ok());
}
