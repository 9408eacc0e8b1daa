#include "solver/posture/internal/optimizers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

#include "solver/posture/internal/sqp_state.hpp"

namespace marionette::posture::detail {

namespace {

double row_tolerance(RowKind kind, const SolverSettings& s, double length) {
  switch (kind) {
    case RowKind::position:
    case RowKind::length: return s.position_tolerance / length;
    case RowKind::angle: return s.angle_tolerance;
    case RowKind::force:
    case RowKind::moment: return s.force_tolerance;
  }
  return s.position_tolerance / length;
}

Eigen::VectorXd tolerances(const std::vector<RowGroup>& groups, int rows, const SolverSettings& s, double length) {
  Eigen::VectorXd tol(rows);
  for (const RowGroup& g : groups) tol.segment(g.first, g.count).setConstant(row_tolerance(g.kind, s, length));
  return tol;
}

}  // namespace

Eigen::VectorXd equality_tolerances(const PostureEvaluator& ev) {
  return tolerances(ev.equality_groups(), ev.equalities(), ev.problem().settings, ev.length_scale());
}

Eigen::VectorXd inequality_tolerances(const PostureEvaluator& ev) {
  return tolerances(ev.inequality_groups(), ev.inequalities(), ev.problem().settings, ev.length_scale());
}

bool feasible(const PostureEvaluator& ev, const Eigen::VectorXd& eq_tol, const Eigen::VectorXd& in_tol,
              double* worst_equality, double* worst_inequality) {
  double we = 0.0, wi = 0.0;
  bool ok = true;
  for (int r = 0; r < ev.equalities(); ++r) {
    we = std::max(we, std::abs(ev.equality[r]));
    if (std::abs(ev.equality[r]) > eq_tol[r]) ok = false;
  }
  for (int r = 0; r < ev.inequalities(); ++r) {
    wi = std::max(wi, -ev.inequality[r]);
    if (ev.inequality[r] < -in_tol[r]) ok = false;
  }
  if (worst_equality) *worst_equality = we;
  if (worst_inequality) *worst_inequality = std::max(0.0, wi);
  return ok;
}

void clamp_into_bounds(const PostureEvaluator& ev, Eigen::VectorXd& z) {
  z = z.cwiseMax(ev.lower_bounds()).cwiseMin(ev.upper_bounds());
}

void trace_line(const SqpOptions& options, const char* format, ...) {
  if (!options.trace) return;
  char buffer[512];
  va_list args;
  va_start(args, format);
  const int length = std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  if (length < 0) return;
  options.trace(std::string(buffer, static_cast<std::size_t>(std::min<int>(length, sizeof buffer - 1))));
}

OptimizerOutcome run_sqp(PostureEvaluator& evaluator, Eigen::VectorXd& z, const SqpOptions& options) {
  return sqp(evaluator, z, nullptr, 1.0, options);
}

OptimizerOutcome run_least_violation(PostureEvaluator& evaluator, Eigen::VectorXd& z,
                                     const Eigen::VectorXd& row_weights, double comfort_weight) {
  return sqp(evaluator, z, &row_weights, comfort_weight, SqpOptions{});
}

}  // namespace marionette::posture::detail
