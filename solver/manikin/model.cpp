#include "solver/manikin/model.hpp"
#include "solver/manikin/internal/helpers.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <unordered_set>

namespace marionette::manikin {

std::string_view to_string(Sex sex) { return sex == Sex::Male ? "male" : "female"; }
std::string_view to_string(JointType type) { return type == JointType::Revolute ? "revolute" : "prismatic"; }

namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

using internal::in_quotes;

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

Result<int> lookup(std::string_view kind, std::string_view name, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  std::string message = "unknown " + std::string(kind) + " " + in_quotes(name);
  const std::string suggestion = closest_name(name, names);
  if (!suggestion.empty()) message += "; did you mean " + in_quotes(suggestion) + "?";
  return Error{message};
}

// The exterior root: prismatic x, y, z then revolute z, y, x, in a chain, massless except link 5
// (the lower lumbar).
std::optional<Error> exterior_root_error(const ModelSpec& spec) {
  const auto& joints = spec.joints;
  static const Eigen::Vector3d kExteriorAxes[kExteriorDof] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                                              Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(),
                                                              Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
  for (int i = 0; i < kExteriorDof; ++i) {
    const auto& j = joints[static_cast<std::size_t>(i)];
    const JointType expected = i < 3 ? JointType::Prismatic : JointType::Revolute;
    if (j.parent != i - 1 || j.type != expected || (j.axis.normalized() - kExteriorAxes[i]).norm() > 1e-12 ||
        !j.placement_rotation.isIdentity(1e-12) || !j.placement_translation.isZero(0.0))
      return Error{"model " + in_quotes(spec.name) + ": exterior-root joint " + in_quotes(j.joint_name) + " (index " +
                   std::to_string(i) +
                   ") must be the chain prismatic x, y, z then revolute z, y, x with identity placements"};
    if (i < kExteriorDof - 1 && j.mass != 0.0)
      return Error{"model " + in_quotes(spec.name) + ": exterior link " + in_quotes(j.link_name) + " must be massless"};
  }
  return std::nullopt;
}

// Joint i of a model spec (names unique, parent earlier, axis, placement, limits, strengths, mass).
std::optional<Error> joint_error(const JointSpec& j, int i, std::unordered_set<std::string>& joint_names,
                                 std::unordered_set<std::string>& link_names) {
  const std::string where = "joint " + in_quotes(j.joint_name) + " (link " + in_quotes(j.link_name) + ")";
  if (j.joint_name.empty() || j.link_name.empty())
    return Error{"joint at index " + std::to_string(i) + ": empty joint or link name"};
  if (!joint_names.insert(j.joint_name).second) return Error{"duplicate joint name " + in_quotes(j.joint_name)};
  if (!link_names.insert(j.link_name).second) return Error{"duplicate link name " + in_quotes(j.link_name)};
  if (i > 0 && (j.parent < 0 || j.parent >= i))
    return Error{where + ": parent index " + std::to_string(j.parent) +
                 " must name an earlier link (topological order, parent < child)"};
  if (!finite(j.axis) || j.axis.norm() < 1e-9) return Error{where + ": joint axis must be a non-zero finite vector"};
  if (!j.placement_translation.allFinite() || !j.placement_rotation.allFinite() ||
      !(j.placement_rotation.transpose() * j.placement_rotation).isIdentity(1e-9) ||
      std::abs(j.placement_rotation.determinant() - 1.0) > 1e-9)
    return Error{where + ": placement must be a finite rigid transform (orthonormal rotation, det +1)"};
  if (std::isnan(j.lower) || std::isnan(j.upper) || std::isnan(j.neutral))
    return Error{where + ": limits and neutral must be numbers"};
  if (j.lower > j.upper) {
    std::ostringstream s;
    s << where << ": joint limits min " << j.lower << " > max " << j.upper;
    return Error{s.str()};
  }
  if (j.neutral < j.lower || j.neutral > j.upper) {
    std::ostringstream s;
    s << where << ": neutral " << j.neutral << " outside limits [" << j.lower << ", " << j.upper << "]";
    return Error{s.str()};
  }
  if (!(j.strength_positive > 0.0) || !(j.strength_negative > 0.0))
    return Error{where + ": joint strengths must be positive"};
  for (const double sd : {j.strength_sd_positive, j.strength_sd_negative})
    if (!std::isfinite(sd) || sd < 0.0) return Error{where + ": strength standard deviations must be finite and >= 0"};
  if (!std::isfinite(j.mass) || j.mass < 0.0) return Error{where + ": link mass must be finite and >= 0"};
  if (!finite(j.com)) return Error{where + ": centre of mass must be finite"};
  return std::nullopt;
}

}  // namespace

std::string closest_name(std::string_view name, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_distance = 4;
  for (const auto& candidate : names) {
    const std::size_t d = edit_distance(name, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  return best;
}

Result<ManikinModel> ManikinModel::create(ModelSpec spec) {
  const auto& joints = spec.joints;
  const int n = static_cast<int>(joints.size());
  if (n < kExteriorDof + 1)
    return Error{"model " + in_quotes(spec.name) +
                 ": needs the six exterior-root joints and at least one body link, got " + std::to_string(n) +
                 " joints"};

  if (std::optional<Error> e = exterior_root_error(spec)) return *e;

  std::unordered_set<std::string> joint_names, link_names, frame_names;
  for (int i = 0; i < n; ++i)
    if (std::optional<Error> e = joint_error(joints[static_cast<std::size_t>(i)], i, joint_names, link_names))
      return *e;

  ManikinModel m;
  m.name_ = std::move(spec.name);
  m.subject_ = spec.subject;
  const auto un = static_cast<std::size_t>(n);
  m.parent_.resize(un);
  m.type_.resize(un);
  m.axis_.resize(un);
  m.axis_parent_.resize(un);
  m.axis_kind_.resize(un);
  m.axis_sign_.resize(un);
  m.identity_placement_.resize(un);
  m.rot0_.resize(un);
  m.trans0_.resize(un);
  m.lower_.resize(un);
  m.upper_.resize(un);
  m.neutral_.resize(un);
  m.strength_pos_.resize(un);
  m.strength_neg_.resize(un);
  m.strength_sd_pos_.resize(un);
  m.strength_sd_neg_.resize(un);
  m.mass_.resize(un);
  m.com_.resize(un);
  m.joint_names_.resize(un);
  m.link_names_.resize(un);
  for (std::size_t i = 0; i < un; ++i) {
    auto& j = spec.joints[i];
    m.parent_[i] = i == 0 ? -1 : j.parent;
    m.type_[i] = j.type;
    m.axis_[i] = j.axis.normalized();
    m.rot0_[i] = j.placement_rotation;
    m.trans0_[i] = j.placement_translation;
    m.axis_parent_[i] = j.placement_rotation * m.axis_[i];
    m.axis_kind_[i] = 3;
    m.axis_sign_[i] = 1.0;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(std::abs(m.axis_[i][k]) - 1.0) == 0.0 && m.axis_[i].squaredNorm() == 1.0) {
        m.axis_kind_[i] = k;
        m.axis_sign_[i] = m.axis_[i][k] > 0.0 ? 1.0 : -1.0;
      }
    }
    m.identity_placement_[i] = j.placement_rotation == Eigen::Matrix3d::Identity() ? 1 : 0;
    m.lower_[i] = j.lower;
    m.upper_[i] = j.upper;
    m.neutral_[i] = j.neutral;
    m.strength_pos_[i] = j.strength_positive;
    m.strength_neg_[i] = j.strength_negative;
    m.strength_sd_pos_[i] = j.strength_sd_positive;
    m.strength_sd_neg_[i] = j.strength_sd_negative;
    m.mass_[i] = j.mass;
    m.com_[i] = j.com;
    m.joint_names_[i] = std::move(j.joint_name);
    m.link_names_[i] = std::move(j.link_name);
    m.total_mass_ += j.mass;
  }
  if (!(m.total_mass_ > 0.0)) return Error{"model " + in_quotes(m.name_) + ": total mass must be positive"};

  // Support chains, root first.
  m.support_offset_.assign(un + 1, 0);
  std::vector<int> chain;
  for (int i = 0; i < n; ++i) {
    chain.clear();
    for (int a = i; a >= 0; a = m.parent_[static_cast<std::size_t>(a)]) chain.push_back(a);
    std::reverse(chain.begin(), chain.end());
    m.support_.insert(m.support_.end(), chain.begin(), chain.end());
    m.support_offset_[static_cast<std::size_t>(i) + 1] = static_cast<int>(m.support_.size());
  }

  for (auto& f : spec.frames) {
    if (f.name.empty()) return Error{"frame with an empty name"};
    if (!frame_names.insert(f.name).second) return Error{"duplicate frame name " + in_quotes(f.name)};
    if (f.link < 0 || f.link >= n) return Error{"frame " + in_quotes(f.name) + ": link index out of range"};
    if (!f.position.allFinite() || !f.rotation.allFinite() || !(f.rotation.transpose() * f.rotation).isIdentity(1e-9) ||
        std::abs(f.rotation.determinant() - 1.0) > 1e-9)
      return Error{"frame " + in_quotes(f.name) + ": axes must be orthonormal and right-handed, position finite"};
  }
  m.frames_ = std::move(spec.frames);
  for (const auto& c : spec.contacts) {
    if (c.frame < 0 || c.frame >= static_cast<int>(m.frames_.size()))
      return Error{"contact rectangle: frame index out of range"};
    const std::string& fname = m.frames_[static_cast<std::size_t>(c.frame)].name;
    if (!(c.x_min < c.x_max) || !(c.y_min < c.y_max))
      return Error{"contact rectangle of frame " + in_quotes(fname) + ": needs x_min < x_max and y_min < y_max"};
  }
  m.contacts_ = std::move(spec.contacts);
  for (const auto& c : spec.capsules) {
    if (c.link < 0 || c.link >= n) return Error{"capsule: link index out of range"};
    if (!(c.radius > 0.0) || !std::isfinite(c.radius) || !c.a.allFinite() || !c.b.allFinite())
      return Error{"capsule of link " + in_quotes(m.link_names_[static_cast<std::size_t>(c.link)]) +
                   ": radius must be positive and end points finite"};
  }
  m.capsules_ = std::move(spec.capsules);
  return m;
}

bool ManikinModel::is_ancestor(int a, int i) const {
  for (const int* s = support_begin(i); s != support_end(i); ++s)
    if (*s == a) return true;
  return false;
}

const ContactRectangle* ManikinModel::contact_of_frame(int f) const {
  for (const auto& c : contacts_)
    if (c.frame == f) return &c;
  return nullptr;
}

Result<int> ManikinModel::joint_index(std::string_view name) const { return lookup("joint", name, joint_names_); }
Result<int> ManikinModel::link_index(std::string_view name) const { return lookup("link", name, link_names_); }
Result<int> ManikinModel::frame_index(std::string_view name) const {
  std::vector<std::string> names;
  names.reserve(frames_.size());
  for (const auto& f : frames_) names.push_back(f.name);
  return lookup("frame", name, names);
}

Eigen::VectorXd ManikinModel::neutral_configuration() const {
  return Eigen::Map<const Eigen::VectorXd>(neutral_.data(), dof());
}
Eigen::VectorXd ManikinModel::lower_limits() const { return Eigen::Map<const Eigen::VectorXd>(lower_.data(), dof()); }
Eigen::VectorXd ManikinModel::upper_limits() const { return Eigen::Map<const Eigen::VectorXd>(upper_.data(), dof()); }

void place_standing(const ManikinModel& model, Eigen::Ref<Eigen::VectorXd> q, const Eigen::Vector3d& floor_point,
                    double yaw) {
  q[0] = floor_point.x();
  q[1] = floor_point.y();
  q[2] = floor_point.z() + model.standing_root_height();
  q[3] = yaw;
  q[4] = 0.0;
  q[5] = 0.0;
}

// Upper bound of the distance between two frames over all postures: the sum of the lengths of
// the rigid offsets along the tree path between them (exterior prismatic joints excluded: a path
// through the exterior root is unbounded).
double ManikinModel::max_frame_distance(int frame_a, int frame_b) const {
  const auto chain = [&](int f) {
    std::vector<int> links;
    for (int l = frame(f).link; l >= 0; l = parent(l)) links.push_back(l);
    return links;
  };
  const std::vector<int> ca = chain(frame_a);
  const std::vector<int> cb = chain(frame_b);
  int common = -1;
  for (int l : ca)
    if (std::find(cb.begin(), cb.end(), l) != cb.end()) {
      common = l;
      break;
    }
  if (common < interior_root()) return std::numeric_limits<double>::infinity();
  double total = frame(frame_a).position.norm() + frame(frame_b).position.norm();
  for (const auto* c : {&ca, &cb})
    for (int l : *c) {
      if (l == common) break;
      total += placement_translation(l).norm();
      if (joint_type(l) == JointType::Prismatic) return std::numeric_limits<double>::infinity();
    }
  return total;
}

}  // namespace marionette::manikin
