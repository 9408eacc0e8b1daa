// One frame of the cable <-> manikin coupling (docs/coupling.md): the fixed point
//
//   clip poses P  --cable solve-->  clip wrenches W(P), stiffness K(P)
//   posture solve with the cable modelled as  -(W + K·ΔP)  on the holding hands  -->  new P
//
// repeated until the clip poses and the wrenches of two successive iterations agree.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "solver/cable/solver.hpp"
#include "solver/common/result.hpp"
#include "solver/posture/posture_problem.hpp"
#include "solver/posture/posture_result.hpp"
#include "solver/posture/posture_solver.hpp"

namespace marionette::coupling {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// A clip (or prescribed clip group) held by a hand frame of the manikin.
struct HeldClip {
  cable::Handle handle;
  std::string hand_frame;                                          // e.g. "right_hand_grip"
  Eigen::Isometry3d hand_to_clip = Eigen::Isometry3d::Identity();  // clip pose in the hand frame
  double share = 1.0;  // fraction of the clip's wrench this hand carries (two hands on one clip: 0.5 each)
  bool loaded = true;  // false: the clip is also fixed elsewhere (snapped), the hand feels nothing
  std::string source;  // the clip's name, for the record (posture::ExternalLoad::source)
};

struct CouplingSettings {
  int max_iterations = 30;
  double position_tolerance = 1e-6;         // m, change of every held clip position between iterations
  double angle_tolerance = 1e-6;            // rad
  double relative_wrench_tolerance = 1e-6;  // |ΔW| <= tol (|W| + floor)
  // The cable's loads on a body it lies on: the change between the cable solve and the loads the
  // posture balanced, relative (floors as for the wrenches; docs/coupling.md, "Body contact").
  double relative_body_load_tolerance = 1e-6;
  double force_floor = 1e-3;    // N
  double torque_floor = 1e-4;   // N m
  bool feedback = true;         // false: the cable is solved and reported but not felt
  bool exact_stiffness = true;  // false: K = 0 (wrench frozen per iteration) — for comparison
  // Hands all prescribed at the solved clip poses: confirm the fixed point from K·Δ (step 0 of
  // solve_scene) rather than by another cable solve. false: always solve again (for comparison).
  bool skip_confirming_solve = true;
  // After max_iterations, a fixed point within these looser tolerances is accepted (and reported
  // as not tight); 0 = off. For hands free within a path tolerance the posture's optimum is flat,
  // and the optimiser's own accuracy limits the fixed point to about 1e-5 m.
  double acceptable_position = 0.0;  // m (angles in rad alike)
  double acceptable_wrench = 0.0;    // relative
};

// The cable wrench on a hand, linearised about a reference clip pose; applied at the hand frame
// origin (force, couple), with its exact derivative with respect to the hand frame's world twist.
class HeldClipWrench final : public posture::ExternalWrenchProvider {
 public:
  // `clip_on_cable`: (force, torque about the clip point) the clip exerts on the cable at
  // `reference`; `stiffness`: its derivative d(clip_on_cable)/d(clip pose). The hand receives
  // -share·(W + K·Δ).
  HeldClipWrench(const Eigen::Isometry3d& reference, const Vector6d& clip_on_cable, const Matrix6d& stiffness,
                 const Eigen::Isometry3d& hand_to_clip, double share);
  posture::AppliedWrench wrench(const Eigen::Isometry3d& frame_pose, posture::Matrix6d* jacobian) const override;

 private:
  Eigen::Isometry3d reference_;
  Vector6d w0_;
  Matrix6d k_;
  Eigen::Isometry3d hand_to_clip_;
  double share_;
};

struct HeldClipResult {
  HeldClip held;
  Eigen::Isometry3d clip_pose = Eigen::Isometry3d::Identity();  // from the final posture
  cable::ClipWrench on_cable;      // what the clip exerts on the cable (cable solve at clip_pose)
  posture::AppliedWrench on_hand;  // what the posture solve applied to the hand (at the hand origin)
};

struct CoupledFrameResult {
  bool converged = false;
  std::string message;         // why not, with the numbers
  int iterations = 0;          // posture solves
  int cable_iterations = 0;    // Newton iterations summed over all cable solves
  int posture_iterations = 0;  // optimiser iterations summed
  double pose_change = 0.0;    // last iteration, max over held clips (m; rad folded in)
  double wrench_change = 0.0;  // last iteration, max relative
  std::vector<double> pose_change_history;
  posture::PostureResult posture;
  cable::SolveReport cable;
  std::vector<HeldClipResult> held;
};

// CPU time of the process so far, s (CLOCK_PROCESS_CPUTIME_ID): computation time that the other
// processes of a shared machine do not inflate. Not deterministic.
double process_cpu_seconds();

// Clip pose <-> cable::Pose.
Eigen::Isometry3d to_isometry(const cable::Pose& pose);
cable::Pose to_cable_pose(const Eigen::Isometry3d& pose);

// A call that changes the cable solver's state. The solver cannot be copied, so a snapshot of a
// run keeps the calls since the solver was created: replaying them on a fresh solver built from
// the same model rebuilds the state bit for bit (every call is deterministic).
struct CableCall {
  enum class Kind { set_pose, solve, stiffness, set_holding, commit_friction, set_shape };
  Kind kind = Kind::solve;
  cable::Handle handle;  // set_pose; set_holding: the group
  cable::Pose pose;
  std::vector<cable::Handle> handles;  // stiffness
  bool free = false;                   // set_holding: the group free
  int clip = -1;                       // set_holding: its clip, of type clip_type
  cable::ClipType clip_type = cable::ClipType::Fixed;
  int shape = -1;              // set_shape: the contact shape moved (a body part), to `geometry`
  geometry::Shape geometry{};  // set_shape
};
using CableLog = std::vector<CableCall>;

// The logged calls, on `cable` (fresh, or in the state the log started from).
void replay(cable::CableSolver& cable, const CableLog& log);

// A capsule of the manikin's collision model among the cable's contact shapes (docs/coupling.md,
// "Body contact"): posed from the posture before every cable solve, and the cable's contact
// forces on it applied to its link in the next posture solve.
struct BodyShape {
  int shape = -1;    // index into the cable's contact shapes (a movable capsule)
  int capsule = -1;  // index into the manikin model's capsules()
};

// One manikin of a scene frame: its posture solver, its problem without the cable loads, the
// clips its hands hold, its warm start, and its body capsules the cables touch.
struct ManikinPart {
  posture::PostureSolver* solver = nullptr;
  posture::PostureProblem problem;
  std::vector<HeldClip> held;
  posture::PostureStart start;
  std::vector<BodyShape> body;
};

// The cable's contact forces on one body capsule from one cable, as one load on the capsule's link:
// their sum through their centre (weighted by magnitude) plus the couple of the rest.
struct BodyContactLoad {
  int capsule = -1;  // model capsule (its link carries the load)
  int shape = -1;    // the cable's contact shape
  int cable = -1;
  int contacts = 0;                                        // node contacts summed
  Eigen::Vector3d point = Eigen::Vector3d::Zero();         // world, at the cable solve's posture
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();        // the same point in the link frame
  Eigen::Vector3d force = Eigen::Vector3d::Zero();         // on the body, N
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();        // couple about `point`, N m
  Eigen::Vector3d normal_force = Eigen::Vector3d::Zero();  // the normal part of `force`
};

struct ManikinOutcome {
  posture::PostureResult posture;
  std::vector<HeldClipResult> held;
  int solves = 0;  // posture solves of this manikin in the frame
  // The cable on the body at the final cable solve (what the posture balanced, to the coupling's
  // tolerance), by capsule and cable.
  std::vector<BodyContactLoad> body_loads;
};

// A frame of several manikins sharing the cable network: one cable solve per iteration, then every
// manikin whose hands feel the cable solves its posture with its own blocks of K (the coupling
// between two manikins through the cable enters through the iteration, not through K).
struct CoupledSceneResult {
  bool converged = false;
  std::string message;
  int failed_manikin = -1;  // index into the parts when a posture solve failed
  int iterations = 0;       // coupling iterations (rounds of posture solves)
  int cable_iterations = 0;
  int posture_iterations = 0;
  double pose_change = 0.0;
  double wrench_change = 0.0;
  double body_load_change = 0.0;  // last iteration, relative (0 without body contact)
  std::vector<double> pose_change_history;
  int cable_solves = 0;           // cable solves (one per iteration; skipped when no clip moved)
  double cable_cpu_time = 0.0;    // s of process CPU in cable solves and stiffness
  double posture_cpu_time = 0.0;  // s of process CPU in posture solves
  cable::SolveReport cable;
  std::vector<ManikinOutcome> manikins;  // parallel to the parts
  bool tight = true;                     // converged within the strict tolerances
};

// What solve_scene derives from a scene's configuration (the manikins' models and the clips their
// hands hold): a kinematics workspace per manikin, the unique handles and who holds each. Built by
// the first solve_scene call with it, reused by the next ones while the configuration is the same
// (the frames of a motion), rebuilt when it changes. A cache: a copy starts empty.
// The first part that holds a clip by a hand frame its model does not have, and that frame.
struct UnknownHandFrame {
  std::size_t part = 0;
  std::string frame;
};
std::optional<UnknownHandFrame> unknown_hand_frame(const std::vector<ManikinPart>& parts);

class SceneWorkspace {
 public:
  SceneWorkspace();
  ~SceneWorkspace();
  SceneWorkspace(const SceneWorkspace&);
  SceneWorkspace& operator=(const SceneWorkspace&);
  SceneWorkspace(SceneWorkspace&&) noexcept;
  SceneWorkspace& operator=(SceneWorkspace&&) noexcept;

  int builds() const;  // how many times it was (re)built

  struct Tables;  // solver/coupling/internal/scene_workspace.hpp
  // The tables for `parts`, rebuilt when their configuration differs from the last one; an error
  // when a part holds a clip by a hand frame its model does not have (unknown_hand_frame).
  Result<Tables*> prepare(const std::vector<ManikinPart>& parts);

 private:
  std::unique_ptr<Tables> tables_;
  int builds_ = 0;
};

// The fixed point for several manikins (`parts`) around one cable network.
// `log`: when given, every state-changing call on `cable` is appended to it.
// `workspace`: reused across the frames of one scene configuration (see SceneWorkspace).
CoupledSceneResult solve_scene(SceneWorkspace& workspace, cable::CableSolver& cable,
                               const std::vector<ManikinPart>& parts, const CouplingSettings& settings = {},
                               CableLog* log = nullptr);
// The same with a workspace of its own (built for this call).
CoupledSceneResult solve_scene(cable::CableSolver& cable, const std::vector<ManikinPart>& parts,
                               const CouplingSettings& settings = {}, CableLog* log = nullptr);

class CoupledFrameSolver {
 public:
  // Both solvers must outlive this object.
  CoupledFrameSolver(cable::CableSolver& cable, posture::PostureSolver& posture);

  // `problem`: everything of the frame except the cable loads (targets, guided points, feet,
  // supports, other loads). Handles held by several hands take their pose from the first holder.
  // Starts from the cable's current clip poses and from `start` for the posture.
  CoupledFrameResult solve(const posture::PostureProblem& problem, const std::vector<HeldClip>& held,
                           const posture::PostureStart& start, const CouplingSettings& settings = {});

  cable::CableSolver& cable() { return *cable_; }
  posture::PostureSolver& posture() { return *posture_; }

 private:
  cable::CableSolver* cable_;
  posture::PostureSolver* posture_;
  SceneWorkspace workspace_;  // reused across the frames of the same held clips
};

}  // namespace marionette::coupling
