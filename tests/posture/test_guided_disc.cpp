// Regression: guided points whose tolerance disc is active (a sliding foot at the rim of the step
// the runtime allows it, the gaze at the edge of its cone). The SQP's linear model of a disc is
// exact only radially; without the discs' curvature in the Hessian (optimizers.cpp,
// add_guided_curvature) these solves crept along the rim with cut steps until the iteration limit
// (examples/hose_assembly.task and wiring_harness.task, frames with sliding feet).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "solver/manikin/kinematics.hpp"
#include "tests/posture/posture_test_util.hpp"

namespace mp = marionette::posture;
namespace mm = marionette::manikin;
using namespace marionette::posture::testing;

namespace {

Eigen::Vector3d frame_point(const mm::ManikinModel& m, const Eigen::VectorXd& q, const std::string& name,
                            const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  mm::ManikinData d(m);
  mm::forward_kinematics(m, d, q);
  const auto f = static_cast<std::size_t>(frame(m, name));
  return d.frame_position[f] + d.frame_rotation[f] * offset;
}

// Sliding feet kept within 5 cm of where they stand (as the runtime's "foot step" guided points),
// a hand target far forward and to the side, and the gaze kept within 25° of a point to the other
// side: the feet end on the rims of their discs and the gaze on its cone.
struct DiscScene {
  mp::PostureProblem problem;
  std::vector<Eigen::Vector3d> foot_centres;
};

DiscScene disc_scene(const mm::ManikinModel& m) {
  DiscScene s;
  s.problem = standing_problem(m);
  const mm::ManikinData d = neutral_data(m);
  for (auto& f : s.problem.feet) {
    f.sliding = true;
    const Eigen::Vector3d c = d.frame_position[static_cast<std::size_t>(frame(m, f.frame))];
    s.foot_centres.push_back(c);
    s.problem.guided_points.push_back({f.label + " step", f.frame, Eigen::Vector3d::Zero(), c, 0.05});
  }
  s.problem.frame_targets.push_back({"right hand", "right_hand_grip",
                                     pose(Eigen::Matrix3d::Identity(), {0.75, -0.45, 1.05}),
                                     mp::RotationFreedom::free});
  const double distance = 0.8;
  s.problem.guided_points.push_back(
      {"gaze", "eyes", {distance, 0.0, 0.0}, {0.5, 0.6, 1.2}, distance * std::sin(25.0 * M_PI / 180.0)});
  return s;
}

// The scene solved from neutral standing.
mp::PostureResult solve_from_neutral(const mm::ManikinModel& m, const DiscScene& s) {
  mp::PostureSolver solver(m);
  mp::PostureResult r = solver.solve(s.problem);
  EXPECT_EQ(r.status, mp::PostureStatus::converged) << r.message;
  return r;
}

}  // namespace

TEST(GuidedDisc, FeetAtTheRimOfTheirStepDiscsConvergeWithoutCreeping) {
  const mm::ManikinModel& m = default_manikin();
  const DiscScene s = disc_scene(m);
  const mp::PostureResult r = solve_from_neutral(m, s);
  ASSERT_TRUE(r.ok());
  // The target is met and the discs hold.
  const auto& t = s.problem.frame_targets.front();
  EXPECT_LT((frame_point(m, r.configuration, t.frame) - t.target.translation()).norm(), 1e-6);
  for (std::size_t i = 0; i < 2; ++i) {
    const Eigen::Vector3d p = frame_point(m, r.configuration, s.problem.feet[i].frame);
    const double moved = (p - s.foot_centres[i]).norm();
    EXPECT_LE(moved, 0.05 + 1e-6) << s.problem.feet[i].label;
    std::printf("%s moved %.4f m\n", s.problem.feet[i].label.c_str(), moved);
  }
  // At least one foot presses on its rim: the discs are what this test is about.
  double most = 0.0;
  for (std::size_t i = 0; i < 2; ++i)
    most = std::max(most, (frame_point(m, r.configuration, s.problem.feet[i].frame) - s.foot_centres[i]).norm());
  EXPECT_GT(most, 0.05 - 1e-4);
  // The count is deterministic; before the curvature term this solve took 200 (the limit).
  std::printf("iterations %d, comfort %.6f\n", r.iterations, r.comfort.total);
  EXPECT_LT(r.iterations, 80);
}

// The optimum is a constrained local minimum: the solve from the converged posture stays there.
TEST(GuidedDisc, WarmStartFromTheRimStaysOnTheRim) {
  const mm::ManikinModel& m = default_manikin();
  const DiscScene s = disc_scene(m);
  const mp::PostureResult a = solve_from_neutral(m, s);
  ASSERT_TRUE(a.ok());
  mp::PostureSolver solver(m);
  const mp::PostureResult b = solver.solve(s.problem, mp::warm_start(a));
  ASSERT_EQ(b.status, mp::PostureStatus::converged) << b.message;
  EXPECT_NEAR(b.comfort.total, a.comfort.total, 1e-6 * std::max(1.0, a.comfort.total));
  EXPECT_LT((b.configuration - a.configuration).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT(b.iterations, 10);
}
