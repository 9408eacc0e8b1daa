// Internal to the REPL (runtime/repl.cpp): what `show` prints of the last frame, and the names
// it resolves. repl.cpp parses the command and reports the errors.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "runtime/frame.hpp"
#include "runtime/state.hpp"
#include "solver/common/result.hpp"

namespace marionette::runtime::show {

// The clip NAME (or CABLE.NAME) of the scene; the error says what is wrong without "show clip: ".
Result<ClipRef> find_clip(const Scene& scene, const std::string& name);
// The cable NAME of the scene.
Result<std::uint32_t> find_cable(const Scene& scene, const std::string& name);

// `show WHAT` of frame f: pose, torques, loads (all: every joint, not the highest ten), forces,
// contacts, comfort, clip (the resolved `clip`), cable (the resolved `cable`).
void frame(std::ostream& out, const RunState& st, const Frame& f, const std::string& what, bool all,
           const std::optional<ClipRef>& clip, const std::optional<std::uint32_t>& cable);

}  // namespace marionette::runtime::show
