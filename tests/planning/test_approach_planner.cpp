// The approach planner (solver/planning, docs/planning.md) on the open box of the issue: a male50
// standing before a box whose near wall's rim (1.05 m) is above his elbow, a grip point inside near
// the bottom. The straight solve is stuck at the wall; the plan must reach the target with every
// waypoint a converged posture (balance residual at the solver's tolerance, every link clear of
// every obstacle by the margin), the same bit for bit on a second run, and a target out of reach
// or a budget too small must be refused with the closest approach and what holds the hand back.
#include <cmath>

#include <gtest/gtest.h>

#include "solver/planning/approach_planner.hpp"
#include "tests/planning/open_box_case.hpp"
#include "tests/posture/posture_test_util.hpp"

namespace marionette::planning {
namespace {

using Eigen::Vector3d;
namespace pt = posture::testing;

using testing::BoxCase;
using testing::kInTheBox;
using testing::kMargin;

void make_case(BoxCase& c, const Vector3d& target) {
  std::string error;
  ASSERT_TRUE(testing::make_case(pt::default_manikin(), c, target, error)) << error;
}

TEST(ApproachPlanner, StraightSolveIsStuckAtTheNearWall) {
  // The premise of the planner: from the standing posture the solver alone cannot take the grip
  // into the box (the forearm meets the near wall).
  BoxCase c;
  make_case(c, kInTheBox);
  posture::PostureProblem p = c.problem.problem;
  p.guided_points[0].guide = kInTheBox;
  posture::PostureSolver solver(pt::default_manikin());
  EXPECT_FALSE(solver.solve(p, c.problem.start).ok());
}

// Both ways of finding it: the sphere's path checked as one chain (the first pass, the default),
// and the search with posture solves alone (sphere_first_radius = 0: what runs when the first
// pass's path does not solve).
void into_the_box(const ApproachSettings& s) {
  BoxCase c;
  make_case(c, kInTheBox);
  const ApproachPlan plan = plan_approach(pt::default_manikin(), c.problem, s);
  ASSERT_TRUE(plan.found) << plan.message;
  ASSERT_GE(plan.waypoints.size(), 3u);  // not the straight line: at least one corner
  EXPECT_EQ(plan.waypoints.front().point, c.problem.from);
  EXPECT_EQ(plan.waypoints.back().point, kInTheBox);
  EXPECT_LE(plan.posture_solves, s.max_posture_solves + 200);  // the search's budget plus the check
  // The path goes over the rim: some waypoint is above it.
  double highest = 0.0;
  for (const ApproachWaypoint& w : plan.waypoints) highest = std::max(highest, w.point.z());
  EXPECT_GT(highest, 1.05);

  // Each waypoint independently: the posture solver started at the waypoint's own posture with the
  // grip guided to its point converges where it is (a solved posture, not a point the planner
  // only claims), balanced, and every link keeps the margin.
  const manikin::ManikinModel& m = pt::default_manikin();
  posture::PostureSolver solver(m);
  for (std::size_t i = 1; i < plan.waypoints.size(); ++i) {
    const ApproachWaypoint& w = plan.waypoints[i];
    manikin::ManikinData d(m);
    manikin::forward_kinematics(m, d, w.configuration);
    const Vector3d grip = d.frame_position[static_cast<std::size_t>(pt::frame(m, "right_hand_grip"))];
    EXPECT_LE((grip - w.point).norm(), s.guide_tolerance + 1e-6) << "waypoint " << i;
    posture::PostureProblem p = c.problem.problem;
    p.guided_points[0].guide = w.point;
    p.weights.previous_posture = 0.0;
    posture::PostureStart st;
    st.configuration = w.configuration;
    const posture::PostureResult r = solver.solve(p, st);
    ASSERT_TRUE(r.ok()) << "waypoint " << i << ": " << r.message;
    const double weight = m.total_mass() * 9.80665;
    EXPECT_LE(r.balance_residual.head<3>().norm(), 1e-5 * weight) << "waypoint " << i;
    std::string where;
    EXPECT_GE(smallest_clearance(r, &where), kMargin - 1e-6) << "waypoint " << i << " " << where;
    EXPECT_GE(w.clearance, kMargin - 1e-6) << "waypoint " << i << " " << w.nearest;
  }
}

TEST(ApproachPlanner, IntoAnOpenBoxEveryWaypointSolvedBalancedAndClear) {
  const ApproachSettings s;
  into_the_box(s);
  // The first pass found it: no tree was grown, and only the check's solves were spent (a chain
  // every 5 cm along a path of 1–2 m; the search spent 153 on this box).
  BoxCase c;
  make_case(c, kInTheBox);
  const ApproachPlan plan = plan_approach(pt::default_manikin(), c.problem, s);
  EXPECT_EQ(plan.tree_states, 0);
  EXPECT_LE(plan.posture_solves, 60);
}

TEST(ApproachPlanner, IntoAnOpenBoxBySearchAlone) {
  ApproachSettings s;
  s.sphere_first_radius = 0.0;
  into_the_box(s);
}

TEST(ApproachPlanner, SameProblemSamePlanBitForBit) {
  BoxCase a, b;
  make_case(a, kInTheBox);
  make_case(b, kInTheBox);
  const ApproachPlan pa = plan_approach(pt::default_manikin(), a.problem);
  const ApproachPlan pb = plan_approach(pt::default_manikin(), b.problem);
  ASSERT_TRUE(pa.found) << pa.message;
  ASSERT_EQ(pa.waypoints.size(), pb.waypoints.size());
  EXPECT_EQ(pa.posture_solves, pb.posture_solves);
  for (std::size_t i = 0; i < pa.waypoints.size(); ++i) {
    EXPECT_EQ(pa.waypoints[i].point, pb.waypoints[i].point) << i;
    EXPECT_EQ(pa.waypoints[i].configuration, pb.waypoints[i].configuration) << i;
  }
}

TEST(ApproachPlanner, TooSmallABudgetNamesTheClosestApproachAndTheObstacle) {
  BoxCase c;
  make_case(c, kInTheBox);
  ApproachSettings s;
  s.max_posture_solves = 4;
  s.sphere_first_radius = 0.0;  // the search's budget (the first pass's path would solve)
  const ApproachPlan plan = plan_approach(pt::default_manikin(), c.problem, s);
  ASSERT_FALSE(plan.found);
  EXPECT_GT(plan.closest_distance, 0.05);
  EXPECT_LT(plan.closest_distance, (c.problem.from - kInTheBox).norm() + 1e-9);
  EXPECT_NE(plan.message.find("budget"), std::string::npos) << plan.message;
  EXPECT_NE(plan.blocked_by.find("wall"), std::string::npos) << plan.blocked_by;
}

TEST(ApproachPlanner, NoRoomForTheGripEndsTheSearchWithoutASolve) {
  // A small ball round the grip's start point (the target's sphere does not touch it): every motion
  // from the start is refused by the sphere test before any posture solve, so only the count of
  // motion checks can end the search (it once ran forever).
  BoxCase c;
  make_case(c, kInTheBox);
  ASSERT_TRUE(c.world.add_sphere("cage", c.problem.from, 0.05));
  ApproachSettings s;
  s.max_motion_checks = 300;
  const ApproachPlan plan = plan_approach(pt::default_manikin(), c.problem, s);
  EXPECT_FALSE(plan.found);
  EXPECT_EQ(plan.tree_states, 1);
  // Only the last step from the start, explained: solves every 5 cm, the first already fails
  // (the hand in the cage).
  EXPECT_LE(plan.posture_solves, 20);
  EXPECT_NE(plan.message.find("budget"), std::string::npos) << plan.message;
}

TEST(ApproachPlanner, BadInputIsAMessage) {
  BoxCase c;
  make_case(c, kInTheBox);
  c.problem.hand_point = 3;
  EXPECT_FALSE(plan_approach(pt::default_manikin(), c.problem).found);
  c.problem.hand_point = 0;
  c.problem.to = Vector3d(std::nan(""), 0, 1);
  const ApproachPlan plan = plan_approach(pt::default_manikin(), c.problem);
  EXPECT_FALSE(plan.found);
  EXPECT_NE(plan.message.find("not finite"), std::string::npos);
}

}  // namespace
}  // namespace marionette::planning
