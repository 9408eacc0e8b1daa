// The compiled posture problem: every Jacobian against central finite differences, and the
// torques against the manikin's backward pass.
#include "solver/posture/internal/posture_evaluator.hpp"

#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "tests/posture/posture_test_util.hpp"

namespace mp = marionette::posture;
namespace mm = marionette::manikin;
using namespace marionette::posture::testing;

namespace {

struct Fixture {
  mp::CollisionWorld world;
  mp::PostureProblem problem;
};

// A problem with every kind of row: full-pose and axis-free targets, a guided point, a fixed and
// a sliding foot, a supporting hand, constant and pose-dependent loads, obstacles near the arm,
// self-collision.
void build_everything(const mm::ManikinModel& m, Fixture& f) {
  const mm::ManikinData d = neutral_data(m);
  f.problem = standing_problem(m);
  f.problem.feet[1].sliding = true;
  const int rh = frame(m, "right_hand_grip");
  const Eigen::Vector3d hand = d.frame_position[static_cast<std::size_t>(rh)];
  ASSERT_TRUE(f.world.add_sphere("ball", hand + Eigen::Vector3d(0.12, -0.05, 0.1), 0.06));
  ASSERT_TRUE(f.world.add_capsule("rail", pose(Eigen::Matrix3d::Identity(), hand + Eigen::Vector3d(0.0, -0.15, 0.2)),
                                  0.02, 0.6));
  ASSERT_TRUE(f.world.add_box("table", pose(Eigen::Matrix3d::Identity(), {0.6, 0.3, 0.4}), {0.6, 0.6, 0.8}));
  f.problem.world = &f.world;
  f.problem.clearance.influence_distance = 0.5;  // every pair near enough to be differentiated
  f.problem.frame_targets.push_back({"right hand", "right_hand_grip",
                                     pose(Eigen::Matrix3d::Identity(), hand + Eigen::Vector3d(0.3, 0, 0.2)),
                                     mp::RotationFreedom::none});
  f.problem.frame_targets.push_back(
      {"gaze", "eyes", pose(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix(), {0.2, 0.0, 1.55}),
       mp::RotationFreedom::about_z});
  f.problem.guided_points.push_back(
      {"palm point", "right_palm", Eigen::Vector3d(0.01, 0.02, 0.0), hand + Eigen::Vector3d(0.3, 0.0, 0.25), 0.03});
  mp::SupportContact s;
  s.label = "left hand";
  s.frame = "left_palm";
  s.surface_point = {0.6, 0.3, 0.8};
  s.surface_normal = Eigen::Vector3d(0.1, 0.0, 1.0);
  s.exempt_obstacles = {"table"};
  f.problem.supports.push_back(s);
  mp::ExternalLoad load;
  load.label = "carried";
  load.frame = "right_hand_grip";
  load.constant.force = {3.0, -2.0, -40.0};
  load.constant.torque = {0.5, 0.1, -0.2};
  mp::Matrix6d K;
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) K(i, j) = 50.0 * n(rng);
  load.model = std::make_shared<mp::LinearizedWrench>(pose(Eigen::Matrix3d::Identity(), hand),
                                                      mp::AppliedWrench{{1, 2, 3}, {0.1, 0.2, 0.3}}, K);
  f.problem.loads.push_back(load);
  f.problem.weights.previous_posture = 0.3;
}

Eigen::VectorXd random_point(const mp::detail::PostureEvaluator& ev, const mm::ManikinModel& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd q = m.neutral_configuration();
  for (int i = 0; i < m.dof(); ++i) {
    const double lo = std::max(m.lower_limit(i), q[i] - 0.3), hi = std::min(m.upper_limit(i), q[i] + 0.3);
    q[i] = 0.5 * (lo + hi) + 0.5 * (hi - lo) * 0.9 * u(rng);
  }
  Eigen::VectorXd contact(ev.contact_variable_count());
  for (int i = 0; i < contact.size(); ++i) contact[i] = 100.0 * u(rng) + (i % 6 == 2 ? 300.0 : 0.0);
  Eigen::VectorXd z;
  ev.to_scaled(q, contact, z);
  return z;
}

}  // namespace

TEST(PostureEvaluator, EveryJacobianMatchesFiniteDifferences) {
  const mm::ManikinModel& m = default_manikin();
  Fixture f;
  build_everything(m, f);
  auto compiled = mp::detail::PostureEvaluator::compile(m, f.problem);
  ASSERT_TRUE(compiled.ok()) << compiled.error().message;
  mp::detail::PostureEvaluator ev(m, std::move(compiled.value()));
  ev.set_previous_configuration(m.neutral_configuration());
  ASSERT_GT(ev.problem().pairs.size(), 10u);
  for (unsigned seed : {1u, 2u, 3u}) {
    const Eigen::VectorXd z = random_point(ev, m, seed);
    ASSERT_TRUE(ev.evaluate(z, true));
    const Eigen::VectorXd grad = ev.gradient;
    const Eigen::MatrixXd A = ev.equality_jacobian;
    const Eigen::MatrixXd G = ev.inequality_jacobian;
    const Eigen::MatrixXd Jd = ev.dense_jacobian;
    int near_pairs = 0;
    for (double d : ev.pair_distance) near_pairs += d < 0.5 ? 1 : 0;
    EXPECT_GT(near_pairs, 5);
    const double h = 1e-6;
    double worst_grad = 0, worst_eq = 0, worst_in = 0, worst_dense = 0;
    for (int k = 0; k < ev.variables(); ++k) {
      Eigen::VectorXd zp = z, zm = z;
      zp[k] += h;
      zm[k] -= h;
      ev.evaluate(zp, false);
      const double cp = ev.cost;
      const Eigen::VectorXd ep = ev.equality, ip = ev.inequality, rp = ev.dense_residual;
      ev.evaluate(zm, false);
      const auto rel = [](double fd, double an) { return std::abs(fd - an) / (1.0 + std::abs(an)); };
      worst_grad = std::max(worst_grad, rel((cp - ev.cost) / (2 * h), grad[k]));
      for (int r = 0; r < ev.equalities(); ++r)
        worst_eq = std::max(worst_eq, rel((ep[r] - ev.equality[r]) / (2 * h), A(r, k)));
      for (int r = 0; r < ev.inequalities(); ++r)
        worst_in = std::max(worst_in, rel((ip[r] - ev.inequality[r]) / (2 * h), G(r, k)));
      for (int r = 0; r < Jd.rows(); ++r)
        worst_dense = std::max(worst_dense, rel((rp[r] - ev.dense_residual[r]) / (2 * h), Jd(r, k)));
    }
    std::printf("worst relative FD errors: gradient %.2e equality %.2e inequality %.2e dense %.2e\n", worst_grad,
                worst_eq, worst_in, worst_dense);
    // Box distances come from FCL (accurate to ~1e-9 m): they bound the inequality / clearance rows.
    EXPECT_LT(worst_grad, 1e-5) << "seed " << seed;
    EXPECT_LT(worst_eq, 1e-7) << "seed " << seed;
    EXPECT_LT(worst_in, 1e-4) << "seed " << seed;
    EXPECT_LT(worst_dense, 1e-4) << "seed " << seed;
  }
}

TEST(PostureEvaluator, TorquesAreTheManikinBackwardPassWithTheContactWrenches) {
  const mm::ManikinModel& m = default_manikin();
  Fixture f;
  build_everything(m, f);
  auto compiled = mp::detail::PostureEvaluator::compile(m, f.problem);
  ASSERT_TRUE(compiled.ok());
  mp::detail::PostureEvaluator ev(m, std::move(compiled.value()));
  const Eigen::VectorXd z = random_point(ev, m, 4);
  ASSERT_TRUE(ev.evaluate(z, true));
  Eigen::VectorXd q, contact;
  ev.from_scaled(z, q, contact);
  // Rebuild the wrenches by hand: feet (force, moment at the sole), hand (point force), loads.
  std::vector<mm::ExternalWrench> w;
  w.push_back({frame(m, "right_sole"), contact.segment<3>(0), contact.segment<3>(3), Eigen::Vector3d::Zero()});
  w.push_back({frame(m, "left_sole"), contact.segment<3>(6), contact.segment<3>(9), Eigen::Vector3d::Zero()});
  const auto& s = ev.problem().supports[0];
  w.push_back({s.frame, contact[12] * s.normal + contact[13] * s.t1 + contact[14] * s.t2, Eigen::Vector3d::Zero(),
               Eigen::Vector3d::Zero()});
  mm::ManikinData d(m);
  mm::forward_kinematics(m, d, q);
  const int rh = frame(m, "right_hand_grip");
  const Eigen::Isometry3d hand =
      pose(d.frame_rotation[static_cast<std::size_t>(rh)], d.frame_position[static_cast<std::size_t>(rh)]);
  const mp::AppliedWrench extra = f.problem.loads[0].model->wrench(hand, nullptr);
  w.push_back({rh, f.problem.loads[0].constant.force + extra.force, f.problem.loads[0].constant.torque + extra.torque,
               Eigen::Vector3d::Zero()});
  ASSERT_TRUE(mm::compute_static_torques(m, d, w));
  EXPECT_LT((d.tau - ev.data.tau).cwiseAbs().maxCoeff(), 1e-9);
}

// The Gauss–Newton Hessian from the non-zero rows by a symmetric rank update equals the plain
// 2 (J_dᵀ J_d + D) — with every pair inside the influence distance and with most pairs beyond it.
TEST(PostureEvaluator, GaussNewtonHessianEqualsTheDenseProduct) {
  const mm::ManikinModel& m = default_manikin();
  for (double influence : {0.5, 0.08}) {
    Fixture f;
    build_everything(m, f);
    f.problem.clearance.influence_distance = influence;
    auto compiled = mp::detail::PostureEvaluator::compile(m, f.problem);
    ASSERT_TRUE(compiled.ok()) << compiled.error().message;
    mp::detail::PostureEvaluator ev(m, std::move(compiled.value()));
    int beyond = 0;
    for (unsigned seed : {5u, 6u}) {
      ASSERT_TRUE(ev.evaluate(random_point(ev, m, seed), true));
      for (double d : ev.pair_distance) beyond += d >= influence ? 1 : 0;
      const Eigen::MatrixXd expected =
          2.0 * (ev.dense_jacobian.transpose() * ev.dense_jacobian + Eigen::MatrixXd(ev.diagonal_hessian.asDiagonal()));
      Eigen::MatrixXd H(3, 3);  // wrong size on purpose: resized
      ev.gauss_newton_hessian(H);
      ASSERT_EQ(H.rows(), ev.variables());
      ASSERT_EQ(H.cols(), ev.variables());
      EXPECT_LT((H - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff())
          << "influence " << influence;
      EXPECT_EQ((H - H.transpose()).cwiseAbs().maxCoeff(), 0.0);
    }
    if (influence < 0.1) {
      EXPECT_GT(beyond, 10);  // rows were skipped
    }
  }
}
