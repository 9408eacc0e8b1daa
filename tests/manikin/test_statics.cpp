#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "solver/standard_gravity.hpp"
#include "tests/manikin/manikin_test_util.hpp"

namespace marionette::manikin {
namespace {

using testing::family;
using testing::frame_id;
using testing::joint_id;
using testing::random_configuration;

// A representative load case: a cable clip in the right hand (force and couple), a snap push
// with the left palm, contact wrenches under both soles.
std::vector<ExternalWrench> load_case(const ManikinModel& model) {
  std::vector<ExternalWrench> w;
  w.push_back({frame_id(model, "right_hand_grip"), {35.0, -20.0, 60.0}, {2.0, -1.5, 0.8}, {0.0, 0.0, 0.01}});
  w.push_back({frame_id(model, "left_palm"), {-10.0, 50.0, -15.0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  w.push_back({frame_id(model, "right_sole"), {5.0, 3.0, 420.0}, {1.0, 12.0, -0.5}, {0.05, 0.01, 0.0}});
  w.push_back({frame_id(model, "left_sole"), {-4.0, 1.0, 380.0}, {-2.0, 9.0, 0.3}, {0.02, -0.01, 0.0}});
  return w;
}

TEST(ManikinStatics, BackwardPassEqualsSumOfJacobianTransposeWrenches) {
  const ManikinModel model = family("male50");
  ManikinData data(model);
  const auto wrenches = load_case(model);
  Matrix6Xd J(6, model.dof());
  double worst = 0.0;
  for (unsigned seed = 21; seed <= 25; ++seed) {
    forward_kinematics(model, data, random_configuration(model, seed));
    ASSERT_TRUE(compute_static_torques(model, data, wrenches).ok());
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(model.dof());
    for (int l = 0; l < model.dof(); ++l) {
      if (model.link_mass(l) == 0.0) continue;
      compute_point_jacobian(model, data, l, data.link_com[static_cast<std::size_t>(l)], J);
      expected -= J.topRows<3>().transpose() * (model.link_mass(l) * kStandardGravity);
    }
    for (const auto& w : wrenches) {
      compute_wrench_jacobian(model, data, w, J);
      Eigen::Matrix<double, 6, 1> wrench;
      wrench << w.force, w.torque;
      expected -= J.transpose() * wrench;
    }
    worst = std::max(worst, (data.tau - expected).cwiseAbs().maxCoeff() / (1.0 + expected.cwiseAbs().maxCoeff()));
  }
  RecordProperty("worst_relative_backward_pass_vs_jacobian_error", testing::scientific(worst));
  EXPECT_LT(worst, 1e-12);
}

TEST(ManikinStatics, ExteriorGeneralisedForcesAreTheNetExternalWrench) {
  const ManikinModel model = family("female95");
  ManikinData data(model);
  const auto wrenches = load_case(model);
  for (unsigned seed = 31; seed <= 34; ++seed) {
    forward_kinematics(model, data, random_configuration(model, seed));
    ASSERT_TRUE(compute_static_torques(model, data, wrenches).ok());
    // Eq. (4.3) evaluated directly.
    const double m = model.total_mass();
    Eigen::Vector3d force = m * kStandardGravity;
    Eigen::Vector3d moment = data.com.cross(m * kStandardGravity);
    for (const auto& w : wrenches) {
      const Eigen::Vector3d p = wrench_application_point(model, data, w);
      force += w.force;
      moment += p.cross(w.force) + w.torque;
    }
    const Wrench residual = balance_residual(data);
    EXPECT_LT((residual.force - force).norm(), 1e-10 * force.norm());
    EXPECT_LT((residual.moment - moment).norm(), 1e-10 * (1.0 + moment.norm()));
    // The six exterior entries: prismatic = -axis . F, revolute = -axis . (moment about the joint).
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(data.tau[k], -force[k], 1e-10 * force.norm());
    for (int k = 3; k < 6; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const double expected = -data.joint_axis[uk].dot(moment - data.link_position[uk].cross(force));
      EXPECT_NEAR(data.tau[k], expected, 1e-9 * (1.0 + moment.norm() + force.norm()));
    }
  }
}

TEST(ManikinStatics, BalancedPostureHasZeroExteriorTorques) {
  const ManikinModel model = family("male50");
  ManikinData data(model);
  forward_kinematics(model, data, random_configuration(model, 41));
  std::vector<ExternalWrench> wrenches = load_case(model);
  wrenches.pop_back();  // the left sole wrench is solved for
  ASSERT_TRUE(compute_static_torques(model, data, wrenches).ok());
  const Wrench unbalanced = balance_residual(data);
  ASSERT_GT(unbalanced.force.norm(), 100.0);
  ExternalWrench contact;
  contact.frame = frame_id(model, "left_sole");
  const Eigen::Vector3d p = wrench_application_point(model, data, contact);
  contact.force = -unbalanced.force;
  contact.torque = -unbalanced.moment + p.cross(unbalanced.force);
  wrenches.push_back(contact);
  ASSERT_TRUE(compute_static_torques(model, data, wrenches).ok());
  const Wrench balanced = balance_residual(data);
  EXPECT_LT(balanced.force.norm(), 1e-10);
  EXPECT_LT(balanced.moment.norm(), 1e-9);
  EXPECT_LT(data.tau.head<6>().cwiseAbs().maxCoeff(), 1e-9);
  // ... while the interior joints still carry load.
  EXPECT_GT(data.tau.tail(model.interior_dof()).cwiseAbs().maxCoeff(), 10.0);
}

TEST(ManikinStatics, TorqueDerivativesMatchCentralFiniteDifferences) {
  const ManikinModel model = family("male50");
  ManikinData data(model), probe(model);
  const auto wrenches = load_case(model);
  constexpr double h = 1e-6;
  double worst_tau = 0.0, worst_balance = 0.0;
  for (unsigned seed = 51; seed <= 54; ++seed) {
    const Eigen::VectorXd q = random_configuration(model, seed);
    forward_kinematics(model, data, q);
    ASSERT_TRUE(compute_static_torques_and_derivatives(model, data, wrenches).ok());
    const double scale = 1.0 + data.dtau_dq.cwiseAbs().maxCoeff();
    for (int k = 0; k < model.dof(); ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += h;
      qm[k] -= h;
      forward_kinematics(model, probe, qp);
      ASSERT_TRUE(compute_static_torques(model, probe, wrenches).ok());
      const Eigen::VectorXd tau_plus = probe.tau;
      const Eigen::Vector3d moment_plus = probe.net_moment, force_plus = probe.net_force;
      forward_kinematics(model, probe, qm);
      ASSERT_TRUE(compute_static_torques(model, probe, wrenches).ok());
      const Eigen::VectorXd fd = (tau_plus - probe.tau) / (2 * h);
      worst_tau = std::max(worst_tau, (data.dtau_dq.col(k) - fd).cwiseAbs().maxCoeff() / scale);
      Eigen::Matrix<double, 6, 1> fd_balance;
      fd_balance << (force_plus - probe.net_force) / (2 * h), (moment_plus - probe.net_moment) / (2 * h);
      worst_balance = std::max(worst_balance, (data.dbalance_dq.col(k) - fd_balance).cwiseAbs().maxCoeff() / scale);
    }
  }
  RecordProperty("worst_relative_dtau_dq_error", testing::scientific(worst_tau));
  RecordProperty("worst_relative_dbalance_dq_error", testing::scientific(worst_balance));
  EXPECT_LT(worst_tau, 1e-7);
  EXPECT_LT(worst_balance, 1e-7);
}

TEST(ManikinStatics, JointLoadCostGradientMatchesFiniteDifferences) {
  const ManikinModel model = family("female50");
  ManikinData data(model), probe(model);
  const auto wrenches = load_case(model);
  const Eigen::VectorXd q = random_configuration(model, 57);
  forward_kinematics(model, data, q);
  ASSERT_TRUE(compute_static_torques_and_derivatives(model, data, wrenches).ok());
  Eigen::VectorXd gradient(model.dof());
  const double cost = joint_load_cost(model, data, gradient);
  EXPECT_DOUBLE_EQ(cost, joint_load_cost(model, data));
  double expected = 0.0;
  for (int i = kExteriorDof; i < model.dof(); ++i)
    expected += std::pow(data.tau[i] / model.strength(i, data.tau[i]), 2);
  EXPECT_NEAR(cost, expected, 1e-12 * expected);
  constexpr double h = 1e-6;
  double worst = 0.0;
  for (int k = 0; k < model.dof(); ++k) {
    Eigen::VectorXd qp = q, qm = q;
    qp[k] += h;
    qm[k] -= h;
    forward_kinematics(model, probe, qp);
    ASSERT_TRUE(compute_static_torques(model, probe, wrenches).ok());
    const double plus = joint_load_cost(model, probe);
    forward_kinematics(model, probe, qm);
    ASSERT_TRUE(compute_static_torques(model, probe, wrenches).ok());
    worst = std::max(worst, std::abs(gradient[k] - (plus - joint_load_cost(model, probe)) / (2 * h)));
  }
  EXPECT_LT(worst, 1e-6 * (1.0 + gradient.cwiseAbs().maxCoeff()));
}

TEST(ManikinStatics, ExteriorTorquesDetermineTheBalanceResidual) {
  // tau[0..5] = -E [F; M_O] with E = [I 0; -z_k^T [o_k]x ... z_k^T]; E is invertible away from
  // pitch = +-90 deg, so tau[0..5] = 0 <=> residual = 0.
  const ManikinModel model = family("male50");
  ManikinData data(model);
  for (unsigned seed = 42; seed <= 46; ++seed) {
    forward_kinematics(model, data, random_configuration(model, seed));
    ASSERT_TRUE(compute_static_torques(model, data, load_case(model)).ok());
    Eigen::Matrix<double, 6, 6> E = Eigen::Matrix<double, 6, 6>::Zero();
    E.topLeftCorner<3, 3>().setIdentity();
    for (int k = 3; k < 6; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const Eigen::Vector3d& z = data.joint_axis[uk];
      const Eigen::Vector3d& o = data.link_position[uk];
      // z . (M - o x F) = z . M + (o x z) . F
      E.block<1, 3>(k, 0) = o.cross(z).transpose();
      E.block<1, 3>(k, 3) = z.transpose();
    }
    Eigen::Matrix<double, 6, 1> residual;
    residual << data.net_force, data.net_moment;
    EXPECT_LT((-E * residual - data.tau.head<6>()).norm(), 1e-9 * (1.0 + residual.norm()));
    const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(E);
    EXPECT_GT(svd.singularValues()(5), 0.3);  // |pitch| < 1 rad: cos(pitch) > 0.54
    const Eigen::Matrix<double, 6, 1> recovered = E.fullPivLu().solve(-data.tau.head<6>());
    EXPECT_LT((recovered - residual).norm(), 1e-9 * (1.0 + residual.norm()));
  }
}

TEST(ManikinStatics, TorqueHessianIsSymmetricForConservativeLoads) {
  // Gravity and world-fixed point forces derive from a potential: d tau / d q = Hessian, symmetric.
  const ManikinModel model = family("female50");
  ManikinData data(model);
  forward_kinematics(model, data, random_configuration(model, 61));
  std::vector<ExternalWrench> forces = load_case(model);
  for (auto& w : forces) w.torque.setZero();
  ASSERT_TRUE(compute_static_torques_and_derivatives(model, data, forces).ok());
  const double asymmetry = (data.dtau_dq - data.dtau_dq.transpose()).cwiseAbs().maxCoeff();
  EXPECT_LT(asymmetry, 1e-11 * data.dtau_dq.cwiseAbs().maxCoeff());
}

TEST(ManikinStatics, TorquesAreLinearInTheWrenchesWithMinusJacobianTranspose) {
  const ManikinModel model = family("male5");
  ManikinData data(model);
  forward_kinematics(model, data, random_configuration(model, 71));
  std::vector<ExternalWrench> wrenches = load_case(model);
  ASSERT_TRUE(compute_static_torques(model, data, wrenches).ok());
  const Eigen::VectorXd tau0 = data.tau;
  Matrix6Xd J(6, model.dof());
  compute_wrench_jacobian(model, data, wrenches[0], J);
  Eigen::Matrix<double, 6, 1> delta;
  delta << 1.5, -2.0, 0.7, 0.3, 0.2, -0.4;
  wrenches[0].force += delta.head<3>();
  wrenches[0].torque += delta.tail<3>();
  ASSERT_TRUE(compute_static_torques(model, data, wrenches).ok());
  EXPECT_LT(((data.tau - tau0) - (-J.transpose() * delta)).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(ManikinStatics, ElbowHoldingALoadMatchesTheLeverArmFormula) {
  const ManikinModel model = family("male50");
  ManikinData data(model);
  Eigen::VectorXd q = model.neutral_configuration();
  const int elbow = joint_id(model, "right_elbow_flexion");
  q[elbow] = std::numbers::pi / 2;  // forearm horizontal, pointing forward
  forward_kinematics(model, data, q);
  const double load_mass = 10.0;
  const ExternalWrench weight{frame_id(model, "right_hand_grip"),
                              {0.0, 0.0, -marionette::kStandardGravityMagnitude * load_mass},
                              Eigen::Vector3d::Zero(),
                              Eigen::Vector3d::Zero()};
  ASSERT_TRUE(compute_static_torques(model, data, std::span(&weight, 1)).ok());
  const Variables v = anthropometric_variables(testing::stdlib_description(), model.subject());
  const double forearm = v.at("forearm");
  const double m_forearm = model.link_mass(joint_id(model, "right_forearm_pronation"));
  const double m_hand = model.link_mass(joint_id(model, "right_wrist_radial_deviation"));
  const double expected = marionette::kStandardGravityMagnitude *
                          (m_forearm * v.at("forearm.com") + m_hand * (forearm + v.at("hand.com")) +
                           load_mass * (forearm + v.at("grip_distal_fraction") * v.at("hand_full")));
  EXPECT_NEAR(data.tau[elbow], expected, 1e-9 * expected);  // positive: the flexors hold it
  EXPECT_GT(expected, 30.0);
  EXPECT_GT(model.load(elbow, data.tau[elbow]), 0.3);
  EXPECT_DOUBLE_EQ(model.load(elbow, data.tau[elbow]), data.tau[elbow] / model.strength_positive(elbow));
  EXPECT_DOUBLE_EQ(model.load(elbow, -20.0), -20.0 / model.strength_negative(elbow));
  EXPECT_EQ(model.load(0, 500.0), 0.0);  // exterior root: not a muscle
}

TEST(ManikinStatics, MirroredPostureGivesMirroredTorques) {
  const ManikinModel model = family("male50");
  ManikinData right(model), left(model);
  Eigen::VectorXd qr = model.neutral_configuration(), ql = qr;
  const std::vector<std::pair<std::string, double>> pose = {
      {"shoulder_flexion", 0.8},   {"shoulder_abduction", 0.3}, {"shoulder_rotation", 0.2}, {"elbow_flexion", 1.1},
      {"forearm_pronation", 0.4},  {"wrist_flexion", 0.2},      {"hip_flexion", 0.3},       {"knee_flexion", 0.5},
      {"ankle_dorsiflexion", 0.1}, {"ankle_inversion", 0.05}};
  for (const auto& [joint, value] : pose) {
    qr[joint_id(model, "right_" + joint)] = value;
    ql[joint_id(model, "left_" + joint)] = value;
  }
  forward_kinematics(model, right, qr);
  forward_kinematics(model, left, ql);
  ASSERT_TRUE(compute_static_torques(model, right, {}).ok());
  ASSERT_TRUE(compute_static_torques(model, left, {}).ok());
  for (const auto& [joint, value] : pose) {
    const double tr = right.tau[joint_id(model, "right_" + joint)];
    const double tl = left.tau[joint_id(model, "left_" + joint)];
    EXPECT_NEAR(tr, tl, 1e-10 * (1.0 + std::abs(tr))) << joint;
  }
  const auto grip_r = static_cast<std::size_t>(frame_id(model, "right_hand_grip"));
  const auto grip_l = static_cast<std::size_t>(frame_id(model, "left_hand_grip"));
  EXPECT_NEAR(right.frame_position[grip_r].y(), -left.frame_position[grip_l].y(), 1e-14);
  EXPECT_NEAR(right.frame_position[grip_r].x(), left.frame_position[grip_l].x(), 1e-14);
}

TEST(ManikinStatics, ResultsAreBitwiseDeterministic) {
  const ManikinModel model = family("male50");
  ManikinData a(model), b(model);
  const auto wrenches = load_case(model);
  const Eigen::VectorXd q = random_configuration(model, 81);
  for (ManikinData* d : {&a, &b}) {
    forward_kinematics(model, *d, q);
    compute_frame_jacobians(model, *d);
    compute_com_jacobian(model, *d);
    ASSERT_TRUE(compute_static_torques_and_derivatives(model, *d, wrenches).ok());
  }
  EXPECT_EQ(std::memcmp(a.tau.data(), b.tau.data(), sizeof(double) * static_cast<std::size_t>(a.tau.size())), 0);
  EXPECT_EQ(
      std::memcmp(a.dtau_dq.data(), b.dtau_dq.data(), sizeof(double) * static_cast<std::size_t>(a.dtau_dq.size())), 0);
  EXPECT_EQ(std::memcmp(a.com_jacobian.data(), b.com_jacobian.data(),
                        sizeof(double) * static_cast<std::size_t>(a.com_jacobian.size())),
            0);
}

TEST(ManikinStatics, WrenchOnAnUnknownFrameIndexIsAnErrorNotACrash) {
  const ManikinModel model = family("male50");
  ManikinData data(model);
  forward_kinematics(model, data, model.neutral_configuration());
  const ExternalWrench bad{model.frame_count(), {0, 0, 1}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  const Status s = compute_static_torques(model, data, std::span(&bad, 1));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("frame index"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace marionette::manikin
