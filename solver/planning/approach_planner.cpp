// The approach planner: OMPL's RRT in the grip point's R³ with the posture chain as its motion
// validator, OMPL's reduceVertices as the simplification, and a check of the final path by one
// chain of solves from the start (docs/planning.md).
#include "solver/planning/approach_planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "solver/planning/internal/posture_chain.hpp"

namespace marionette::planning {

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using detail::ChainNode;
using detail::EdgeResult;
using detail::PostureChain;
using Eigen::Vector3d;

Vector3d point_of(const ob::State* s) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  return {v[0], v[1], v[2]};
}

void set_point(ob::State* s, const Vector3d& p) {
  double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  v[0] = p.x();
  v[1] = p.y();
  v[2] = p.z();
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string vec(const Vector3d& p) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.3g, %.3g, %.3g) m", p.x(), p.y(), p.z());
  return b;
}

// OMPL prints to the console and seeds its generators from the clock unless told otherwise; every
// generator the planner uses also gets its own local seed (below), so a second plan in the same
// process draws the same numbers as the first.
void quiet_and_seeded() {
  static std::once_flag once;
  std::call_once(once, [] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(20);
  });
}

class SeededSampler final : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

class SeededRRT final : public og::RRT {
 public:
  SeededRRT(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::RRT(si) { rng_.setLocalSeed(seed); }
  std::size_t tree_size() const { return nn_ ? nn_->size() : 0; }
};

class SeededRRTConnect final : public og::RRTConnect {
 public:
  SeededRRTConnect(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::RRTConnect(si) {
    rng_.setLocalSeed(seed);
  }
};

class SeededSimplifier final : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

// What the search learns besides the tree: each reached node's parent and the node closest to the
// target.
struct SearchLog {
  std::map<std::array<double, 3>, Vector3d> parent;
  std::optional<ChainNode> closest;
  double closest_distance = std::numeric_limits<double>::infinity();
  int motions = 0;  // motion checks, the cheap ones that solve nothing included
};

std::array<double, 3> key(const Vector3d& p) { return {p.x(), p.y(), p.z()}; }

// A motion is valid when the grip point's sphere sweeps it clear of the obstacles and the posture
// chain from the first state's posture reaches its end within the budget.
class ChainValidator final : public ob::MotionValidator {
 public:
  ChainValidator(const ob::SpaceInformationPtr& si, PostureChain& chain, SearchLog& log, const Vector3d& target,
                 int budget)
      : ob::MotionValidator(si), chain_(chain), log_(log), target_(target), budget_(budget) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    std::pair<ob::State*, double> last{nullptr, 0.0};
    return checkMotion(s1, s2, last);
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last) const override {
    last.second = 0.0;
    ++log_.motions;
    const ChainNode* a = chain_.find(point_of(s1));
    const Vector3d b = point_of(s2);
    if (!a || chain_.solves() >= budget_ || !chain_.segment_clear(a->point, b)) {
      return false;
    }
    const ChainNode from = *a;  // find()'s node may move when the edge's end is remembered
    EdgeResult e = chain_.edge(from, b);
    last.second = e.fraction;
    if (last.first && e.fraction > 0) set_point(last.first, e.last.point);
    const double d = (e.last.point - target_).norm();
    if (e.fraction > 0 && d < log_.closest_distance) {
      log_.closest_distance = d;
      log_.closest = e.last;
      log_.parent[key(e.last.point)] = from.point;
    }
    if (!e.complete()) return false;
    chain_.remember(e.last);
    log_.parent[key(b)] = from.point;
    return true;
  }

 private:
  PostureChain& chain_;
  SearchLog& log_;
  Vector3d target_;
  int budget_;
};

// The first pass's motions: the grip's sphere swept clear of every obstacle, of the first pass's
// radius away from the start and the target and shrinking to the hand's own radius near them (the
// target may lie near a surface, a clip in a box; a blocked motion starts next to the obstacle):
// the radius is the segment's distance from the nearer of the two, within those two radii.
class SphereValidator final : public ob::MotionValidator {
 public:
  SphereValidator(const ob::SpaceInformationPtr& si, const PostureChain& chain, const Vector3d& start,
                  const Vector3d& target, double radius, double hand_radius, int& motions)
      : ob::MotionValidator(si),
        chain_(chain),
        start_(start),
        target_(target),
        radius_(radius),
        hand_radius_(hand_radius),
        motions_(motions) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    ++motions_;
    const Vector3d a = point_of(s1), b = point_of(s2);
    const double near = std::min(distance(a, b, start_), distance(a, b, target_));
    return chain_.segment_clear(a, b, std::clamp(near, hand_radius_, std::max(radius_, hand_radius_)));
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last) const override {
    last.second = 0.0;
    return checkMotion(s1, s2);
  }

 private:
  // From point p to the segment a-b.
  static double distance(const Vector3d& a, const Vector3d& b, const Vector3d& p) {
    const Vector3d ab = b - a;
    const double u = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    return (a + u * ab - p).norm();
  }
  const PostureChain& chain_;
  Vector3d start_, target_;
  double radius_, hand_radius_;
  int& motions_;
};

// The space of the search with the motions `validator` gives it, and the problem from the grip's
// start to its target.
std::pair<ob::SpaceInformationPtr, ob::ProblemDefinitionPtr> search_problem(
    const ob::StateSpacePtr& space,
    const std::function<ob::MotionValidatorPtr(const ob::SpaceInformationPtr&)>& validator,
    const ApproachProblem& problem, const ApproachSettings& settings) {
  auto si = std::make_shared<ob::SpaceInformation>(space);
  ob::SpaceInformation* raw = si.get();
  si->setStateValidityChecker([raw](const ob::State* s) { return raw->satisfiesBounds(s); });
  si->setMotionValidator(validator(si));
  si->setup();
  ob::ScopedState<> from(space), to(space);
  set_point(from.get(), problem.from);
  set_point(to.get(), problem.to);
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(from, to, settings.goal_tolerance);
  return {si, pdef};
}

// The first pass: a path of the grip's sphere alone (RRT-Connect, no posture: the path does not
// need the postures of its states), shortened by reduceVertices; empty when none was found within
// its budget of motion checks.
std::vector<Vector3d> sphere_path(const PostureChain& chain, const ob::StateSpacePtr& space,
                                  const ApproachProblem& problem, const ApproachSettings& settings) {
  int motions = 0;
  const auto [si, pdef] = search_problem(
      space,
      [&](const ob::SpaceInformationPtr& s) -> ob::MotionValidatorPtr {
        return std::make_shared<SphereValidator>(s, chain, problem.from, problem.to, settings.sphere_first_radius,
                                                 settings.hand_radius, motions);
      },
      problem, settings);
  auto planner = std::make_shared<SeededRRTConnect>(si, settings.seed + 3);
  planner->setRange(settings.range);
  planner->setProblemDefinition(pdef);
  planner->setNearestNeighbors<ompl::NearestNeighborsLinear>();
  planner->setup();
  const int budget = settings.sphere_first_motions;
  planner->solve(ob::PlannerTerminationCondition([&motions, budget] { return motions >= budget; }));
  std::vector<Vector3d> out;
  if (!pdef->hasExactSolution()) return out;
  auto& path = static_cast<og::PathGeometric&>(*pdef->getSolutionPath());
  // Shortened as far as the sphere allows: every check is a few capsule distances.
  SeededSimplifier simplifier(si, settings.seed + 4);
  for (int round = 0; round < 8; ++round)
    if (!simplifier.reduceVertices(path) && !simplifier.shortcutPath(path)) break;
  simplifier.reduceVertices(path);
  for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(point_of(path.getState(i)));
  return out;
}

// The chain of solves through `points` from the start node: the waypoints, or nullopt when a
// segment fails (`failure` then says why).
std::optional<std::vector<ApproachWaypoint>> check_path(PostureChain& chain, const ChainNode& start,
                                                        const std::vector<Vector3d>& points, std::string& failure) {
  std::vector<ApproachWaypoint> out;
  out.push_back({start.point, start.warm.configuration, start.clearance, start.nearest});
  ChainNode at = start;
  for (std::size_t i = 1; i < points.size(); ++i) {
    EdgeResult e = chain.edge(at, points[i], detail::EdgeMode::check);
    if (!e.complete()) {
      failure = e.failure;
      return std::nullopt;
    }
    at = std::move(e.last);
    out.push_back({at.point, at.warm.configuration, at.clearance, at.nearest});
  }
  return out;
}

double polyline_length(const std::vector<Vector3d>& p) {
  double l = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

// The tree path from the root to `node` (parents recorded by the validator).
std::vector<Vector3d> tree_path(const SearchLog& log, const Vector3d& root, Vector3d node) {
  std::vector<Vector3d> back{node};
  while (node != root && back.size() < 10000) {
    const auto it = log.parent.find(key(node));
    if (it == log.parent.end()) break;
    node = it->second;
    back.push_back(node);
  }
  return {back.rbegin(), back.rend()};
}

void finish_found(ApproachPlan& plan, std::vector<ApproachWaypoint> waypoints) {
  plan.found = true;
  plan.waypoints = std::move(waypoints);
  std::vector<Vector3d> pts;
  plan.min_clearance = std::numeric_limits<double>::infinity();
  std::string where;
  for (const ApproachWaypoint& w : plan.waypoints) {
    pts.push_back(w.point);
    if (w.clearance < plan.min_clearance) {
      plan.min_clearance = w.clearance;
      where = w.nearest;
    }
  }
  plan.length = polyline_length(pts);
  plan.message = "planned approach: " + std::to_string(plan.waypoints.size() - 1) + " segments, " + num(plan.length) +
                 " m, " + std::to_string(plan.posture_solves) + " posture solves";
  if (!where.empty())
    plan.message += ", smallest clearance at a waypoint " + num(plan.min_clearance * 1000) + " mm (" + where + ")";
}

// The grip point's search space: the box round start and target, widened by the margin, sampled
// with the plan's seed.
ob::StateSpacePtr grip_space(const ApproachProblem& problem, const ApproachSettings& settings) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds bounds(3);
  for (int i = 0; i < 3; ++i) {
    bounds.setLow(i, std::min(problem.from[i], problem.to[i]) - settings.bounds_margin);
    bounds.setHigh(i, std::max(problem.from[i], problem.to[i]) + settings.bounds_margin);
  }
  space->setBounds(bounds);
  const std::uint32_t seed = settings.seed;
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* s) -> ob::StateSamplerPtr { return std::make_shared<SeededSampler>(s, seed); });
  return space;
}

// Not found within the budget: the last step from the closest approach towards the target says
// what holds the hand back there. When that step reaches the target after all (the search ran
// out between two samples), its path is the plan.
void explain_not_found(ApproachPlan& plan, PostureChain& chain, const SearchLog& log, const ChainNode& start,
                       const ApproachProblem& problem, const ApproachSettings& settings) {
  plan.closest_distance = log.closest_distance;
  const ChainNode closest = log.closest.value_or(start);
  if (!log.closest) plan.closest_distance = (start.point - problem.to).norm();
  plan.closest = closest.point;
  const EdgeResult last = chain.edge(closest, problem.to, detail::EdgeMode::explain);
  std::string failure;
  if (last.complete()) {
    std::vector<Vector3d> pts = tree_path(log, start.point, closest.point);
    pts.push_back(problem.to);
    std::optional<std::vector<ApproachWaypoint>> w = check_path(chain, start, pts, failure);
    plan.posture_solves = chain.solves();
    if (w && pts.front() == start.point) {
      plan.raw_length = polyline_length(pts);
      finish_found(plan, std::move(*w));
      return;
    }
  }
  plan.posture_solves = chain.solves();
  plan.blocked_by = last.complete() ? failure : last.failure;
  plan.message = "no collision-free, balanced approach within the planner's budget (" +
                 std::to_string(plan.posture_solves) + " posture solves, " + std::to_string(plan.tree_states) +
                 " tree states, seed " + std::to_string(settings.seed) + "): ";
  // Within a millimetre the way is not what is missing: the posture at the end of it is.
  if (plan.closest_distance < 1e-3)
    plan.message += "the way reaches the target, at " + vec(problem.to) +
                    ", but no posture holds the grip there with its orientation";
  else
    plan.message +=
        "the closest approach came to " + num(plan.closest_distance) + " m of the target, at " + vec(plan.closest);
  if (!plan.blocked_by.empty()) plan.message += ", held back there by: " + plan.blocked_by;
}

}  // namespace

ApproachPlan plan_approach(const manikin::ManikinModel& model, const ApproachProblem& problem,
                           const ApproachSettings& settings) {
  ApproachPlan plan;
  if (problem.hand_point >= problem.problem.guided_points.size()) {
    plan.message = "the approach problem has no guided point " + std::to_string(problem.hand_point);
    return plan;
  }
  if (!problem.from.allFinite() || !problem.to.allFinite()) {
    plan.message = "the approach's start or target is not finite";
    return plan;
  }
  quiet_and_seeded();
  PostureChain chain(model, problem, settings);
  std::string failure;
  const std::optional<ChainNode> start = chain.start(failure);
  if (!start) {
    plan.posture_solves = chain.solves();
    plan.message = "the start posture with the hand at its start point could not be solved: " + failure;
    return plan;
  }
  chain.remember(*start);

  const ob::StateSpacePtr space = grip_space(problem, settings);
  const std::uint32_t seed = settings.seed;
  if (settings.sphere_first_radius > 0) {
    // The first pass: the sphere's path, checked as the final path is. Its solves stay in the
    // chain's memory, so a search that follows reuses them.
    const std::vector<Vector3d> first = sphere_path(chain, space, problem, settings);
    if (first.size() >= 2 && first.front() == problem.from && first.back() == problem.to) {
      std::optional<std::vector<ApproachWaypoint>> w = check_path(chain, *start, first, failure);
      if (w) {
        plan.posture_solves = chain.solves();
        plan.raw_length = polyline_length(first);
        finish_found(plan, std::move(*w));
        return plan;
      }
    }
  }
  SearchLog log;
  const auto [si, pdef] = search_problem(
      space,
      [&](const ob::SpaceInformationPtr& s) -> ob::MotionValidatorPtr {
        return std::make_shared<ChainValidator>(s, chain, log, problem.to, settings.max_posture_solves);
      },
      problem, settings);
  auto rrt = std::make_shared<SeededRRT>(si, seed + 1);
  rrt->setRange(settings.range);
  rrt->setGoalBias(settings.goal_bias);
  rrt->setProblemDefinition(pdef);
  rrt->setNearestNeighbors<ompl::NearestNeighborsLinear>();
  rrt->setup();
  const int budget = settings.max_posture_solves;
  // Solves, and motion checks: where the grip's sphere fits nowhere every check is refused before
  // any solve, and the solve count alone would never end the search.
  const int max_motions = settings.max_motion_checks;
  const ob::PlannerTerminationCondition ptc(
      [&chain, &log, budget, max_motions] { return chain.solves() >= budget || log.motions >= max_motions; });
  rrt->solve(ptc);
  plan.tree_states = static_cast<int>(rrt->tree_size());

  std::vector<Vector3d> raw;
  if (pdef->hasExactSolution()) {
    auto& path = static_cast<og::PathGeometric&>(*pdef->getSolutionPath());
    for (std::size_t i = 0; i < path.getStateCount(); ++i) raw.push_back(point_of(path.getState(i)));
    plan.raw_length = polyline_length(raw);
    if (settings.simplify) {
      SeededSimplifier simplifier(si, seed + 2);
      simplifier.reduceVertices(path);
    }
    std::vector<Vector3d> simple;
    for (std::size_t i = 0; i < path.getStateCount(); ++i) simple.push_back(point_of(path.getState(i)));
    std::optional<std::vector<ApproachWaypoint>> w = check_path(chain, *start, simple, failure);
    if (!w && simple != raw) w = check_path(chain, *start, raw, failure);
    plan.posture_solves = chain.solves();
    if (w) {
      finish_found(plan, std::move(*w));
      return plan;
    }
  }
  explain_not_found(plan, chain, log, *start, problem, settings);
  return plan;
}

}  // namespace marionette::planning
