// Collision-free approach motions of a hand (docs/planning.md): a path of the hand's grip point
// from where it is to its target on which every waypoint is a solved, balanced, collision-free
// posture. Planned in the hand's task space (R³, the grip point) with OMPL's RRT; the posture
// solver is the projection of a grip point onto the manikin's configurations: a state is kept
// only when the posture problem with the hand guided to it converges, warm-started from the
// posture of the tree state it grows from, so a path through the tree is a chain of solves the
// runtime can replay frame by frame. The budget is a number of posture solves and every random
// number is seeded: the same problem gives the same path bit for bit.
//
// Knows nothing of the language or the runtime: the caller gives the posture problem of one
// waypoint (feet, loads, the other hand, the clearance) with the moving hand as a guided point.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solver/manikin/model.hpp"
#include "solver/posture/posture_problem.hpp"
#include "solver/posture/posture_result.hpp"

namespace marionette::planning {

struct ApproachSettings {
  double range = 0.25;             // m: the longest edge the tree grows at once
  double resolution = 0.15;        // m: posture solves along an edge of the search at most this far apart
  double check_resolution = 0.05;  // m: the same along the final path (its solves are the runtime's frames)
  double guide_tolerance = 0.01;   // m: the grip within this of each waypoint (the guided point's tolerance)
  double goal_tolerance = 1e-3;    // m: a tree state this close to the target ends the search
  double bounds_margin = 0.35;     // m: the sampled box is the box of start and target grown by this
  double goal_bias = 0.2;          // share of samples that are the target itself
  double hand_radius = 0.04;       // m: the grip point's swept sphere kept clear of every obstacle
  int max_posture_solves = 800;    // the budget: posture solves of the search (the check afterwards is extra)
  int max_motion_checks = 5000;    // and motion checks (most are refused by the sphere test without a solve)
  std::uint32_t seed = 20;         // RRT's, the sampler's and the simplifier's random numbers
  bool simplify = true;            // OMPL's reduceVertices on the found path, then checked again
  // First pass (0: none): a path of the grip's sphere alone of this radius (m; the last segment
  // into the target with hand_radius), found and shortened with no posture solve, then checked as
  // one chain of solves; only when that fails does the search with solves run.
  double sphere_first_radius = 0.10;
  int sphere_first_motions = 3000;  // its budget of motion checks (each a few capsule distances)
};

struct ApproachProblem {
  // The posture problem of a waypoint: guided_points[hand_point] is the moving grip, whose guide
  // and tolerance the planner sets. Its `world` is also what the grip point is kept clear of.
  posture::PostureProblem problem;
  std::size_t hand_point = 0;
  // The posture problem at the target itself (the grip frame exactly, with its orientation), or
  // none: a path ends at the target only where this solves warm from the last waypoint.
  std::optional<posture::PostureProblem> at_target;
  // Called with each state's grip point after the planner set guided_points[hand_point]'s guide
  // there, or empty: other guided points that move with the hand (a held clip's axis points,
  // carried along with it) are placed by the caller as a function of the point alone.
  std::function<void(const Eigen::Vector3d& point, posture::PostureProblem& problem)> place;
  posture::PostureStart start;                     // the current posture (its configuration must be set)
  Eigen::Vector3d from = Eigen::Vector3d::Zero();  // m, world: the grip point now
  Eigen::Vector3d to = Eigen::Vector3d::Zero();    // m, world: the target
};

struct ApproachWaypoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // m, world: the guide of the grip
  Eigen::VectorXd configuration;                    // the solved posture there
  double clearance = 0.0;                           // m: the smallest link clearance of that posture
  std::string nearest;                              // the link and obstacle of that clearance
};

struct ApproachPlan {
  bool found = false;
  // from .. to: the start (with the start posture) and every waypoint, each solved warm from the
  // one before along straight segments at most `check_resolution` apart.
  std::vector<ApproachWaypoint> waypoints;
  int posture_solves = 0;  // search and check together
  int tree_states = 0;
  double length = 0.0;      // m along the waypoints
  double raw_length = 0.0;  // m before simplification
  double min_clearance = 0.0;
  // Not found: how close the tree came to the target, where, and what held the hand back there.
  double closest_distance = 0.0;  // m
  Eigen::Vector3d closest = Eigen::Vector3d::Zero();
  std::string blocked_by;  // the posture solver's explanation of the last step towards the target
  std::string message;     // one sentence for a user (found or not)
};

// Plans the approach. Never throws for a bad problem: found = false with the reason in `message`.
ApproachPlan plan_approach(const manikin::ManikinModel& model, const ApproachProblem& problem,
                           const ApproachSettings& settings = {});

// The smallest clearance of a solved posture (m) and "link to obstacle"; +inf and "" without any.
double smallest_clearance(const posture::PostureResult& result, std::string* where = nullptr);

}  // namespace marionette::planning
