// What a posture solve returns: status, posture, contact wrenches, torques, loads, every comfort
// term, per-constraint residuals, clearances, and for an infeasible problem why.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solver/posture/posture_problem.hpp"

namespace marionette::posture {

enum class PostureStatus {
  converged,      // all constraints within tolerance and a KKT point of the comfort
  infeasible,     // a constraint cannot be met; see `infeasibility`
  not_converged,  // iteration cap (or the wall-time safety net) hit; best feasible point if any
  invalid_input,  // the problem itself is wrong (NaN, unknown frame, μ < 0, ...); see `message`
};

const char* status_name(PostureStatus status);

struct ComfortTerms {
  double joint_torque = 0.0;
  double joint_limit = 0.0;
  double neutral = 0.0;
  double clearance = 0.0;
  double contact_friction = 0.0;
  double contact_moment = 0.0;
  double contact_force = 0.0;
  double support_force = 0.0;
  double previous_posture = 0.0;
  double total = 0.0;  // Σ weight · term
};

// One group of constraint rows, e.g. "right hand position" (SI units, worst row).
struct ConstraintResidual {
  std::string name;
  bool equality = true;
  double value = 0.0;  // equality: max |residual|; inequality: worst violation (0 when met)
  std::string unit;    // "m", "rad", "N", "N·m"
};

struct ContactWrenchResult {
  std::string label;
  std::string frame;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();               // world, applied to the body
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();              // world, about the frame origin (0 for a hand)
  Eigen::Vector3d centre_of_pressure = Eigen::Vector3d::Zero();  // world
  Eigen::Vector3d frame_origin = Eigen::Vector3d::Zero();        // world: the point `moment` is about
};

// A load the balance included (PostureProblem::loads, the held cable through its model included),
// evaluated at the result: a force through `point` (the load frame's origin) plus the couple
// `torque`, world frame, applied to the body.
struct AppliedLoadResult {
  std::string label;
  std::string kind;    // ExternalLoad::kind
  std::string source;  // ExternalLoad::source
  std::string frame;   // the manikin frame it acts at (a load on a link: the link's name)
  std::string link;    // the link it acts on (ManikinModel::link_name)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // about `point`
};

struct LinkClearance {
  std::string link;
  std::string nearest;  // obstacle name or "self:<link>"; empty when nothing is checked
  double distance = std::numeric_limits<double>::infinity();
};

struct Infeasibility {
  std::string constraint;   // e.g. "right hand position", "balance"
  double shortfall = 0.0;   // SI: metres for a target, metres of COM/CoP for balance
  std::string explanation;  // "right hand target is 0.12 m beyond reach"
};

struct PostureResult {
  PostureStatus status = PostureStatus::not_converged;
  std::string message;
  std::vector<Infeasibility> infeasibility;
  OptimizerKind optimizer = OptimizerKind::gauss_newton_sqp;
  int iterations = 0;
  int evaluations = 0;
  bool wall_time_limit_hit = false;

  Eigen::VectorXd configuration;      // θ, size dof()
  Eigen::VectorXd contact_variables;  // the solver's contact unknowns (for a warm start)
  // The SQP's quasi-Newton correction of its Gauss–Newton model at the converged result (scaled
  // variables; for a warm start of the next frame's solve), or empty.
  Eigen::MatrixXd quasi_newton_model;
  // The inequality rows and bounds active at the SQP's last QP step (for a warm start), or empty.
  std::vector<int> qp_active_rows;
  std::vector<ContactWrenchResult> contacts;
  std::vector<AppliedLoadResult> loads;  // every PostureProblem::loads entry, in its order
  Eigen::VectorXd joint_torques;         // manikin backward pass at the result, size dof()
  Eigen::VectorXd joint_loads;           // torque / strength (0 for the exterior root)
  Eigen::Vector3d centre_of_mass = Eigen::Vector3d::Zero();
  Vector6d balance_residual = Vector6d::Zero();  // exterior-root generalised forces
  // m: how far the feet's centre of pressure lies inside the convex hull of the soles (negative:
  // outside); absent without feet or without load on them.
  std::optional<double> balance_margin;
  ComfortTerms comfort;
  std::vector<ConstraintResidual> residuals;
  std::vector<LinkClearance> clearances;
  double max_equality_violation = 0.0;    // scaled (m/stature, rad, N/mg) — what tolerances use
  double max_inequality_violation = 0.0;  // scaled

  bool ok() const { return status == PostureStatus::converged; }
};

// "posture infeasible: MESSAGE; EXPLANATION; ..." for a failed solve: its status, its message and
// each explanation of `infeasibility` once (the message is often the first of them).
std::string failure_text(const PostureResult& result);

}  // namespace marionette::posture
