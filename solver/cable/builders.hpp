// Convenience constructors for common cable set-ups (used by tests, benchmarks and callers).
#pragma once

#include <string>
#include <utility>

#include "solver/cable/model.hpp"

namespace marionette::cable {

/// Effective stiffnesses given directly. Shear defaults to 0.3 EA unless set afterwards.
inline EffectiveStiffness make_stiffness(double EA, double EI1, double EI2, double GJ, double linear_density) {
  return {.stretch = EA, .bend_1 = EI1, .bend_2 = EI2, .twist = GJ, .linear_density = linear_density};
}

/// A cable of one uniform segment.
inline CableSpec uniform_cable(std::string name, double length, const EffectiveStiffness& stiffness,
                               int elements = 100) {
  CableSpec c;
  c.name = std::move(name);
  c.elements = elements;
  CableSegment seg;
  seg.length = length;
  seg.stiffness = stiffness;
  c.segments.push_back(seg);
  return c;
}

/// A clip on `cable` at arc length `s` with world (or group-frame) pose.
inline ClipSpec make_clip(std::string name, int cable, double s, ClipType type, const Pose& pose, bool sliding = false,
                          int group = -1) {
  return {.name = std::move(name),
          .cable = cable,
          .arc_length = s,
          .type = type,
          .sliding = sliding,
          .group = group,
          .pose = pose};
}

}  // namespace marionette::cable
