// The diagnosis of an infeasible posture problem. Stage A0: the targets as least squares with the
// feet and supports held and balance dropped — is it reach? If so, stage A with balance held gives
// the shortfall in balance. Otherwise stage B: balance as least squares with the kinematics held,
// explained by the support polygon, friction, or the contact limits.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "solver/posture/internal/optimizers.hpp"
#include "solver/posture/internal/posture_diagnosis.hpp"

namespace marionette::posture::detail {

namespace {

class Diagnosis {
 public:
  Diagnosis(PostureEvaluator& ev, PostureResult& result)
      : ev_(ev), P_(ev.problem()), L_(ev.length_scale()), settings_(ev.problem().settings), result_(result) {
    for (const RowGroup& g : ev.equality_groups())
      balance_present_ = balance_present_ || g.category == RowCategory::balance;
  }

  void run(const Eigen::VectorXd& z) {
    Eigen::VectorXd z_kin = z;
    const OptimizerOutcome kin = run_least_violation(ev_, z_kin, weights_for(1.0, -1.0, 0.0), 1e-12);
    ev_.evaluate(z_kin, false);
    blocked_by_ = blockers(kin, false);
    std::vector<Infeasibility> reach;
    target_shortfalls(reach);
    if (!reach.empty()) return explain_reach(z_kin, kin, reach);
    if (explain_reach_in_balance(z, z_kin)) return;
    if (balance_present_) return explain_balance(z_kin);
    // Only inequalities are violated.
    fill_result(ev_, z_kin, result_);
    for (const ConstraintResidual& r : result_.residuals)
      if (!r.equality && r.value > 0.0) {
        std::ostringstream os;
        os.precision(3);
        os << r.name << " cannot be met: violated by " << r.value << " " << r.unit;
        result_.infeasibility.push_back({r.name, r.value, os.str()});
      }
  }

 private:
  // Least-squares weights per equality row by category (negative: held as a constraint).
  Eigen::VectorXd weights_for(double target, double contact, double balance) const {
    Eigen::VectorXd w(ev_.equalities());
    for (const RowGroup& g : ev_.equality_groups()) {
      const double v = g.category == RowCategory::balance  ? balance
                       : g.category == RowCategory::target ? target
                                                           : contact;
      w.segment(g.first, g.count).setConstant(v);
    }
    return w;
  }

  // Inequality groups that hold a least-violation solution back: a QP multiplier of at least
  // 1e-3 of the largest one (joint limits included in the comparison, not in the list: a joint
  // at its limit is what "beyond reach" means).
  // With `contacts` false the contact rows (friction, centre of pressure, torsion) are left out: with
  // balance dropped they cannot hold a target back, and a multiplier on them is round-off.
  std::string blockers(const OptimizerOutcome& o, bool contacts) const {
    std::vector<std::pair<double, std::string>> found;
    if (o.inequality_multipliers.size() != ev_.inequalities()) return std::string();
    double largest = o.bound_multipliers.size() > 0 ? o.bound_multipliers.cwiseAbs().maxCoeff() : 0.0;
    if (o.inequality_multipliers.size() > 0) largest = std::max(largest, o.inequality_multipliers.maxCoeff());
    for (const RowGroup& g : ev_.inequality_groups()) {
      if (!contacts && g.category == RowCategory::contact) continue;
      const double lambda = o.inequality_multipliers.segment(g.first, g.count).maxCoeff();
      if (lambda > 1e-3 * largest && lambda > 1e-12) found.emplace_back(lambda, g.name);
    }
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::string text;
    for (std::size_t i = 0; i < found.size() && i < 3; ++i) text += (i ? ", " : "") + found[i].second;
    if (found.size() > 3) text += " and " + std::to_string(found.size() - 3) + " more";
    return text;
  }

  // The targets the evaluated point misses (beyond 10 tolerances), with what holds them back.
  void target_shortfalls(std::vector<Infeasibility>& out) const {
    for (const RowGroup& g : ev_.equality_groups()) {
      if (g.category != RowCategory::target) continue;
      const Eigen::VectorXd seg = ev_.equality.segment(g.first, g.count);
      const bool position = g.kind == RowKind::position;
      const double value = position ? seg.norm() * L_ : seg.norm();
      const double threshold = position ? 10.0 * settings_.position_tolerance : 10.0 * settings_.angle_tolerance;
      if (value <= threshold) continue;
      const std::string& label = P_.targets[static_cast<std::size_t>(g.source)].label;
      std::ostringstream os;
      os.precision(3);
      if (position && !blocked_by_.empty())
        os << label << " target cannot be reached: " << format_metres(value) << " short, held back by " << blocked_by_;
      else if (position)
        os << label << " target is " << format_metres(value) << " beyond reach";
      else
        os << label << " target orientation cannot be reached: off by " << value << " rad";
      out.push_back({g.name, value, os.str()});
    }
  }

  // The targets as least squares with balance and contacts held, from `zz` (evaluated there after):
  // whether every row but the targets' holds within `factor` tolerances.
  bool targets_in_balance(Eigen::VectorXd& zz, double factor, OptimizerOutcome& out) {
    out = run_least_violation(ev_, zz, weights_for(1.0, -1.0, -1.0), 1e-12);
    ev_.evaluate(zz, false);
    const Eigen::VectorXd eq_tol = equality_tolerances(ev_);
    bool held = !out.qp_infeasible;
    for (const RowGroup& g : ev_.equality_groups())
      if (g.category != RowCategory::target)
        for (int r = g.first; r < g.first + g.count; ++r)
          held = held && std::abs(ev_.equality[r]) <= factor * eq_tol[r];
    return held;
  }

  void infeasible(const std::vector<Infeasibility>& why, const Eigen::VectorXd& at) {
    result_.infeasibility = why;
    fill_result(ev_, at, result_);
  }

  // The targets are out of reach with balance dropped (`reach`, from z_kin): said so, or the
  // shortfall in balance where balance makes it longer.
  void explain_reach(const Eigen::VectorXd& z_kin, const OptimizerOutcome& kin, std::vector<Infeasibility> reach) {
    if (balance_present_) {
      // The same in balance: the shortfall a balanced manikin has.
      Eigen::VectorXd z_bal = z_kin;
      OptimizerOutcome a;
      if (targets_in_balance(z_bal, 1e3, a) && explain_balanced_shortfall(z_kin, kin, reach, z_bal, a)) return;
      ev_.evaluate(z_kin, false);
      blocked_by_ = blockers(kin, false);
    }
    infeasible(reach, z_kin);
  }

  // A balanced solve (z_bal, outcome a) next to the unbalanced one: true when it explained.
  bool explain_balanced_shortfall(const Eigen::VectorXd& z_kin, const OptimizerOutcome& kin,
                                  std::vector<Infeasibility>& reach, const Eigen::VectorXd& z_bal,
                                  const OptimizerOutcome& a) {
    // Balance holds the reach back only where it makes the shortfall longer than the arm's
    // reach alone does; a shortfall (about) as long as without balance is beyond reach from any
    // stance allowed, and is said so, whatever contact rows the balanced solve leans on (an
    // overhead target's balanced shortfall came out 0.108 m "held back by the centres of
    // pressure" where the unbalanced one was 0.107 m: a reach limit).
    std::vector<Infeasibility> in_balance;
    blocked_by_.clear();
    target_shortfalls(in_balance);
    bool balance_matters = false;
    for (const Infeasibility& b : in_balance) {
      double unbalanced = 0.0;
      for (const Infeasibility& k : reach)
        if (k.constraint == b.constraint) unbalanced = k.shortfall;
      balance_matters = balance_matters || b.shortfall > unbalanced + std::max(1e-3, 0.02 * unbalanced);
    }
    if (!balance_matters && !in_balance.empty()) {
      // Both solves are witnesses of how close the hand gets (a balanced posture meets every
      // kinematic constraint too); the closer one is reported, with its kinematic blockers
      // (the least-violation solve is local: at +0.16 m over the overhead reach boundary the
      // unbalanced one stopped 1 cm short of the balanced one).
      double kin_total = 0.0, bal_total = 0.0;
      for (const Infeasibility& k : reach) kin_total += k.shortfall;
      for (const Infeasibility& b : in_balance) bal_total += b.shortfall;
      const bool balanced_closer = bal_total <= kin_total;
      const Eigen::VectorXd& witness = balanced_closer ? z_bal : z_kin;
      ev_.evaluate(witness, false);
      blocked_by_ = blockers(balanced_closer ? a : kin, false);
      reach.clear();
      target_shortfalls(reach);
      infeasible(reach, witness);
      return true;
    }
    blocked_by_ = blockers(a, true);
    in_balance.clear();
    target_shortfalls(in_balance);
    if (in_balance.empty()) return false;
    infeasible(in_balance, z_bal);
    return true;
  }

  // The targets are met only by a body out of balance (a manikin leaning as a rigid body reaches
  // far). Is it the reach or the loads? Without its external loads, can a balanced body reach the
  // targets? If not, the targets lie beyond reach from the stance allowed: say first how far the
  // hands stay short in balance (with the loads), balance named as what holds them back (a clip
  // 1.5 m in front of fixed feet read "no balanced posture: the centre of mass and loads project
  // 0.284 m outside the support polygon", which hid that it is out of reach). If it can, the loads
  // are what cannot be balanced: stage B explains that by the support polygon. True when explained.
  bool explain_reach_in_balance(const Eigen::VectorXd& z, const Eigen::VectorXd& z_kin) {
    if (!reach_limited(z)) return false;
    Eigen::VectorXd z_reach = z;  // from the optimiser's end point, nearer balance than the leaning z_kin
    OptimizerOutcome a;
    // Held within 1e4 tolerances: the least-violation solve leaves the feet up to ~0.2 mm off here
    // (a diagnosis, not a posture that is used).
    if (targets_in_balance(z_reach, 1e4, a)) {
      const std::string others = blockers(a, false);  // the contact rows are what "balance" means here
      blocked_by_ = "balance (the centre of mass would leave the support polygon)" +
                    (others.empty() ? std::string() : ", " + others);
      std::vector<Infeasibility> in_balance;
      target_shortfalls(in_balance);
      if (!in_balance.empty()) {
        infeasible(in_balance, z_reach);
        return true;
      }
    }
    ev_.evaluate(z_kin, false);
    return false;
  }

  // Whether a balanced body stays short of the targets without the external loads.
  bool reach_limited(const Eigen::VectorXd& z) {
    if (!balance_present_ || P_.loads.empty()) return balance_present_;
    CompiledProblem bare = P_;
    bare.loads.clear();
    PostureEvaluator unloaded(ev_.model(), std::move(bare));
    Eigen::VectorXd z_bare = z;
    run_least_violation(unloaded, z_bare, weights_for(1.0, -1.0, -1.0), 1e-12);
    unloaded.evaluate(z_bare, false);
    bool limited = false;
    for (const RowGroup& g : unloaded.equality_groups())
      if (g.category == RowCategory::target && g.kind == RowKind::position)
        limited =
            limited || unloaded.equality.segment(g.first, g.count).norm() * L_ > 10.0 * settings_.position_tolerance;
    return limited;
  }

  // Stage B: the kinematics held, balance as a least-squares residual.
  void explain_balance(const Eigen::VectorXd& z_kin) {
    Eigen::VectorXd z_bal = z_kin;
    run_least_violation(ev_, z_bal, weights_for(-1.0, -1.0, 1.0), 1e-12);
    ev_.evaluate(z_bal, false);
    {
      const Eigen::VectorXd eq_tol = equality_tolerances(ev_);
      bool balanced = true;
      for (const RowGroup& g : ev_.equality_groups())
        if (g.category == RowCategory::balance)
          for (int r = g.first; r < g.first + g.count; ++r)
            balanced = balanced && std::abs(ev_.equality[r]) <= 10.0 * eq_tol[r];
      if (balanced) return;  // a balanced point exists: not an infeasible problem
    }
    // Where would a single floor reaction have to act? From the non-contact wrench (gravity and
    // loads): the needed centre of pressure on the floor, compared with the support polygon.
    const manikin::ManikinModel& m = ev_.model();
    Eigen::Vector3d F = m.total_mass() * P_.gravity;
    Eigen::Vector3d M = ev_.data.com.cross(F);
    const std::size_t n_contacts = P_.feet.size() + P_.supports.size();
    for (std::size_t i = n_contacts; i < ev_.wrenches.size(); ++i) {
      const manikin::ExternalWrench& w = ev_.wrenches[i];
      const Eigen::Vector3d x = manikin::wrench_application_point(m, ev_.data, w);
      F += w.force;
      M += x.cross(w.force) + w.torque;
    }
    std::ostringstream os;
    os.precision(3);
    double shortfall = 0.0;
    // Supporting hands on surfaces that can carry weight (normal within 60° of vertical) join the
    // feet: their contact points, projected onto the floor, are corners of the support polygon.
    bool vertical_supports = true;
    for (const CompiledSupport& s : P_.supports) vertical_supports = vertical_supports && s.normal.z() > 0.5;
    if (!P_.feet.empty() && vertical_supports && -F.z() > 1e-9) {
      shortfall = explain_support_polygon(F, M, os);
    } else if (-F.z() <= 1e-9) {
      os << "no balanced posture: the loads lift the body off its contacts (net vertical force " << F.z()
         << " N upwards)";
    } else {
      os << "no balanced posture within the contact limits";
    }
    result_.infeasibility.push_back({"balance", shortfall, os.str()});
    fill_result(ev_, z_bal, result_);
  }

  // The floor reaction's needed centre of pressure (from the non-contact force F and moment M
  // about the origin) against the support polygon and the friction available: the explanation
  // into `os`, the shortfall returned.
  double explain_support_polygon(const Eigen::Vector3d& F, const Eigen::Vector3d& M, std::ostringstream& os) const {
    const double h = P_.feet.front().floor;
    const Eigen::Vector3d Fc = -F, Mc = -M;
    const Eigen::Vector2d cop((h * Fc.x() - Mc.y()) / Fc.z(), (Mc.x() + h * Fc.y()) / Fc.z());
    std::vector<Eigen::Vector2d> corners;
    for (const CompiledFoot& f : P_.feet) add_sole_corners(ev_, f, corners);
    for (const CompiledSupport& s : P_.supports) {
      const Eigen::Vector3d& c = ev_.data.frame_position[static_cast<std::size_t>(s.frame)];
      corners.emplace_back(c.x(), c.y());
    }
    const double outside = polygon_signed_distance(convex_hull(corners), cop);
    const double horizontal = std::hypot(F.x(), F.y());
    double mu = 0.0;
    for (const CompiledFoot& f : P_.feet) mu = std::max(mu, f.mu);
    if (outside > 0.0) {
      os << "no balanced posture: the centre of mass and loads project " << format_metres(outside)
         << " outside the support polygon" << (P_.supports.empty() ? "" : " of the feet and the supporting hand");
      return outside;
    }
    if (horizontal > mu * -F.z()) {
      os << "no balanced posture: the horizontal load needs a friction coefficient of " << horizontal / -F.z()
         << ", more than the " << mu << " available";
      return horizontal / -F.z() - mu;
    }
    // By the numbers a floor reaction could balance the body: what the least-squares point
    // could not meet is named, so that a reader sees it is not the support polygon.
    os << "no balanced posture found although the centre of mass and loads project " << format_metres(-outside)
       << " inside the support polygon (friction needed " << horizontal / -F.z() << " of " << mu
       << "): the contact limits (centre of pressure, torsion) together with the other constraints";
    std::string held;
    int named = 0;
    for (const RowGroup& g : ev_.inequality_groups()) {
      const double v = ev_.inequality.segment(g.first, g.count).minCoeff() * g.si_scale;
      if (v < -1e-4 && named < 3) {
        std::ostringstream one;
        one.precision(2);
        one << g.name << " (" << -v << " " << unit_of(g.kind) << ")";
        held += (named++ ? ", " : "") + one.str();
      }
    }
    if (!held.empty()) os << "; violated there: " << held;
    return 0.0;
  }

  PostureEvaluator& ev_;
  const CompiledProblem& P_;
  const double L_;
  const SolverSettings& settings_;
  PostureResult& result_;
  bool balance_present_ = false;
  std::string blocked_by_;
};

}  // namespace

void diagnose(PostureEvaluator& ev, Eigen::VectorXd z, PostureResult& result) { Diagnosis(ev, result).run(z); }

}  // namespace marionette::posture::detail
