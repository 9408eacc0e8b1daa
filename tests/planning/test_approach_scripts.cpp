// The scripts of issue 20 (tests/scripts/reach_*.task) end to end: each is run twice by
// `marionette run` in-process, and the two motion files must be byte for byte the same (seeded
// planner, single-threaded). From the motion file alone (docs/output.md) every frame's link
// capsules (the model's, placed by the frame's link poses) are measured against every box of the
// scene with the closed-form capsule–box distance: each must keep the runtime's 5 mm margin.
// The box and sill scripts must have planned an approach (the frame note says so) and the hand
// must have gone above the box's rim; the door script reaches straight and must not plan. The
// same for the other hand targets: a held clip moved and snapped into the box over its near wall,
// a palm supported on a shelf behind its lip (the palm itself bears on the shelf at the end: that
// one pair is not measured).
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "runtime/run_command.hpp"
#include "solver/manikin/manikin.hpp"
#include "solver/posture/capsule_geometry.hpp"

namespace marionette::planning {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string run_to_json(const std::string& script, const std::string& tag) {
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("marionette_reach_" + tag + "_" + std::to_string(::getpid()) + ".json");
  runtime::RunOptions o;
  o.file = std::string(MARIONETTE_TEST_SCRIPTS_DIR) + "/" + script;
  o.json_path = out.string();
  o.quiet = true;
  o.wall_time = false;
  std::ostringstream sink;
  o.out = &sink;
  o.err = &sink;
  EXPECT_EQ(runtime::run_command(o), 0) << sink.str();
  std::string text = read(out);
  std::filesystem::remove(out);
  return text;
}

Vector3d vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }
Matrix3d mat(const nlohmann::json& j) {
  Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r(i, k) = j[static_cast<std::size_t>(3 * i + k)].get<double>();  // row-major
  return r;
}

struct Measured {
  double clearance = std::numeric_limits<double>::infinity();
  std::string where;
  double highest_grip = -1.0;  // m: the right hand's capsule end, highest over the frames
  bool planned = false;
  std::size_t frames = 0;
};

Measured measure(const std::string& motion, const std::string& exempt) {
  const nlohmann::json d = nlohmann::json::parse(motion);
  Measured out;
  const std::string family = d["scene"]["manikins"][0]["model"]["name"].get<std::string>();
  auto loaded = manikin::load_manikin(MARIONETTE_MANIKIN_SOURCE_DATA_DIR, family);
  EXPECT_TRUE(loaded) << loaded.error().message;
  if (!loaded) return out;
  const manikin::ManikinModel model = std::move(loaded).value();
  const int hand = model.link_index("right_hand").value();
  for (const nlohmann::json& f : d["frames"]) {
    ++out.frames;
    for (const nlohmann::json& n : f.value("notes", nlohmann::json::array()))
      if (n.get<std::string>().find("planned approach") != std::string::npos) out.planned = true;
    const nlohmann::json& poses = f["manikins"][0]["link_poses"];
    for (const manikin::Capsule& c : model.capsules()) {
      const nlohmann::json& lp = poses[static_cast<std::size_t>(c.link)];
      const Matrix3d R = mat(lp["rotation"]);
      const Vector3d p = vec(lp["position"]);
      const posture::LinkCapsule cap{R * c.a + p, R * c.b + p, c.radius};
      if (c.link == hand) out.highest_grip = std::max({out.highest_grip, cap.a.z(), cap.b.z()});
      for (const nlohmann::json& g : d["scene"]["geometry"]) {
        if (g["kind"] != "box") continue;
        if (c.link == hand && g["name"].get<std::string>() == exempt) continue;
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.linear() = mat(g["rotation"]);
        pose.translation() = vec(g["center"]);
        const double dist = posture::capsule_box_distance(cap, pose, vec(g["size"])).distance;
        if (dist < out.clearance) {
          out.clearance = dist;
          out.where = model.link_name(c.link) + " to " + g["name"].get<std::string>() + " in frame " +
                      std::to_string(f["index"].get<int>());
        }
      }
    }
  }
  return out;
}

constexpr double kMargin = 0.005;  // m, the runtime's clearance margin (solve_once)
constexpr double kSlack = 1e-6;    // m, the posture solver's constraint tolerance and the JSON round trip

void check_script(const std::string& script, bool must_plan, double above, const std::string& exempt = "") {
  const std::string first = run_to_json(script, "a");
  const std::string second = run_to_json(script, "b");
  ASSERT_FALSE(first.empty());
  EXPECT_TRUE(first == second) << script << ": two runs gave different motion files";
  const Measured m = measure(first, exempt);
  EXPECT_GE(m.clearance, kMargin - kSlack) << script << ": " << m.where;
  EXPECT_EQ(m.planned, must_plan) << script;
  if (above > 0) {
    EXPECT_GT(m.highest_grip, above) << script;
  }
}

TEST(ApproachScripts, IntoTheBoxFemale5) { check_script("reach_into_box_female5.task", true, 1.05); }
TEST(ApproachScripts, IntoTheBoxMale95) { check_script("reach_into_box_male95.task", true, 1.05); }
TEST(ApproachScripts, UnderTheSill) { check_script("reach_under_sill.task", true, 0.0); }
TEST(ApproachScripts, ThroughTheDoorWithoutPlanning) { check_script("reach_through_door.task", false, 0.0); }
// `via` points: the way dictated, nothing planned; the moved plug passes within the guide tolerance
// (1 cm) of each of the move's via points, in order.
TEST(ApproachScripts, ViaPoints) {
  const std::string first = run_to_json("move_via.task", "a");
  const std::string second = run_to_json("move_via.task", "b");
  ASSERT_FALSE(first.empty());
  EXPECT_TRUE(first == second) << "two runs gave different motion files";
  const Measured m = measure(first, "");
  EXPECT_GE(m.clearance, kMargin - kSlack) << m.where;
  EXPECT_FALSE(m.planned);
  const nlohmann::json d = nlohmann::json::parse(first);
  std::size_t after = 0;  // the frame index from which the next via point is looked for
  for (const Vector3d& via : {Vector3d(0.30, -0.20, 1.15), Vector3d(0.05, -0.05, 1.20)}) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t at = after;
    for (std::size_t i = after; i < d["frames"].size(); ++i)
      for (const nlohmann::json& c : d["frames"][i]["clips"])
        if (c["name"] == "lead.plug") {
          const double dist = (vec(c["pose"]["position"]) - via).norm();
          if (dist < best) {
            best = dist;
            at = i;
          }
        }
    EXPECT_LE(best, 0.01 + kSlack) << via.transpose();
    after = at + 1;
  }
}

TEST(ApproachScripts, MoveIntoTheBox) { check_script("move_into_box.task", true, 1.05); }
TEST(ApproachScripts, SnapIntoTheBox) { check_script("snap_into_box.task", true, 1.05); }
TEST(ApproachScripts, SupportOverTheLip) { check_script("support_over_lip.task", true, 1.0, "shelf"); }

}  // namespace
}  // namespace marionette::planning
