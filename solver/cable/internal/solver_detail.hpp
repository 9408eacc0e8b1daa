// Internal helpers of the CableSolver sources: names in messages, handle lookup.
#pragma once

#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include "solver/cable/internal/solver_impl.hpp"

namespace marionette::cable::solver_detail {

inline std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

inline std::string clip_name(const NetworkSpec& s, int c) {
  return s.clips[c].name.empty() ? "clip #" + std::to_string(c) : "clip '" + s.clips[c].name + "'";
}
inline std::string cable_name(const NetworkSpec& s, int k) {
  return s.cables[k].name.empty() ? "cable #" + std::to_string(k) : "cable '" + s.cables[k].name + "'";
}
inline std::string group_name(const NetworkSpec& s, int g) {
  return s.groups[g].name.empty() ? "clip group #" + std::to_string(g) : "clip group '" + s.groups[g].name + "'";
}

inline std::optional<Error> handle_error(const NetworkSpec& spec, Handle h) {
  if (h.kind == Handle::Kind::Clip) {
    if (h.index < 0 || h.index >= static_cast<int>(spec.clips.size()))
      return Error{"clip index " + std::to_string(h.index) + " does not exist"};
    if (spec.clips[h.index].group >= 0)
      return Error{clip_name(spec, h.index) + " belongs to a group and is not a handle by itself"};
    return std::nullopt;
  }
  if (h.index < 0 || h.index >= static_cast<int>(spec.groups.size()))
    return Error{"clip group index " + std::to_string(h.index) + " does not exist"};
  if (spec.groups[h.index].free) return Error{group_name(spec, h.index) + " is free, not a prescribed handle"};
  return std::nullopt;
}

inline Result<int> handle_body(const CableSolver::Impl& im, Handle h) {
  if (auto e = handle_error(im.model.spec(), h)) return *e;
  return h.kind == Handle::Kind::Clip ? im.clip_standalone_body[h.index] : im.group_body[h.index];
}

/// Part of a valid handle of a network solved in parts, and the handle within that part.
inline std::pair<int, Handle> part_handle(const CableSolver::Impl& im, Handle h) {
  if (h.kind == Handle::Kind::Clip) return {im.clip_part[h.index], Handle::clip(im.clip_local[h.index])};
  return {im.group_part[h.index], Handle::group(im.group_local[h.index])};
}

}  // namespace marionette::cable::solver_detail
