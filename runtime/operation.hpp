// Operations: what one instruction asks the executor to do, with every argument evaluated (SI,
// directions normalised, entities as Scene references). docs/runtime.md §4.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "lang/source.hpp"
#include "runtime/value.hpp"

namespace marionette::runtime {

// Each operation has its `name` (the motion file's "kind", docs/output.md) and lists its arguments
// for the motion file in `void arguments(auto& a) const`, one chained call a member in the motion
// file's order: `a.clip(key, clip).vector(key, v).value(key, number)...` (runtime/recorder.cpp's
// Arguments; an optional member is written only when it is set).

struct GraspOp {
  static constexpr const char* name = "grasp";
  ClipRef clip;
  HandRef hand;                   // Hand::both: both hands, each at `offset` (mirrored is the executor's choice)
  Vec3 offset{};                  // m, in the clip's frame; (0, 0, 0) when not written
  std::optional<Vec3> free_axis;  // `free about`: unit axis in the clip's frame the hand may rotate about
  std::vector<Vec3> via;          // m, world: `via` points the grip passes through in order (one hand only)
  void arguments(auto& a) const {
    a.clip("clip", clip).hand("hand", hand).vector("offset", offset).vector("free_axis", free_axis).vectors("via", via);
  }
};

struct ReleaseOp {
  static constexpr const char* name = "release";
  HandRef hand;  // Hand::both releases both
  void arguments(auto& a) const { a.hand("hand", hand); }
};

struct Tolerance {
  double from = 0.0;  // m, at the start of the motion
  double to = 0.0;    // m, at its end
};

struct MoveAlongOp {
  static constexpr const char* name = "move_along";
  ClipRef clip;
  PathPtr path;
  std::optional<Tolerance> tolerance;  // absent: the executor's default
  std::optional<int> steps;            // absent: the executor's default
  void arguments(auto& a) const {
    a.clip("clip", clip).path("path", path).tolerance("tolerance", tolerance).value("steps", steps);
  }
};

// `move CLIP to TARGET`: a frame (position + orientation), a point (position only) or a fixture
// (its position, and its dir/up when declared).
struct MoveToOp {
  static constexpr const char* name = "move_to";
  ClipRef clip;
  Vec3 position{};
  std::optional<Rotation> orientation;  // absent for a point target
  std::optional<std::uint32_t> fixture;
  std::optional<Tolerance> tolerance;
  std::optional<int> steps;
  std::vector<Vec3> via;  // m, world: `via` points the clip passes through in order
  void arguments(auto& a) const {
    a.clip("clip", clip)
        .vector("position", position)
        .rotation("rotation", orientation)
        .fixture("fixture", fixture)
        .tolerance("tolerance", tolerance)
        .value("steps", steps)
        .vectors("via", via);
  }
};

struct SupportOp {
  static constexpr const char* name = "support";
  EntityRef limb;     // a hand (not both) or a foot
  EntityRef surface;  // a surface or a geometry
  std::optional<Vec3> at;
  void arguments(auto& a) const { a.limb("limb", limb).entity("surface", surface).vector("at", at); }
};

struct SnapOp {
  static constexpr const char* name = "snap";
  ClipRef clip;
  std::uint32_t fixture = 0;
  double force = 0.0;  // N
  double over = 0.01;  // m (default 10 mm)
  void arguments(auto& a) const {
    a.clip("clip", clip).fixture("fixture", fixture).value("force", force).value("over", over);
  }
};

struct LookAtOp {
  static constexpr const char* name = "look_at";
  Vec3 point{};                          // the point looked at (the clip's or fixture's current position)
  std::optional<EntityRef> target;       // when a clip or a fixture was named
  std::optional<std::uint32_t> manikin;  // absent: every manikin
  void arguments(auto& a) const { a.vector("point", point).entity("target", target); }
};

struct WaitOp {
  static constexpr const char* name = "wait";
  double duration = 0.0;  // s
  void arguments(auto& a) const { a.value("duration", duration); }
};

struct FeedbackOp {
  static constexpr const char* name = "feedback";
  bool on = true;
  void arguments(auto& a) const { a.value("on", on); }
};

struct FeetOp {
  static constexpr const char* name = "feet";
  bool sliding = false;  // applies to every manikin
  void arguments(auto& a) const { a.value("sliding", sliding); }
};

// `reset`: every effect of the instructions so far is undone — postures, feet, cable shapes, grasps,
// supports, snapped clips, gaze, feedback and feet modes return to their state before the run's
// first instruction. The clock, the frames, the script's variables and its output carry on.
struct ResetOp {
  static constexpr const char* name = "reset";
  void arguments(auto&) const {}
};

using OperationKind = std::variant<GraspOp, ReleaseOp, MoveAlongOp, MoveToOp, SupportOp, SnapOp, LookAtOp, WaitOp,
                                   FeedbackOp, FeetOp, ResetOp>;

struct Operation {
  std::size_t index = 0;  // 0, 1, 2, ... in the order the run performs them
  OperationKind kind;
  lang::SourceRange range{};  // the instruction
  std::string text;           // the instruction's source text (one line, for summaries)
  std::string task;           // the task it belongs to
};

// The operation's `name`: "grasp", "release", "move_along", "move_to", "support", "snap", "look_at", "wait",
// "feedback", "feet", "reset".
const char* operation_name(const OperationKind& kind);

}  // namespace marionette::runtime
