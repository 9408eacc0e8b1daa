#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "tests/manikin/manikin_test_util.hpp"

namespace marionette::manikin {
namespace {

using testing::family;
using testing::stdlib_description;

std::string stdlib_text() {
  std::ifstream in(std::string(MARIONETTE_MANIKIN_SOURCE_DATA_DIR) + "/manikin.json");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Parses a copy of the stdlib file after `edit`; expects an error whose message contains every
// string of `expected`.
void expect_description_error(const std::function<void(nlohmann::json&)>& edit,
                              std::initializer_list<const char*> expected) {
  nlohmann::json j = nlohmann::json::parse(stdlib_text());
  edit(j);
  const Result<BodyDescription> d = parse_body_description(j.dump(), "edited.json");
  ASSERT_FALSE(d.ok()) << "expected an error";
  for (const char* e : expected) EXPECT_NE(d.error().message.find(e), std::string::npos) << d.error().message;
}

nlohmann::json& link_named(nlohmann::json& j, const std::string& name) {
  for (auto& l : j["links"])
    if (l["name"] == name) return l;
  throw std::runtime_error("no link " + name);
}

TEST(ManikinBadInput, AbsurdStatureOrMassIsAnErrorNamingIt) {
  const BodyDescription& d = stdlib_description();
  for (const double stature : {-1.7, 0.0, 0.3, 175.0}) {
    const Result<ManikinModel> m = build_manikin(d, {Sex::Male, stature, 80.0});
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.error().message.find("stature"), std::string::npos) << m.error().message;
  }
  for (const double mass : {-70.0, 0.0, 5.0, 900.0, std::nan("")}) {
    const Result<ManikinModel> m = build_manikin(d, {Sex::Female, 1.65, mass});
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.error().message.find("mass"), std::string::npos) << m.error().message;
  }
  const Result<ManikinModel> bmi = build_manikin(d, {Sex::Male, 2.4, 30.0});
  ASSERT_FALSE(bmi.ok());
  EXPECT_NE(bmi.error().message.find("BMI"), std::string::npos) << bmi.error().message;
}

TEST(ManikinBadInput, UnknownNamesAreErrorsWithSuggestions) {
  const ManikinModel model = family("male50");
  const Result<int> joint = model.joint_index("right_elbow_flexon");
  ASSERT_FALSE(joint.ok());
  EXPECT_NE(joint.error().message.find("unknown joint 'right_elbow_flexon'"), std::string::npos)
      << joint.error().message;
  EXPECT_NE(joint.error().message.find("did you mean 'right_elbow_flexion'"), std::string::npos)
      << joint.error().message;
  const Result<int> frame = model.frame_index("right_hand_grp");
  ASSERT_FALSE(frame.ok());
  EXPECT_NE(frame.error().message.find("unknown frame 'right_hand_grp'"), std::string::npos) << frame.error().message;
  EXPECT_NE(frame.error().message.find("'right_hand_grip'"), std::string::npos) << frame.error().message;
  const Result<int> link = model.link_index("spleen");
  ASSERT_FALSE(link.ok());
  EXPECT_EQ(link.error().message, "unknown link 'spleen'");
  const Result<ManikinModel> fam = build_family_member(stdlib_description(), "male59");
  ASSERT_FALSE(fam.ok());
  EXPECT_NE(fam.error().message.find("unknown manikin family 'male59'"), std::string::npos) << fam.error().message;
}

TEST(ManikinBadInput, MalformedOrMissingFilesAreErrors) {
  const Result<BodyDescription> missing = load_body_description("/nonexistent/manikin.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("cannot open"), std::string::npos) << missing.error().message;
  const Result<BodyDescription> broken = parse_body_description("{ \"format\": \"marionette.manikin\", ", "bad.json");
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.error().message.find("bad.json"), std::string::npos) << broken.error().message;
  EXPECT_NE(broken.error().message.find("malformed JSON"), std::string::npos) << broken.error().message;
  const Result<BodyDescription> wrong = parse_body_description("[1, 2, 3]", "array.json");
  ASSERT_FALSE(wrong.ok());
  const Result<BodyDescription> truncated = parse_body_description(stdlib_text().substr(0, 5000), "cut.json");
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.error().message.find("cut.json"), std::string::npos);
  // The directory form works, too.
  EXPECT_TRUE(load_manikin(MARIONETTE_MANIKIN_SOURCE_DATA_DIR, "female95").ok());
  EXPECT_FALSE(load_manikin("/nonexistent", "female95").ok());
}

TEST(ManikinBadInput, LimitsWithMinAboveMaxNameTheJoint) {
  expect_description_error(
      [](nlohmann::json& j) {
        auto& joint = link_named(j, "right_elbow_link")["joints"][0];
        joint["min"] = 150;
        joint["max"] = -5;
      },
      {"edited.json", "right_elbow_flexion", "min 150", "max -5"});
}

TEST(ManikinBadInput, StructuralMistakesNameTheItem) {
  expect_description_error([](nlohmann::json& j) { link_named(j, "right_shank")["parent"] = "right_thygh"; },
                           {"link 'right_shank'", "right_thygh"});
  expect_description_error([](nlohmann::json& j) { link_named(j, "right_shank")["joints"][0]["strength"][0] = "kne"; },
                           {"right_knee_flexion", "unknown strength 'kne'"});
  expect_description_error([](nlohmann::json& j) { link_named(j, "right_shank")["origin"][2] = "-thigh * tibia"; },
                           {"link 'right_shank'", "unknown variable 'tibia'"});
  expect_description_error([](nlohmann::json& j) { link_named(j, "right_shank")["origin"][2] = "-(thigh"; },
                           {"link 'right_shank'", "missing ')'"});
  expect_description_error([](nlohmann::json& j) { link_named(j, "right_shank")["mass"]["segment"] = "calf"; },
                           {"right_shank", "unknown segment 'calf'"});
  expect_description_error([](nlohmann::json& j) { link_named(j, "left_shank")["mass"]["share"] = "2"; },
                           {"left_shank", "outside [0, 1]"});
  expect_description_error([](nlohmann::json& j) { link_named(j, "head")["mass"]["share"] = "0.2"; },
                           {"mass fractions", "sum to"});
  expect_description_error(
      [](nlohmann::json& j) {
        link_named(j, "head")["joints"][0]["axis"] = {0, 0, 0};
      },
      {"head_flexion", "axis"});
  expect_description_error([](nlohmann::json& j) { link_named(j, "head")["joints"][1]["name"] = "head_flexion"; },
                           {"head_flexion", "duplicate joint"});
  expect_description_error([](nlohmann::json& j) { j["frames"][1]["link"] = "right_paw"; },
                           {"frame 'right_hand_grip'", "unknown link 'right_paw'"});
  expect_description_error(
      [](nlohmann::json& j) {
        j["frames"][1]["axes"]["x"] = {1, 1, 0};
      },
      {"frame 'right_hand_grip'", "orthonormal"});
  expect_description_error([](nlohmann::json& j) { j["families"]["members"]["male50"]["stature"] = -1.75; },
                           {"family 'male50'", "stature"});
  expect_description_error([](nlohmann::json& j) { j["families"]["members"]["male50"]["sex"] = "m"; },
                           {"family 'male50'", "sex"});
  expect_description_error([](nlohmann::json& j) { j["anthropometry"]["female"]["segments"].erase("thigh"); },
                           {"segment 'thigh'"});
  expect_description_error(
      [](nlohmann::json& j) { j["anthropometry"]["male"]["segments"]["thigh"]["length"] = "long"; },
      {"anthropometry.male.segments.thigh", "expected a number"});
  expect_description_error(
      [](nlohmann::json& j) {
        j["anthropometry"]["female"]["segments"]["foot"]["length_from_survey"]["length"] = 246.3;
      },
      {"anthropometry.female.segments.foot.length_from_survey", "0 < length < stature"});
  expect_description_error(
      [](nlohmann::json& j) { j["anthropometry"]["male"]["segments"]["foot"]["length_from_survey"].erase("stature"); },
      {"anthropometry.male.segments.foot.length_from_survey", "missing key 'stature'"});
  expect_description_error([](nlohmann::json& j) { j["strengths"]["values"]["neck_flexion"]["sd_male"] = 0.0; },
                           {"strengths.values.neck_flexion", "standard deviations must be positive"});
  expect_description_error([](nlohmann::json& j) { j.erase("links"); }, {"missing key 'links'"});
  expect_description_error([](nlohmann::json& j) { j["version"] = 7; }, {"version"});
}

TEST(ManikinBadInput, ModelCreateRejectsInconsistentSpecs) {
  const ManikinModel good = family("male50");
  const auto base_spec = [&] {
    ModelSpec spec;
    spec.name = "test";
    for (int i = 0; i < good.dof(); ++i) {
      JointSpec j;
      j.link_name = good.link_name(i);
      j.joint_name = good.joint_name(i);
      j.parent = good.parent(i);
      j.type = good.joint_type(i);
      j.axis = good.axis(i);
      j.placement_translation = good.placement_translation(i);
      j.lower = good.lower_limit(i);
      j.upper = good.upper_limit(i);
      j.neutral = good.neutral(i);
      j.strength_positive = good.strength_positive(i);
      j.strength_negative = good.strength_negative(i);
      j.mass = good.link_mass(i);
      j.com = good.link_com(i);
      spec.joints.push_back(j);
    }
    return spec;
  };
  ASSERT_TRUE(ManikinModel::create(base_spec()).ok());
  const auto expect_error = [&](const std::function<void(ModelSpec&)>& edit, const char* expected) {
    ModelSpec spec = base_spec();
    edit(spec);
    const Result<ManikinModel> m = ManikinModel::create(spec);
    ASSERT_FALSE(m.ok()) << expected;
    EXPECT_NE(m.error().message.find(expected), std::string::npos) << m.error().message;
  };
  expect_error([](ModelSpec& s) { s.joints[10].parent = 12; }, "parent < child");
  expect_error([](ModelSpec& s) { std::swap(s.joints[20].lower, s.joints[20].upper); }, "min");
  expect_error([](ModelSpec& s) { s.joints[20].axis.setZero(); }, "axis");
  expect_error([](ModelSpec& s) { s.joints[20].mass = -1.0; }, "mass");
  expect_error([](ModelSpec& s) { s.joints[20].strength_positive = 0.0; }, "strength");
  expect_error([](ModelSpec& s) { s.joints[21].joint_name = s.joints[20].joint_name; }, "duplicate joint");
  expect_error([](ModelSpec& s) { s.joints[3].axis = Eigen::Vector3d::UnitX(); }, "exterior-root");
  expect_error([](ModelSpec& s) { s.joints[1].mass = 3.0; }, "massless");
  expect_error([](ModelSpec& s) { s.joints.resize(4); }, "exterior-root");
  expect_error(
      [](ModelSpec& s) {
        s.frames.push_back({"f", 99, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()});
      },
      "frame 'f'");
  expect_error(
      [](ModelSpec& s) {
        s.capsules.push_back({7, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), -0.1});
      },
      "capsule");
}

TEST(ManikinBadInput, ExpressionEvaluatorReportsFaults) {
  const Variables v{{"a", 2.0}, {"b.c", 0.5}};
  EXPECT_DOUBLE_EQ(evaluate_expression("-(a + 1) * b.c / 2 - -1", v).value(), 0.25);
  EXPECT_DOUBLE_EQ(evaluate_expression("  1.5e-1 ", v).value(), 0.15);
  for (const char* bad : {"", "a +", "a b", "(a", "a / 0", "c", "1..2", "a $ 2"}) {
    const Result<double> r = evaluate_expression(bad, v);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_NE(r.error().message.find("expression"), std::string::npos) << r.error().message;
    }
  }
}

}  // namespace
}  // namespace marionette::manikin
