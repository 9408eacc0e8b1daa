// The joint-angle mapping on known postures (docs/ergonomics.md §2): joint values -> body-part
// angles, including the sign conventions and the left/right mirror.
#include <gtest/gtest.h>

#include "tests/ergonomics/ergonomics_test_util.hpp"

namespace marionette::ergonomics {
namespace {

using testing::angles_of;
using testing::male50;
using testing::Posture;

constexpr double kTol = 1e-9;

TEST(BodyAngles, NeutralStandingIsAllZero) {
  const auto& m = male50();
  const BodyAngles a = angles_of(m, m.neutral_configuration());
  EXPECT_NEAR(a.trunk_flexion, 0.0, kTol);
  EXPECT_NEAR(a.trunk_side_bend, 0.0, kTol);
  EXPECT_NEAR(a.trunk_twist, 0.0, kTol);
  EXPECT_NEAR(a.neck_flexion, 0.0, kTol);
  EXPECT_NEAR(a.neck_side_bend, 0.0, kTol);
  EXPECT_NEAR(a.neck_twist, 0.0, kTol);
  for (const ArmAngles& arm : a.arm) {
    EXPECT_NEAR(arm.upper_arm_flexion, 0.0, kTol);
    EXPECT_NEAR(arm.upper_arm_abduction, 0.0, kTol);
    EXPECT_NEAR(arm.upper_arm_angle, 0.0, kTol);
    EXPECT_NEAR(arm.lower_arm_flexion, 0.0, kTol);
    EXPECT_NEAR(arm.wrist_flexion, 0.0, kTol);
    EXPECT_NEAR(arm.twist_range_fraction, 0.0, kTol);
    EXPECT_GT(arm.wrist_lateral, 0.1);  // hanging hands beside the body, not across the midline
    EXPECT_NEAR(arm.wrist_outside_shoulder, 0.0, 1e-6);
  }
}

TEST(BodyAngles, PelvisPitchIsTrunkFlexionRelativeToVerticalAndLeavesTheArmRelativeToTheTrunk) {
  const auto& m = male50();
  Posture p(m);
  p.q[4] = 30.0 * testing::kRad;  // root pitch: the whole body tilts forward about the hips
  const BodyAngles a = angles_of(m, p.q);
  EXPECT_NEAR(a.trunk_flexion, 30.0, 1e-9);
  EXPECT_NEAR(a.trunk_twist, 0.0, 1e-9);
  EXPECT_NEAR(a.arm[1].upper_arm_flexion, 0.0, 1e-9);  // relative to the trunk, not to gravity
}

TEST(BodyAngles, LumbarFlexionTiltsTheHipToC7Line) {
  const auto& m = male50();
  // C7 rotates about the lumbar joint (OMPH), which lies above MIDH: the MIDH-C7 line tilts less
  // than the joint angle; hand calculation from the neutral heights.
  manikin::ManikinData d(m);
  manikin::forward_kinematics(m, d, m.neutral_configuration());
  const double h_joint =
      d.link_position[static_cast<std::size_t>(testing::joint(m, "lumbar_flexion"))].z() - d.link_position[5].z();
  const double h_c7 =
      d.link_position[static_cast<std::size_t>(testing::joint(m, "neck_flexion"))].z() - d.link_position[5].z();
  const double th = 30.0 * testing::kRad;
  const double expected =
      std::atan2((h_c7 - h_joint) * std::sin(th), h_joint + (h_c7 - h_joint) * std::cos(th)) / testing::kRad;
  const BodyAngles a = angles_of(m, Posture(m).set("lumbar_flexion", 30).q);
  EXPECT_NEAR(a.trunk_flexion, expected, 1e-9);
  EXPECT_GT(a.trunk_flexion, 20.0);
  EXPECT_LT(a.trunk_flexion, 30.0);
}

TEST(BodyAngles, SpineSideBendAndTwistSigns) {
  const auto& m = male50();
  Eigen::VectorXd q = m.neutral_configuration();
  q[5] = 20.0 * testing::kRad;  // root roll about +x: the body tilts to the right
  EXPECT_NEAR(angles_of(m, q).trunk_side_bend, 20.0, 1e-9);
  const BodyAngles twist =
      angles_of(m, Posture(m).set("thoracic_axial_rotation", 20).set("thoracolumbar_axial_rotation", 10).q);
  EXPECT_NEAR(twist.trunk_twist, 30.0, 1e-9);  // + to the left
  EXPECT_NEAR(twist.trunk_flexion, 0.0, 1e-9);
  const BodyAngles right = angles_of(m, Posture(m).set("lumbar_lateral_bending", 10).q);
  EXPECT_GT(right.trunk_side_bend, 0.0);  // lateral bending + is to the right
}

TEST(BodyAngles, NeckIsNeckPlusHeadRelativeToTheThorax) {
  const auto& m = male50();
  EXPECT_NEAR(angles_of(m, Posture(m).set("neck_flexion", 20).set("head_flexion", 10).q).neck_flexion, 30.0, 1e-9);
  EXPECT_NEAR(angles_of(m, Posture(m).set("neck_flexion", -30).q).neck_flexion, -30.0, 1e-9);
  EXPECT_NEAR(angles_of(m, Posture(m).set("neck_lateral_bending", 15).q).neck_side_bend, 15.0, 1e-9);
  EXPECT_NEAR(angles_of(m, Posture(m).set("neck_axial_rotation", 20).set("head_axial_rotation", 5).q).neck_twist, 25.0,
              1e-9);
  // Relative to the thorax: a flexed trunk with the head in line has a neutral neck.
  EXPECT_NEAR(angles_of(m, Posture(m).set("thoracic_flexion", 15).q).neck_flexion, 0.0, 1e-9);
}

TEST(BodyAngles, UpperArmFlexionAbductionExtensionBothSides) {
  const auto& m = male50();
  for (const char* side : {"left_", "right_"}) {
    const int s = std::string(side) == "left_" ? 0 : 1;
    const std::string pre(side);
    const BodyAngles f = angles_of(m, Posture(m).set(pre + "shoulder_flexion", 60).q);
    EXPECT_NEAR(f.arm[s].upper_arm_flexion, 60.0, 1e-9) << side;
    EXPECT_NEAR(f.arm[s].upper_arm_angle, 60.0, 1e-9) << side;
    EXPECT_NEAR(f.arm[s].upper_arm_abduction, 0.0, 1e-9) << side;
    const BodyAngles ab = angles_of(m, Posture(m).set(pre + "shoulder_abduction", 45).q);
    EXPECT_NEAR(ab.arm[s].upper_arm_abduction, 45.0, 1e-9) << side;
    EXPECT_NEAR(ab.arm[s].upper_arm_angle, 45.0, 1e-9) << side;
    EXPECT_GT(ab.arm[s].wrist_outside_shoulder, 0.2) << side;
    const BodyAngles ex = angles_of(m, Posture(m).set(pre + "shoulder_flexion", -30).q);
    EXPECT_NEAR(ex.arm[s].upper_arm_angle, -30.0, 1e-9) << side;
    const BodyAngles up = angles_of(m, Posture(m).set(pre + "shoulder_flexion", 120).q);
    EXPECT_NEAR(up.arm[s].upper_arm_angle, 120.0, 1e-9) << side;
    const BodyAngles j = angles_of(m, Posture(m)
                                          .set(pre + "elbow_flexion", 90)
                                          .set(pre + "wrist_flexion", -20)
                                          .set(pre + "wrist_radial_deviation", -15)
                                          .set(pre + "forearm_pronation", 60)
                                          .set(pre + "clavicle_elevation", 20)
                                          .q);
    EXPECT_NEAR(j.arm[s].lower_arm_flexion, 90.0, 1e-9);
    EXPECT_NEAR(j.arm[s].wrist_flexion, -20.0, 1e-9);
    EXPECT_NEAR(j.arm[s].wrist_deviation, -15.0, 1e-9);
    EXPECT_NEAR(j.arm[s].forearm_pronation, 60.0, 1e-9);
    EXPECT_NEAR(j.arm[s].twist_range_fraction, 0.75, 1e-9);  // 60 of 80 degrees
    EXPECT_NEAR(j.arm[s].shoulder_elevation, 20.0, 1e-9);
  }
}

TEST(BodyAngles, ForearmAcrossTheBodyCrossesTheMidline) {
  const auto& m = male50();
  // Right arm flexed 60°, elbow 100°, upper arm rotated internally 60°: the hand swings to the left.
  const BodyAngles a = angles_of(m, Posture(m)
                                        .set("right_shoulder_flexion", 40)
                                        .set("right_shoulder_rotation", 70)
                                        .set("right_elbow_flexion", 110)
                                        .q);
  EXPECT_LT(a.arm[1].wrist_lateral, 0.0);
}

TEST(BodyAngles, KneeFlexion) {
  const auto& m = male50();
  const BodyAngles a = angles_of(m, Posture(m).set("left_knee_flexion", 40).set("right_knee_flexion", 70).q);
  EXPECT_NEAR(a.knee_flexion[0], 40.0, 1e-9);
  EXPECT_NEAR(a.knee_flexion[1], 70.0, 1e-9);
}

}  // namespace
}  // namespace marionette::ergonomics
