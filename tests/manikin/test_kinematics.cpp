#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/manikin/manikin_test_util.hpp"

namespace marionette::manikin {
namespace {

using testing::angular_difference;
using testing::family;
using testing::frame_id;
using testing::random_configuration;

constexpr double kStep = 1e-6;

TEST(ManikinKinematics, FrameJacobiansMatchCentralFiniteDifferences) {
  for (const char* name : {"male50", "female5"}) {
    const ManikinModel model = family(name);
    ManikinData data(model), probe(model);
    double worst_linear = 0.0, worst_angular = 0.0;
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const Eigen::VectorXd q = random_configuration(model, seed);
      forward_kinematics(model, data, q);
      compute_frame_jacobians(model, data);
      for (int k = 0; k < model.dof(); ++k) {
        Eigen::VectorXd qp = q, qm = q;
        qp[k] += kStep;
        qm[k] -= kStep;
        forward_kinematics(model, probe, qp);
        const auto pos_plus = probe.frame_position;
        const auto rot_plus = probe.frame_rotation;
        forward_kinematics(model, probe, qm);
        for (int f = 0; f < model.frame_count(); ++f) {
          const auto uf = static_cast<std::size_t>(f);
          const Eigen::Vector3d v = (pos_plus[uf] - probe.frame_position[uf]) / (2.0 * kStep);
          const Eigen::Vector3d w =
              angular_difference(probe.frame_rotation[uf], rot_plus[uf], data.frame_rotation[uf], kStep);
          worst_linear = std::max(worst_linear, (data.frame_jacobian[uf].block<3, 1>(0, k) - v).norm());
          worst_angular = std::max(worst_angular, (data.frame_jacobian[uf].block<3, 1>(3, k) - w).norm());
        }
      }
    }
    RecordProperty(std::string(name) + "_worst_linear", testing::scientific(worst_linear));
    RecordProperty(std::string(name) + "_worst_angular", testing::scientific(worst_angular));
    EXPECT_LT(worst_linear, 1e-8) << name;
    EXPECT_LT(worst_angular, 1e-8) << name;
  }
}

TEST(ManikinKinematics, SingleFrameAndPointJacobiansAgreeWithTheBatch) {
  const ManikinModel model = family("male95");
  ManikinData data(model);
  forward_kinematics(model, data, random_configuration(model, 7));
  compute_frame_jacobians(model, data);
  Matrix6Xd J(6, model.dof());
  for (int f = 0; f < model.frame_count(); ++f) {
    compute_frame_jacobian(model, data, f, J);
    EXPECT_EQ((J - data.frame_jacobian[static_cast<std::size_t>(f)]).norm(), 0.0);
    compute_point_jacobian(model, data, model.frame(f).link, data.frame_position[static_cast<std::size_t>(f)], J);
    EXPECT_EQ((J - data.frame_jacobian[static_cast<std::size_t>(f)]).norm(), 0.0);
  }
}

TEST(ManikinKinematics, ComJacobianMatchesCentralFiniteDifferences) {
  const ManikinModel model = family("male50");
  ManikinData data(model), probe(model);
  double worst = 0.0;
  for (unsigned seed = 11; seed <= 15; ++seed) {
    const Eigen::VectorXd q = random_configuration(model, seed);
    forward_kinematics(model, data, q);
    compute_com_jacobian(model, data);
    for (int k = 0; k < model.dof(); ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += kStep;
      qm[k] -= kStep;
      forward_kinematics(model, probe, qp);
      const Eigen::Vector3d plus = probe.com;
      forward_kinematics(model, probe, qm);
      worst = std::max(worst, (data.com_jacobian.col(k) - (plus - probe.com) / (2.0 * kStep)).norm());
    }
    // The COM is the mass-weighted mean of the link COMs.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i = 0; i < model.dof(); ++i) sum += model.link_mass(i) * data.link_com[static_cast<std::size_t>(i)];
    EXPECT_LT((sum / model.total_mass() - data.com).norm(), 1e-14);
  }
  RecordProperty("worst_com_jacobian_error", testing::scientific(worst));
  EXPECT_LT(worst, 1e-9);
}

TEST(ManikinKinematics, ExteriorRootIsTranslationThenYawPitchRoll) {
  const ManikinModel model = family("male50");
  ManikinData data(model);
  Eigen::VectorXd q = model.neutral_configuration();
  q.head<6>() << 0.3, -0.2, 1.1, 0.4, -0.3, 0.2;
  forward_kinematics(model, data, q);
  const int root = ManikinModel::interior_root();
  EXPECT_EQ(model.link_name(root), "lower_lumbar");
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  EXPECT_LT((data.link_rotation[root] - expected).norm(), 1e-14);
  EXPECT_LT((data.link_position[root] - Eigen::Vector3d(0.3, -0.2, 1.1)).norm(), 1e-15);
  for (int i = 0; i < root; ++i) EXPECT_EQ(model.link_mass(i), 0.0);
}

TEST(ManikinKinematics, PlaceStandingFacingPlusY) {
  const ManikinModel model = family("female50");
  ManikinData data(model);
  Eigen::VectorXd q = model.neutral_configuration();
  place_standing(model, q, Eigen::Vector3d(1.0, -0.55, 0.0), std::numbers::pi / 2);
  forward_kinematics(model, data, q);
  const auto eyes = static_cast<std::size_t>(frame_id(model, "eyes"));
  EXPECT_LT((data.frame_rotation[eyes].col(0) - Eigen::Vector3d::UnitY()).norm(), 1e-15);  // gaze along +y
  for (const char* sole : {"right_sole", "left_sole"}) {
    const auto f = static_cast<std::size_t>(frame_id(model, sole));
    EXPECT_NEAR(data.frame_position[f].z(), 0.0, 1e-12) << sole;
    EXPECT_NEAR(data.frame_position[f].y(), -0.55, 1e-12) << sole;  // feet side by side along x
  }
  // The right foot is on the manikin's right: facing +y, right is +x.
  EXPECT_GT(data.frame_position[static_cast<std::size_t>(frame_id(model, "right_sole"))].x(), 1.0);
}

TEST(ManikinKinematics, JointAxesFollowTheSignConventions) {
  const ManikinModel model = family("male50");
  ManikinData data(model);
  const Eigen::VectorXd q0 = model.neutral_configuration();
  forward_kinematics(model, data, q0);
  const auto grip = static_cast<std::size_t>(frame_id(model, "right_hand_grip"));
  const Eigen::Vector3d hand0 = data.frame_position[grip];
  // Positive flexion of shoulder and elbow brings the hand forward (+x) and up.
  for (const char* joint : {"right_shoulder_flexion", "right_elbow_flexion"}) {
    Eigen::VectorXd q = q0;
    q[testing::joint_id(model, joint)] = 0.3;
    forward_kinematics(model, data, q);
    EXPECT_GT(data.frame_position[grip].x(), hand0.x() + 0.01) << joint;
    EXPECT_GT(data.frame_position[grip].z(), hand0.z()) << joint;
  }
  // Positive abduction moves either hand away from the midline.
  for (const char* side : {"right", "left"}) {
    Eigen::VectorXd q = q0;
    q[testing::joint_id(model, std::string(side) + "_shoulder_abduction")] = 0.3;
    forward_kinematics(model, data, q);
    const auto f = static_cast<std::size_t>(frame_id(model, std::string(side) + "_hand_grip"));
    forward_kinematics(model, data, q);
    const double y = data.frame_position[f].y();
    forward_kinematics(model, data, q0);
    EXPECT_GT(std::abs(y), std::abs(data.frame_position[f].y()) + 0.01) << side;
  }
  // Positive knee flexion moves the foot backwards; positive lumbar flexion the eyes forward.
  {
    Eigen::VectorXd q = q0;
    q[testing::joint_id(model, "right_knee_flexion")] = 0.5;
    forward_kinematics(model, data, q);
    EXPECT_LT(data.frame_position[static_cast<std::size_t>(frame_id(model, "right_sole"))].x(), -0.05);
    q = q0;
    q[testing::joint_id(model, "lumbar_flexion")] = 0.3;
    forward_kinematics(model, data, q);
    EXPECT_GT(data.frame_position[static_cast<std::size_t>(frame_id(model, "eyes"))].x(), 0.2);
  }
}

}  // namespace
}  // namespace marionette::manikin
