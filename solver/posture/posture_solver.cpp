#include "solver/posture/posture_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <sstream>

#include "solver/manikin/kinematics.hpp"
#include "solver/posture/internal/optimizers.hpp"
#include "solver/posture/internal/posture_diagnosis.hpp"
#include "solver/posture/internal/posture_evaluator.hpp"

namespace marionette::posture {

const char* status_name(PostureStatus status) {
  switch (status) {
    case PostureStatus::converged: return "converged";
    case PostureStatus::infeasible: return "infeasible";
    case PostureStatus::not_converged: return "not converged";
    case PostureStatus::invalid_input: return "invalid input";
  }
  return "?";
}

std::string failure_text(const PostureResult& result) {
  std::string text = std::string("posture ") + status_name(result.status) + ": " + result.message;
  for (const Infeasibility& inf : result.infeasibility)
    if (text.find(inf.explanation) == std::string::npos) text += "; " + inf.explanation;
  return text;
}

struct PostureSolver::Cache {};

PostureSolver::PostureSolver(const manikin::ManikinModel& model) : model_(&model), cache_(std::make_unique<Cache>()) {}
PostureSolver::~PostureSolver() = default;
PostureSolver::PostureSolver(PostureSolver&&) noexcept = default;
PostureSolver& PostureSolver::operator=(PostureSolver&&) noexcept = default;

PostureStart warm_start(const PostureResult& previous) {
  return {.configuration = previous.configuration,
          .contact_variables = previous.contact_variables,
          .previous_configuration = previous.configuration,
          .quasi_newton_model = previous.quasi_newton_model,
          .qp_active_rows = previous.qp_active_rows};
}

namespace detail {

const char* unit_of(RowKind kind) {
  switch (kind) {
    case RowKind::position:
    case RowKind::length: return "m";
    case RowKind::angle: return "rad";
    case RowKind::force: return "N";
    case RowKind::moment: return "N·m";
  }
  return "";
}

std::string format_metres(double v) {
  std::ostringstream os;
  os.precision(v < 0.1 ? 2 : 3);
  os << v << " m";
  return os.str();
}

double polygon_signed_distance(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  if (hull.size() < 3) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& v : hull) best = std::min(best, (v - p).norm());
    return best;
  }
  bool inside = true;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
    const Eigen::Vector2d e = b - a;
    const double cross = e.x() * (p - a).y() - e.y() * (p - a).x();
    if (cross < 0.0) inside = false;
    const double t = std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * e - p).norm());
  }
  return inside ? -best : best;
}

std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(),
            [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (pts.size() < 3) return pts;
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  std::size_t k = 0;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

void add_sole_corners(const PostureEvaluator& ev, const CompiledFoot& f, std::vector<Eigen::Vector2d>& corners) {
  const auto uf = static_cast<std::size_t>(f.frame);
  for (double x : {f.x_min, f.x_max})
    for (double y : {f.y_min, f.y_max}) {
      const Eigen::Vector3d c = ev.data.frame_position[uf] + ev.data.frame_rotation[uf] * Eigen::Vector3d(x, y, 0.0);
      corners.emplace_back(c.x(), c.y());
    }
}

void fill_result(PostureEvaluator& ev, const Eigen::VectorXd& z, PostureResult& result) {
  const manikin::ManikinModel& m = ev.model();
  const detail::CompiledProblem& P = ev.problem();
  ev.evaluate(z, true);
  Eigen::VectorXd q, contact;
  ev.from_scaled(z, q, contact);
  result.configuration = q;
  result.contact_variables = contact;
  result.joint_torques = ev.data.tau;
  result.joint_loads.setZero(m.dof());
  for (int i = manikin::kExteriorDof; i < m.dof(); ++i) result.joint_loads[i] = m.load(i, ev.data.tau[i]);
  result.centre_of_mass = ev.data.com;
  result.balance_residual = ev.data.tau.head<6>();
  result.comfort = ev.terms;
  result.contacts.clear();
  std::size_t k = 0;
  for (const detail::CompiledFoot& f : P.feet) {
    const manikin::ExternalWrench& w = ev.wrenches[k++];
    const Eigen::Matrix3d& R = ev.data.frame_rotation[static_cast<std::size_t>(f.frame)];
    const Eigen::Vector3d& p = ev.data.frame_position[static_cast<std::size_t>(f.frame)];
    ContactWrenchResult c{f.label, m.frame(f.frame).name, w.force, w.torque, Eigen::Vector3d::Zero(), p};
    const Eigen::Vector3d ml = R.transpose() * w.torque;
    const double fz = (R.transpose() * w.force).z();
    c.centre_of_pressure = fz > 1e-9 ? Eigen::Vector3d(p + R * Eigen::Vector3d(-ml.y() / fz, ml.x() / fz, 0.0)) : p;
    result.contacts.push_back(c);
  }
  // The balance margin: how far the feet's centre of pressure (their reactions' f_z-weighted
  // centres of pressure) lies inside the convex hull of the soles, in the floor plane.
  result.balance_margin.reset();
  {
    std::vector<Eigen::Vector2d> corners;
    Eigen::Vector2d cop = Eigen::Vector2d::Zero();
    double fz = 0.0;
    for (std::size_t i = 0; i < P.feet.size(); ++i) {
      add_sole_corners(ev, P.feet[i], corners);
      const double f_i = std::max(0.0, result.contacts[i].force.z());
      cop += f_i * result.contacts[i].centre_of_pressure.head<2>();
      fz += f_i;
    }
    if (fz > 1e-9 && corners.size() >= 3)
      result.balance_margin = -polygon_signed_distance(convex_hull(corners), cop / fz);
  }
  for (const detail::CompiledSupport& s : P.supports) {
    const manikin::ExternalWrench& w = ev.wrenches[k++];
    const Eigen::Vector3d& p = ev.data.frame_position[static_cast<std::size_t>(s.frame)];
    result.contacts.push_back({s.label, m.frame(s.frame).name, w.force, Eigen::Vector3d::Zero(), p, p});
  }
  result.loads.clear();
  for (std::size_t i = 0; i < P.loads.size(); ++i) {
    const manikin::ExternalWrench& w = ev.wrenches[k++];
    const detail::CompiledLoad& l = P.loads[i];
    const std::string& link = m.link_name(manikin::wrench_link(m, w));
    result.loads.push_back({l.label, l.kind, l.source, l.frame >= 0 ? m.frame(l.frame).name : link, link,
                            manikin::wrench_application_point(m, ev.data, w), w.force, w.torque});
  }
  result.residuals.clear();
  for (const RowGroup& g : ev.equality_groups()) {
    const double v = ev.equality.segment(g.first, g.count).cwiseAbs().maxCoeff() * g.si_scale;
    result.residuals.push_back({g.name, true, v, unit_of(g.kind)});
  }
  for (const RowGroup& g : ev.inequality_groups()) {
    const double v = std::max(0.0, -ev.inequality.segment(g.first, g.count).minCoeff()) * g.si_scale;
    result.residuals.push_back({g.name, false, v, unit_of(g.kind)});
  }
  const Eigen::VectorXd eq_tol = detail::equality_tolerances(ev);
  const Eigen::VectorXd in_tol = detail::inequality_tolerances(ev);
  detail::feasible(ev, eq_tol, in_tol, &result.max_equality_violation, &result.max_inequality_violation);
  // Clearance per link: the nearest checked obstacle or trunk capsule.
  result.clearances.clear();
  const auto& capsules = m.capsules();
  for (std::size_t p = 0; p < P.pairs.size(); ++p) {
    const detail::ClearancePair& pair = P.pairs[p];
    const std::string& link = m.link_name(capsules[static_cast<std::size_t>(pair.capsule)].link);
    const std::string other = pair.obstacle >= 0
                                  ? P.world->name(static_cast<ObstacleId>(pair.obstacle))
                                  : "self:" + m.link_name(capsules[static_cast<std::size_t>(pair.other_capsule)].link);
    auto it = std::find_if(result.clearances.begin(), result.clearances.end(),
                           [&](const LinkClearance& c) { return c.link == link; });
    if (it == result.clearances.end()) {
      result.clearances.push_back({link, other, ev.pair_distance[p]});
    } else if (ev.pair_distance[p] < it->distance) {
      it->nearest = other;
      it->distance = ev.pair_distance[p];
    }
  }
}

}  // namespace detail

namespace {

using detail::PostureEvaluator;
using detail::RowGroup;
using detail::RowKind;

// The constraint group that the evaluated point violates most, relative to its tolerance, with its
// violation in SI units ("right hand position off by 0.12 m"), or "" when every row is met.
std::string most_violated(const PostureEvaluator& ev, const Eigen::VectorXd& eq_tol, const Eigen::VectorXd& in_tol) {
  const RowGroup* worst = nullptr;
  double worst_ratio = 1.0, worst_value = 0.0;
  const auto consider = [&](const RowGroup& g, double violation, double tolerance) {
    if (violation / tolerance > worst_ratio) {
      worst_ratio = violation / tolerance;
      worst_value = violation;
      worst = &g;
    }
  };
  for (const RowGroup& g : ev.equality_groups())
    for (int r = g.first; r < g.first + g.count; ++r) consider(g, std::abs(ev.equality[r]), eq_tol[r]);
  for (const RowGroup& g : ev.inequality_groups())
    for (int r = g.first; r < g.first + g.count; ++r) consider(g, -ev.inequality[r], in_tol[r]);
  if (worst == nullptr) return "";
  std::ostringstream os;
  os.precision(3);
  os << worst->name << " off by " << worst_value * worst->si_scale << " " << unit_of(worst->kind);
  return os.str();
}

// No feasible point and no explanation asked for (the caller retries another way): the
// least-violation point z_lv's worst row.
PostureResult unexplained(PostureEvaluator& ev, const Eigen::VectorXd& z_lv, const Eigen::VectorXd& eq_tol,
                          const Eigen::VectorXd& in_tol, PostureResult result) {
  std::ostringstream os;
  os << "no posture meets every constraint";
  if (const std::string worst = most_violated(ev, eq_tol, in_tol); !worst.empty()) os << " (closest: " << worst << ")";
  os << "; not explained further";
  result.status = PostureStatus::infeasible;
  result.message = os.str();
  detail::fill_result(ev, z_lv, result);
  return result;
}

// The diagnosis from the optimiser's end point z (feet held there, unlike the least-violation
// point): an infeasible result, or nothing when it found the problem feasible after all.
std::optional<PostureResult> diagnosis(PostureEvaluator& ev, const Eigen::VectorXd& z, const PostureResult& result) {
  PostureResult diagnosis = result;
  detail::diagnose(ev, z, diagnosis);
  if (diagnosis.infeasibility.empty()) return std::nullopt;
  diagnosis.status = PostureStatus::infeasible;
  diagnosis.message = diagnosis.infeasibility.front().explanation;
  for (std::size_t i = 1; i < diagnosis.infeasibility.size(); ++i)
    diagnosis.message += "; " + diagnosis.infeasibility[i].explanation;
  return diagnosis;
}

// The result of the optimiser's end point z: converged, or not converged with why.
PostureResult finish(PostureEvaluator& ev, const Eigen::VectorXd& z, detail::OptimizerOutcome& outcome,
                     const detail::SqpOptions& sqp_options, PostureResult result) {
  detail::trace_line(
      sqp_options, "posture solve end: converged %d feasible %d iterations %d soc %d qn updates %d resets %d note '%s'",
      outcome.converged ? 1 : 0, outcome.feasible ? 1 : 0, result.iterations, outcome.second_order_corrections,
      outcome.quasi_newton_updates, outcome.quasi_newton_resets, outcome.note.c_str());
  if (outcome.converged && outcome.feasible) {
    result.status = PostureStatus::converged;
    result.message = "converged";
    result.quasi_newton_model = std::move(outcome.quasi_newton_model);
    result.qp_active_rows = std::move(outcome.active_rows);
    detail::fill_result(ev, z, result);
    return result;
  }
  result.status = PostureStatus::not_converged;
  // The status says "not converged"; the message says why, and for an infeasible end point which
  // constraint group it misses most and by how much (in SI units).
  result.message = (outcome.feasible ? "feasible, its optimum not certified: " : "") + outcome.note;
  if (outcome.wall_time_limit_hit) result.message += " (wall-time safety net hit)";
  detail::fill_result(ev, z, result);  // evaluates at z
  if (!outcome.feasible) {
    const std::string worst = most_violated(ev, detail::equality_tolerances(ev), detail::inequality_tolerances(ev));
    if (!worst.empty()) result.message += "; most violated: " + worst;
  }
  return result;
}

// The start configuration: the caller's, or the neutral posture standing over the fixed feet.
Result<Eigen::VectorXd> start_configuration(const manikin::ManikinModel& m, const PostureEvaluator& ev,
                                            const PostureStart& start) {
  if (start.configuration.size() == m.dof() && start.configuration.allFinite()) return start.configuration;
  if (start.configuration.size() != 0) return Error{"start configuration has the wrong size or is not finite"};
  Eigen::VectorXd q0 = m.neutral_configuration();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  int fixed = 0;
  for (const detail::CompiledFoot& f : ev.problem().feet)
    if (!f.sliding) {
      centre += Eigen::Vector3d(f.x, f.y, f.floor);
      yaw += f.yaw;
      ++fixed;
    }
  if (fixed > 0) {
    centre /= fixed;
    yaw /= fixed;
  } else if (!ev.problem().feet.empty()) {
    centre.z() = ev.problem().feet.front().floor;
  }
  manikin::place_standing(m, q0, centre, yaw);
  return q0;
}

// The SQP's options: the A/B switches and the trace from the problem's settings, the model and
// active set carried from the start.
detail::SqpOptions sqp_options_for(const PostureProblem& problem, const PostureStart& start) {
  detail::SqpOptions o;
  o.quasi_newton = problem.settings.quasi_newton;
  o.warm_correction = problem.settings.warm_correction;
  o.guess_active_set = problem.settings.guess_active_set;
  o.trace = problem.settings.trace;
  o.initial_model = start.quasi_newton_model.size() > 0 ? &start.quasi_newton_model : nullptr;
  o.initial_active_rows = &start.qp_active_rows;
  return o;
}

void trace_problem(const detail::SqpOptions& o, const PostureProblem& problem, const PostureEvaluator& ev) {
  if (!o.trace) return;
  detail::trace_line(o, "posture solve: %zu targets, %zu guided, %zu supports, %zu loads, %d eq, %d ineq, %d vars",
                     problem.frame_targets.size(), problem.guided_points.size(), problem.supports.size(),
                     problem.loads.size(), ev.equalities(), ev.inequalities(), ev.variables());
  for (const auto& t : problem.frame_targets)
    detail::trace_line(o, "  target %s %s at (%.4f %.4f %.4f) freedom %d", t.label.c_str(), t.frame.c_str(),
                       t.target.translation().x(), t.target.translation().y(), t.target.translation().z(),
                       static_cast<int>(t.rotation));
  for (const auto& g : problem.guided_points)
    detail::trace_line(o, "  guided %s %s to (%.4f %.4f %.4f) tol %.4f", g.label.c_str(), g.frame.c_str(), g.guide.x(),
                       g.guide.y(), g.guide.z(), g.tolerance);
}

// A compile error as a result: contradictory targets are an infeasible problem, the rest invalid input.
PostureResult compile_failure(PostureResult result, const Error& error) {
  if (error.message.rfind("contradictory", 0) == 0) {
    result.status = PostureStatus::infeasible;
    result.infeasibility.push_back({"targets", error.amount, error.message});
  } else {
    result.status = PostureStatus::invalid_input;
  }
  result.message = error.message;
  return result;
}

}  // namespace

// One solve: compile, start, optimise; on a failure without a feasible point, look for one
// (least squares on every equality, inequalities kept) and start again from there, or explain
// why there is none.
PostureResult PostureSolver::solve(const PostureProblem& problem, const PostureStart& start) {
  PostureResult result;
  result.optimizer = problem.settings.optimizer;
  const manikin::ManikinModel& m = *model_;
  auto compiled = PostureEvaluator::compile(m, problem);
  if (!compiled) return compile_failure(std::move(result), compiled.error());
  PostureEvaluator ev(m, std::move(compiled.value()));
  Result<Eigen::VectorXd> start_q = start_configuration(m, ev, start);
  if (!start_q) {
    result.status = PostureStatus::invalid_input;
    result.message = start_q.error().message;
    return result;
  }
  const Eigen::VectorXd& q0 = start_q.value();
  ev.set_previous_configuration(start.previous_configuration.size() == m.dof() ? start.previous_configuration : q0);
  Eigen::VectorXd contact0 = start.contact_variables;
  if (contact0.size() != ev.contact_variable_count() || !contact0.allFinite())
    contact0 = ev.default_contact_variables(q0);
  Eigen::VectorXd z;
  ev.to_scaled(q0, contact0, z);
  // Locked joints: both bounds at the start value.
  for (int j : ev.problem().locked) {
    const_cast<Eigen::VectorXd&>(ev.lower_bounds())[j] = z[j];
    const_cast<Eigen::VectorXd&>(ev.upper_bounds())[j] = z[j];
  }

  detail::SqpOptions sqp_options = sqp_options_for(problem, start);
  const auto optimise = [&](Eigen::VectorXd& zz) {
    return problem.settings.optimizer == OptimizerKind::nlopt_slsqp ? detail::run_slsqp(ev, zz)
                                                                    : detail::run_sqp(ev, zz, sqp_options);
  };
  trace_problem(sqp_options, problem, ev);
  detail::OptimizerOutcome outcome = optimise(z);
  result.iterations = outcome.iterations;
  result.evaluations = outcome.evaluations;
  result.wall_time_limit_hit = outcome.wall_time_limit_hit;
  if (!outcome.converged && !outcome.feasible && !outcome.wall_time_limit_hit) {
    Eigen::VectorXd z_lv = z;
    const detail::OptimizerOutcome lv =
        detail::run_least_violation(ev, z_lv, Eigen::VectorXd::Ones(ev.equalities()), 1e-12);
    result.iterations += lv.iterations;
    result.evaluations += lv.evaluations;
    ev.evaluate(z_lv, false);
    const Eigen::VectorXd eq_tol = detail::equality_tolerances(ev);
    const Eigen::VectorXd in_tol = detail::inequality_tolerances(ev);
    if (detail::feasible(ev, 100.0 * eq_tol, 100.0 * in_tol)) {
      z = z_lv;
      sqp_options.initial_model = nullptr;  // learnt along the path that failed
      outcome = optimise(z);
      result.iterations += outcome.iterations;
      result.evaluations += outcome.evaluations;
      result.wall_time_limit_hit = result.wall_time_limit_hit || outcome.wall_time_limit_hit;
    } else if (!problem.settings.explain_infeasibility) {
      return unexplained(ev, z_lv, eq_tol, in_tol, std::move(result));
    } else if (std::optional<PostureResult> d = diagnosis(ev, z, result)) {
      return std::move(*d);
    }
  }
  return finish(ev, z, outcome, sqp_options, std::move(result));
}

}  // namespace marionette::posture
