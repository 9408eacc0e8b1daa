// Shared helpers for the posture tests: the default manikin, a standing problem, targets.
#pragma once

#include <cstdlib>

#include <gtest/gtest.h>

#include "solver/manikin/manikin.hpp"
#include "solver/posture/posture_solver.hpp"

namespace marionette::posture::testing {

inline const manikin::ManikinModel& default_manikin() {
  static const manikin::ManikinModel model = [] {
    auto m = manikin::load_manikin(MARIONETTE_MANIKIN_SOURCE_DATA_DIR, "male50");
    if (!m) {
      ADD_FAILURE() << m.error().message;
      std::abort();
    }
    return std::move(m).value();
  }();
  return model;
}

inline int frame(const manikin::ManikinModel& m, const std::string& name) { return m.frame_index(name).value(); }

// Poses of every frame in the neutral standing posture (feet at y = ±hip, facing +x).
inline manikin::ManikinData neutral_data(const manikin::ManikinModel& m) {
  manikin::ManikinData d(m);
  manikin::forward_kinematics(m, d, m.neutral_configuration());
  return d;
}

inline Eigen::Isometry3d pose(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = r;
  p.translation() = t;
  return p;
}

// Both feet fixed where they stand in the neutral posture, balance on.
inline PostureProblem standing_problem(const manikin::ManikinModel& m) {
  const manikin::ManikinData d = neutral_data(m);
  PostureProblem p;
  for (const char* side : {"right", "left"}) {
    FootContact f;
    f.label = std::string(side) + " foot";
    f.frame = std::string(side) + "_sole";
    const Eigen::Vector3d s = d.frame_position[static_cast<std::size_t>(frame(m, f.frame))];
    f.x = s.x();
    f.y = s.y();
    p.feet.push_back(f);
  }
  return p;
}

// Hand grips in front of the body at `forward` m ahead and `height` m high, palms as in neutral
// rotated so that the grip axis points forward-ish; rotation fixed (full pose target).
inline void add_hand_targets(const manikin::ManikinModel& m, PostureProblem& p, double forward, double height,
                             double half_width, RotationFreedom freedom = RotationFreedom::none) {
  const manikin::ManikinData d = neutral_data(m);
  // Forearms horizontal forward: rotate the neutral grip frames by -90 deg about the lateral axis.
  const Eigen::Matrix3d pitch = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (const char* side : {"right", "left"}) {
    const std::string name = std::string(side) + "_hand_grip";
    const double y = std::string(side) == "right" ? -half_width : half_width;
    const Eigen::Matrix3d r = pitch * d.frame_rotation[static_cast<std::size_t>(frame(m, name))];
    p.frame_targets.push_back({std::string(side) + " hand", name, pose(r, {forward, y, height}), freedom});
  }
}

inline const FrameTarget& target(const PostureProblem& p, const std::string& label) {
  for (const auto& t : p.frame_targets)
    if (t.label == label) return t;
  std::abort();
}

}  // namespace marionette::posture::testing
