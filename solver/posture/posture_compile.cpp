// PostureEvaluator::compile: a PostureProblem checked against the model item by item (each error
// names the item and why) into a CompiledProblem, with its clearance pairs and the contradictions
// no posture can meet.
#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <sstream>

#include "solver/manikin/kinematics.hpp"
#include "solver/posture/internal/posture_evaluator.hpp"

namespace marionette::posture {
namespace detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite(const Eigen::Isometry3d& t) { return t.matrix().allFinite(); }

bool is_rotation(const Eigen::Matrix3d& r) {
  return r.allFinite() && (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6 && r.determinant() > 0.0;
}

std::string or_default(const std::string& label, const std::string& fallback) {
  return label.empty() ? fallback : label;
}

bool name_has(const std::string& name, const char* part) { return name.find(part) != std::string::npos; }

}  // namespace

namespace {

// compile()'s state: the problem checked item by item into `c`; each step returns the first
// error it finds.
struct ProblemCompiler {
  const manikin::ManikinModel& model;
  const PostureProblem& p;
  CompiledProblem c;
  std::set<int> constrained_frames;

  Result<int> frame_of(const std::string& name, const std::string& what) const {
    auto f = model.frame_index(name);
    if (!f) return Error{what + ": " + f.error().message};
    return f.value();
  }

  std::optional<Error> claim(int frame, const std::string& what) {
    if (!constrained_frames.insert(frame).second)
      return Error{what + ": frame '" + model.frame(frame).name +
                   "' is constrained twice (redundant or contradictory equalities)"};
    return std::nullopt;
  }

  // Frame targets and guided points.
  std::optional<Error> targets() {
    for (const FrameTarget& t : p.frame_targets) {
      const std::string what = "target '" + or_default(t.label, t.frame) + "'";
      auto f = frame_of(t.frame, what);
      if (!f) return f.error();
      if (!finite(t.target) || !is_rotation(t.target.linear()))
        return Error{what + ": the target pose is not finite or not a rotation"};
      if (auto e = claim(*f, what)) return *e;
      c.targets.push_back({or_default(t.label, t.frame), *f, t.target, t.rotation});
    }
    for (const GuidedPoint& g : p.guided_points) {
      const std::string what = "guided point '" + or_default(g.label, g.frame) + "'";
      auto f = frame_of(g.frame, what);
      if (!f) return f.error();
      if (!g.offset.allFinite() || !g.guide.allFinite() || !std::isfinite(g.tolerance))
        return Error{what + ": offset, guide and tolerance must be finite"};
      if (g.tolerance <= 0.0) return Error{what + ": tolerance must be > 0 (use a frame target for an exact position)"};
      c.guided.push_back({or_default(g.label, g.frame), *f, g.offset, g.guide, g.tolerance});
    }
    return std::nullopt;
  }

  std::optional<Error> feet() {
    for (const FootContact& foot : p.feet) {
      const std::string what = "foot '" + or_default(foot.label, foot.frame) + "'";
      auto f = frame_of(foot.frame, what);
      if (!f) return f.error();
      const manikin::ContactRectangle* rect = model.contact_of_frame(*f);
      if (!rect) return Error{what + ": frame '" + foot.frame + "' has no contact rectangle"};
      if (!std::isfinite(foot.friction) || foot.friction < 0.0)
        return Error{what + ": friction coefficient must be finite and >= 0 (got " + std::to_string(foot.friction) +
                     ")"};
      if (!std::isfinite(foot.floor_height) || !std::isfinite(foot.x) || !std::isfinite(foot.y) ||
          !std::isfinite(foot.yaw))
        return Error{what + ": floor height and placement must be finite"};
      if (auto e = claim(*f, what)) return *e;
      CompiledFoot cf;
      cf.label = or_default(foot.label, foot.frame);
      cf.frame = *f;
      cf.floor = foot.floor_height;
      cf.mu = foot.friction;
      cf.sliding = foot.sliding;
      cf.x = foot.x;
      cf.y = foot.y;
      cf.yaw = foot.yaw;
      cf.x_min = rect->x_min;
      cf.x_max = rect->x_max;
      cf.y_min = rect->y_min;
      cf.y_max = rect->y_max;
      cf.torsion_radius = 0.5 * std::min(rect->x_max - rect->x_min, rect->y_max - rect->y_min);
      c.feet.push_back(cf);
    }
    return std::nullopt;
  }

  std::optional<Error> supports() {
    for (const SupportContact& s : p.supports) {
      const std::string what = "support '" + or_default(s.label, s.frame) + "'";
      auto f = frame_of(s.frame, what);
      if (!f) return f.error();
      if (!s.surface_point.allFinite() || !s.surface_normal.allFinite() || s.surface_normal.norm() < 1e-9)
        return Error{what + ": surface point and normal must be finite, the normal non-zero"};
      if (!std::isfinite(s.friction) || s.friction < 0.0)
        return Error{what + ": friction coefficient must be finite and >= 0"};
      if (!std::isfinite(s.max_tilt) || s.max_tilt < 0.0 || s.max_tilt > M_PI)
        return Error{what + ": max_tilt must be in [0, pi]"};
      if (auto e = claim(*f, what)) return *e;
      CompiledSupport cs;
      cs.label = or_default(s.label, s.frame);
      cs.frame = *f;
      cs.point = s.surface_point;
      cs.normal = s.surface_normal.normalized();
      const Eigen::Vector3d trial = std::abs(cs.normal.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
      cs.t1 = (trial - trial.dot(cs.normal) * cs.normal).normalized();
      cs.t2 = cs.normal.cross(cs.t1);
      cs.mu = s.friction;
      cs.cos_max_tilt = std::cos(s.max_tilt);
      for (const std::string& name : s.exempt_obstacles) {
        if (!p.world) return Error{what + ": exempt obstacle '" + name + "' but the problem has no collision world"};
        auto id = p.world->find(name);
        if (!id) return Error{what + ": unknown obstacle '" + name + "'"};
        cs.exempt_obstacles.push_back(static_cast<int>(*id));
      }
      c.supports.push_back(cs);
    }
    return std::nullopt;
  }

  // Loads and locked joints.
  std::optional<Error> loads() {
    for (const ExternalLoad& l : p.loads) {
      const std::string& where = l.link.empty() ? l.frame : l.link;
      const std::string what = "load '" + or_default(l.label, where) + "'";
      if (!l.constant.force.allFinite() || !l.constant.torque.allFinite() || !l.offset.allFinite())
        return Error{what + ": force, torque and offset must be finite"};
      if (l.link.empty()) {
        auto f = frame_of(l.frame, what);
        if (!f) return f.error();
        c.loads.push_back({or_default(l.label, l.frame), *f, l.constant, l.model, l.kind, l.source, -1, l.offset});
        continue;
      }
      // A point force on a link (ExternalLoad::link).
      if (!l.frame.empty()) return Error{what + ": give a frame or a link, not both"};
      if (l.model) return Error{what + ": a load on a link takes no wrench model"};
      auto k = model.link_index(l.link);
      if (!k) return Error{what + ": " + k.error().message};
      c.loads.push_back({or_default(l.label, l.link), -1, l.constant, nullptr, l.kind, l.source, k.value(), l.offset});
    }
    for (const std::string& name : p.locked_joints) {
      auto j = model.joint_index(name);
      if (!j) return Error{"locked joint: " + j.error().message};
      c.locked.push_back(j.value());
    }
    return std::nullopt;
  }

  // Gravity, clearance settings, comfort weights, solver settings, something to balance on.
  std::optional<Error> settings() const {
    if (!p.gravity.allFinite()) return Error{"gravity must be finite"};
    const ClearanceSettings& cl = p.clearance;
    if (!std::isfinite(cl.margin) || cl.margin < 0.0)
      return Error{"clearance margin must be finite and >= 0 (got " + std::to_string(cl.margin) + ")"};
    if (!std::isfinite(cl.self_margin) || cl.self_margin < 0.0) return Error{"self-collision margin must be >= 0"};
    if (!std::isfinite(cl.influence_distance) || cl.influence_distance <= std::max(cl.margin, cl.self_margin))
      return Error{"clearance influence distance must exceed the margins"};
    const ComfortWeights& w = p.weights;
    for (double v : {w.joint_torque, w.joint_limit, w.neutral, w.clearance, w.contact_friction, w.contact_moment,
                     w.contact_force, w.support_force, w.previous_posture})
      if (!std::isfinite(v) || v < 0.0) return Error{"comfort weights must be finite and >= 0"};
    if (!(w.limit_band > 0.0 && w.limit_band < 0.5)) return Error{"joint-limit band must be in (0, 0.5)"};
    const SolverSettings& s = p.settings;
    if (s.max_iterations <= 0) return Error{"max_iterations must be > 0"};
    for (double v : {s.position_tolerance, s.angle_tolerance, s.force_tolerance, s.optimality_tolerance})
      if (!std::isfinite(v) || v <= 0.0) return Error{"solver tolerances must be finite and > 0"};
    if (p.balance && p.feet.empty() && p.supports.empty())
      return Error{"balance is required but there is no foot or supporting-hand contact to balance on"};
    return std::nullopt;
  }

  // Every capsule (but the exempt links') against every obstacle of the world, but those a
  // supporting hand on that link is exempt from.
  void environment_pairs(const std::vector<char>& exempt_link) {
    const auto& capsules = model.capsules();
    if (p.world) {
      for (std::size_t ci = 0; ci < capsules.size(); ++ci) {
        const int link = capsules[ci].link;
        if (exempt_link[static_cast<std::size_t>(link)]) continue;
        for (std::size_t o = 0; o < p.world->size(); ++o) {
          bool exempt = false;
          for (const CompiledSupport& sup : c.supports)
            if (model.frame(sup.frame).link == link &&
                std::find(sup.exempt_obstacles.begin(), sup.exempt_obstacles.end(), static_cast<int>(o)) !=
                    sup.exempt_obstacles.end())
              exempt = true;
          if (!exempt) c.pairs.push_back({static_cast<int>(ci), static_cast<int>(o), -1});
        }
      }
    }
  }

  // Arms (upper arm, forearm, hand) against the trunk and head, and the two arms against each
  // other; pairs already closer than the margin + 2 cm in the neutral posture are the model's
  // own overlaps at the shoulders and are left out.
  void self_pairs() {
    const auto& capsules = model.capsules();
    const ClearanceSettings& cl = p.clearance;
    manikin::ManikinData neutral(model);
    manikin::forward_kinematics(model, neutral, model.neutral_configuration());
    const auto world_capsule = [&](std::size_t i) {
      const manikin::Capsule& cap = capsules[i];
      const auto ul = static_cast<std::size_t>(cap.link);
      return LinkCapsule{neutral.link_rotation[ul] * cap.a + neutral.link_position[ul],
                         neutral.link_rotation[ul] * cap.b + neutral.link_position[ul], cap.radius};
    };
    const auto is_arm = [&](const std::string& n) {
      return name_has(n, "upper_arm") || name_has(n, "forearm") || (name_has(n, "hand") && !name_has(n, "handle"));
    };
    const auto is_trunk = [&](const std::string& n) {
      return name_has(n, "lumbar") || name_has(n, "thorax") || name_has(n, "head") || name_has(n, "thigh");
    };
    const auto side = [&](const std::string& n) { return name_has(n, "right") ? 1 : (name_has(n, "left") ? -1 : 0); };
    for (std::size_t i = 0; i < capsules.size(); ++i) {
      const std::string& ni = model.link_name(capsules[i].link);
      if (!is_arm(ni)) continue;
      for (std::size_t j = 0; j < capsules.size(); ++j) {
        if (i == j) continue;
        const std::string& nj = model.link_name(capsules[j].link);
        const bool trunk = is_trunk(nj);
        const bool other_arm = is_arm(nj) && side(nj) != side(ni) && j > i;
        if (!trunk && !other_arm) continue;
        if (capsule_pair_distance(world_capsule(i), world_capsule(j)).distance < cl.self_margin + 0.02) continue;
        c.pairs.push_back({static_cast<int>(i), -1, static_cast<int>(j)});
      }
    }
  }

  std::optional<Error> clearance_pairs() {
    const ClearanceSettings& cl = p.clearance;
    if (!cl.enabled) return std::nullopt;
    std::vector<char> exempt_link(static_cast<std::size_t>(model.dof()), 0);
    for (const std::string& name : cl.exempt_links) {
      auto l = model.link_index(name);
      if (!l) return Error{"clearance exempt link: " + l.error().message};
      exempt_link[static_cast<std::size_t>(l.value())] = 1;
    }
    environment_pairs(exempt_link);
    if (cl.self_collision) self_pairs();
    return std::nullopt;
  }

  std::optional<Error> contradictions() const {
    // Contradictory targets: two fixed frames farther apart than any posture can place them.
    struct Fixed {
      std::string label;
      int frame;
      Eigen::Vector3d position;
    };
    std::vector<Fixed> fixed;
    for (const CompiledTarget& t : c.targets) fixed.push_back({t.label, t.frame, t.target.translation()});
    for (const CompiledFoot& f : c.feet)
      if (!f.sliding) fixed.push_back({f.label, f.frame, Eigen::Vector3d(f.x, f.y, f.floor)});
    for (std::size_t i = 0; i < fixed.size(); ++i)
      for (std::size_t j = i + 1; j < fixed.size(); ++j) {
        const double reach = model.max_frame_distance(fixed[i].frame, fixed[j].frame);
        const double gap = (fixed[i].position - fixed[j].position).norm();
        if (gap > reach) {
          std::ostringstream os;
          os.precision(3);
          os << "contradictory constraints: " << fixed[i].label << " and " << fixed[j].label << " are held " << gap
             << " m apart, more than the " << reach << " m the body can span between them";
          return Error{os.str(), gap - reach};
        }
      }

    // A guided point (a hand on its way, within a tolerance of its path) whose whole tolerance ball
    // lies beyond what the body can span from a fixed foot: no posture can meet it (a clip 5 m away
    // failed at the first approach frame as "no balanced posture", hiding that it is out of reach).
    for (const CompiledGuided& g : c.guided)
      for (const CompiledFoot& f : c.feet) {
        if (f.sliding) continue;
        const double reach = model.max_frame_distance(g.frame, f.frame) + g.offset.norm();
        const double gap = (g.guide - Eigen::Vector3d(f.x, f.y, f.floor)).norm() - g.tolerance;
        if (gap > reach) {
          std::ostringstream os;
          os.precision(3);
          os << "out of reach: " << g.label << " is to be within " << g.tolerance << " m of a point "
             << gap + g.tolerance << " m from " << f.label << ", more than the " << reach
             << " m the body can span from there (" << gap - reach << " m short)";
          return Error{os.str(), gap - reach};
        }
      }
    return std::nullopt;
  }
};

}  // namespace

Result<CompiledProblem> PostureEvaluator::compile(const manikin::ManikinModel& model, const PostureProblem& p) {
  ProblemCompiler pc{model, p, CompiledProblem{}, {}};
  if (std::optional<Error> e = pc.targets()) return *e;
  if (std::optional<Error> e = pc.feet()) return *e;
  if (std::optional<Error> e = pc.supports()) return *e;
  if (std::optional<Error> e = pc.loads()) return *e;
  if (std::optional<Error> e = pc.settings()) return *e;
  if (std::optional<Error> e = pc.clearance_pairs()) return *e;
  if (std::optional<Error> e = pc.contradictions()) return *e;
  CompiledProblem& c = pc.c;
  c.balance = p.balance;
  c.gravity = p.gravity;
  c.world = p.world;
  c.clearance = p.clearance;
  c.weights = p.weights;
  c.settings = p.settings;
  return std::move(pc.c);
}

}  // namespace detail
}  // namespace marionette::posture
