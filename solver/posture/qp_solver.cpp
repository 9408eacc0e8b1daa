#include "solver/posture/qp_solver.hpp"

#include <cmath>
#include <limits>

namespace marionette::posture {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-14;
constexpr double kViolation = 1e-11;  // a constraint is violated below this slack
// Working sets tried from a guessed active set before the full method: the guess, then up to five
// corrections (rows with a negative multiplier dropped, violated rows taken in). Each costs a
// block update (~0.1 M instructions at n = 65), the full method about 1.5 M; 3 -> 6 took the 10 MPa
// push from 82 to 69 full inequality phases, 10 gave 68.
constexpr int kGuessAttempts = 6;
}  // namespace

void DenseQpSolver::normal(int k, Eigen::VectorXd& out) const {
  if (k < n_eq_) {
    out = A_eq_->row(k).transpose();
  } else if (k < n_eq_ + n_in_) {
    out = A_in_->row(k - n_eq_).transpose();
  } else {
    const int b = k - n_eq_ - n_in_;
    out.setZero();
    out[b / 2] = (b % 2 == 0) ? 1.0 : -1.0;
  }
}

double DenseQpSolver::slack(int k, const Eigen::VectorXd& x) const {
  if (k < n_eq_) return A_eq_->row(k).dot(x) - (*b_eq_)[k];
  if (k < n_eq_ + n_in_) return A_in_->row(k - n_eq_).dot(x) - (*b_in_)[k - n_eq_];
  const int b = k - n_eq_ - n_in_;
  const int i = b / 2;
  return (b % 2 == 0) ? x[i] - (*lo_)[i] : (*hi_)[i] - x[i];
}

double DenseQpSolver::rhs(int k) const {
  if (k < n_eq_) return (*b_eq_)[k];
  if (k < n_eq_ + n_in_) return (*b_in_)[k - n_eq_];
  const int b = k - n_eq_ - n_in_;
  return (b % 2 == 0) ? (*lo_)[b / 2] : -(*hi_)[b / 2];  // an upper bound: -x >= -hi
}

bool DenseQpSolver::add_constraint(Eigen::VectorXd& d) {
  const int n = n_;
  // n active constraints already span the space: another one is dependent on them.
  if (iq_ >= n) return false;
  for (int j = n - 1; j >= iq_ + 1; --j) {
    double cc = d[j - 1];
    double ss = d[j];
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    d[j] = 0.0;
    ss /= h;
    cc /= h;
    if (cc < 0.0) {
      cc = -cc;
      ss = -ss;
      d[j - 1] = -h;
    } else {
      d[j - 1] = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = 0; k < n; ++k) {
      const double t1 = J_(k, j - 1);
      const double t2 = J_(k, j);
      J_(k, j - 1) = t1 * cc + t2 * ss;
      J_(k, j) = xny * (t1 + J_(k, j - 1)) - t2;
    }
  }
  ++iq_;
  R_.col(iq_ - 1).head(iq_) = d.head(iq_);
  if (std::abs(d[iq_ - 1]) <= kEps * r_norm_) return false;
  r_norm_ = std::max(r_norm_, std::abs(d[iq_ - 1]));
  return true;
}

void DenseQpSolver::delete_constraint(int qq) {
  const int n = n_;
  is_active_[static_cast<std::size_t>(active_[static_cast<std::size_t>(qq)])] = 0;
  for (int i = qq; i < iq_ - 1; ++i) {
    active_[static_cast<std::size_t>(i)] = active_[static_cast<std::size_t>(i) + 1];
    u_[i] = u_[i + 1];
    R_.col(i) = R_.col(i + 1);
  }
  active_[static_cast<std::size_t>(iq_) - 1] = active_[static_cast<std::size_t>(iq_)];
  u_[iq_ - 1] = u_[iq_];
  active_[static_cast<std::size_t>(iq_)] = -1;
  u_[iq_] = 0.0;
  for (int j = 0; j < iq_; ++j) R_(j, iq_ - 1) = 0.0;
  --iq_;
  if (iq_ == 0) return;
  for (int j = qq; j < iq_; ++j) {
    double cc = R_(j, j);
    double ss = R_(j + 1, j);
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    cc /= h;
    ss /= h;
    R_(j + 1, j) = 0.0;
    if (cc < 0.0) {
      R_(j, j) = -h;
      cc = -cc;
      ss = -ss;
    } else {
      R_(j, j) = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = j + 1; k < iq_; ++k) {
      const double t1 = R_(j, k);
      const double t2 = R_(j + 1, k);
      R_(j, k) = t1 * cc + t2 * ss;
      R_(j + 1, k) = xny * (t1 + R_(j, k)) - t2;
    }
    for (int k = 0; k < n; ++k) {
      const double t1 = J_(k, j);
      const double t2 = J_(k, j + 1);
      J_(k, j) = t1 * cc + t2 * ss;
      J_(k, j + 1) = xny * (J_(k, j) + t1) - t2;
    }
  }
}

bool DenseQpSolver::solve_equalities(const Eigen::VectorXd& g, Eigen::VectorXd& x, bool reuse) {
  const int n = n_, m = n_eq_;
  if (m > n) return false;  // more equalities than unknowns
  // M = L⁻¹ A_eqᵀ = Q [R; 0].
  if (!reuse) {
    M_ = A_eq_->transpose();
    llt_.matrixL().solveInPlace(M_);
    qr_.compute(M_);
  }
  const Eigen::MatrixXd& qr = qr_.matrixQR();
  // The dependence test of add_constraint, constraint by constraint.
  for (int i = 0; i < m; ++i) {
    const double rii = std::abs(qr(i, i));
    if (rii <= kEps * r_norm_) return false;
    r_norm_ = std::max(r_norm_, rii);
  }
  // In the variables y with x = L⁻ᵀ Q y the objective is ½|y|² + wᵀy with w = Qᵀ L⁻¹ g and the
  // equalities read Rᵀ y_1 = b_eq: y_1 = R⁻ᵀ b_eq, y_2 = -w_2; multipliers R u = y_1 + w_1.
  w_ = g;
  llt_.matrixL().solveInPlace(w_);
  w_.applyOnTheLeft(qr_.householderQ().adjoint());
  const auto R = qr.topLeftCorner(m, m).triangularView<Eigen::Upper>();
  y_.resize(n);
  y_.head(m) = R.transpose().solve(*b_eq_);
  y_.tail(n - m) = -w_.tail(n - m);
  u_.head(m) = R.solve(y_.head(m) + w_.head(m));
  x = y_;
  x.applyOnTheLeft(qr_.householderQ());
  llt_.matrixU().solveInPlace(x);
  for (int i = 0; i < m; ++i) {
    active_[static_cast<std::size_t>(i)] = i;
    is_active_[static_cast<std::size_t>(i)] = 1;
  }
  iq_ = m;
  return true;
}

void DenseQpSolver::form_factors() {
  if (factors_cached_) {  // same H and A_eq as the call that formed them (see solve)
    J_ = cached_J_;
    R_ = cached_R_;
    factors_ready_ = true;
    return;
  }
  const int n = n_, m = iq_;
  J_.setIdentity(n, n);
  llt_.matrixU().solveInPlace(J_);
  R_.setZero(n, n);
  if (m > 0) {
    J_.applyOnTheRight(qr_.householderQ());
    R_.topLeftCorner(m, m) = qr_.matrixQR().topLeftCorner(m, m).triangularView<Eigen::Upper>();
  }
  factors_ready_ = true;
  if (cache_valid_) {  // this call's H and A_eq are cached: keep the factors for a call with the same
    cached_J_ = J_;
    cached_R_ = R_;
    factors_cached_ = true;
  }
}

bool DenseQpSolver::solve_on_last_active_set(const Eigen::VectorXd& g, Eigen::VectorXd& x) {
  const int n = n_, q = iq_;
  // Right-hand sides of the active rows, normal·x = rhs (an upper bound's normal is -e_i).
  active_rhs_.resize(q);
  for (int pos = 0; pos < q; ++pos) active_rhs_[pos] = rhs(active_[static_cast<std::size_t>(pos)]);
  // x = J y with JᵀHJ = I and the active normals' Jᵀ N = [R; 0]: Rᵀ y_1 = rhs, y_2 = -(Jᵀg)_2,
  // multipliers R u = y_1 + (Jᵀg)_1.
  const auto R = R_.topLeftCorner(q, q).triangularView<Eigen::Upper>();
  active_w_.noalias() = J_.transpose() * g;
  active_y_.resize(n);
  active_y_.head(q) = R.transpose().solve(active_rhs_);
  active_y_.tail(n - q) = -active_w_.tail(n - q);
  active_u_ = R.solve(active_y_.head(q) + active_w_.head(q));
  for (int pos = n_eq_; pos < q; ++pos)
    if (!(active_u_[pos] >= 0.0)) return false;
  Eigen::VectorXd& candidate = active_x_;  // workspace: no allocation once sized
  candidate.noalias() = J_ * active_y_;
  if (!candidate.allFinite()) return false;
  if (violated_rows(candidate, is_active_, nullptr) > 0) return false;
  x = candidate;
  u_.head(q) = active_u_;
  return true;
}

bool DenseQpSolver::solve_on_guessed_active_set(Eigen::VectorXd& x) {
  // After solve_equalities: L⁻¹ A_eqᵀ = Q [R₁₁; 0] (qr_) and w = Qᵀ L⁻¹ g (w_). The working set's
  // normals N extend it by a block update: Qᵀ L⁻¹ N = [R₁₂; B] and B = Q₂ [R₂₂; 0], so that
  // L⁻¹ [A_eqᵀ N] = Q diag(I, Q₂) [R₁₁ R₁₂; 0 R₂₂] — only the new columns are factored.
  const int n = n_, m = n_eq_;
  const int total = n_eq_ + n_in_ + 2 * n;
  const Eigen::MatrixXd& qr = qr_.matrixQR();
  std::vector<int>& work = guess_work_;
  work.clear();
  for (int offset : guess_) work.push_back(n_eq_ + offset);
  for (int attempt = 0; attempt < kGuessAttempts; ++attempt) {
    const int a = static_cast<int>(work.size()), q = m + a;
    if (q > n) return false;
    guess_mark_.assign(static_cast<std::size_t>(total), 0);
    // The working set's normals as columns and their right-hand sides.
    guess_M_.resize(n, a);
    guess_rhs_.resize(q);
    guess_rhs_.head(m) = *b_eq_;
    for (int j = 0; j < a; ++j) {
      const int k = work[static_cast<std::size_t>(j)];
      guess_mark_[static_cast<std::size_t>(k)] = 1;
      normal(k, np_);
      guess_M_.col(j) = np_;
      guess_rhs_[m + j] = rhs(k);
    }
    guess_R_.setZero(q, q);
    guess_R_.topLeftCorner(m, m) = qr.topLeftCorner(m, m).triangularView<Eigen::Upper>();
    guess_y_ = w_;  // becomes diag(I, Q₂)ᵀ w
    if (a > 0) {    // (an empty working set — every guessed row dropped — is the equality phase's point)
      llt_.matrixL().solveInPlace(guess_M_);
      guess_M_.applyOnTheLeft(qr_.householderQ().adjoint());
      guess_R_.topRightCorner(m, a) = guess_M_.topRows(m);
      guess_qr_.compute(guess_M_.bottomRows(n - m));
      guess_R_.bottomRightCorner(a, a) = guess_qr_.matrixQR().topRows(a).triangularView<Eigen::Upper>();
      guess_y_.tail(n - m).applyOnTheLeft(guess_qr_.householderQ().adjoint());
    }
    // The same dependence test as add_constraint, column by column.
    double r_norm = 1.0;
    for (int i = 0; i < q; ++i) {
      const double rii = std::abs(guess_R_(i, i));
      if (rii <= kEps * r_norm) return false;
      r_norm = std::max(r_norm, rii);
    }
    // As solve_equalities: y_1 = R⁻ᵀ rhs, y_2 = -w_2, multipliers R u = y_1 + w_1.
    const Eigen::MatrixXd& R_full = guess_R_;
    const auto R = R_full.triangularView<Eigen::Upper>();
    guess_x_.resize(n);
    guess_x_.head(q) = R.transpose().solve(guess_rhs_);
    guess_u_ = R.solve(guess_x_.head(q) + guess_y_.head(q));
    guess_x_.tail(n - q) = -guess_y_.tail(n - q);
    if (a > 0) guess_x_.tail(n - m).applyOnTheLeft(guess_qr_.householderQ());
    guess_x_.applyOnTheLeft(qr_.householderQ());
    llt_.matrixU().solveInPlace(guess_x_);
    if (!guess_x_.allFinite() || !guess_u_.allFinite()) return false;
    // The KKT conditions: the working rows' multipliers >= 0, every other row satisfied.
    bool optimal = true;
    guess_next_.clear();
    for (int j = 0; j < a; ++j) {
      if (guess_u_[m + j] >= 0.0)
        guess_next_.push_back(work[static_cast<std::size_t>(j)]);
      else
        optimal = false;  // the row holds the solution back no more: dropped
    }
    // Violated rows are taken into the working set.
    if (violated_rows(guess_x_, guess_mark_, &guess_next_) > 0) optimal = false;
    if (!optimal) {
      std::swap(work, guess_next_);
      continue;
    }
    // The optimum: record the active set as the full method would leave it.
    x = guess_x_;
    u_.setZero(n + 1);
    u_.head(q) = guess_u_;
    for (int j = 0; j < a; ++j) {
      const int k = work[static_cast<std::size_t>(j)];
      active_[static_cast<std::size_t>(m + j)] = k;
      is_active_[static_cast<std::size_t>(k)] = 1;
    }
    iq_ = q;
    r_norm_ = r_norm;
    return true;
  }
  return false;
}

int DenseQpSolver::violated_rows(const Eigen::VectorXd& x, const std::vector<char>& skip, std::vector<int>* out) {
  slack_in_.noalias() = *A_in_ * x;
  slack_in_ -= *b_in_;
  const int total = n_eq_ + n_in_ + 2 * n_;
  int count = 0;
  for (int k = n_eq_; k < total; ++k) {
    if (!skip.empty() && skip[static_cast<std::size_t>(k)]) continue;
    double sl;
    if (k < n_eq_ + n_in_) {
      sl = slack_in_[k - n_eq_];
    } else {
      const int b = k - n_eq_ - n_in_;
      sl = (b % 2 == 0) ? x[b / 2] - (*lo_)[b / 2] : (*hi_)[b / 2] - x[b / 2];
    }
    if (sl < -kViolation) {
      ++count;
      if (out == nullptr) return count;
      out->push_back(k);
    }
  }
  return count;
}

void DenseQpSolver::remember_active_set() {
  guess_.clear();
  for (int pos = n_eq_; pos < iq_; ++pos) guess_.push_back(active_[static_cast<std::size_t>(pos)] - n_eq_);
  guess_n_ = n_;
  guess_n_in_ = n_in_;
  last_optimal_ = true;
}

std::vector<int> DenseQpSolver::active_rows() const { return last_optimal_ ? guess_ : std::vector<int>{}; }

void DenseQpSolver::guess_active_rows(const std::vector<int>& rows, int n, int n_in) {
  guess_.clear();
  guess_n_ = -1;
  for (int r : rows)
    if (r < 0 || r >= n_in + 2 * n) return;  // not of this shape: no guess
  guess_ = rows;
  guess_n_ = n;
  guess_n_in_ = n_in;
}

void DenseQpSolver::collect_multipliers() {
  lambda_eq_.setZero(n_eq_);
  lambda_in_.setZero(n_in_);
  lambda_bound_.setZero(n_);
  for (int pos = 0; pos < iq_; ++pos) {
    const int k = active_[static_cast<std::size_t>(pos)];
    if (k < n_eq_) {
      lambda_eq_[k] = u_[pos];
    } else if (k < n_eq_ + n_in_) {
      lambda_in_[k - n_eq_] = u_[pos];
    } else {
      const int b = k - n_eq_ - n_in_;
      lambda_bound_[b / 2] += (b % 2 == 0) ? u_[pos] : -u_[pos];
    }
  }
}

void DenseQpSolver::bind(const Eigen::MatrixXd& A_eq, const Eigen::VectorXd& b_eq, const Eigen::MatrixXd& A_in,
                         const Eigen::VectorXd& b_in, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, int n) {
  n_ = n;
  n_eq_ = static_cast<int>(A_eq.rows());
  n_in_ = static_cast<int>(A_in.rows());
  A_eq_ = &A_eq;
  b_eq_ = &b_eq;
  A_in_ = &A_in;
  b_in_ = &b_in;
  lo_ = &lo;
  hi_ = &hi;
}

void DenseQpSolver::reset_workspace() {
  const int n = n_;
  const int total = n_eq_ + n_in_ + 2 * n;
  d_.resize(n);
  z_.resize(n);
  r_.resize(n);
  np_.resize(n);
  u_.setZero(n + 1);
  active_.assign(static_cast<std::size_t>(n) + 1, -1);
  is_active_.assign(static_cast<std::size_t>(total), 0);
  excluded_.assign(static_cast<std::size_t>(total), 0);
  iq_ = 0;
  r_norm_ = 1.0;
  factors_ready_ = false;
}

void DenseQpSolver::step_directions(int k) {
  const int n = n_;
  normal(k, np_);
  d_.noalias() = J_.transpose() * np_;
  z_.noalias() = J_.rightCols(n - iq_) * d_.tail(n - iq_);
  if (iq_ > 0) r_.head(iq_) = R_.topLeftCorner(iq_, iq_).triangularView<Eigen::Upper>().solve(d_.head(iq_));
}

bool DenseQpSolver::add_equalities_one_at_a_time(const Eigen::VectorXd& g, Eigen::VectorXd& x) {
  const int n = n_;
  // J = L^{-T}: then Jᵀ H J = I.
  R_.setZero(n, n);
  J_.setIdentity(n, n);
  llt_.matrixU().solveInPlace(J_);
  factors_ready_ = true;
  x = -llt_.solve(g);
  // Equalities first, one at a time: full steps.
  for (int i = 0; i < n_eq_; ++i) {
    step_directions(i);
    double t2 = 0.0;
    const double zn = z_.dot(np_);
    if (z_.squaredNorm() > kEps) t2 = -slack(i, x) / zn;
    x += t2 * z_;
    u_[iq_] = t2;
    if (iq_ > 0) u_.head(iq_) -= t2 * r_.head(iq_);
    active_[static_cast<std::size_t>(iq_)] = i;
    is_active_[static_cast<std::size_t>(i)] = 1;
    if (!add_constraint(d_)) return false;
  }
  return true;
}

int DenseQpSolver::most_violated(const Eigen::VectorXd& x) {
  const int total = n_eq_ + n_in_ + 2 * n_;
  const Eigen::VectorXd& lo = *lo_;
  const Eigen::VectorXd& hi = *hi_;
  int ip = -1;
  double worst = -kViolation;
  // Inequality slacks in one matrix-vector product, bounds directly.
  slack_in_.noalias() = *A_in_ * x;
  slack_in_ -= *b_in_;
  for (int k = n_eq_; k < total; ++k) {
    if (is_active_[static_cast<std::size_t>(k)] || excluded_[static_cast<std::size_t>(k)]) continue;
    double s;
    if (k < n_eq_ + n_in_) {
      s = slack_in_[k - n_eq_];
    } else {
      const int b = k - n_eq_ - n_in_;
      s = (b % 2 == 0) ? x[b / 2] - lo[b / 2] : hi[b / 2] - x[b / 2];
    }
    if (s < worst) {
      worst = s;
      ip = k;
    }
  }
  return ip;
}

QpStatus DenseQpSolver::add_violated(int ip, Eigen::VectorXd& x) {
  const int n = n_;
  u_[iq_] = 0.0;
  bool added = false;
  while (!added) {
    if (++iterations_ > max_iterations) return QpStatus::iteration_limit;
    step_directions(ip);
    double t1 = kInf;
    int l = -1;
    for (int pos = n_eq_; pos < iq_; ++pos) {
      if (r_[pos] > kEps) {
        const double ratio = u_[pos] / r_[pos];
        if (ratio < t1) {
          t1 = ratio;
          l = pos;
        }
      }
    }
    const double zz = z_.squaredNorm();
    const double t2 = zz > kEps ? -slack(ip, x) / z_.dot(np_) : kInf;
    const double t = std::min(t1, t2);
    if (!std::isfinite(t)) return QpStatus::infeasible;
    if (!std::isfinite(t2)) {
      // Step in the dual space only.
      if (iq_ > 0) u_.head(iq_) -= t * r_.head(iq_);
      u_[iq_] += t;
      delete_constraint(l);
      continue;
    }
    x += t * z_;
    if (iq_ > 0) u_.head(iq_) -= t * r_.head(iq_);
    u_[iq_] += t;
    if (t == t2) {
      active_[static_cast<std::size_t>(iq_)] = ip;
      is_active_[static_cast<std::size_t>(ip)] = 1;
      const bool full = iq_ >= n;
      if (!add_constraint(d_)) {
        // Numerically dependent on the active set: drop it and never pick it again.
        if (!full) {
          --iq_;
          R_.col(iq_).setZero();
        }
        active_[static_cast<std::size_t>(iq_)] = -1;
        u_[iq_] = 0.0;
        is_active_[static_cast<std::size_t>(ip)] = 0;
        excluded_[static_cast<std::size_t>(ip)] = 1;
      }
      added = true;
    } else {
      delete_constraint(l);
    }
  }
  return QpStatus::optimal;
}

QpStatus DenseQpSolver::solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A_eq,
                              const Eigen::VectorXd& b_eq, const Eigen::MatrixXd& A_in, const Eigen::VectorXd& b_in,
                              const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::VectorXd& x) {
  bind(A_eq, b_eq, A_in, b_in, lo, hi, static_cast<int>(H.rows()));
  const int n = n_;
  iterations_ = 0;
  solved_on_guess_ = false;
  const bool have_guess =
      guess_active_set && block_equalities && n_eq_ > 0 && !guess_.empty() && guess_n_ == n_ && guess_n_in_ == n_in_;
  last_optimal_ = false;  // set by an optimal return (remember_active_set)

  // The same H and A_eq as the last call (the SQP's second-order correction): same factors.
  const bool reuse = cache_valid_ && block_equalities && n_eq_ > 0 && cached_H_.rows() == H.rows() &&
                     cached_H_.cols() == H.cols() && cached_A_eq_.rows() == A_eq.rows() &&
                     cached_A_eq_.cols() == A_eq.cols() && cached_H_ == H && cached_A_eq_ == A_eq;
  cache_valid_ = false;
  const bool same_active_set = reuse && last_active_set_valid_ && cached_A_in_.rows() == A_in.rows() &&
                               cached_A_in_.cols() == A_in.cols() && cached_A_in_ == A_in &&
                               static_cast<int>(active_.size()) == n + 1;
  last_active_set_valid_ = false;
  if (same_active_set && solve_on_last_active_set(g, x)) {
    iterations_ = 0;
    cache_valid_ = true;  // H and A_eq unchanged; J, R and the active set stay those of this solution
    last_active_set_valid_ = true;
    collect_multipliers();
    remember_active_set();
    return QpStatus::optimal;
  }
  if (!reuse) {
    factors_cached_ = false;
    llt_.compute(H);
    if (llt_.info() != Eigen::Success) return QpStatus::not_positive_definite;
  }
  reset_workspace();

  if (block_equalities && n_eq_ == 0) {
    x = -llt_.solve(g);  // J = L⁻ᵀ formed only if an inequality or bound must be added
  } else if (block_equalities) {
    if (!solve_equalities(g, x, reuse)) return QpStatus::dependent_equalities;
    if (!reuse) {
      cached_H_ = H;
      cached_A_eq_ = A_eq;
    }
    cache_valid_ = true;
    // The equality-constrained minimum leaves a row violated: the guessed active set first.
    if (have_guess && violated_rows(x, {}, nullptr) > 0 && solve_on_guessed_active_set(x)) {
      solved_on_guess_ = true;
      collect_multipliers();
      remember_active_set();
      return QpStatus::optimal;
    }
  } else if (!add_equalities_one_at_a_time(g, x)) {
    return QpStatus::dependent_equalities;
  }

  while (true) {
    if (++iterations_ > max_iterations) return QpStatus::iteration_limit;
    const int ip = most_violated(x);
    if (ip < 0) break;
    if (!factors_ready_) form_factors();
    const QpStatus status = add_violated(ip, x);
    if (status != QpStatus::optimal) return status;
  }

  collect_multipliers();
  remember_active_set();
  if (cache_valid_ && factors_ready_) {
    // A call with the same H, A_eq and A_in may start from this solution's active set.
    cached_A_in_ = A_in;
    last_active_set_valid_ = true;
  }
  return QpStatus::optimal;
}

}  // namespace marionette::posture
