// The posture solver on the default manikin: targets, balance, contact forces, loads,
// clearance, infeasibility, local optimality, sliding feet, bad input — for both optimisers.
#include "solver/posture/posture_solver.hpp"
#include "solver/standard_gravity.hpp"

#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "solver/posture/internal/posture_evaluator.hpp"
#include "solver/posture/so3.hpp"
#include "tests/posture/posture_test_util.hpp"

namespace mp = marionette::posture;
namespace mm = marionette::manikin;
using namespace marionette::posture::testing;

namespace {

class PostureSolverTest : public ::testing::TestWithParam<mp::OptimizerKind> {};

std::string optimizer_label(const ::testing::TestParamInfo<mp::OptimizerKind>& info) {
  return info.param == mp::OptimizerKind::gauss_newton_sqp ? "GaussNewtonSqp" : "NloptSlsqp";
}

// World pose of a frame at the result.
Eigen::Isometry3d frame_pose(const mm::ManikinModel& m, const Eigen::VectorXd& q, const std::string& name) {
  mm::ManikinData d(m);
  mm::forward_kinematics(m, d, q);
  const auto f = static_cast<std::size_t>(frame(m, name));
  return pose(d.frame_rotation[f], d.frame_position[f]);
}

Eigen::Vector3d total_contact_force(const mp::PostureResult& r) {
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  for (const auto& c : r.contacts) f += c.force;
  return f;
}

// Force-weighted mean centre of pressure of the feet: where the resultant floor reaction acts.
Eigen::Vector3d total_centre_of_pressure(const mp::PostureResult& r) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double fz = 0.0;
  for (const auto& c : r.contacts) {
    p += c.force.z() * c.centre_of_pressure;
    fz += c.force.z();
  }
  return p / fz;
}

double load_of(const mm::ManikinModel& m, const mp::PostureResult& r, const std::string& joint) {
  return std::abs(r.joint_loads[m.joint_index(joint).value()]);
}

mp::PostureProblem two_hand_problem(const mm::ManikinModel& m, mp::OptimizerKind kind) {
  mp::PostureProblem p = standing_problem(m);
  add_hand_targets(m, p, 0.40, 1.05, 0.18);
  p.settings.optimizer = kind;
  return p;
}

void expect_targets_met(const mm::ManikinModel& m, const mp::PostureProblem& p, const mp::PostureResult& r) {
  for (const auto& t : p.frame_targets) {
    const Eigen::Isometry3d x = frame_pose(m, r.configuration, t.frame);
    EXPECT_LT((x.translation() - t.target.translation()).norm(), 1e-6) << t.label;
    if (t.rotation == mp::RotationFreedom::none) {
      EXPECT_LT(mp::log_so3(x.linear() * t.target.linear().transpose()).norm(), 1e-6) << t.label;
    }
  }
}

void expect_balanced(const mm::ManikinModel& m, const mp::PostureProblem& p, const mp::PostureResult& r) {
  const double mg = m.total_mass() * marionette::kStandardGravityMagnitude;
  // Exterior-root generalised forces ≤ 1e-6 mg (moments per metre of stature).
  EXPECT_LT(r.balance_residual.head<3>().cwiseAbs().maxCoeff(), 1e-6 * mg);
  EXPECT_LT(r.balance_residual.tail<3>().cwiseAbs().maxCoeff(), 1e-6 * mg * m.subject().stature);
  // Σ contact forces = weight + external loads.
  Eigen::Vector3d loads = Eigen::Vector3d::Zero();
  for (const auto& l : p.loads) loads += l.constant.force;
  const Eigen::Vector3d expected = -(m.total_mass() * p.gravity + loads);
  EXPECT_LT((total_contact_force(r) - expected).norm(), 1e-6 * mg);
}

}  // namespace

TEST_P(PostureSolverTest, ReachableTargetsAreMetInBalance) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureProblem p = two_hand_problem(m, GetParam());
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(p);
  ASSERT_EQ(r.status, mp::PostureStatus::converged) << r.message;
  expect_targets_met(m, p, r);
  expect_balanced(m, p, r);
  for (const auto& c : r.contacts) {
    EXPECT_GT(c.force.z(), 0.0) << c.label;
    EXPECT_LE(std::hypot(c.force.x(), c.force.y()), 0.6 * c.force.z() + 1e-6) << c.label;
  }
  std::printf("%s: %d iterations, comfort %.6f (torque %.4f, neutral %.4f, limits %.5f)\n",
              mp::optimizer_name(GetParam()), r.iterations, r.comfort.total, r.comfort.joint_torque, r.comfort.neutral,
              r.comfort.joint_limit);
}

TEST_P(PostureSolverTest, ReportedTorquesAreTheManikinBackwardPass) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureProblem p = two_hand_problem(m, GetParam());
  p.loads.push_back({"right load", "right_hand_grip", {{0.0, 0.0, -30.0}, {0.0, 0.0, 0.0}}, nullptr, "load", ""});
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(p);
  ASSERT_EQ(r.status, mp::PostureStatus::converged) << r.message;
  mm::ManikinData d(m);
  mm::forward_kinematics(m, d, r.configuration);
  std::vector<mm::ExternalWrench> w;
  for (const auto& c : r.contacts) w.push_back({frame(m, c.frame), c.force, c.moment, Eigen::Vector3d::Zero()});
  w.push_back({frame(m, "right_hand_grip"), {0.0, 0.0, -30.0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  ASSERT_TRUE(mm::compute_static_torques(m, d, w));
  EXPECT_LT((d.tau - r.joint_torques).cwiseAbs().maxCoeff(), 1e-9);
  for (int i = mm::kExteriorDof; i < m.dof(); ++i) EXPECT_DOUBLE_EQ(r.joint_loads[i], m.load(i, d.tau[i]));
}

TEST(PostureSolver, BothOptimisersFindTheSameOptimum) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  const mp::PostureResult a = solver.solve(two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp));
  const mp::PostureResult b = solver.solve(two_hand_problem(m, mp::OptimizerKind::nlopt_slsqp));
  ASSERT_TRUE(a.ok() && b.ok()) << a.message << " / " << b.message;
  EXPECT_NEAR(a.comfort.total, b.comfort.total, 1e-6 * a.comfort.total);
  EXPECT_LT((a.configuration - b.configuration).cwiseAbs().maxCoeff(), 1e-3);
}

// The SQP's variants are settings of the problem: each finds the same optimum by another path
// (pure Gauss-Newton, no quasi-Newton correction: other iterates); the trace callback gets at least
// a line per iteration and changes nothing.
TEST(PostureSolver, SqpVariantsAndTraceAreSettings) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  const mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
  const mp::PostureResult base = solver.solve(p);
  ASSERT_TRUE(base.ok()) << base.message;
  mp::PostureProblem gauss_newton = p;
  gauss_newton.settings.quasi_newton = false;
  const mp::PostureResult gn = solver.solve(gauss_newton);
  ASSERT_TRUE(gn.ok()) << gn.message;
  EXPECT_NEAR(gn.comfort.total, base.comfort.total, 1e-6 * base.comfort.total);
  EXPECT_TRUE(gn.iterations != base.iterations || gn.configuration != base.configuration)
      << "the setting reaches the SQP";
  mp::PostureProblem traced = p;
  std::vector<std::string> lines;
  traced.settings.trace = [&](const std::string& line) { lines.push_back(line); };
  const mp::PostureResult t = solver.solve(traced);
  ASSERT_TRUE(t.ok()) << t.message;
  EXPECT_EQ(t.configuration, base.configuration) << "tracing changes nothing";
  EXPECT_GE(static_cast<int>(lines.size()), t.iterations);
}

TEST(PostureSolver, WarmStartFromTheSolutionConvergesAtOnce) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  const mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
  const mp::PostureResult cold = solver.solve(p);
  ASSERT_TRUE(cold.ok()) << cold.message;
  const mp::PostureResult warm = solver.solve(p, mp::warm_start(cold));
  ASSERT_TRUE(warm.ok()) << warm.message;
  EXPECT_LE(warm.iterations, 2);
  EXPECT_NEAR(warm.comfort.total, cold.comfort.total, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(BothOptimisers, PostureSolverTest,
                         ::testing::Values(mp::OptimizerKind::gauss_newton_sqp, mp::OptimizerKind::nlopt_slsqp),
                         optimizer_label);

namespace {

// The smallest distance between any checked link capsule and the obstacle, computed afresh.
double min_clearance(const mm::ManikinModel& m, const Eigen::VectorXd& q, const mp::CollisionWorld& world,
                     mp::ObstacleId id, std::string* worst_link = nullptr) {
  mm::ManikinData d(m);
  mm::forward_kinematics(m, d, q);
  double best = 1e9;
  for (const mm::Capsule& c : m.capsules()) {
    const auto l = static_cast<std::size_t>(c.link);
    const mp::LinkCapsule w{d.link_rotation[l] * c.a + d.link_position[l],
                            d.link_rotation[l] * c.b + d.link_position[l], c.radius};
    const double dist = world.distance(w, id).distance;
    if (dist < best) {
      best = dist;
      if (worst_link) *worst_link = m.link_name(c.link);
    }
  }
  return best;
}

}  // namespace

TEST_P(PostureSolverTest, TargetBehindAWallEdgeIsReachedWithoutPenetration) {
  const mm::ManikinModel& m = default_manikin();
  mp::CollisionWorld world;
  // A wall in front of the right half of the body, its free edge at y = -0.05; the target is
  // behind it, so the arm has to reach round the edge.
  const auto wall = world.add_box("wall", pose(Eigen::Matrix3d::Identity(), {0.42, -0.55, 1.0}), {0.04, 1.0, 2.0});
  ASSERT_TRUE(wall.ok());
  mp::PostureProblem p = standing_problem(m);
  p.settings.optimizer = GetParam();
  p.world = &world;
  p.clearance.margin = 0.01;
  p.clearance.exempt_links = {"right_foot", "right_toes", "left_foot", "left_toes"};
  const Eigen::Vector3d behind(0.52, -0.10, 1.05);  // 8 cm behind the wall, 5 cm beyond its edge
  p.frame_targets.push_back(
      {"right hand", "right_hand_grip", pose(Eigen::Matrix3d::Identity(), behind), mp::RotationFreedom::free});
  mp::PostureSolver solver(m);

  // Without clearance the straight reach goes through the wall.
  mp::PostureProblem blind = p;
  blind.clearance.enabled = false;
  const mp::PostureResult through = solver.solve(blind);
  ASSERT_TRUE(through.ok()) << through.message;
  EXPECT_LT(min_clearance(m, through.configuration, world, *wall), 0.0);

  // With clearance, along a path past the edge (each frame warm-started from the last), as the
  // runtime drives a reach: beside the edge, past the wall plane, then behind the wall.
  mp::PostureResult r;
  mp::PostureStart start;
  for (const Eigen::Vector3d& waypoint : {Eigen::Vector3d(0.30, 0.02, 1.05), Eigen::Vector3d(0.50, 0.0, 1.05),
                                          Eigen::Vector3d(0.52, -0.05, 1.05), behind}) {
    p.frame_targets[0].target.translation() = waypoint;
    r = solver.solve(p, start);
    ASSERT_EQ(r.status, mp::PostureStatus::converged) << "at " << waypoint.transpose() << ": " << r.message;
    start = mp::warm_start(r);
  }
  expect_targets_met(m, p, r);
  expect_balanced(m, p, r);
  std::string worst;
  const double clearance = min_clearance(m, r.configuration, world, *wall, &worst);
  EXPECT_GE(clearance, p.clearance.margin - 1e-6) << worst;
  for (const auto& c : r.clearances) EXPECT_GE(c.distance, p.clearance.margin - 1e-6) << c.link << " to " << c.nearest;
  std::printf("%s: min clearance %.6f m (%s), %d iterations\n", mp::optimizer_name(GetParam()), clearance,
              worst.c_str(), r.iterations);
}

TEST(PostureSolver, UnreachableTargetIsReportedWithItsShortfall) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  const auto problem_at = [&](double height) {
    mp::PostureProblem p = standing_problem(m);
    p.frame_targets.push_back({"right hand", "right_hand_grip", pose(Eigen::Matrix3d::Identity(), {0.1, -0.2, height}),
                               mp::RotationFreedom::free});
    return p;
  };
  // The reach boundary by bisection on feasibility.
  double lo = 1.6, hi = 2.8;
  ASSERT_TRUE(solver.solve(problem_at(lo)).ok());
  ASSERT_EQ(solver.solve(problem_at(hi)).status, mp::PostureStatus::infeasible);
  while (hi - lo > 1e-3) {
    const double mid = 0.5 * (lo + hi);
    (solver.solve(problem_at(mid)).ok() ? lo : hi) = mid;
  }
  // Beyond the boundary the reported shortfall is the distance to the reachable set: it grows
  // one to one with the target's height. (The converged solves stop a little below the reach the
  // least-violation solve finds with the arm stretched — a near-singular arm — hence the
  // one-sided tolerance on the absolute value.)
  const mp::PostureResult r = solver.solve(problem_at(lo + 0.12));
  const mp::PostureResult r2 = solver.solve(problem_at(lo + 0.16));
  ASSERT_EQ(r.status, mp::PostureStatus::infeasible);
  ASSERT_EQ(r2.status, mp::PostureStatus::infeasible);
  ASSERT_FALSE(r.infeasibility.empty());
  ASSERT_FALSE(r2.infeasibility.empty());
  EXPECT_EQ(r.infeasibility.front().constraint, "right hand position");
  // The least-violation solves are local: each may stop up to ~12 mm short of the stretched-arm
  // reach (measured with g = 9.80665: +0.12 m gave 0.108 m, +0.16 m gave 0.160 m), so the growth
  // between the two is 0.04 m within that.
  EXPECT_NEAR(r2.infeasibility.front().shortfall - r.infeasibility.front().shortfall, 0.04, 0.015);
  EXPECT_GT(r.infeasibility.front().shortfall, 0.12 - 0.04);
  EXPECT_LT(r.infeasibility.front().shortfall, 0.12 + 0.005);
  EXPECT_NE(r.message.find("right hand target is"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("beyond reach"), std::string::npos) << r.message;
  std::printf("reach boundary %.3f m; +0.12 m: %s; +0.16 m: %s\n", lo, r.message.c_str(), r2.message.c_str());
}

// SolverSettings::explain_infeasibility off (an attempt the caller retries another way): the same
// verdict, infeasible, without the explaining stages — the message names the closest row of the
// least-violation point, in SI units.
TEST(PostureSolver, AnUnexplainedInfeasibleProblemIsStillInfeasibleAndNamesItsWorstRow) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  mp::PostureProblem p = standing_problem(m);
  p.frame_targets.push_back({"right hand", "right_hand_grip", pose(Eigen::Matrix3d::Identity(), {0.1, -0.2, 2.25}),
                             mp::RotationFreedom::free});
  const mp::PostureResult explained = solver.solve(p);
  ASSERT_EQ(explained.status, mp::PostureStatus::infeasible);
  ASSERT_FALSE(explained.infeasibility.empty());
  p.settings.explain_infeasibility = false;
  const mp::PostureResult unexplained = solver.solve(p);
  EXPECT_EQ(unexplained.status, mp::PostureStatus::infeasible);
  EXPECT_TRUE(unexplained.infeasibility.empty());
  EXPECT_NE(unexplained.message.find("no posture meets every constraint (closest: right hand position off by"),
            std::string::npos)
      << unexplained.message;
  EXPECT_NE(unexplained.message.find(" m)"), std::string::npos) << unexplained.message;
  std::printf("explained: %s (%d iterations); unexplained: %s (%d iterations)\n", explained.message.c_str(),
              explained.iterations, unexplained.message.c_str(), unexplained.iterations);
}

TEST(PostureSolver, LoadOnBothHandsRaisesShoulderAndLumbarLoadsAndShiftsTheCentreOfPressure) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  const mp::PostureProblem base = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
  mp::PostureProblem loaded = base;
  for (const char* f : {"right_hand_grip", "left_hand_grip"})
    loaded.loads.push_back({"50 N", f, {{0.0, 0.0, -50.0}, Eigen::Vector3d::Zero()}, nullptr, "load", ""});
  const mp::PostureResult a = solver.solve(base);
  const mp::PostureResult b = solver.solve(loaded);
  ASSERT_TRUE(a.ok() && b.ok()) << a.message << " / " << b.message;
  expect_balanced(m, loaded, b);
  for (const char* j : {"right_shoulder_flexion", "left_shoulder_flexion", "lumbar_flexion"})
    EXPECT_GT(load_of(m, b, j), load_of(m, a, j) + 0.02) << j;
  // The resultant of weight and loads moves towards the hands (forward) and stays between the feet.
  const Eigen::Vector3d ca = total_centre_of_pressure(a), cb = total_centre_of_pressure(b);
  EXPECT_GT(cb.x(), ca.x() + 0.005);
  const double y_right = b.contacts[0].centre_of_pressure.y(), y_left = b.contacts[1].centre_of_pressure.y();
  EXPECT_GT(cb.y(), std::min(y_right, y_left));
  EXPECT_LT(cb.y(), std::max(y_right, y_left));
  std::printf("CoP x %.4f -> %.4f m; shoulder load %.3f -> %.3f; lumbar %.3f -> %.3f\n", ca.x(), cb.x(),
              load_of(m, a, "right_shoulder_flexion"), load_of(m, b, "right_shoulder_flexion"),
              load_of(m, a, "lumbar_flexion"), load_of(m, b, "lumbar_flexion"));
}

TEST(PostureSolver, ForwardPushOnTheHandsShiftsTheCentreOfPressureForward) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  const mp::PostureProblem base = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
  mp::PostureProblem pushed = base;
  for (const char* f : {"right_hand_grip", "left_hand_grip"})
    pushed.loads.push_back({"push", f, {{30.0, 0.0, 0.0}, Eigen::Vector3d::Zero()}, nullptr, "load", ""});
  const mp::PostureResult a = solver.solve(base);
  const mp::PostureResult b = solver.solve(pushed);
  ASSERT_TRUE(a.ok() && b.ok()) << a.message << " / " << b.message;
  expect_balanced(m, pushed, b);
  EXPECT_GT(total_centre_of_pressure(b).x(), total_centre_of_pressure(a).x() + 0.01);
  // The floor holds the push by friction: Σ horizontal contact force = -60 N.
  EXPECT_NEAR(total_contact_force(b).x(), -60.0, 1e-4);
}

TEST(PostureSolver, SolutionIsALocalOptimum) {
  const mm::ManikinModel& m = default_manikin();
  const mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(p);
  ASSERT_TRUE(r.ok()) << r.message;
  auto compiled = mp::detail::PostureEvaluator::compile(m, p);
  ASSERT_TRUE(compiled.ok());
  mp::detail::PostureEvaluator ev(m, std::move(compiled.value()));
  ev.set_previous_configuration(r.configuration);
  Eigen::VectorXd z;
  ev.to_scaled(r.configuration, r.contact_variables, z);
  ASSERT_TRUE(ev.evaluate(z, true));
  const double f0 = ev.cost;
  // Rows that are active: equalities, inequalities at zero, bounds at their limit.
  std::vector<Eigen::RowVectorXd> active;
  for (int i = 0; i < ev.equalities(); ++i) active.push_back(ev.equality_jacobian.row(i));
  for (int i = 0; i < ev.inequalities(); ++i)
    if (ev.inequality[i] < 1e-7) active.push_back(ev.inequality_jacobian.row(i));
  for (int i = 0; i < ev.variables(); ++i)
    if (z[i] - ev.lower_bounds()[i] < 1e-9 || ev.upper_bounds()[i] - z[i] < 1e-9)
      active.push_back(Eigen::RowVectorXd::Unit(ev.variables(), i));
  Eigen::MatrixXd A(static_cast<Eigen::Index>(active.size()), ev.variables());
  for (std::size_t i = 0; i < active.size(); ++i) A.row(static_cast<Eigen::Index>(i)) = active[i];
  const Eigen::MatrixXd N = A.fullPivLu().kernel();  // tangent directions of the active set
  ASSERT_GT(N.cols(), 10);
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  int tried = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Eigen::VectorXd v(N.cols());
    for (int i = 0; i < v.size(); ++i) v[i] = n(rng);
    Eigen::VectorXd d = N * v;
    d /= d.norm();
    for (double eps : {1e-3, -1e-3}) {
      // Step along the tangent, then back onto the equalities (Gauss–Newton, minimum norm).
      Eigen::VectorXd zt = z + eps * d;
      for (int k = 0; k < 8; ++k) {
        ev.evaluate(zt, true);
        const Eigen::MatrixXd& J = ev.equality_jacobian;
        zt -= J.transpose() * (J * J.transpose()).ldlt().solve(ev.equality);
      }
      ev.evaluate(zt, false);
      if (ev.equality.cwiseAbs().maxCoeff() > 1e-10) continue;
      if (ev.inequality.size() > 0 && ev.inequality.minCoeff() < -1e-10) continue;
      if (((zt - ev.lower_bounds()).array() < -1e-12).any() || ((ev.upper_bounds() - zt).array() < -1e-12).any())
        continue;
      ++tried;
      EXPECT_GE(ev.cost, f0 - 1e-9 * std::max(1.0, f0)) << "trial " << trial << " eps " << eps;
    }
  }
  EXPECT_GT(tried, 60);
}

TEST(PostureSolver, SlidingFeetStepTowardsAFarTargetInsteadOfOverReaching) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  mp::PostureProblem fixed = standing_problem(m);
  fixed.frame_targets.push_back({"right hand", "right_hand_grip", pose(Eigen::Matrix3d::Identity(), {0.85, -0.2, 1.0}),
                                 mp::RotationFreedom::free});
  mp::PostureProblem sliding = fixed;
  for (auto& f : sliding.feet) f.sliding = true;
  const mp::PostureResult a = solver.solve(fixed);
  const mp::PostureResult b = solver.solve(sliding);
  ASSERT_EQ(b.status, mp::PostureStatus::converged) << b.message;
  expect_balanced(m, sliding, b);
  // The root (lower lumbar) moves forward, the feet come along, and the posture is more comfortable.
  EXPECT_GT(b.configuration[0], 0.2);
  for (const auto& c : b.contacts) EXPECT_GT(c.centre_of_pressure.x(), 0.15) << c.label;
  if (a.ok()) {
    EXPECT_LT(b.comfort.total, a.comfort.total);
  }
  std::printf("fixed feet: %s (comfort %.4f); sliding: root x %.3f m, comfort %.4f\n", mp::status_name(a.status),
              a.comfort.total, b.configuration[0], b.comfort.total);
}

// Standing, the left palm on the top (z = 0.75) of the world's "table" at (0.6, 0.25).
static mp::PostureProblem left_hand_on_the_table(const mm::ManikinModel& m, const mp::CollisionWorld& world) {
  mp::PostureProblem p = standing_problem(m);
  p.world = &world;
  p.clearance.exempt_links = {"right_foot", "right_toes", "left_foot", "left_toes"};
  mp::SupportContact s;
  s.label = "left hand";
  s.frame = "left_palm";
  s.surface_point = {0.6, 0.25, 0.75};
  s.surface_normal = Eigen::Vector3d::UnitZ();
  s.exempt_obstacles = {"table"};
  p.supports.push_back(s);
  return p;
}

TEST(PostureSolver, SupportingHandCarriesPartOfTheWeight) {
  const mm::ManikinModel& m = default_manikin();
  mp::CollisionWorld world;
  ASSERT_TRUE(world.add_box("table", pose(Eigen::Matrix3d::Identity(), {0.75, 0.0, 0.375}), {0.5, 1.2, 0.75}));
  mp::PostureProblem p = left_hand_on_the_table(m, world);
  p.frame_targets.push_back({"right hand", "right_hand_grip", pose(Eigen::Matrix3d::Identity(), {0.75, -0.25, 0.95}),
                             mp::RotationFreedom::free});
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(p);
  ASSERT_EQ(r.status, mp::PostureStatus::converged) << r.message;
  expect_balanced(m, p, r);
  const auto& hand = r.contacts.back();
  EXPECT_GE(hand.force.z(), -1e-9);
  EXPECT_LE(std::hypot(hand.force.x(), hand.force.y()), 0.5 * hand.force.z() + 1e-6);
  EXPECT_NEAR(hand.centre_of_pressure.z(), 0.75, 1e-6);
  std::printf("supporting hand carries %.1f N of %.1f N\n", hand.force.z(),
              m.total_mass() * marionette::kStandardGravityMagnitude);
}

TEST(PostureSolver, PoseDependentWrenchModelIsFelt) {
  // A spring pulling the right hand back to a reference point: w = -k (p - p_ref). At the solution
  // the reported torques include it, and the balance holds with the spring force.
  const mm::ManikinModel& m = default_manikin();
  mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
  mp::Matrix6d K = mp::Matrix6d::Zero();
  K.topLeftCorner<3, 3>() = -200.0 * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d ref(0.3, -0.18, 1.0);
  mp::ExternalLoad spring;
  spring.label = "spring";
  spring.frame = "right_hand_grip";
  spring.model = std::make_shared<mp::LinearizedWrench>(pose(Eigen::Matrix3d::Identity(), ref), mp::AppliedWrench{}, K);
  p.loads.push_back(spring);
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(p);
  ASSERT_TRUE(r.ok()) << r.message;
  const Eigen::Vector3d hand = target(p, "right hand").target.translation();
  const Eigen::Vector3d spring_force = -200.0 * (hand - ref);
  EXPECT_LT((total_contact_force(r) + m.total_mass() * p.gravity + spring_force).norm(), 1e-5);
}

TEST(PostureSolver, BadInputGivesAClearErrorNeverACrash) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  {
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    p.frame_targets[0].target.translation().x() = std::nan("");
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::invalid_input);
    EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
  }
  {
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    p.feet[0].friction = -0.1;
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::invalid_input);
    EXPECT_NE(r.message.find("friction"), std::string::npos) << r.message;
  }
  {
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    p.clearance.margin = -0.01;
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::invalid_input);
    EXPECT_NE(r.message.find("margin"), std::string::npos) << r.message;
  }
  {
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    p.frame_targets[0].frame = "right_hand_grp";
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::invalid_input);
    EXPECT_NE(r.message.find("right_hand_grip"), std::string::npos) << r.message;  // the suggestion
  }
  for (const auto kind : {mp::OptimizerKind::gauss_newton_sqp, mp::OptimizerKind::nlopt_slsqp}) {
    // Two hands locked 3 m apart: farther than the arm span.
    mp::PostureProblem p = two_hand_problem(m, kind);
    p.frame_targets[0].target.translation() = Eigen::Vector3d(0.4, -1.5, 1.2);
    p.frame_targets[1].target.translation() = Eigen::Vector3d(0.4, 1.5, 1.2);
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::infeasible);
    EXPECT_NE(r.message.find("apart"), std::string::npos) << r.message;
  }
  {
    // Hands 1.6 m apart: within the crude span bound, yet not reachable with the feet fixed —
    // the solver must say so, not loop.
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    p.frame_targets[0].target.translation() = Eigen::Vector3d(0.5, -0.8, 1.3);
    p.frame_targets[1].target.translation() = Eigen::Vector3d(0.5, 0.8, 1.3);
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::infeasible) << r.message;
    EXPECT_FALSE(r.infeasibility.empty());
  }
  {
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    p.feet.clear();
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::invalid_input);
  }
  {
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    p.frame_targets.push_back(p.frame_targets[0]);  // redundant equalities (nlopt#567)
    const auto r = solver.solve(p);
    EXPECT_EQ(r.status, mp::PostureStatus::invalid_input);
    EXPECT_NE(r.message.find("constrained twice"), std::string::npos) << r.message;
  }
}

TEST(PostureSolver, ImpossibleBalanceIsExplainedByTheSupportPolygon) {
  // 800 N hung from each hand 0.5 m in front of the feet cannot be balanced with both feet fixed (600 N
  // could be, just, once the sole reached the ANSUR II foot length, Dec 2026; 700 N cannot either).
  const mm::ManikinModel& m = default_manikin();
  mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
  p.frame_targets[0].target.translation() = Eigen::Vector3d(0.55, -0.18, 1.0);
  p.frame_targets[1].target.translation() = Eigen::Vector3d(0.55, 0.18, 1.0);
  for (const char* f : {"right_hand_grip", "left_hand_grip"})
    p.loads.push_back({"heavy", f, {{0.0, 0.0, -800.0}, Eigen::Vector3d::Zero()}, nullptr, "load", ""});
  mp::PostureSolver solver(m);
  const auto r = solver.solve(p);
  ASSERT_EQ(r.status, mp::PostureStatus::infeasible) << r.message;
  ASSERT_FALSE(r.infeasibility.empty());
  EXPECT_EQ(r.infeasibility.front().constraint, "balance");
  // The least-violation posture leans back as far as it can: what remains is how far the
  // resultant of weight and loads still falls outside the feet.
  EXPECT_GT(r.infeasibility.front().shortfall, 1e-3);
  EXPECT_NE(r.message.find("outside the support polygon"), std::string::npos) << r.message;
  std::printf("%s\n", r.message.c_str());
}

TEST(PostureSolver, ImpossibleBalanceWithASupportingHandGivesTheDistanceOutsideFeetAndHand) {
  // The left hand leans on a table in front-left; a 1500 N load hangs from the right hand far out
  // to the right: the resultant falls outside the polygon of the feet and the supporting hand.
  const mm::ManikinModel& m = default_manikin();
  mp::CollisionWorld world;
  ASSERT_TRUE(world.add_box("table", pose(Eigen::Matrix3d::Identity(), {0.75, 0.3, 0.375}), {0.5, 0.6, 0.75}));
  mp::PostureProblem p = left_hand_on_the_table(m, world);
  const mp::SupportContact& s = p.supports.front();
  // The support surface is a plane: keep the palm on the table top (within 2 cm of its point).
  p.guided_points.push_back({"left palm on the table", "left_palm", Eigen::Vector3d::Zero(), s.surface_point, 0.02});
  p.frame_targets.push_back({"right hand", "right_hand_grip", pose(Eigen::Matrix3d::Identity(), {0.2, -0.6, 1.0}),
                             mp::RotationFreedom::free});
  p.loads.push_back({"heavy", "right_hand_grip", {{0.0, 0.0, -1500.0}, Eigen::Vector3d::Zero()}, nullptr, "load", ""});
  mp::PostureSolver solver(m);
  const mp::PostureResult r = solver.solve(p);
  ASSERT_EQ(r.status, mp::PostureStatus::infeasible) << r.message;
  ASSERT_FALSE(r.infeasibility.empty());
  EXPECT_EQ(r.infeasibility.front().constraint, "balance") << r.message;
  EXPECT_NE(r.message.find("outside the support polygon of the feet and the supporting hand"), std::string::npos)
      << r.message;
  // 1500 N at y = -0.6 against ~770 N of body weight near y = 0 puts the resultant near
  // y = -0.40, ~0.27 m beyond the right sole's outer edge (y ≈ -0.13); leaning the body left
  // (towards the supporting hand) takes some of that back: the reported distance is of that order.
  EXPECT_GT(r.infeasibility.front().shortfall, 0.05);
  EXPECT_LT(r.infeasibility.front().shortfall, 0.3);
  std::printf("%s\n", r.message.c_str());
}

// A target that a body leaning out of balance could reach, but a balanced one cannot: the diagnosis
// says how far the hand stays short in balance, and that balance holds it back (it used to report
// only "no balanced posture: the centre of mass ... outside the support polygon").
TEST(PostureSolver, AReachThatOnlyAFallingBodyMakesIsReportedAsAShortfallInBalance) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  mp::PostureProblem p = standing_problem(m);
  p.frame_targets.push_back({"right hand", "right_hand_grip", pose(Eigen::Matrix3d::Identity(), {1.5, -0.2, 1.0}),
                             mp::RotationFreedom::free});
  const mp::PostureResult r = solver.solve(p);
  ASSERT_EQ(r.status, mp::PostureStatus::infeasible) << r.message;
  ASSERT_FALSE(r.infeasibility.empty());
  EXPECT_EQ(r.infeasibility.front().constraint, "right hand position");
  EXPECT_GT(r.infeasibility.front().shortfall, 0.1);
  EXPECT_NE(r.message.find("cannot be reached"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("held back by balance"), std::string::npos) << r.message;
  // The reported posture is balanced (it is the closest balanced approach).
  const auto eq =
      std::find_if(r.residuals.begin(), r.residuals.end(), [](const auto& x) { return x.name == "balance force"; });
  ASSERT_NE(eq, r.residuals.end());
  EXPECT_LT(eq->value, 1e-3 * m.total_mass() * 9.80665);
}

// A guided point whose whole tolerance ball is beyond what the body can span from a fixed foot is
// refused before solving, as out of reach.
TEST(PostureSolver, AGuidedPointBeyondTheBodysSpanIsOutOfReach) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  mp::PostureProblem p = standing_problem(m);
  p.guided_points.push_back(
      {"right hand on its way", "right_hand_grip", Eigen::Vector3d::Zero(), Eigen::Vector3d(5.0, -0.2, 1.0), 0.5});
  const mp::PostureResult r = solver.solve(p);
  EXPECT_NE(r.status, mp::PostureStatus::converged);
  EXPECT_NE(r.message.find("out of reach: right hand on its way"), std::string::npos) << r.message;
  // Within reach of the tolerance ball: solved.
  p.guided_points.back().guide = Eigen::Vector3d(0.5, -0.2, 1.0);
  EXPECT_TRUE(solver.solve(p).ok());
}

// The balance margin: the feet's centre of pressure inside the hull of the soles, recomputed here
// from the result's contacts and the soles' rectangles (feet side by side: the hull is the
// rectangle spanning both soles, and the margin the distance to its nearest edge).
TEST(PostureSolver, TheBalanceMarginIsTheCentreOfPressuresDistanceInsideTheSoles) {
  const mm::ManikinModel& m = default_manikin();
  mp::PostureSolver solver(m);
  for (const double forward : {0.3, 0.55}) {
    mp::PostureProblem p = two_hand_problem(m, mp::OptimizerKind::gauss_newton_sqp);
    for (auto& t : p.frame_targets) t.target.translation().x() = forward;
    const mp::PostureResult r = solver.solve(p);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_TRUE(r.balance_margin);
    mm::ManikinData d(m);
    mm::forward_kinematics(m, d, r.configuration);
    double x_min = 1e9, x_max = -1e9, y_min = 1e9, y_max = -1e9;
    Eigen::Vector2d cop = Eigen::Vector2d::Zero();
    double fz = 0;
    for (const auto& c : r.contacts) {
      const int f = m.frame_index(c.frame).value();
      const mm::ContactRectangle* rect = m.contact_of_frame(f);
      ASSERT_NE(rect, nullptr);
      for (double x : {rect->x_min, rect->x_max})
        for (double y : {rect->y_min, rect->y_max}) {
          const Eigen::Vector3d w = d.frame_position[static_cast<std::size_t>(f)] +
                                    d.frame_rotation[static_cast<std::size_t>(f)] * Eigen::Vector3d(x, y, 0);
          x_min = std::min(x_min, w.x()), x_max = std::max(x_max, w.x()), y_min = std::min(y_min, w.y()),
          y_max = std::max(y_max, w.y());
        }
      cop += c.force.z() * c.centre_of_pressure.head<2>();
      fz += c.force.z();
    }
    cop /= fz;
    // The soles stand parallel (neutral stance), so the hull is this rectangle to within the sole's
    // yaw; compare with a millimetre.
    const double expected = std::min({cop.x() - x_min, x_max - cop.x(), cop.y() - y_min, y_max - cop.y()});
    EXPECT_NEAR(*r.balance_margin, expected, 1e-3) << "hands " << forward << " m ahead";
    EXPECT_GT(*r.balance_margin, 0.0);
  }
}
