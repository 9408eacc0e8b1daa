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

struct GraspOp {
  ClipRef clip;
  HandRef hand;                   // Hand::both: both hands, each at `offset` (mirrored is the executor's choice)
  Vec3 offset{};                  // m, in the clip's frame; (0, 0, 0) when not written
  std::optional<Vec3> free_axis;  // `free about`: unit axis in the clip's frame the hand may rotate about
  std::vector<Vec3> via;          // m, world: `via` points the grip passes through in order (one hand only)
};

struct ReleaseOp {
  HandRef hand;  // Hand::both releases both
};

struct Tolerance {
  double from = 0.0;  // m, at the start of the motion
  double to = 0.0;    // m, at its end
};

struct MoveAlongOp {
  ClipRef clip;
  PathPtr path;
  std::optional<Tolerance> tolerance;  // absent: the executor's default
  std::optional<int> steps;            // absent: the executor's default
};

// `move CLIP to TARGET`: a frame (position + orientation), a point (position only) or a fixture
// (its position, and its dir/up when declared).
struct MoveToOp {
  ClipRef clip;
  Vec3 position{};
  std::optional<Rotation> orientation;  // absent for a point target
  std::optional<std::uint32_t> fixture;
  std::optional<Tolerance> tolerance;
  std::optional<int> steps;
  std::vector<Vec3> via;  // m, world: `via` points the clip passes through in order
};

struct SupportOp {
  EntityRef limb;     // a hand (not both) or a foot
  EntityRef surface;  // a surface or a geometry
  std::optional<Vec3> at;
};

struct SnapOp {
  ClipRef clip;
  std::uint32_t fixture = 0;
  double force = 0.0;  // N
  double over = 0.01;  // m (default 10 mm)
};

struct LookAtOp {
  Vec3 point{};                          // the point looked at (the clip's or fixture's current position)
  std::optional<EntityRef> target;       // when a clip or a fixture was named
  std::optional<std::uint32_t> manikin;  // absent: every manikin
};

struct WaitOp {
  double duration = 0.0;  // s
};

struct FeedbackOp {
  bool on = true;
};

struct FeetOp {
  bool sliding = false;  // applies to every manikin
};

// `reset`: every effect of the instructions so far is undone — postures, feet, cable shapes, grasps,
// supports, snapped clips, gaze, feedback and feet modes return to their state before the run's
// first instruction. The clock, the frames, the script's variables and its output carry on.
struct ResetOp {};

using OperationKind = std::variant<GraspOp, ReleaseOp, MoveAlongOp, MoveToOp, SupportOp, SnapOp, LookAtOp, WaitOp,
                                   FeedbackOp, FeetOp, ResetOp>;

struct Operation {
  std::size_t index = 0;  // 0, 1, 2, ... in the order the run performs them
  OperationKind kind;
  lang::SourceRange range{};  // the instruction
  std::string text;           // the instruction's source text (one line, for summaries)
  std::string task;           // the task it belongs to
};

// "grasp", "release", "move_along", "move_to", "support", "snap", "look_at", "wait", "feedback", "feet",
// "reset".
const char* operation_name(const OperationKind& kind);

}  // namespace marionette::runtime
