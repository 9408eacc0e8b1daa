// Internal: the tables of a SceneWorkspace (coupled_frame.hpp) and the state of one solve_scene
// call's fixed-point iteration (coupled_frame.cpp).
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "solver/coupling/coupled_frame.hpp"
#include "solver/manikin/data.hpp"

namespace marionette::coupling {

namespace scene {

// A hand holding a clip: the part, its held-clip index, the hand frame and the handle's slot.
struct Holder {
  std::size_t part = 0, held = 0;
  int frame = -1;
  int slot = -1;
};

// A unique handle over all manikins, with its first holder (the hand its pose is taken from).
struct HandleSlot {
  cable::Handle handle;
  std::size_t part = 0, held = 0;  // the first holder
  int frame = -1;                  // its hand frame
};

// What the tables depend on, per part: the model and the handle and hand frame of every held clip.
struct HeldKey {
  cable::Handle handle;
  std::string hand_frame;
  int frame = -1;  // its index in the model
};
struct PartKey {
  const manikin::ManikinModel* model = nullptr;
  int dof = 0, frames = 0;
  std::vector<HeldKey> held;
};

}  // namespace scene

struct SceneWorkspace::Tables {
  std::vector<scene::PartKey> key;
  std::vector<manikin::ManikinData> data;  // one per part, overwritten by forward kinematics
  std::vector<scene::HandleSlot> slots;
  std::vector<std::vector<scene::Holder>> holders;  // per part
  std::vector<cable::Handle> handles;               // the slots' handles, for the stiffness

  Eigen::Isometry3d hand_pose(std::size_t part, int frame) const;
};

namespace scene {

// The iteration state of one solve_scene call (the frame's fixed point).
struct FixedPoint {
  std::vector<Eigen::Isometry3d> poses;           // the clip poses the cable is solved at next
  std::vector<Eigen::Isometry3d> previous_pose;   // ... and was solved at last
  std::vector<Vector6d> wrench, previous_wrench;  // the cable's wrench there (clip on cable)
  std::vector<posture::PostureStart> starts;
  bool have_posture = false;
  // Fixed-point residual: how far the hands' clip poses are from the poses the cable was solved
  // at (scaled by the tolerances), and the relaxation of the pose update. A full step (1) is the
  // Newton-like step of the linearised cable; when the residual stops contracting (the cable's
  // nonlinearity over a large rotation) the update is under-relaxed.
  double residual = 0.0, previous_residual = std::numeric_limits<double>::infinity();
  double relaxation = 1.0;
  // How far the hands ended from where the cable is solved next (0 after a full step; the
  // relaxed steps leave the cable short of the hands).
  double offset = 0.0;
  std::vector<std::vector<std::shared_ptr<const HeldClipWrench>>> last_model;  // per part, per held clip
  Eigen::MatrixXd K;       // this iteration's stiffness (zero when not formed)
  Eigen::MatrixXd last_K;  // the stiffness of the last iteration (feedback, exact), for step 0
  // Per slot: the stiffness the postures' cable model used (0 for a hand prescribed at the solved
  // pose, and without exact stiffness).
  std::vector<Matrix6d> used_K;
  // Body contact (docs/coupling.md, "Body contact"), per part: the cable's loads on the body at the
  // last cable solve, and those the last posture solve balanced (the fixed point's lagged loads).
  std::vector<std::vector<BodyContactLoad>> body_loads, used_body_loads;
  bool any_body = false;     // some part has body shapes
  double body_change = 0.0;  // the last comparison of the two (relative, max over the loads)
  // Whether a load on the body acts or acted in this iteration (the iteration goes on while so).
  bool body_active() const {
    for (std::size_t t = 0; t < body_loads.size(); ++t)
      if (!body_loads[t].empty() || !used_body_loads[t].empty()) return true;
    return false;
  }
};

}  // namespace scene

}  // namespace marionette::coupling
