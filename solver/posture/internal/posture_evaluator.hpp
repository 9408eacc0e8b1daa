// Internal: a PostureProblem compiled against a manikin model, and the evaluation of its cost,
// residuals, constraints and exact Jacobians in scaled variables. Shared by both optimisers.
//
// Scaled variables z (what the optimisers see):
//   z = [ q_0/L, q_1/L, q_2/L, q_3.. q_{n-1},  foot wrenches (f/mg, m/(mg L)) ×6 per foot,
//         supporting-hand forces (f/mg) ×3 per support (normal, tangent 1, tangent 2) ]
// with L the stature and mg the body weight. Constraint rows are scaled alike (lengths / L,
// forces / mg, moments / (mg L), angles as they are), so that one tolerance fits all.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "solver/common/result.hpp"
#include "solver/manikin/data.hpp"
#include "solver/manikin/model.hpp"
#include "solver/manikin/statics.hpp"
#include "solver/posture/posture_problem.hpp"
#include "solver/posture/posture_result.hpp"

namespace marionette::posture::detail {

enum class RowKind { position, angle, force, moment, length };  // for SI conversion of residuals
enum class RowCategory { target, foot, support, balance, contact, guided, clearance };

struct RowGroup {
  std::string name;
  int first = 0;
  int count = 0;
  RowKind kind = RowKind::position;
  double si_scale = 1.0;  // SI value = scaled value × si_scale
  int source = -1;        // index in the problem's list of that kind
  RowCategory category = RowCategory::target;
};

struct CompiledTarget {
  std::string label;
  int frame = -1;
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  RotationFreedom rotation = RotationFreedom::none;
};

struct CompiledGuided {
  std::string label;
  int frame = -1;
  Eigen::Vector3d offset, guide;
  double tolerance = 0.0;
};

struct CompiledFoot {
  std::string label;
  int frame = -1;
  double floor = 0.0, mu = 0.0;
  bool sliding = false;
  double x = 0.0, y = 0.0, yaw = 0.0;
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0, torsion_radius = 0.0;
  int variable = 0;  // first of 6 scaled variables
};

struct CompiledSupport {
  std::string label;
  int frame = -1;
  Eigen::Vector3d point, normal, t1, t2;
  double mu = 0.0, cos_max_tilt = 0.0;
  int variable = 0;  // first of 3
  std::vector<int> exempt_obstacles;
};

struct CompiledLoad {
  std::string label;
  int frame = -1;
  AppliedWrench constant;
  std::shared_ptr<const ExternalWrenchProvider> model;
  std::string kind, source;  // for the record only (ExternalLoad)
  int link = -1;             // frame < 0: the load acts on this link
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

struct ClearancePair {
  int capsule = -1;
  int obstacle = -1;       // >= 0: environment obstacle
  int other_capsule = -1;  // >= 0: self-collision pair
};

struct CompiledProblem {
  std::vector<CompiledTarget> targets;
  std::vector<CompiledGuided> guided;
  std::vector<CompiledFoot> feet;
  std::vector<CompiledSupport> supports;
  std::vector<CompiledLoad> loads;
  std::vector<ClearancePair> pairs;
  std::vector<int> locked;  // joint indices
  bool balance = true;
  Eigen::Vector3d gravity;
  const CollisionWorld* world = nullptr;
  ClearanceSettings clearance;
  ComfortWeights weights;
  SolverSettings settings;
};

class PostureEvaluator {
 public:
  // Validates the problem against the model; errors say which item is wrong and why.
  static Result<CompiledProblem> compile(const manikin::ManikinModel& model, const PostureProblem& problem);

  PostureEvaluator(const manikin::ManikinModel& model, CompiledProblem problem);

  const manikin::ManikinModel& model() const { return *model_; }
  const CompiledProblem& problem() const { return problem_; }
  int variables() const { return n_z_; }
  int equalities() const { return n_eq_; }
  int inequalities() const { return n_in_; }
  const std::vector<RowGroup>& equality_groups() const { return eq_groups_; }
  const std::vector<RowGroup>& inequality_groups() const { return in_groups_; }
  const Eigen::VectorXd& lower_bounds() const { return lo_; }
  const Eigen::VectorXd& upper_bounds() const { return hi_; }
  double length_scale() const { return length_; }
  double force_scale() const { return weight_; }

  void to_scaled(const Eigen::VectorXd& q, const Eigen::VectorXd& contact, Eigen::VectorXd& z) const;
  void from_scaled(const Eigen::VectorXd& z, Eigen::VectorXd& q, Eigen::VectorXd& contact) const;
  int contact_variable_count() const { return n_z_ - n_q_; }
  // "joint <name>" for a joint variable, "contact <i>" for a contact unknown (traces).
  std::string variable_name(int i) const;
  // A start for the contact variables: the weight (plus vertical loads) shared by the feet.
  Eigen::VectorXd default_contact_variables(const Eigen::VectorXd& q);
  void set_previous_configuration(const Eigen::VectorXd& q) { previous_q_ = q; }

  // Evaluates at z. With derivatives: Jacobians too. Returns false when the manikin failed.
  bool evaluate(const Eigen::VectorXd& z, bool derivatives);
  // After evaluate(z, true): H = 2 (J_dᵀ J_d + diag(D)), the Gauss–Newton Hessian of the cost,
  // from the rows of J_d that are not identically zero (the clearance rows of pairs beyond the
  // influence distance are) and by a symmetric rank update (half the products of J_dᵀ J_d).
  void gauss_newton_hessian(Eigen::MatrixXd& H);

  // --- results of the last evaluate ---
  double cost = 0.0;
  ComfortTerms terms;
  Eigen::VectorXd gradient;  // d cost / dz
  // Gauss–Newton model of the cost: cost ≈ |r_d|² + Σ diag terms; H_gn = 2 (J_dᵀ J_d + D).
  Eigen::VectorXd dense_residual;
  Eigen::MatrixXd dense_jacobian;
  Eigen::VectorXd diagonal_hessian;  // D (per variable)
  Eigen::VectorXd equality;          // c(z) = 0
  Eigen::MatrixXd equality_jacobian;
  Eigen::VectorXd inequality;  // g(z) >= 0
  Eigen::MatrixXd inequality_jacobian;
  // Physical state at z.
  manikin::ManikinData data;
  std::vector<manikin::ExternalWrench> wrenches;  // contacts, then loads
  std::vector<double> pair_distance;              // SI, per clearance pair
  std::vector<std::string> pair_nearest_name;

 private:
  void build_layout();  // place_variables, build_row_groups, size_workspace
  void place_variables();
  void build_row_groups();
  void size_workspace();
  double pair_value(std::size_t p, bool derivatives, Eigen::Ref<Eigen::RowVectorXd> row_q);
  // The parts of evaluate(), in the order it calls them (posture_evaluator.cpp); each writes the
  // results above and the workspace below, sized once by build_layout().
  void set_applied_wrenches(const Eigen::VectorXd& z, bool derivatives);
  void torque_derivatives();
  void load_model_derivative(std::size_t load);
  void comfort(const Eigen::VectorXd& z, bool derivatives);
  void torque_rows(bool derivatives);
  void clearance_rows(bool derivatives);
  void joint_terms();
  void contact_terms(const Eigen::VectorXd& z);
  void square_term(const Eigen::VectorXd& z, int var, double factor, double weight, double& term);
  void equalities(bool derivatives);
  int target_rows(const CompiledTarget& t, int r, bool derivatives);
  int foot_rows(const CompiledFoot& f, int r, bool derivatives);
  void inequalities(const Eigen::VectorXd& z, bool derivatives);
  int foot_contact_rows(const Eigen::VectorXd& z, const CompiledFoot& f, int r, bool derivatives);
  int support_contact_rows(const Eigen::VectorXd& z, const CompiledSupport& s, int r, bool derivatives);
  // rows × diag(the joint variables' z scale): a Jacobian's rows by q turned into rows by z.
  template <class Rows>
  auto scaled_q(const Rows& rows) const {
    return rows * z_scale_.head(n_q_).asDiagonal();
  }

  const manikin::ManikinModel* model_;
  CompiledProblem problem_;
  int n_q_ = 0, n_z_ = 0, n_eq_ = 0, n_in_ = 0, n_dense_ = 0;
  double length_ = 1.0, weight_ = 1.0;
  Eigen::VectorXd z_scale_;     // physical = z × scale
  std::vector<int> prismatic_;  // joints whose z scale is not 1
  Eigen::VectorXd lo_, hi_;
  Eigen::VectorXd previous_q_;
  std::vector<RowGroup> eq_groups_, in_groups_;
  // Workspace.
  Eigen::VectorXd q_, contact_;
  Eigen::MatrixXd dtau_dz_;       // n_q × n_z
  std::vector<int> dense_rows_;   // rows of dense_jacobian that may be non-zero (last evaluate)
  Eigen::MatrixXd dense_active_;  // those rows, gathered
  Eigen::MatrixXd pair_rows_;     // per clearance pair: d distance / d z_q (zero beyond the cutoff)
  std::vector<double> pair_values_;
  std::vector<Matrix6d> provider_jacobians_;
  Eigen::Matrix3Xd dml_dq_;
  Eigen::MatrixXd provider_kj_;
  std::vector<int> chain_columns_;  // the non-zero columns of a load frame's Jacobian
  Eigen::RowVectorXd row_q_;
  manikin::Matrix6Xd frame_j_, point_j_, point_j2_;
  std::vector<manikin::Matrix6Xd> frame_jacobians_;  // per model frame, filled on demand
  std::vector<char> frame_jacobian_ready_;
  const manikin::Matrix6Xd& frame_jacobian(int frame);
};

}  // namespace marionette::posture::detail
