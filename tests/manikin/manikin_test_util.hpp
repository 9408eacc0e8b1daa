// Shared helpers for the manikin tests: the stdlib description, family models, deterministic
// random configurations, finite differences.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>

#include "solver/manikin/manikin.hpp"

namespace marionette::manikin::testing {

inline const BodyDescription& stdlib_description() {
  static const BodyDescription description = [] {
    Result<BodyDescription> d = load_body_description(MARIONETTE_MANIKIN_SOURCE_DATA_DIR);
    if (!d) {
      ADD_FAILURE() << d.error().message;
      std::abort();
    }
    return std::move(d).value();
  }();
  return description;
}

inline ManikinModel family(const std::string& name) {
  Result<ManikinModel> m = build_family_member(stdlib_description(), name);
  if (!m) {
    ADD_FAILURE() << m.error().message;
    std::abort();
  }
  return std::move(m).value();
}

// Interior joints uniform within their limits, exterior root anywhere near the origin with
// |pitch| < 1 rad (away from the Euler singularity). Deterministic for a given seed.
inline Eigen::VectorXd random_configuration(const ManikinModel& model, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < 3; ++i) q[i] = -1.0 + 2.0 * unit(rng);
  for (int i = 3; i < 6; ++i) q[i] = -1.0 + 2.0 * unit(rng);
  for (int i = kExteriorDof; i < model.dof(); ++i)
    q[i] = model.lower_limit(i) + (model.upper_limit(i) - model.lower_limit(i)) * unit(rng);
  return q;
}

// Angular velocity from rotation matrices at q-h and q+h (central difference).
inline Eigen::Vector3d angular_difference(const Eigen::Matrix3d& minus, const Eigen::Matrix3d& plus,
                                          const Eigen::Matrix3d& at, double h) {
  const Eigen::Matrix3d S = (plus - minus) / (2.0 * h) * at.transpose();
  const Eigen::Matrix3d W = 0.5 * (S - S.transpose());
  return {W(2, 1), W(0, 2), W(1, 0)};
}

inline std::string scientific(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3e", v);
  return buffer;
}

inline int frame_id(const ManikinModel& model, const std::string& name) {
  Result<int> f = model.frame_index(name);
  if (!f) {
    ADD_FAILURE() << f.error().message;
    return 0;
  }
  return f.value();
}

inline int joint_id(const ManikinModel& model, const std::string& name) {
  Result<int> j = model.joint_index(name);
  if (!j) {
    ADD_FAILURE() << j.error().message;
    return 0;
  }
  return j.value();
}

}  // namespace marionette::manikin::testing
