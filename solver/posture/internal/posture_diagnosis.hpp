// Internal: what PostureSolver::solve (posture_solver.cpp) and the diagnosis of an infeasible
// problem (posture_diagnosis.cpp) share — the result of a solved point, the diagnosis, and the
// support-polygon geometry both use.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "solver/posture/internal/posture_evaluator.hpp"
#include "solver/posture/posture_result.hpp"

namespace marionette::posture::detail {

// "m", "rad", "N", "N·m" for a row kind.
const char* unit_of(RowKind kind);
// "0.12 m" (two significant digits below 0.1 m, three above).
std::string format_metres(double v);
// Distance from p to the convex polygon `hull` (counter-clockwise), negative inside.
double polygon_signed_distance(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p);
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> pts);
// The four corners of foot f's sole (its contact rectangle at the evaluated posture), in the
// floor plane, appended to `corners`.
void add_sole_corners(const PostureEvaluator& ev, const CompiledFoot& f, std::vector<Eigen::Vector2d>& corners);
// The result at z: configuration, torques, contacts, loads, residuals, clearances, balance margin.
void fill_result(PostureEvaluator& ev, const Eigen::VectorXd& z, PostureResult& result);
// Why is the problem infeasible? Fills result.infeasibility (and the result at the witness point);
// leaves it empty when a feasible point is found after all.
void diagnose(PostureEvaluator& ev, Eigen::VectorXd z, PostureResult& result);

}  // namespace marionette::posture::detail
