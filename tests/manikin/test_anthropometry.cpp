#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "tests/manikin/manikin_test_util.hpp"

namespace marionette::manikin {
namespace {

using testing::family;
using testing::joint_id;
using testing::stdlib_description;

const char* const kFamilies[] = {"female5", "female50", "female95", "male5", "male50", "male95"};

TEST(ManikinAnthropometry, DefaultManikinHasTheRequiredStructure) {
  const ManikinModel model = family("male50");
  EXPECT_EQ(model.dof(), 53);
  EXPECT_GE(model.interior_dof(), 45);
  EXPECT_EQ(model.link_name(ManikinModel::interior_root()), "lower_lumbar");
  for (int i = 0; i < 3; ++i) EXPECT_EQ(model.joint_type(i), JointType::Prismatic);
  for (int i = 3; i < model.dof(); ++i) EXPECT_EQ(model.joint_type(i), JointType::Revolute);
  for (int i = 1; i < model.dof(); ++i) {
    EXPECT_LT(model.parent(i), i);
    // every body link descends from the lower lumbar
    if (i > ManikinModel::interior_root()) {
      EXPECT_TRUE(model.is_ancestor(ManikinModel::interior_root(), i));
    }
  }
  for (const char* joint : {"lumbar_flexion",
                            "thoracolumbar_lateral_bending",
                            "thoracic_axial_rotation",
                            "neck_flexion",
                            "head_axial_rotation",
                            "right_clavicle_elevation",
                            "left_clavicle_protraction",
                            "right_shoulder_flexion",
                            "left_shoulder_abduction",
                            "right_shoulder_rotation",
                            "right_elbow_flexion",
                            "left_forearm_pronation",
                            "right_wrist_flexion",
                            "left_wrist_radial_deviation",
                            "right_hip_flexion",
                            "left_hip_abduction",
                            "right_hip_rotation",
                            "left_knee_flexion",
                            "right_ankle_dorsiflexion",
                            "left_ankle_inversion",
                            "right_toe_flexion"})
    EXPECT_TRUE(model.joint_index(joint).ok()) << joint;
  for (const char* frame :
       {"right_hand_grip", "left_hand_grip", "right_palm", "left_palm", "right_sole", "left_sole", "eyes", "pelvis"})
    EXPECT_TRUE(model.frame_index(frame).ok()) << frame;
  for (const char* sole : {"right_sole", "left_sole", "right_palm", "left_palm"})
    EXPECT_NE(model.contact_of_frame(model.frame_index(sole).value()), nullptr) << sole;
  // One capsule per body link with extent.
  EXPECT_EQ(model.capsules().size(), 22u);  // the zero-length elbow links have none
  for (int i = kExteriorDof; i < model.dof(); ++i) {
    EXPECT_GT(model.strength_positive(i), 0.0);
    EXPECT_LT(model.lower_limit(i), model.upper_limit(i));
  }
}

TEST(ManikinAnthropometry, StandingNeutralPostureIsPlausibleForEveryFamily) {
  for (const char* name : kFamilies) {
    const ManikinModel model = family(name);
    ManikinData data(model);
    forward_kinematics(model, data, model.neutral_configuration());
    double mass = 0.0;
    for (int i = 0; i < model.dof(); ++i) mass += model.link_mass(i);
    EXPECT_NEAR(mass, model.subject().mass, 1e-12 * model.subject().mass) << name;
    const double ratio = data.com.z() / model.subject().stature;
    RecordProperty(std::string(name) + "_com_height_over_stature", testing::scientific(ratio));
    // Published standing COM height: about 0.55-0.57 of stature (e.g. Winter 2009; Croskey et al. 1922).
    if (model.subject().sex == Sex::Male) {
      EXPECT_GE(ratio, 0.55) << name;
      EXPECT_LE(ratio, 0.57) << name;
    } else {
      EXPECT_GE(ratio, 0.53) << name;
      EXPECT_LE(ratio, 0.57) << name;
    }
    EXPECT_NEAR(data.com.y(), 0.0, 1e-14) << name;
    // COM ahead of the ankles, inside the support rectangle.
    const auto sole = static_cast<std::size_t>(model.frame_index("right_sole").value());
    const ContactRectangle* rect = model.contact_of_frame(static_cast<int>(sole));
    const double com_x = data.com.x() - data.frame_position[sole].x();
    EXPECT_GT(com_x, 0.0) << name;
    EXPECT_LT(com_x, rect->x_max) << name;
    // Soles on the floor, eyes at ~0.936 stature.
    EXPECT_NEAR(data.frame_position[sole].z(), 0.0, 1e-12);
    const auto eyes = static_cast<std::size_t>(model.frame_index("eyes").value());
    EXPECT_NEAR(data.frame_position[eyes].z() / model.subject().stature, 0.936, 1e-9) << name;
  }
}

TEST(ManikinAnthropometry, LeftAndRightAreMirrorImages) {
  const ManikinModel model = family("female50");
  ManikinData data(model);
  forward_kinematics(model, data, model.neutral_configuration());
  int pairs = 0;
  for (int i = 0; i < model.dof(); ++i) {
    const std::string& name = model.link_name(i);
    if (name.rfind("right_", 0) != 0) continue;
    const Result<int> mirror = model.link_index("left_" + name.substr(6));
    ASSERT_TRUE(mirror.ok()) << mirror.error().message;
    const int j = mirror.value();
    const auto ui = static_cast<std::size_t>(i), uj = static_cast<std::size_t>(j);
    EXPECT_DOUBLE_EQ(model.link_mass(i), model.link_mass(j)) << name;
    const Eigen::Vector3d mirrored(data.link_position[uj].x(), -data.link_position[uj].y(), data.link_position[uj].z());
    EXPECT_LT((data.link_position[ui] - mirrored).norm(), 1e-15) << name;
    const Eigen::Vector3d com(data.link_com[uj].x(), -data.link_com[uj].y(), data.link_com[uj].z());
    EXPECT_LT((data.link_com[ui] - com).norm(), 1e-15) << name;
    EXPECT_DOUBLE_EQ(model.strength_positive(i), model.strength_positive(j)) << name;
    EXPECT_DOUBLE_EQ(model.lower_limit(i), model.lower_limit(j)) << name;
    ++pairs;
  }
  EXPECT_EQ(pairs, 9 + 7);  // arm and leg links of one side
}

TEST(ManikinAnthropometry, SegmentMassesFollowDeLevaForEachSex) {
  for (const auto& [name, sex_table] :
       {std::pair{"male50", &stdlib_description().male}, std::pair{"female50", &stdlib_description().female}}) {
    const ManikinModel model = family(name);
    const double m = model.subject().mass;
    double sum_fractions = 0.0;
    for (const auto& [segment, p] : sex_table->segments)
      if (segment != "head_midg" && segment != "hand_full")
        sum_fractions += p.mass_fraction * (segment.find("arm") != std::string::npos || segment == "hand" ||
                                                    segment == "thigh" || segment == "shank" || segment == "foot"
                                                ? 2.0
                                                : 1.0);
    const auto& s = sex_table->segments;
    const auto link_mass = [&](const std::string& joint) { return model.link_mass(joint_id(model, joint)); };
    EXPECT_NEAR(link_mass("right_hip_rotation"), m * s.at("thigh").mass_fraction / sum_fractions, 1e-12) << name;
    EXPECT_NEAR(link_mass("left_knee_flexion"), m * s.at("shank").mass_fraction / sum_fractions, 1e-12) << name;
    EXPECT_NEAR(link_mass("right_shoulder_rotation"), m * s.at("upper_arm").mass_fraction / sum_fractions, 1e-12);
    EXPECT_NEAR(link_mass("head_axial_rotation"), m * s.at("head").mass_fraction / sum_fractions, 1e-12) << name;
    // The middle trunk is split over upper_lumbar and lower_thorax keeping its mass and COM.
    const double upper_lumbar = link_mass("lumbar_axial_rotation");
    const double lower_thorax = link_mass("thoracolumbar_axial_rotation");
    const auto& mpt = s.at("middle_trunk");
    EXPECT_NEAR(upper_lumbar + lower_thorax, m * mpt.mass_fraction / sum_fractions, 1e-12) << name;
    ManikinData data(model);
    forward_kinematics(model, data, model.neutral_configuration());
    const int ul = joint_id(model, "lumbar_axial_rotation"), lt = joint_id(model, "thoracolumbar_axial_rotation");
    const double z_com = (upper_lumbar * data.link_com[static_cast<std::size_t>(ul)].z() +
                          lower_thorax * data.link_com[static_cast<std::size_t>(lt)].z()) /
                         (upper_lumbar + lower_thorax);
    const int ut = joint_id(model, "thoracic_flexion");  // its origin is XYPH
    const double length = mpt.length * model.subject().stature / sex_table->reference_stature;
    EXPECT_NEAR(z_com, data.link_position[static_cast<std::size_t>(ut)].z() - mpt.com_fraction * length, 1e-12);
  }
  // The tables themselves: issue's quoted male fractions and the sums of de Leva's Table 4.
  const auto& male = stdlib_description().male.segments;
  EXPECT_DOUBLE_EQ(male.at("upper_trunk").mass_fraction + male.at("middle_trunk").mass_fraction +
                       male.at("lower_trunk").mass_fraction,
                   0.4346);
  EXPECT_EQ(male.at("upper_arm").mass_fraction, 0.0271);
  EXPECT_EQ(male.at("forearm").mass_fraction, 0.0162);
  EXPECT_EQ(male.at("hand").mass_fraction, 0.0061);
  EXPECT_EQ(male.at("thigh").mass_fraction, 0.1416);
  EXPECT_EQ(male.at("shank").mass_fraction, 0.0433);
  EXPECT_EQ(male.at("foot").mass_fraction, 0.0137);
  EXPECT_EQ(male.at("head").mass_fraction, 0.0694);
}

TEST(ManikinAnthropometry, ScalingAFamilyMemberPreservesFractionsAndScalesLengths) {
  const BodyDescription& d = stdlib_description();
  for (const Sex sex : {Sex::Male, Sex::Female}) {
    const Result<ManikinModel> small = build_manikin(d, {sex, 1.50, 48.0});
    const Result<ManikinModel> large = build_manikin(d, {sex, 1.95, 118.0});
    ASSERT_TRUE(small.ok()) << small.error().message;
    ASSERT_TRUE(large.ok()) << large.error().message;
    const ManikinModel& a = small.value();
    const ManikinModel& b = large.value();
    const double s = 1.95 / 1.50;
    ManikinData da(a), db(b);
    forward_kinematics(a, da, a.neutral_configuration());
    forward_kinematics(b, db, b.neutral_configuration());
    for (int i = 0; i < a.dof(); ++i) {
      const auto ui = static_cast<std::size_t>(i);
      EXPECT_NEAR(a.link_mass(i) / a.total_mass(), b.link_mass(i) / b.total_mass(), 1e-15);
      EXPECT_LT((db.link_position[ui] - s * da.link_position[ui]).norm(), 1e-13) << a.link_name(i);
      EXPECT_LT((db.link_com[ui] - s * da.link_com[ui]).norm(), 1e-13) << a.link_name(i);
      if (i >= kExteriorDof) {
        // strength ~ mass x stature
        EXPECT_NEAR(b.strength_positive(i) / a.strength_positive(i), (118.0 * 1.95) / (48.0 * 1.50), 1e-12);
        EXPECT_NEAR(b.strength_negative(i) / a.strength_negative(i), (118.0 * 1.95) / (48.0 * 1.50), 1e-12);
        EXPECT_EQ(a.lower_limit(i), b.lower_limit(i));
        // Published SDs scale like the strengths; 0 (none published) stays 0.
        EXPECT_NEAR(b.strength_sd_positive(i), a.strength_sd_positive(i) * (118.0 * 1.95) / (48.0 * 1.50),
                    1e-12 * b.strength_positive(i));
      }
    }
    EXPECT_NEAR(db.com.z() / da.com.z(), s, 1e-12);
    for (std::size_t c = 0; c < a.capsules().size(); ++c) {
      // radius ~ sqrt(mass / stature)
      EXPECT_NEAR(b.capsules()[c].radius / a.capsules()[c].radius, std::sqrt((118.0 / 48.0) / s), 1e-12);
      EXPECT_LT((b.capsules()[c].b - s * a.capsules()[c].b).norm(), 1e-13);
    }
  }
}

TEST(ManikinAnthropometry, SexSelectsTheTableAndFamiliesMatchTheirSurvey) {
  const ManikinModel f = family("female50");
  const ManikinModel m = family("male50");
  EXPECT_EQ(f.subject().sex, Sex::Female);
  const double f_thigh = f.link_mass(joint_id(f, "right_hip_rotation")) / f.total_mass();
  const double m_thigh = m.link_mass(joint_id(m, "right_hip_rotation")) / m.total_mass();
  EXPECT_NEAR(f_thigh, 0.1478 / 0.9999, 1e-12);
  EXPECT_NEAR(m_thigh, 0.1416, 1e-12);
  // Female upper-body strength per unit mass x stature is lower than the male one (the table).
  const int elbow = joint_id(m, "right_elbow_flexion");
  EXPECT_LT(f.strength_positive(elbow) / (f.total_mass() * f.subject().stature),
            m.strength_positive(elbow) / (m.total_mass() * m.subject().stature));
  // Family statures are ordered.
  const double s[6] = {family("female5").subject().stature, f.subject().stature, family("female95").subject().stature,
                       family("male5").subject().stature,   m.subject().stature, family("male95").subject().stature};
  EXPECT_LT(s[0], s[1]);
  EXPECT_LT(s[1], s[2]);
  EXPECT_LT(s[3], s[4]);
  EXPECT_LT(s[4], s[5]);
  EXPECT_EQ(stdlib_description().default_family, "male50");
}

// The six members are the 5th, 50th and 95th percentiles of stature and of body weight of the ANSUR II
// public data (Gordon et al. 2014; the values and where they were read: docs/manikin.md §8): stature in
// mm, `weightkg` in 0.1 kg, so the file's numbers are these integers exactly.
TEST(ManikinAnthropometry, FamiliesAreTheAnsurIIPercentiles) {
  struct Percentile {
    const char* name;
    Sex sex;
    double stature_mm, weight_hg;
  };
  const Percentile kAnsur[] = {{"female5", Sex::Female, 1525, 513},  {"female50", Sex::Female, 1626, 668},
                               {"female95", Sex::Female, 1740, 871}, {"male5", Sex::Male, 1648, 644},
                               {"male50", Sex::Male, 1755, 846},     {"male95", Sex::Male, 1870, 1107}};
  ASSERT_EQ(stdlib_description().families.size(), std::size(kAnsur));
  for (const Percentile& p : kAnsur) {
    const FamilyMember* member = stdlib_description().family(p.name);
    ASSERT_NE(member, nullptr) << p.name;
    EXPECT_EQ(member->subject.sex, p.sex) << p.name;
    EXPECT_NEAR(member->subject.stature, p.stature_mm / 1000.0, 1e-12) << p.name;
    EXPECT_NEAR(member->subject.mass, p.weight_hg / 10.0, 1e-12) << p.name;
  }
}

// Foot length (the sole rectangle, heel to toe tip) and hand length (wrist to the middle fingertip, which
// places the grip and the palm) are the ANSUR II mean ratios to stature, not de Leva's: de Leva's women's
// foot and hand are 13 % and 12 % shorter than the survey's (docs/manikin.md §6.1).
TEST(ManikinAnthropometry, FootAndHandLengthsAreTheAnsurIIRatiosToStature) {
  struct Ratio {
    const char* name;
    double foot_mm, hand_mm, stature_mm;  // ANSUR II means
  };
  for (const Ratio& r : {Ratio{"female50", 246.3, 181.1, 1628.5}, Ratio{"male50", 271.2, 193.3, 1756.2}}) {
    const ManikinModel model = family(r.name);
    const double stature = model.subject().stature;
    const Variables v = anthropometric_variables(stdlib_description(), model.subject());
    EXPECT_NEAR(v.at("foot"), r.foot_mm / r.stature_mm * stature, 1e-12) << r.name;
    EXPECT_NEAR(v.at("hand_full"), r.hand_mm / r.stature_mm * stature, 1e-12) << r.name;
    for (const char* sole : {"right_sole", "left_sole"}) {
      const ContactRectangle* rect = model.contact_of_frame(model.frame_index(sole).value());
      ASSERT_NE(rect, nullptr);
      EXPECT_NEAR(rect->x_max - rect->x_min, r.foot_mm / r.stature_mm * stature, 1e-12) << r.name << " " << sole;
    }
    // The other segments keep de Leva's length x stature / reference stature.
    const SexTable& table = stdlib_description().table(model.subject().sex);
    EXPECT_NEAR(v.at("thigh"), table.segments.at("thigh").length * stature / table.reference_stature, 1e-12);
    EXPECT_NEAR(v.at("hand"), table.segments.at("hand").length * stature / table.reference_stature, 1e-12);
  }
  // The women's foot against de Leva's: the survey's is longer by about 15 % (de Leva shorter by 13 %).
  const SexTable& f = stdlib_description().female;
  EXPECT_NEAR((f.segments.at("foot").length / f.reference_stature) / (246.3 / 1628.5), 0.87, 0.01);
  EXPECT_NEAR((f.segments.at("hand_full").length / f.reference_stature) / (181.1 / 1628.5), 0.88, 0.01);
}

TEST(ManikinAnthropometry, MaleFiftiethJointStrengthsAreInThePublishedRange) {
  const ManikinModel m = family("male50");
  const auto flex = [&](const char* j) { return m.strength_positive(joint_id(m, j)); };
  const auto ext = [&](const char* j) { return m.strength_negative(joint_id(m, j)); };
  // N·m, broad literature ranges for adult men (Anderson et al. 2007; Chaffin et al. 2006).
  EXPECT_GT(ext("right_hip_flexion"), 150.0);
  EXPECT_LT(ext("right_hip_flexion"), 300.0);
  EXPECT_GT(ext("right_knee_flexion"), 150.0);  // knee extension
  EXPECT_LT(ext("right_knee_flexion"), 300.0);
  EXPECT_GT(flex("right_elbow_flexion"), 60.0);
  EXPECT_LT(flex("right_elbow_flexion"), 110.0);
  EXPECT_GT(ext("lumbar_flexion"), 150.0);  // trunk extension
  EXPECT_GT(ext("lumbar_flexion"), flex("lumbar_flexion"));
  EXPECT_GT(ext("right_ankle_dorsiflexion"), flex("right_ankle_dorsiflexion"));  // plantar > dorsi
}

}  // namespace
}  // namespace marionette::manikin
