// NLopt SLSQP through the C API (internal/optimizers.hpp: run_slsqp): no C++ exceptions to translate.
#include <nlopt.h>

#include <cmath>
#include <string>
#include <vector>

#include "solver/posture/internal/optimizers.hpp"

namespace marionette::posture::detail {

namespace {

struct NloptContext {
  PostureEvaluator* ev = nullptr;
  Eigen::VectorXd last;
  bool has_last = false;
  bool last_had_derivatives = false;
  int evaluations = 0;
  bool failed = false;
};

void ensure_evaluated(NloptContext& c, unsigned n, const double* x, bool derivatives) {
  Eigen::Map<const Eigen::VectorXd> xv(x, static_cast<Eigen::Index>(n));
  if (c.has_last && (!derivatives || c.last_had_derivatives) && c.last == xv) return;
  c.last = xv;
  c.has_last = true;
  c.last_had_derivatives = derivatives;
  if (!c.ev->evaluate(c.last, derivatives)) c.failed = true;
  ++c.evaluations;
}

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<NloptContext*>(data);
  ensure_evaluated(c, n, x, grad != nullptr);
  if (grad) Eigen::Map<Eigen::VectorXd>(grad, static_cast<Eigen::Index>(n)) = c.ev->gradient;
  return c.ev->cost;
}

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void nlopt_equalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<NloptContext*>(data);
  ensure_evaluated(c, n, x, grad != nullptr);
  Eigen::Map<Eigen::VectorXd>(result, static_cast<Eigen::Index>(m)) = c.ev->equality;
  if (grad) Eigen::Map<RowMajor>(grad, m, n) = c.ev->equality_jacobian;
}

void nlopt_inequalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<NloptContext*>(data);
  ensure_evaluated(c, n, x, grad != nullptr);
  // NLopt's convention is fc(x) <= 0.
  Eigen::Map<Eigen::VectorXd>(result, static_cast<Eigen::Index>(m)) = -c.ev->inequality;
  if (grad) Eigen::Map<RowMajor>(grad, m, n) = -c.ev->inequality_jacobian;
}

}  // namespace

OptimizerOutcome run_slsqp(PostureEvaluator& ev, Eigen::VectorXd& z) {
  const SolverSettings& settings = ev.problem().settings;
  const unsigned n = static_cast<unsigned>(ev.variables());
  OptimizerOutcome out;
  clamp_into_bounds(ev, z);
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, n);
  if (!opt) {
    out.note = "nlopt_create failed";
    return out;
  }
  NloptContext context;
  context.ev = &ev;
  std::vector<double> lo(ev.lower_bounds().data(), ev.lower_bounds().data() + n);
  std::vector<double> hi(ev.upper_bounds().data(), ev.upper_bounds().data() + n);
  for (unsigned i = 0; i < n; ++i) {
    if (!std::isfinite(lo[i])) lo[i] = -HUGE_VAL;
    if (!std::isfinite(hi[i])) hi[i] = HUGE_VAL;
  }
  nlopt_set_lower_bounds(opt, lo.data());
  nlopt_set_upper_bounds(opt, hi.data());
  nlopt_set_min_objective(opt, nlopt_objective, &context);
  const Eigen::VectorXd eq_tol = equality_tolerances(ev);
  const Eigen::VectorXd in_tol = inequality_tolerances(ev);
  // NLopt stops when its own tolerance is met; ask for a tenth of ours, then check ourselves.
  const Eigen::VectorXd eq_tol_nlopt = 0.1 * eq_tol;
  const Eigen::VectorXd in_tol_nlopt = 0.1 * in_tol;
  if (ev.equalities() > 0)
    nlopt_add_equality_mconstraint(opt, static_cast<unsigned>(ev.equalities()), nlopt_equalities, &context,
                                   eq_tol_nlopt.data());
  if (ev.inequalities() > 0)
    nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(ev.inequalities()), nlopt_inequalities, &context,
                                     in_tol_nlopt.data());
  nlopt_set_ftol_rel(opt, settings.optimality_tolerance * settings.optimality_tolerance);
  nlopt_set_xtol_rel(opt, 1e-12);
  nlopt_set_maxeval(opt, 10 * settings.max_iterations);
  nlopt_set_maxtime(opt, settings.wall_time_limit);
  std::vector<double> x(z.data(), z.data() + n);
  double f = 0.0;
  const nlopt_result r = nlopt_optimize(opt, x.data(), &f);
  nlopt_destroy(opt);
  z = Eigen::Map<Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(n));
  ev.evaluate(z, true);
  out.evaluations = context.evaluations + 1;
  out.iterations = context.evaluations;
  out.wall_time_limit_hit = r == NLOPT_MAXTIME_REACHED;
  // NLopt may report success with constraints still violated (nlopt#552): check ourselves.
  out.feasible = feasible(ev, eq_tol, in_tol);
  out.converged = out.feasible && r > 0 && r != NLOPT_MAXEVAL_REACHED && r != NLOPT_MAXTIME_REACHED;
  out.note = std::string("nlopt result ") + nlopt_result_to_string(r);
  if (r == NLOPT_ROUNDOFF_LIMITED && out.feasible) out.converged = true;
  return out;
}

}  // namespace marionette::posture::detail
