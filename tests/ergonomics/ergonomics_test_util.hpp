// Shared helpers for the ergonomics tests: the stdlib manikin family members, joint lookups.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>

#include "solver/ergonomics/ergonomics.hpp"
#include "solver/manikin/manikin.hpp"

namespace marionette::ergonomics::testing {

inline constexpr double kRad = std::numbers::pi / 180.0;

inline const manikin::BodyDescription& description() {
  static const manikin::BodyDescription d = [] {
    auto r = manikin::load_body_description(MARIONETTE_MANIKIN_SOURCE_DATA_DIR);
    if (!r) {
      ADD_FAILURE() << r.error().message;
      std::abort();
    }
    return std::move(r).value();
  }();
  return d;
}

inline const manikin::ManikinModel& member(const std::string& name) {
  static std::map<std::string, manikin::ManikinModel> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    auto m = manikin::build_family_member(description(), name);
    if (!m) {
      ADD_FAILURE() << m.error().message;
      std::abort();
    }
    it = cache.emplace(name, std::move(m).value()).first;
  }
  return it->second;
}

inline const manikin::ManikinModel& male50() { return member("male50"); }

inline int joint(const manikin::ManikinModel& model, const std::string& name) {
  auto j = model.joint_index(name);
  if (!j) {
    ADD_FAILURE() << j.error().message;
    return 0;
  }
  return j.value();
}

// Neutral standing at the origin; set joints by name in degrees.
struct Posture {
  const manikin::ManikinModel& model;
  Eigen::VectorXd q;
  explicit Posture(const manikin::ManikinModel& m) : model(m), q(m.neutral_configuration()) {}
  Posture& set(const std::string& name, double degrees) {
    q[joint(model, name)] = degrees * kRad;
    return *this;
  }
};

inline BodyAngles angles_of(const manikin::ManikinModel& model, const Eigen::VectorXd& q) {
  auto map = resolve_body_map(model);
  EXPECT_TRUE(map.ok()) << (map.ok() ? "" : map.error().message);
  manikin::ManikinData data(model);
  manikin::forward_kinematics(model, data, q);
  return compute_body_angles(model, map.value(), data);
}

// A complete input for `q` with static torques from gravity and the given hand forces.
inline ErgonomicsInput input_for(const manikin::ManikinModel& model, const Eigen::VectorXd& q,
                                 const Eigen::Vector3d& left_force = Eigen::Vector3d::Zero(),
                                 const Eigen::Vector3d& right_force = Eigen::Vector3d::Zero()) {
  ErgonomicsInput in;
  in.model = &model;
  in.q = q;
  in.hand_force = {left_force, right_force};
  manikin::ManikinData data(model);
  manikin::forward_kinematics(model, data, q);
  std::vector<manikin::ExternalWrench> wrenches;
  for (const char* f : {"left_hand_grip", "right_hand_grip"}) {
    manikin::ExternalWrench w;
    w.frame = model.frame_index(f).value();
    w.force = std::string(f) == "left_hand_grip" ? left_force : right_force;
    wrenches.push_back(w);
  }
  auto st = manikin::compute_static_torques(model, data, wrenches);
  EXPECT_TRUE(st.ok());
  in.tau = data.tau;
  return in;
}

}  // namespace marionette::ergonomics::testing
