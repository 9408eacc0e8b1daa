// Regression: the two-hand grasp of examples/hose_assembly.task, built the way
// runtime/assembly_executor.cpp builds it — a handle 0.40 m in front of a male50 standing at
// (0, -0.6) facing +y, at 1.17 m, both hands on it 9 cm apart, feet sliding, the cable felt as a
// LinearizedWrench of ~45 N on the right hand, the gaze as a guided point, the wall panel boxes.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "solver/manikin/kinematics.hpp"
#include "solver/posture/so3.hpp"
#include "solver/standard_gravity.hpp"
#include "tests/posture/posture_test_util.hpp"

namespace mp = marionette::posture;
namespace mm = marionette::manikin;
using namespace marionette::posture::testing;

namespace {

struct GraspScene {
  mp::CollisionWorld world;
  mp::PostureProblem problem;
  mp::PostureStart start;
};

// Grip frame (x out of the palm, z along the handle towards the thumb) from the palm normal and
// the thumb direction.
Eigen::Matrix3d grip(const Eigen::Vector3d& palm_out, const Eigen::Vector3d& thumb) {
  Eigen::Matrix3d r;
  r.col(0) = palm_out.normalized();
  r.col(2) = thumb.normalized();
  r.col(1) = r.col(2).cross(r.col(0));
  return r;
}

void build(const mm::ManikinModel& m, GraspScene& s, const Eigen::Matrix3d& right, const Eigen::Vector3d& right_at,
           const Eigen::Matrix3d& left, const Eigen::Vector3d& left_at) {
  const auto box = [&](const char* name, Eigen::Vector3d c, Eigen::Vector3d size) {
    ASSERT_TRUE(s.world.add_box(name, pose(Eigen::Matrix3d::Identity(), c), size).ok());
  };
  box("panel_left", {-0.55, 0.12, 1.10}, {0.90, 0.04, 2.20});
  box("panel_right", {0.55, 0.12, 1.10}, {0.90, 0.04, 2.20});
  box("panel_below", {0.0, 0.12, 0.55}, {0.20, 0.04, 1.10});
  box("panel_above", {0.0, 0.12, 1.75}, {0.20, 0.04, 0.90});
  box("pump", {0.0, 0.75, 1.20}, {0.30, 0.20, 0.30});
  mp::PostureProblem& p = s.problem;
  p.world = &s.world;
  p.clearance.margin = 0.005;
  p.weights.previous_posture = 0.5;
  for (int f = 0; f < 2; ++f)
    p.feet.push_back({f == 0 ? "right_foot" : "left_foot", f == 0 ? "right_sole" : "left_sole", 0.0, 0.6, true,
                      f == 0 ? 0.09 : -0.09, -0.6, M_PI / 2});
  p.frame_targets.push_back({"right hand", "right_hand_grip", pose(right, right_at), mp::RotationFreedom::none});
  p.frame_targets.push_back({"left hand", "left_hand_grip", pose(left, left_at), mp::RotationFreedom::none});
  // The gaze as the runtime builds it: a point on the eyes' x axis at the grommet's distance
  // (0.8 m from the start) guided to the grommet within distance · sin(25°).
  p.guided_points.push_back({"gaze", "eyes", {0.8, 0.0, 0.0}, {0.0, 0.1, 1.2}, 0.8 * std::sin(25.0 * M_PI / 180.0)});
  // The relaxed hose: its weight and a little pull back, ~45 N, stiffer along the hose.
  mp::Matrix6d K = mp::Matrix6d::Zero();
  K.topLeftCorner<3, 3>() = Eigen::Vector3d(-150.0, -400.0, -150.0).asDiagonal();
  K.bottomRightCorner<3, 3>() = -2.0 * Eigen::Matrix3d::Identity();
  mp::ExternalLoad cable;
  cable.label = "cable";
  cable.frame = "right_hand_grip";
  cable.model = std::make_shared<mp::LinearizedWrench>(pose(right, right_at),
                                                       mp::AppliedWrench{{0.0, -20.0, -40.0}, {0.0, 0.0, 0.0}}, K);
  p.loads.push_back(cable);
  // Start: standing at (0, -0.6) facing +y, as the runtime's first frame.
  s.start.configuration = m.neutral_configuration();
  mm::place_standing(m, s.start.configuration, {0.0, -0.6, 0.0}, M_PI / 2);
}

Eigen::Isometry3d frame_pose(const mm::ManikinModel& m, const Eigen::VectorXd& q, const std::string& name) {
  mm::ManikinData d(m);
  mm::forward_kinematics(m, d, q);
  const auto f = static_cast<std::size_t>(frame(m, name));
  return pose(d.frame_rotation[f], d.frame_position[f]);
}

// Both grips met to 1e-6 m and rad, balanced to 1e-6 mg, every clearance at least the margin.
void expect_grasped(const mm::ManikinModel& m, const mp::PostureProblem& p, const mp::PostureResult& r) {
  for (const auto& t : p.frame_targets) {
    const Eigen::Isometry3d x = frame_pose(m, r.configuration, t.frame);
    EXPECT_LT((x.translation() - t.target.translation()).norm(), 1e-6) << t.label;
    EXPECT_LT(mp::log_so3(x.linear() * t.target.linear().transpose()).norm(), 1e-6) << t.label;
  }
  const double mg = m.total_mass() * marionette::kStandardGravityMagnitude;
  EXPECT_LT(r.balance_residual.head<3>().cwiseAbs().maxCoeff(), 1e-6 * mg);
  EXPECT_LT(r.balance_residual.tail<3>().cwiseAbs().maxCoeff(), 1e-6 * mg * m.subject().stature);
  for (const auto& c : r.clearances) EXPECT_GE(c.distance, p.clearance.margin - 1e-6) << c.link << " to " << c.nearest;
}

}  // namespace

TEST(GraspRegression, TwoHandGraspOfAHandleInFrontWithSlidingFeetConverges) {
  const mm::ManikinModel& m = default_manikin();
  // A bar handle across the body (along x), both hands over it, palms down, thumbs inwards,
  // 9 cm apart: the manikin must step forward from 0.60 m to reach it.
  const Eigen::Vector3d down(0, 0, -1);
  GraspScene s;
  build(m, s, grip(down, {-1, 0, 0}), {0.045, -0.2, 1.17}, grip(down, {1, 0, 0}), {-0.045, -0.2, 1.17});
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(s.problem, s.start);
  ASSERT_EQ(r.status, mp::PostureStatus::converged) << r.message;
  expect_grasped(m, s.problem, r);
  std::printf("two-hand grasp: %d iterations, comfort %.4f, root (%.3f, %.3f)\n", r.iterations, r.comfort.total,
              r.configuration[0], r.configuration[1]);
}

// The hose of examples/hose_assembly.task with the runtime's grip convention (grip z, the thumb,
// along the cable direction +y; palms facing each other across the hose): with the two grips 9 cm
// apart ALONG the hose the grasp is solvable.
TEST(GraspRegression, TwoHandGraspAlongAForwardHoseConverges) {
  const mm::ManikinModel& m = default_manikin();
  const Eigen::Vector3d forward(0, 1, 0);
  GraspScene s;
  build(m, s, grip({-1, 0, 0}, forward), {0.0, -0.245, 1.17}, grip({1, 0, 0}, forward), {0.0, -0.155, 1.17});
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(s.problem, s.start);
  ASSERT_EQ(r.status, mp::PostureStatus::converged) << r.message;
  expect_grasped(m, s.problem, r);
}

// The same grips placed as the example asks — offsets (0, 0, ∓45) mm in the clip frame, i.e. one
// hand 4.5 cm below and one 4.5 cm above the hose axis. Both wrists are then above their grips,
// so the lower hand's forearm must pass through the upper hand: a true self-collision. The
// diagnosis must say what holds the hands back (the arm–arm clearance), not "beyond reach".
TEST(GraspRegression, StackedGraspIsExplainedBySelfCollisionNotReach) {
  const mm::ManikinModel& m = default_manikin();
  const Eigen::Vector3d forward(0, 1, 0);
  GraspScene s;
  build(m, s, grip({-1, 0, 0}, forward), {0.0, -0.2, 1.125}, grip({1, 0, 0}, forward), {0.0, -0.2, 1.215});
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(s.problem, s.start);
  ASSERT_EQ(r.status, mp::PostureStatus::infeasible) << r.message;
  EXPECT_EQ(r.message.find("beyond reach"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("held back by clearance"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("forearm"), std::string::npos) << r.message;
  ASSERT_FALSE(r.infeasibility.empty());
  EXPECT_GT(r.infeasibility.front().shortfall, 0.005);
  EXPECT_LT(r.infeasibility.front().shortfall, 0.1);
  // Without self-collision the same targets are met: the arms would have to interpenetrate.
  s.problem.clearance.self_collision = false;
  const mp::PostureResult free = solver.solve(s.problem, s.start);
  EXPECT_EQ(free.status, mp::PostureStatus::converged) << free.message;
}
