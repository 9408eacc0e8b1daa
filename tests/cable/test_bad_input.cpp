// Bad input: every case gives a clear error naming the cable/clip/group and the value.
#include <gtest/gtest.h>

#include "lang/limits.hpp"  // header-only constants: the language's element limits
#include "solver/cable/builders.hpp"
#include "solver/cable/solver.hpp"

using namespace marionette::cable;
using Eigen::Vector3d;

namespace {

NetworkSpec good() {
  NetworkSpec net;
  net.cables.push_back(uniform_cable("hose", 1.0, make_stiffness(1e4, 0.01, 0.01, 0.01, 0.2), 20));
  net.clips.push_back(
      make_clip("base", 0, 0.0, ClipType::Fixed, pose_with_direction(Vector3d::Zero(), Vector3d::UnitX())));
  net.clips.push_back(
      make_clip("handle", 0, 1.0, ClipType::Fixed, pose_with_direction(Vector3d(0.8, 0, 0), Vector3d::UnitX())));
  return net;
}

void expect_error(const NetworkSpec& net, const std::vector<std::string>& words) {
  auto m = CableModel::create(net);
  ASSERT_FALSE(m.ok());
  for (const auto& w : words)
    EXPECT_NE(m.error().message.find(w), std::string::npos) << m.error().message << " / " << w;
}

}  // namespace

TEST(BadInput, GoodNetworkSolves) {
  auto m = CableModel::create(good());
  ASSERT_TRUE(m.ok());
  auto s = CableSolver::create(std::move(m.value()));
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(s->solve().ok());
}

// The language accepts exactly the element counts the cable solver meshes (lang/limits.hpp, which the
// checker and the interpreter use): its largest is a valid model, one more is refused by both.
TEST(BadInput, ElementCountLimitsOfTheLanguageAreTheSolvers) {
  NetworkSpec n = good();
  n.cables[0].elements = marionette::lang::kMaxCableElements;
  EXPECT_TRUE(CableModel::create(n).ok());
  n.cables[0].elements = marionette::lang::kMinCableElements;
  EXPECT_TRUE(CableModel::create(n).ok());
  n.cables[0].elements = marionette::lang::kMaxCableElements + 1;
  expect_error(n, {"cable 'hose'", "element count", "100001"});
}

TEST(BadInput, NonPositiveStiffnessLengthDensity) {
  NetworkSpec n = good();
  n.cables[0].segments[0].stiffness.bend_1 = -2.0;
  expect_error(n, {"cable 'hose'", "EI1", "-2"});
  n = good();
  n.cables[0].segments[0].length = 0.0;
  expect_error(n, {"cable 'hose'", "length", "0"});
  n = good();
  n.cables[0].segments[0].stiffness.linear_density = 0.0;
  expect_error(n, {"cable 'hose'", "density"});
  n = good();
  n.cables[0].segments[0].stiffness.twist = std::nan("");
  expect_error(n, {"cable 'hose'", "GJ"});
}

TEST(BadInput, ClipOutsideCable) {
  NetworkSpec n = good();
  n.clips[1].arc_length = 1.2;
  expect_error(n, {"clip 'handle'", "cable 'hose'", "1.2", "outside"});
  n.clips[1].arc_length = -0.1;
  expect_error(n, {"clip 'handle'", "-0.1"});
}

TEST(BadInput, TwoClipsAtTheSameArcLength) {
  NetworkSpec n = good();
  n.clips[1].arc_length = 0.0;
  expect_error(n, {"clip 'base'", "clip 'handle'", "same arc length"});
}

TEST(BadInput, GroupWithoutClipsAndUnheldCable) {
  NetworkSpec n = good();
  ClipGroupSpec g;
  g.name = "connector";
  n.groups.push_back(g);
  expect_error(n, {"clip group 'connector'", "no clip"});
  n = good();
  n.clips.clear();
  expect_error(n, {"cable 'hose'", "not held"});
  // A cable held only by a free group falls.
  n = good();
  ClipGroupSpec f;
  f.name = "floating";
  f.free = true;
  n.groups.push_back(f);
  n.clips[0].group = 0;
  n.clips[1].group = 0;
  expect_error(n, {"cable 'hose'", "not held"});
}

TEST(BadInput, ClipsFartherApartThanTheCableReaches) {
  auto m = CableModel::create(good());
  ASSERT_TRUE(m.ok());
  auto s = CableSolver::create(std::move(m.value()));
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(s->solve().ok());
  s->set_clip_pose(1, pose_with_direction(Vector3d(1.5, 0, 0), Vector3d::UnitX()));
  const SolveReport r = s->solve();
  EXPECT_EQ(r.status, SolveStatus::InvalidInput);
  EXPECT_NE(r.message.find("clip 'base'"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("clip 'handle'"), std::string::npos);
  EXPECT_NE(r.message.find("1.5"), std::string::npos);
  // The solver keeps its last equilibrium and recovers when the clip comes back.
  s->set_clip_pose(1, pose_with_direction(Vector3d(0.9, 0, 0), Vector3d::UnitX()));
  EXPECT_TRUE(s->solve().ok());
}

TEST(BadInput, NonFinitePoseAndBadHandles) {
  auto m = CableModel::create(good());
  auto s = CableSolver::create(std::move(m.value()));
  ASSERT_TRUE(s.ok());
  Pose bad = pose_with_direction(Vector3d(std::nan(""), 0, 0), Vector3d::UnitX());
  auto e = s->set_clip_pose(1, bad);
  ASSERT_TRUE(e.has_value());
  EXPECT_NE(e->message.find("not finite"), std::string::npos);
  EXPECT_TRUE(s->set_clip_pose(7, Pose{}).has_value());
  EXPECT_TRUE(s->set_group_pose(0, Pose{}).has_value());
  EXPECT_FALSE(s->stiffness({Handle::clip(0)}).ok());  // nothing solved yet
}

TEST(BadInput, PoissonRatioOutOfRange) {
  auto k = effective_stiffness(Material{1e7, 0.7, 1000}, SolidCircle{0.005}, "cable 'wire'");
  ASSERT_FALSE(k.ok());
  EXPECT_NE(k.error().message.find("0.7"), std::string::npos);
}

TEST(BadInput, FailedSolveKeepsTheLastEquilibriumAndItsWrenches) {
  auto m = CableModel::create(good());
  auto s = CableSolver::create(std::move(m.value()));
  ASSERT_TRUE(s->solve().ok());
  const ClipWrench before = s->clip_wrenches()[1];
  // An impossible budget makes the next solve fail: the outputs stay those of the equilibrium.
  s->options().max_iterations = 0;
  s->options().max_substep_depth = 0;
  s->set_clip_pose(1, pose_with_direction(Vector3d(0.5, 0.3, 0.2), Vector3d::UnitY()));
  const SolveReport r = s->solve();
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.message.empty());
  const ClipWrench after = s->clip_wrenches()[1];
  EXPECT_EQ((after.force - before.force).norm(), 0.0);
  EXPECT_EQ((after.point - before.point).norm(), 0.0);
  for (const auto& x : s->shape(0).nodes) EXPECT_TRUE(x.allFinite());
  // With a normal budget the pending target is reached.
  s->options().max_iterations = 200;
  s->options().max_substep_depth = 6;
  ASSERT_TRUE(s->solve().ok());
  EXPECT_NEAR((s->clip_wrenches()[1].point - Vector3d(0.5, 0.3, 0.2)).norm(), 0.0, 1e-12);
}

TEST(BadInput, AFailedSolveNamesTheCablesItConcerns) {
  // Newton allowed a single iteration: the cold solve cannot finish. The message says which cable:
  // alone, and in a network of two independent parts (the first that fails).
  SolveOptions one;
  one.max_iterations = one.max_cold_iterations = 1;
  one.max_substep_depth = 0;
  auto failure = [&](const NetworkSpec& net) {
    auto m = CableModel::create(net);
    EXPECT_TRUE(m.ok());
    auto s = CableSolver::create(std::move(m.value()), one);
    EXPECT_TRUE(s.ok());
    const SolveReport r = s->solve();
    EXPECT_FALSE(r.ok());
    return r.message;
  };
  NetworkSpec net = good();
  net.clips[1].pose = pose_with_direction(Vector3d(0.3, 0, -0.2), Vector3d::UnitZ());  // a bent start
  EXPECT_EQ(failure(net).rfind("cable 'hose': ", 0), 0u) << failure(net);
  NetworkSpec two = net;
  CableSpec lead = two.cables[0];
  lead.name = "lead";
  two.cables.push_back(lead);
  two.clips.push_back(
      make_clip("a", 1, 0.0, ClipType::Fixed, pose_with_direction(Vector3d(0, 1, 0), Vector3d::UnitX())));
  two.clips.push_back(
      make_clip("b", 1, 1.0, ClipType::Fixed, pose_with_direction(Vector3d(0.3, 1, -0.2), Vector3d::UnitZ())));
  EXPECT_EQ(failure(two).rfind("cable 'hose': ", 0), 0u) << failure(two);  // parts: the first to fail
}
