// Internal to solver/planning: the posture solver as the projection of grip points onto solved,
// balanced, collision-free postures, and straight edges between grip points as chains of such
// solves, each warm-started from the one before (what the runtime replays frame by frame).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Core>

#include "solver/planning/approach_planner.hpp"
#include "solver/posture/posture_solver.hpp"

namespace marionette::planning::detail {

// A grip point with the posture solved there.
struct ChainNode {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  posture::PostureStart warm;  // the solved posture as the start of the next solve
  // Which solve gave `warm` (0: the start posture): a solve from the same node to the same point
  // with the same problem is the same solve, remembered rather than repeated.
  std::uint64_t id = 0;
  double clearance = 0.0;
  std::string nearest;
};

// Where a straight edge ended: the last node reached, the share of the edge it covers, and the
// explanation of the solve that failed (empty when the edge was completed).
struct EdgeResult {
  ChainNode last;
  double fraction = 0.0;
  std::string failure;
  bool complete() const { return failure.empty(); }
};

// search: the search's resolution, failures unexplained; check: the final path's resolution (the
// runtime's frames solve the same problems from the same starts); explain: as check, and a failure
// says why (the posture solver's infeasibility stages, as costly as the solve: only for the
// message at the end).
enum class EdgeMode { search, check, explain };

class PostureChain {
 public:
  PostureChain(const manikin::ManikinModel& model, const ApproachProblem& problem, const ApproachSettings& settings);

  // The start node: the given posture at `from` as it is (a solved posture: the runtime's last
  // frame), so that a chain from it replays the frames that follow it.
  std::optional<ChainNode> start(std::string& failure) const;
  // From node `a` straight to `b`: a solve every `resolution` m (search) or `check_resolution` m
  // (check, explain). Stops at the first failure. At the target the problem `at_target` must
  // solve too.
  EdgeResult edge(const ChainNode& a, const Eigen::Vector3d& b, EdgeMode mode = EdgeMode::search);
  // Cheap test before any solve: the grip point's sphere (hand_radius) swept from a to b clear of
  // every obstacle.
  bool segment_clear(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    return segment_clear(a, b, settings_.hand_radius);
  }
  // The same with a sphere of `radius` (the obstacles the target's own hand_radius sphere touches
  // are left out whatever the radius).
  bool segment_clear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) const;

  int solves() const { return solves_; }

  // Nodes the search reached, by exact grip point (OMPL hands the planner's states back by value).
  void remember(const ChainNode& node);
  const ChainNode* find(const Eigen::Vector3d& point) const;

 private:
  std::optional<ChainNode> solve_at(const Eigen::Vector3d& point, const ChainNode& from, std::string& failure);
  void set_mode(EdgeMode mode);
  std::optional<ChainNode> solve(posture::PostureProblem& problem, bool at_target, const Eigen::Vector3d& point,
                                 const ChainNode& from, std::string& failure);

  posture::PostureSolver solver_;
  posture::PostureProblem problem_;
  std::optional<posture::PostureProblem> at_target_problem_;
  std::function<void(const Eigen::Vector3d&, posture::PostureProblem&)> place_;
  Eigen::Vector3d to_;
  std::size_t hand_point_;
  posture::PostureStart start_;
  Eigen::Vector3d from_;
  ApproachSettings settings_;
  int solves_ = 0;
  std::uint64_t next_id_ = 1;
  bool explain_ = false;
  // Every solve by (start node, point, at the target, explained): its node, or its failure.
  struct Solved {
    std::optional<ChainNode> node;
    std::string failure;
  };
  std::map<std::tuple<std::uint64_t, std::array<double, 3>, bool, bool>, Solved> solved_;
  std::map<std::array<double, 3>, ChainNode> nodes_;
  std::vector<posture::ObstacleId> at_target_;  // obstacles the target's sphere touches
};

}  // namespace marionette::planning::detail
