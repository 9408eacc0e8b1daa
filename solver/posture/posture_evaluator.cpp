#include "solver/posture/internal/posture_evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "solver/manikin/kinematics.hpp"
#include "solver/posture/so3.hpp"

namespace marionette::posture {

const char* optimizer_name(OptimizerKind kind) {
  switch (kind) {
    case OptimizerKind::gauss_newton_sqp: return "gauss-newton-sqp";
    case OptimizerKind::nlopt_slsqp: return "nlopt-slsqp";
  }
  return "?";
}

AppliedWrench LinearizedWrench::wrench(const Eigen::Isometry3d& frame_pose, Matrix6d* jacobian) const {
  Vector6d delta;
  delta.head<3>() = frame_pose.translation() - reference_.translation();
  const Eigen::Vector3d phi = log_so3(frame_pose.linear() * reference_.linear().transpose());
  delta.tail<3>() = phi;
  const Vector6d w = stiffness_ * delta;
  if (jacobian) {
    Matrix6d dd = Matrix6d::Identity();
    dd.bottomRightCorner<3, 3>() = left_jacobian_inverse(phi);
    *jacobian = stiffness_ * dd;
  }
  return {w0_.force + w.head<3>(), w0_.torque + w.tail<3>()};
}

namespace detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

PostureEvaluator::PostureEvaluator(const manikin::ManikinModel& model, CompiledProblem problem)
    : data(model), model_(&model), problem_(std::move(problem)) {
  length_ = model.subject().stature;
  weight_ = model.total_mass() * std::max(problem_.gravity.norm(), 1e-9);
  build_layout();
}

void PostureEvaluator::build_layout() {
  place_variables();
  build_row_groups();
  size_workspace();
}

// The scaled variables: joints, then 6 per foot and 3 per support; their scales and bounds.
void PostureEvaluator::place_variables() {
  const manikin::ManikinModel& m = *model_;
  n_q_ = m.dof();
  int v = n_q_;
  for (CompiledFoot& f : problem_.feet) {
    f.variable = v;
    v += 6;
  }
  for (CompiledSupport& s : problem_.supports) {
    s.variable = v;
    v += 3;
  }
  n_z_ = v;
  z_scale_.setOnes(n_z_);
  prismatic_.clear();
  for (int i = 0; i < n_q_; ++i)
    if (m.joint_type(i) == manikin::JointType::Prismatic) {
      z_scale_[i] = length_;
      prismatic_.push_back(i);
    }
  for (const CompiledFoot& f : problem_.feet) {
    z_scale_.segment<3>(f.variable).setConstant(weight_);
    z_scale_.segment<3>(f.variable + 3).setConstant(weight_ * length_);
  }
  for (const CompiledSupport& s : problem_.supports) z_scale_.segment<3>(s.variable).setConstant(weight_);

  lo_.setConstant(n_z_, -kInf);
  hi_.setConstant(n_z_, kInf);
  for (int i = 0; i < n_q_; ++i) {
    lo_[i] = m.lower_limit(i) / z_scale_[i];
    hi_[i] = m.upper_limit(i) / z_scale_[i];
  }
  // Exterior root pitch and roll away from the Euler singularity.
  for (int i = 4; i < 6; ++i) {
    lo_[i] = std::max(lo_[i], -1.3);
    hi_[i] = std::min(hi_[i], 1.3);
  }
  for (const CompiledFoot& f : problem_.feet) lo_[f.variable + 2] = 0.0;
  for (const CompiledSupport& s : problem_.supports) lo_[s.variable] = 0.0;
}

// The rows of the equalities and inequalities, grouped and named (residuals, diagnoses).
void PostureEvaluator::build_row_groups() {
  RowCategory category = RowCategory::target;
  const auto add = [&category](std::vector<RowGroup>& groups, int& rows, std::string name, int count, RowKind kind,
                               double scale, int source) {
    groups.push_back({std::move(name), rows, count, kind, scale, source, category});
    rows += count;
  };
  n_eq_ = 0;
  eq_groups_.clear();
  category = RowCategory::target;
  for (std::size_t i = 0; i < problem_.targets.size(); ++i) {
    const CompiledTarget& t = problem_.targets[i];
    add(eq_groups_, n_eq_, t.label + " position", 3, RowKind::position, length_, static_cast<int>(i));
    const int rot = t.rotation == RotationFreedom::none ? 3 : (t.rotation == RotationFreedom::free ? 0 : 2);
    if (rot > 0) add(eq_groups_, n_eq_, t.label + " orientation", rot, RowKind::angle, 1.0, static_cast<int>(i));
  }
  category = RowCategory::foot;
  for (std::size_t i = 0; i < problem_.feet.size(); ++i) {
    const CompiledFoot& f = problem_.feet[i];
    add(eq_groups_, n_eq_, f.label + " height", 1, RowKind::position, length_, static_cast<int>(i));
    add(eq_groups_, n_eq_, f.label + " flat on the floor", 2, RowKind::angle, 1.0, static_cast<int>(i));
    if (!f.sliding) {
      add(eq_groups_, n_eq_, f.label + " placement", 2, RowKind::position, length_, static_cast<int>(i));
      add(eq_groups_, n_eq_, f.label + " yaw", 1, RowKind::angle, 1.0, static_cast<int>(i));
    }
  }
  category = RowCategory::support;
  for (std::size_t i = 0; i < problem_.supports.size(); ++i)
    add(eq_groups_, n_eq_, problem_.supports[i].label + " on the surface", 1, RowKind::position, length_,
        static_cast<int>(i));
  category = RowCategory::balance;
  if (problem_.balance) {
    add(eq_groups_, n_eq_, "balance force", 3, RowKind::force, weight_, -1);
    add(eq_groups_, n_eq_, "balance moment", 3, RowKind::moment, weight_ * length_, -1);
  }

  n_in_ = 0;
  in_groups_.clear();
  category = RowCategory::contact;
  for (std::size_t i = 0; i < problem_.feet.size(); ++i) {
    const std::string& l = problem_.feet[i].label;
    add(in_groups_, n_in_, l + " friction", 4, RowKind::force, weight_, static_cast<int>(i));
    add(in_groups_, n_in_, l + " centre of pressure", 4, RowKind::moment, weight_ * length_, static_cast<int>(i));
    add(in_groups_, n_in_, l + " torsion", 2, RowKind::moment, weight_ * length_, static_cast<int>(i));
  }
  for (std::size_t i = 0; i < problem_.supports.size(); ++i) {
    const std::string& l = problem_.supports[i].label;
    add(in_groups_, n_in_, l + " friction", 4, RowKind::force, weight_, static_cast<int>(i));
    add(in_groups_, n_in_, l + " palm facing the surface", 1, RowKind::angle, 1.0, static_cast<int>(i));
  }
  category = RowCategory::guided;
  for (std::size_t i = 0; i < problem_.guided.size(); ++i)
    add(in_groups_, n_in_, problem_.guided[i].label + " path tolerance", 1, RowKind::length, length_,
        static_cast<int>(i));
  category = RowCategory::clearance;
  const auto& capsules = model_->capsules();
  for (std::size_t i = 0; i < problem_.pairs.size(); ++i) {
    const ClearancePair& p = problem_.pairs[i];
    const std::string link = model_->link_name(capsules[static_cast<std::size_t>(p.capsule)].link);
    const std::string other = p.obstacle >= 0
                                  ? problem_.world->name(static_cast<ObstacleId>(p.obstacle))
                                  : model_->link_name(capsules[static_cast<std::size_t>(p.other_capsule)].link);
    add(in_groups_, n_in_, "clearance " + link + " to " + other, 1, RowKind::length, length_, static_cast<int>(i));
  }
}

// The results and the workspace at their sizes: evaluate() allocates nothing.
void PostureEvaluator::size_workspace() {
  n_dense_ = (n_q_ - manikin::kExteriorDof) + static_cast<int>(problem_.pairs.size());
  dense_residual.setZero(n_dense_);
  dense_jacobian.setZero(n_dense_, n_z_);
  diagonal_hessian.setZero(n_z_);
  gradient.setZero(n_z_);
  equality.setZero(n_eq_);
  equality_jacobian.setZero(n_eq_, n_z_);
  inequality.setZero(n_in_);
  inequality_jacobian.setZero(n_in_, n_z_);
  dtau_dz_.setZero(n_q_, n_z_);
  dense_rows_.reserve(static_cast<std::size_t>(n_dense_));
  dense_active_.setZero(n_dense_, n_z_);
  pair_rows_.setZero(static_cast<Eigen::Index>(problem_.pairs.size()), n_q_);
  pair_values_.assign(problem_.pairs.size(), 0.0);
  provider_jacobians_.assign(problem_.loads.size(), Matrix6d::Zero());
  dml_dq_.setZero(3, n_q_);
  provider_kj_.setZero(6, n_q_);
  row_q_.setZero(n_q_);
  frame_j_.setZero(6, n_q_);
  point_j_.setZero(6, n_q_);
  point_j2_.setZero(6, n_q_);
  frame_jacobians_.assign(static_cast<std::size_t>(model_->frame_count()), manikin::Matrix6Xd());  // sized on first use
  frame_jacobian_ready_.assign(static_cast<std::size_t>(model_->frame_count()), 0);
  wrenches.resize(problem_.feet.size() + problem_.supports.size() + problem_.loads.size());
  pair_distance.assign(problem_.pairs.size(), kInf);
  pair_nearest_name.assign(problem_.pairs.size(), std::string());
  q_.setZero(n_q_);
  contact_.setZero(n_z_ - n_q_);
  previous_q_ = model_->neutral_configuration();
}

std::string PostureEvaluator::variable_name(int i) const {
  if (i < n_q_) return model_->joint_name(i);
  return "contact " + std::to_string(i - n_q_);
}

void PostureEvaluator::to_scaled(const Eigen::VectorXd& q, const Eigen::VectorXd& contact, Eigen::VectorXd& z) const {
  z.resize(n_z_);
  z.head(n_q_) = q.cwiseQuotient(z_scale_.head(n_q_));
  if (contact.size() == n_z_ - n_q_)
    z.tail(n_z_ - n_q_) = contact.cwiseQuotient(z_scale_.tail(n_z_ - n_q_));
  else
    z.tail(n_z_ - n_q_).setZero();
}

void PostureEvaluator::from_scaled(const Eigen::VectorXd& z, Eigen::VectorXd& q, Eigen::VectorXd& contact) const {
  q = z.head(n_q_).cwiseProduct(z_scale_.head(n_q_));
  contact = z.tail(n_z_ - n_q_).cwiseProduct(z_scale_.tail(n_z_ - n_q_));
}

void PostureEvaluator::gauss_newton_hessian(Eigen::MatrixXd& H) {
  const auto k = static_cast<Eigen::Index>(dense_rows_.size());
  for (Eigen::Index i = 0; i < k; ++i)
    dense_active_.row(i) = dense_jacobian.row(dense_rows_[static_cast<std::size_t>(i)]);
  H.setZero(n_z_, n_z_);
  H.selfadjointView<Eigen::Lower>().rankUpdate(dense_active_.topRows(k).transpose(), 2.0);
  H.triangularView<Eigen::StrictlyUpper>() = H.transpose();
  H.diagonal() += 2.0 * diagonal_hessian;
}

const manikin::Matrix6Xd& PostureEvaluator::frame_jacobian(int frame) {
  const auto uf = static_cast<std::size_t>(frame);
  if (!frame_jacobian_ready_[uf]) {
    if (frame_jacobians_[uf].cols() != n_q_) frame_jacobians_[uf].resize(6, n_q_);
    manikin::compute_frame_jacobian(*model_, data, frame, frame_jacobians_[uf]);
    frame_jacobian_ready_[uf] = 1;
  }
  return frame_jacobians_[uf];
}

Eigen::VectorXd PostureEvaluator::default_contact_variables(const Eigen::VectorXd& q) {
  // Minimum-norm contact wrenches that balance the body at q (balance is linear in them).
  Eigen::VectorXd z;
  to_scaled(q, Eigen::VectorXd(), z);
  evaluate(z, true);
  const int nc = n_z_ - n_q_;
  Eigen::VectorXd contact = Eigen::VectorXd::Zero(nc);
  if (nc == 0) return contact;
  const Eigen::MatrixXd A = dtau_dz_.topRightCorner(manikin::kExteriorDof, nc);
  const Eigen::VectorXd tau0 = data.tau.head(manikin::kExteriorDof);
  const Eigen::VectorXd zc = A.completeOrthogonalDecomposition().solve(-tau0);
  for (int i = 0; i < nc; ++i) contact[i] = zc[i] * z_scale_[n_q_ + i];
  for (const CompiledFoot& f : problem_.feet)
    contact[f.variable - n_q_ + 2] = std::max(contact[f.variable - n_q_ + 2], 0.0);
  return contact;
}

double PostureEvaluator::pair_value(std::size_t p, bool derivatives, Eigen::Ref<Eigen::RowVectorXd> row_q) {
  const ClearancePair& pair = problem_.pairs[p];
  const auto& capsules = model_->capsules();
  const double cap = problem_.clearance.influence_distance;
  const auto world_capsule = [&](int index) {
    const manikin::Capsule& c = capsules[static_cast<std::size_t>(index)];
    const auto ul = static_cast<std::size_t>(c.link);
    return LinkCapsule{data.link_rotation[ul] * c.a + data.link_position[ul],
                       data.link_rotation[ul] * c.b + data.link_position[ul], c.radius};
  };
  const LinkCapsule first = world_capsule(pair.capsule);
  const int link = capsules[static_cast<std::size_t>(pair.capsule)].link;
  if (derivatives) row_q.setZero();
  if (pair.obstacle >= 0) {
    CollisionQueryOptions options;
    options.cutoff = cap;
    const CapsuleDistance d = problem_.world->distance(first, static_cast<ObstacleId>(pair.obstacle), options);
    pair_distance[p] = d.distance;
    if (d.beyond_cutoff || d.distance >= cap) return cap;
    if (derivatives) {
      manikin::compute_point_jacobian(*model_, data, link, first.a, point_j_);
      manikin::compute_point_jacobian(*model_, data, link, first.b, point_j2_);
      row_q.noalias() =
          d.gradient_a.transpose() * point_j_.topRows<3>() + d.gradient_b.transpose() * point_j2_.topRows<3>();
    }
    return d.distance;
  }
  const LinkCapsule second = world_capsule(pair.other_capsule);
  const int other_link = capsules[static_cast<std::size_t>(pair.other_capsule)].link;
  const CapsulePairDistance d = capsule_pair_distance(first, second);
  pair_distance[p] = d.distance;
  if (d.distance >= cap) return cap;
  if (derivatives) {
    manikin::compute_point_jacobian(*model_, data, link, first.a, point_j_);
    manikin::compute_point_jacobian(*model_, data, link, first.b, point_j2_);
    row_q.noalias() = d.gradient_first_a.transpose() * point_j_.topRows<3>() +
                      d.gradient_first_b.transpose() * point_j2_.topRows<3>();
    manikin::compute_point_jacobian(*model_, data, other_link, second.a, point_j_);
    manikin::compute_point_jacobian(*model_, data, other_link, second.b, point_j2_);
    row_q.noalias() += d.gradient_second_a.transpose() * point_j_.topRows<3>() +
                       d.gradient_second_b.transpose() * point_j2_.topRows<3>();
  }
  return d.distance;
}

// evaluate() in its parts, in the order it calls them. Each part reads the state the earlier ones
// left (q_, data, wrenches, dtau_dz_, the frame Jacobians) and writes into the preallocated
// results and workspace (build_layout): no allocation per evaluation.
bool PostureEvaluator::evaluate(const Eigen::VectorXd& z, bool derivatives) {
  from_scaled(z, q_, contact_);
  manikin::forward_kinematics(*model_, data, q_);
  std::fill(frame_jacobian_ready_.begin(), frame_jacobian_ready_.end(), 0);
  set_applied_wrenches(z, derivatives);
  const auto status = derivatives
                          ? manikin::compute_static_torques_and_derivatives(*model_, data, wrenches, problem_.gravity)
                          : manikin::compute_static_torques(*model_, data, wrenches, problem_.gravity);
  if (!status) return false;
  if (derivatives) torque_derivatives();
  comfort(z, derivatives);
  equalities(derivatives);
  inequalities(z, derivatives);
  return true;
}

// Applied wrenches: contacts (unknowns), then loads (a load's model gives its derivative too).
void PostureEvaluator::set_applied_wrenches(const Eigen::VectorXd& z, bool derivatives) {
  const CompiledProblem& P = problem_;
  const double L = length_;
  const double mg = weight_;
  std::size_t k = 0;
  for (const CompiledFoot& f : P.feet) {
    manikin::ExternalWrench& w = wrenches[k++];
    w.frame = f.frame;
    w.force = mg * z.segment<3>(f.variable);
    w.torque = mg * L * z.segment<3>(f.variable + 3);
    w.offset.setZero();
  }
  for (const CompiledSupport& s : P.supports) {
    manikin::ExternalWrench& w = wrenches[k++];
    w.frame = s.frame;
    w.force = mg * (z[s.variable] * s.normal + z[s.variable + 1] * s.t1 + z[s.variable + 2] * s.t2);
    w.torque.setZero();
    w.offset.setZero();
  }
  std::vector<Matrix6d>& provider_jacobians = provider_jacobians_;
  for (std::size_t i = 0; i < P.loads.size(); ++i) {
    const CompiledLoad& l = P.loads[i];
    manikin::ExternalWrench& w = wrenches[k++];
    w.frame = l.frame;
    w.link = l.link;
    w.force = l.constant.force;
    w.torque = l.constant.torque;
    w.offset = l.offset;
    if (l.model) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = data.frame_rotation[static_cast<std::size_t>(l.frame)];
      pose.translation() = data.frame_position[static_cast<std::size_t>(l.frame)];
      if (derivatives) provider_jacobians[i].setZero();
      const AppliedWrench extra = l.model->wrench(pose, derivatives ? &provider_jacobians[i] : nullptr);
      w.force += extra.force;
      w.torque += extra.torque;
    }
  }
}

// dtau_dz_: the joint torques' derivatives in scaled variables — by the configuration (with the
// load models' stiffness), and by the contact unknowns.
void PostureEvaluator::torque_derivatives() {
  const CompiledProblem& P = problem_;
  const double L = length_;
  const double mg = weight_;
  // dtau_dq × diag(z scale): the scale is 1 but for the prismatic (root translation) columns.
  dtau_dz_.leftCols(n_q_) = data.dtau_dq;
  for (int i : prismatic_) dtau_dz_.col(i) *= z_scale_[i];
  for (std::size_t i = 0; i < P.loads.size(); ++i)
    if (P.loads[i].model) load_model_derivative(i);
  for (const CompiledFoot& f : P.feet) {
    const manikin::Matrix6Xd& J = frame_jacobian(f.frame);
    dtau_dz_.middleCols<3>(f.variable).noalias() = -mg * J.topRows<3>().transpose();
    dtau_dz_.middleCols<3>(f.variable + 3).noalias() = -mg * L * J.bottomRows<3>().transpose();
  }
  for (const CompiledSupport& s : P.supports) {
    const manikin::Matrix6Xd& J = frame_jacobian(s.frame);
    Eigen::Matrix3d B;
    B << s.normal, s.t1, s.t2;
    dtau_dz_.middleCols<3>(s.variable).noalias() = -mg * J.topRows<3>().transpose() * B;
  }
}

// -Jᵀ P J diag(z scale) added to dtau_dz_, P load i's provider derivative: J has non-zero columns
// only for the joints that move the frame (its chain, ~20 of 65), so the product is formed on
// those (docs/decisions.md, 2026-12-21).
void PostureEvaluator::load_model_derivative(std::size_t i) {
  const manikin::Matrix6Xd& J = frame_jacobian(problem_.loads[i].frame);
  std::vector<int>& cols = chain_columns_;
  cols.clear();
  for (int j = 0; j < n_q_; ++j)
    if (J.col(j).squaredNorm() != 0.0) cols.push_back(j);
  const int c = static_cast<int>(cols.size());
  provider_kj_.resize(6, c);
  for (int a = 0; a < c; ++a)
    provider_kj_.col(a).noalias() = provider_jacobians_[i] * J.col(cols[static_cast<std::size_t>(a)]);
  for (int b = 0; b < c; ++b) {
    const int jb = cols[static_cast<std::size_t>(b)];
    const double scale = z_scale_[jb];
    for (int a = 0; a < c; ++a) {
      const int ja = cols[static_cast<std::size_t>(a)];
      dtau_dz_(ja, jb) -= J.col(ja).dot(provider_kj_.col(b)) * scale;
    }
  }
}

// ---- comfort ----
void PostureEvaluator::comfort(const Eigen::VectorXd& z, bool derivatives) {
  const ComfortWeights& W = problem_.weights;
  terms = ComfortTerms{};
  gradient.setZero();
  diagonal_hessian.setZero();
  torque_rows(derivatives);
  clearance_rows(derivatives);
  joint_terms();
  contact_terms(z);
  terms.total = W.joint_torque * terms.joint_torque + W.joint_limit * terms.joint_limit + W.neutral * terms.neutral +
                W.clearance * terms.clearance + W.contact_friction * terms.contact_friction +
                W.contact_moment * terms.contact_moment + W.contact_force * terms.contact_force +
                W.support_force * terms.support_force + W.previous_posture * terms.previous_posture;
  cost = terms.total;
  if (derivatives) gradient.noalias() += 2.0 * dense_jacobian.transpose() * dense_residual;
}

// The joint loads as dense residual rows (one per interior joint).
void PostureEvaluator::torque_rows(bool derivatives) {
  const manikin::ManikinModel& m = *model_;
  const Eigen::VectorXd& tau = data.tau;
  const double sw_t = std::sqrt(problem_.weights.joint_torque);
  for (int i = manikin::kExteriorDof; i < n_q_; ++i) {
    const int row = i - manikin::kExteriorDof;
    const double load = m.load(i, tau[i]);
    terms.joint_torque += load * load;
    dense_residual[row] = sw_t * load;
    if (derivatives) dense_jacobian.row(row) = (sw_t * m.load_derivative(i, tau[i])) * dtau_dz_.row(i);
  }
}

// Clearance: penalty rows (dense) here and constraint rows (inequalities()) share the distance
// derivatives (pair_rows_, pair_values_).
void PostureEvaluator::clearance_rows(bool derivatives) {
  const CompiledProblem& P = problem_;
  const double D = P.clearance.influence_distance;
  const double w_clearance = P.weights.clearance;
  const int n_int = n_q_ - manikin::kExteriorDof;
  Eigen::RowVectorXd& row_q = row_q_;
  std::vector<double>& pair_values = pair_values_;
  if (derivatives) {
    dense_rows_.resize(static_cast<std::size_t>(n_int));
    for (int row = 0; row < n_int; ++row) dense_rows_[static_cast<std::size_t>(row)] = row;
  }
  for (std::size_t p = 0; p < P.pairs.size(); ++p) {
    const double margin = P.pairs[p].obstacle >= 0 ? P.clearance.margin : P.clearance.self_margin;
    const double d = pair_value(p, derivatives, row_q);
    pair_values[p] = d;
    const int row = n_int + static_cast<int>(p);
    const double pen = d < D ? (D - d) / (D - margin) : 0.0;
    terms.clearance += pen * pen;
    dense_residual[row] = std::sqrt(w_clearance) * pen;
    if (derivatives) {
      const auto pair_row = pair_rows_.row(static_cast<Eigen::Index>(p));
      pair_rows_.row(static_cast<Eigen::Index>(p)) = row_q.cwiseProduct(z_scale_.head(n_q_).transpose());
      dense_jacobian.row(row).setZero();
      if (d < D) {
        dense_jacobian.row(row).head(n_q_) = (-std::sqrt(w_clearance) / (D - margin)) * pair_row;
        dense_rows_.push_back(row);
      }
    }
  }
}

// Separable terms per joint variable: neutral posture, previous posture, joint-limit band.
void PostureEvaluator::joint_terms() {
  const manikin::ManikinModel& m = *model_;
  const ComfortWeights& W = problem_.weights;
  const double band = W.limit_band;
  for (int i = manikin::kExteriorDof; i < n_q_; ++i) {
    const double lo = m.lower_limit(i), hi = m.upper_limit(i);
    const double range = (std::isfinite(lo) && std::isfinite(hi) && hi > lo) ? hi - lo : 2.0 * M_PI;
    const double q = q_[i];
    const double u = (q - m.neutral(i)) / range;
    terms.neutral += u * u;
    gradient[i] += W.neutral * 2.0 * u / range;
    diagonal_hessian[i] += W.neutral / (range * range);
    if (W.previous_posture > 0.0 && previous_q_.size() == n_q_) {
      const double v = (q - previous_q_[i]) / range;
      terms.previous_posture += v * v;
      gradient[i] += W.previous_posture * 2.0 * v / range;
      diagonal_hessian[i] += W.previous_posture / (range * range);
    }
    if (std::isfinite(lo) && std::isfinite(hi)) {
      const bool near_lower = q - lo < hi - q;
      const double s = (near_lower ? q - lo : hi - q) / range;
      if (s < band) {
        const double t = (band - s) / band;
        terms.joint_limit += t * t * t * t;
        const double ds = (near_lower ? 1.0 : -1.0) / range;
        const double dt = -ds / band;
        gradient[i] += W.joint_limit * 4.0 * t * t * t * dt;
        diagonal_hessian[i] += W.joint_limit * 4.0 * t * t * dt * dt;  // (d(t²)/dq)²
      }
    }
  }
}

// (factor z[var])² into `term`, with its gradient and (Gauss–Newton) diagonal Hessian.
void PostureEvaluator::square_term(const Eigen::VectorXd& z, int var, double factor, double weight, double& term) {
  const double r = factor * z[var];
  term += r * r;
  gradient[var] += weight * 2.0 * r * factor;
  diagonal_hessian[var] += weight * factor * factor;
}

// Separable terms per contact unknown: friction, force, moment (feet), supporting force.
void PostureEvaluator::contact_terms(const Eigen::VectorXd& z) {
  const ComfortWeights& W = problem_.weights;
  const double L = length_;
  for (const CompiledFoot& f : problem_.feet) {
    const double size = std::max(f.x_max - f.x_min, 1e-3);
    for (int c = 0; c < 2; ++c) square_term(z, f.variable + c, 1.0, W.contact_friction, terms.contact_friction);
    for (int c = 0; c < 3; ++c) square_term(z, f.variable + c, 1.0, W.contact_force, terms.contact_force);
    for (int c = 3; c < 6; ++c) square_term(z, f.variable + c, L / size, W.contact_moment, terms.contact_moment);
  }
  for (const CompiledSupport& s : problem_.supports) {
    for (int c = 1; c < 3; ++c) square_term(z, s.variable + c, 1.0, W.contact_friction, terms.contact_friction);
    for (int c = 0; c < 3; ++c) square_term(z, s.variable + c, 1.0, W.contact_force, terms.contact_force);
    square_term(z, s.variable, 1.0, W.support_force, terms.support_force);
  }
}

// ---- equalities ----
void PostureEvaluator::equalities(bool derivatives) {
  const CompiledProblem& P = problem_;
  int r = 0;
  if (derivatives) equality_jacobian.setZero();
  for (const CompiledTarget& t : P.targets) r = target_rows(t, r, derivatives);
  for (const CompiledFoot& f : P.feet) r = foot_rows(f, r, derivatives);
  const double L = length_;
  for (const CompiledSupport& s : P.supports) {
    const Eigen::Vector3d& p = data.frame_position[static_cast<std::size_t>(s.frame)];
    equality[r] = s.normal.dot(p - s.point) / L;
    if (derivatives)
      equality_jacobian.block(r, 0, 1, n_q_) =
          scaled_q(s.normal.transpose() * frame_jacobian(s.frame).topRows<3>()) / L;
    ++r;
  }
  if (P.balance) {
    const double mg = weight_;
    for (int i = 0; i < 6; ++i) {
      const double scale = i < 3 ? mg : mg * L;
      equality[r + i] = data.tau[i] / scale;
      if (derivatives) equality_jacobian.row(r + i) = dtau_dz_.row(i) / scale;
    }
    r += 6;
  }
}

// A frame target's rows from row r: position, and the orientation as far as it is fixed.
int PostureEvaluator::target_rows(const CompiledTarget& t, int r, bool derivatives) {
  const double L = length_;
  const auto uf = static_cast<std::size_t>(t.frame);
  const Eigen::Vector3d& p = data.frame_position[uf];
  const Eigen::Matrix3d& R = data.frame_rotation[uf];
  equality.segment<3>(r) = (p - t.target.translation()) / L;
  const manikin::Matrix6Xd* J = derivatives ? &frame_jacobian(t.frame) : nullptr;
  if (J) equality_jacobian.block(r, 0, 3, n_q_) = scaled_q(J->topRows<3>()) / L;
  r += 3;
  if (t.rotation == RotationFreedom::none) {
    const Eigen::Vector3d e = log_so3(R * t.target.linear().transpose());
    equality.segment<3>(r) = e;
    if (J) equality_jacobian.block(r, 0, 3, n_q_) = scaled_q(left_jacobian_inverse(e) * J->bottomRows<3>());
    r += 3;
  } else if (t.rotation != RotationFreedom::free) {
    const int axis = t.rotation == RotationFreedom::about_x ? 0 : (t.rotation == RotationFreedom::about_y ? 1 : 2);
    const Eigen::Vector3d a = R.col(axis);
    for (int other = 0, row = 0; other < 3; ++other) {
      if (other == axis) continue;
      const Eigen::Vector3d u = t.target.linear().col(other);
      equality[r + row] = u.dot(a);
      if (J) equality_jacobian.block(r + row, 0, 1, n_q_) = scaled_q(a.cross(u).transpose() * J->bottomRows<3>());
      ++row;
    }
    r += 2;
  }
  return r;
}

// A foot's rows from row r: height, flat on the floor, and (unless sliding) placement and yaw.
int PostureEvaluator::foot_rows(const CompiledFoot& f, int r, bool derivatives) {
  const double L = length_;
  const auto uf = static_cast<std::size_t>(f.frame);
  const Eigen::Vector3d& p = data.frame_position[uf];
  const Eigen::Matrix3d& R = data.frame_rotation[uf];
  const manikin::Matrix6Xd* J = derivatives ? &frame_jacobian(f.frame) : nullptr;
  equality[r] = (p.z() - f.floor) / L;
  if (J) equality_jacobian.block(r, 0, 1, n_q_) = scaled_q(J->row(2)) / L;
  ++r;
  const Eigen::Vector3d zs = R.col(2);
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector3d u = Eigen::Vector3d::Unit(c);
    equality[r] = zs.dot(u);
    if (J) equality_jacobian.block(r, 0, 1, n_q_) = scaled_q(zs.cross(u).transpose() * J->bottomRows<3>());
    ++r;
  }
  if (!f.sliding) {
    equality[r] = (p.x() - f.x) / L;
    equality[r + 1] = (p.y() - f.y) / L;
    if (J) equality_jacobian.block(r, 0, 2, n_q_) = scaled_q(J->topRows<2>()) / L;
    r += 2;
    const Eigen::Vector3d xs = R.col(0);
    const Eigen::Vector3d u(-std::sin(f.yaw), std::cos(f.yaw), 0.0);
    equality[r] = xs.dot(u);
    if (J) equality_jacobian.block(r, 0, 1, n_q_) = scaled_q(xs.cross(u).transpose() * J->bottomRows<3>());
    ++r;
  }
  return r;
}

// ---- inequalities (>= 0) ----
void PostureEvaluator::inequalities(const Eigen::VectorXd& z, bool derivatives) {
  const CompiledProblem& P = problem_;
  const double L = length_;
  int r = 0;
  if (derivatives) inequality_jacobian.setZero();
  for (const CompiledFoot& f : P.feet) r = foot_contact_rows(z, f, r, derivatives);
  for (const CompiledSupport& s : P.supports) r = support_contact_rows(z, s, r, derivatives);
  for (const CompiledGuided& g : P.guided) {
    const auto uf = static_cast<std::size_t>(g.frame);
    const Eigen::Vector3d arm = data.frame_rotation[uf] * g.offset;
    const Eigen::Vector3d e = data.frame_position[uf] + arm - g.guide;
    inequality[r] = (g.tolerance * g.tolerance - e.squaredNorm()) / (2.0 * g.tolerance * L);
    if (derivatives) {
      const manikin::Matrix6Xd& J = frame_jacobian(g.frame);
      const Eigen::Matrix3Xd Jp = J.topRows<3>() - skew(arm) * J.bottomRows<3>();
      inequality_jacobian.block(r, 0, 1, n_q_) = scaled_q(-e.transpose() * Jp) / (g.tolerance * L);
    }
    ++r;
  }
  for (std::size_t p = 0; p < P.pairs.size(); ++p) {
    const double margin = P.pairs[p].obstacle >= 0 ? P.clearance.margin : P.clearance.self_margin;
    inequality[r] = (pair_values_[p] - margin) / L;
    if (derivatives) inequality_jacobian.block(r, 0, 1, n_q_) = pair_rows_.row(static_cast<Eigen::Index>(p)) / L;
    ++r;
  }
}

// A foot's contact rows from row r: friction pyramid, centre of pressure in the sole, torsion.
int PostureEvaluator::foot_contact_rows(const Eigen::VectorXd& z, const CompiledFoot& f, int r, bool derivatives) {
  const double L = length_;
  const int v = f.variable;
  const double mu = f.mu / std::sqrt(2.0);
  for (int c = 0; c < 2; ++c)
    for (int sgn : {1, -1}) {
      inequality[r] = mu * z[v + 2] + sgn * z[v + c];
      if (derivatives) {
        inequality_jacobian(r, v + 2) = mu;
        inequality_jacobian(r, v + c) = sgn;
      }
      ++r;
    }
  const Eigen::Matrix3d& Rs = data.frame_rotation[static_cast<std::size_t>(f.frame)];
  const Eigen::Vector3d zm = z.segment<3>(v + 3);
  const Eigen::Vector3d ml = Rs.transpose() * zm;
  const double fz = z[v + 2];
  // CoP x = -m_ly / f_z in [x_min, x_max], CoP y = m_lx / f_z in [y_min, y_max].
  const double cop_rows[4][3] = {// coefficients of (m_lx, m_ly, f_z·L)
                                 {0.0, -1.0, -f.x_min / L},
                                 {0.0, 1.0, f.x_max / L},
                                 {1.0, 0.0, -f.y_min / L},
                                 {-1.0, 0.0, f.y_max / L}};
  Eigen::Matrix3Xd& dml_dq = dml_dq_;
  if (derivatives)
    dml_dq.noalias() =
        (Rs.transpose() * skew(zm)) * frame_jacobian(f.frame).bottomRows<3>() * z_scale_.head(n_q_).asDiagonal();
  for (const auto& c : cop_rows) {
    inequality[r] = c[0] * ml.x() + c[1] * ml.y() + c[2] * fz;
    if (derivatives) {
      const Eigen::RowVector3d coeff(c[0], c[1], 0.0);
      inequality_jacobian.block(r, 0, 1, n_q_) = coeff * dml_dq;
      inequality_jacobian.block(r, v + 3, 1, 3) = coeff * Rs.transpose();
      inequality_jacobian(r, v + 2) = c[2];
    }
    ++r;
  }
  const double tors = f.mu * f.torsion_radius / L;
  for (int sgn : {1, -1}) {
    inequality[r] = tors * fz + sgn * zm.z();
    if (derivatives) {
      inequality_jacobian(r, v + 2) = tors;
      inequality_jacobian(r, v + 5) = sgn;
    }
    ++r;
  }
  return r;
}

// A supporting hand's rows from row r: friction pyramid, palm facing the surface.
int PostureEvaluator::support_contact_rows(const Eigen::VectorXd& z, const CompiledSupport& s, int r,
                                           bool derivatives) {
  const int v = s.variable;
  const double mu = s.mu / std::sqrt(2.0);
  for (int c = 1; c < 3; ++c)
    for (int sgn : {1, -1}) {
      inequality[r] = mu * z[v] + sgn * z[v + c];
      if (derivatives) {
        inequality_jacobian(r, v) = mu;
        inequality_jacobian(r, v + c) = sgn;
      }
      ++r;
    }
  const Eigen::Vector3d zp = data.frame_rotation[static_cast<std::size_t>(s.frame)].col(2);
  inequality[r] = -zp.dot(s.normal) - s.cos_max_tilt;
  if (derivatives)
    inequality_jacobian.block(r, 0, 1, n_q_) =
        scaled_q(-zp.cross(s.normal).transpose() * frame_jacobian(s.frame).bottomRows<3>());
  ++r;
  return r;
}

}  // namespace detail
}  // namespace marionette::posture
