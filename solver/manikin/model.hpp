// The manikin's kinematic tree: a constant model stored in flat arrays in topological order.
//
// Every link i (0 <= i < dof()) is carried by exactly one 1-DOF joint i (revolute or prismatic)
// that connects it to parent(i) < i. Links 0..5 are the exterior root: joints 0..2 are prismatic
// along world x, y, z and joints 3..5 are revolute about z (yaw), y (pitch), x (roll), so that the
// pose of link 5 is  T = Trans(q0, q1, q2) · Rz(q3) · Ry(q4) · Rx(q5).  Link 5 *is* the lower
// lumbar (the interior root, ancestor of every body link); links 0..4 are massless.
//
// Link pose:  R_i = R_p · R0_i · Rot(a_i, q_i),  p_i = p_p + R_p · t0_i (+ R_p · R0_i · a_i · q_i
// for a prismatic joint), with (R0_i, t0_i) the fixed placement of joint i in the parent frame and
// a_i the unit joint axis in the joint frame. Per-evaluation results live in ManikinData.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "solver/common/result.hpp"

namespace marionette::manikin {

enum class JointType : std::uint8_t { Revolute, Prismatic };
enum class Sex : std::uint8_t { Female, Male };

std::string_view to_string(Sex sex);
std::string_view to_string(JointType type);

inline constexpr int kExteriorDof = 6;
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Who the model was built for.
struct Subject {
  Sex sex = Sex::Male;
  double stature = 1.755;  // m (the male50 family member)
  double mass = 84.6;      // kg
};

// One link together with the joint that carries it.
struct JointSpec {
  std::string link_name;
  std::string joint_name;
  int parent = -1;
  JointType type = JointType::Revolute;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();                   // in the joint frame
  Eigen::Matrix3d placement_rotation = Eigen::Matrix3d::Identity();  // joint frame in parent frame
  Eigen::Vector3d placement_translation = Eigen::Vector3d::Zero();
  double lower = -kInfinity;  // rad or m
  double upper = kInfinity;
  double neutral = 0.0;
  // Maximum voluntary torque (N·m) in the direction of positive / negative joint motion.
  // Infinity means "not a muscle" (the exterior root).
  double strength_positive = kInfinity;
  double strength_negative = kInfinity;
  // Population standard deviation of that strength (N·m) where a study publishes one; 0 = none
  // published (the ergonomics' percent capable then assumes a coefficient of variation).
  double strength_sd_positive = 0.0;
  double strength_sd_negative = 0.0;
  double mass = 0.0;                              // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  // in the link frame
};

// A named frame rigidly attached to a link.
struct FrameSpec {
  std::string name;
  int link = -1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // frame axes in the link frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // frame origin in the link frame
};

// Support polygon of a sole (or palm) frame: a rectangle in the frame's x-y plane (z = 0).
struct ContactRectangle {
  int frame = -1;
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
};

// A collision capsule: segment a-b in the link frame, radius r.
struct Capsule {
  int link = -1;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

struct ModelSpec {
  std::string name;
  Subject subject;
  std::vector<JointSpec> joints;
  std::vector<FrameSpec> frames;
  std::vector<ContactRectangle> contacts;
  std::vector<Capsule> capsules;
};

class ManikinModel {
 public:
  // Validates the spec (names unique, parent < index, exterior root structure, unit axes,
  // lower <= neutral <= upper, positive strengths, finite non-negative masses, orthonormal frames,
  // positive capsule radii, ...) and returns an error naming the offending item.
  static Result<ManikinModel> create(ModelSpec spec);

  const std::string& name() const { return name_; }
  const Subject& subject() const { return subject_; }
  int dof() const { return static_cast<int>(parent_.size()); }
  int interior_dof() const { return dof() - kExteriorDof; }
  static constexpr int interior_root() { return kExteriorDof - 1; }

  // Per joint / link (index i carries link i and joint i).
  int parent(int i) const { return parent_[static_cast<std::size_t>(i)]; }
  JointType joint_type(int i) const { return type_[static_cast<std::size_t>(i)]; }
  const Eigen::Vector3d& axis(int i) const { return axis_[static_cast<std::size_t>(i)]; }
  const Eigen::Matrix3d& placement_rotation(int i) const { return rot0_[static_cast<std::size_t>(i)]; }
  const Eigen::Vector3d& placement_translation(int i) const { return trans0_[static_cast<std::size_t>(i)]; }
  // R0_i · a_i, the joint axis expressed in the parent link frame (precomputed).
  const Eigen::Vector3d& axis_in_parent(int i) const { return axis_parent_[static_cast<std::size_t>(i)]; }
  // 0, 1, 2 when the joint axis is +-x, +-y, +-z exactly (sign in axis_sign), 3 otherwise; lets
  // forward kinematics rotate two columns instead of multiplying 3x3 matrices.
  int axis_kind(int i) const { return axis_kind_[static_cast<std::size_t>(i)]; }
  double axis_sign(int i) const { return axis_sign_[static_cast<std::size_t>(i)]; }
  bool placement_is_identity_rotation(int i) const { return identity_placement_[static_cast<std::size_t>(i)] != 0; }
  double lower_limit(int i) const { return lower_[static_cast<std::size_t>(i)]; }
  double upper_limit(int i) const { return upper_[static_cast<std::size_t>(i)]; }
  double neutral(int i) const { return neutral_[static_cast<std::size_t>(i)]; }
  double strength_positive(int i) const { return strength_pos_[static_cast<std::size_t>(i)]; }
  double strength_negative(int i) const { return strength_neg_[static_cast<std::size_t>(i)]; }
  // Published population SD of the strength (N·m), 0 where none is published (JointSpec).
  double strength_sd_positive(int i) const { return strength_sd_pos_[static_cast<std::size_t>(i)]; }
  double strength_sd_negative(int i) const { return strength_sd_neg_[static_cast<std::size_t>(i)]; }
  double link_mass(int i) const { return mass_[static_cast<std::size_t>(i)]; }
  const Eigen::Vector3d& link_com(int i) const { return com_[static_cast<std::size_t>(i)]; }
  const std::string& joint_name(int i) const { return joint_names_[static_cast<std::size_t>(i)]; }
  const std::string& link_name(int i) const { return link_names_[static_cast<std::size_t>(i)]; }
  double total_mass() const { return total_mass_; }

  // Strength in the direction of `torque` (positive direction for torque >= 0).
  double strength(int i, double torque) const {
    return torque >= 0.0 ? strength_pos_[static_cast<std::size_t>(i)] : strength_neg_[static_cast<std::size_t>(i)];
  }
  // Signed load ratio torque / strength(direction of torque); |load| <= 1 is within capacity.
  // 0 for the exterior root (infinite strength). The posture cost sum(load^2) is C1 in the torque.
  double load(int i, double torque) const { return torque / strength(i, torque); }
  // d load / d torque = 1 / strength(direction of torque).
  double load_derivative(int i, double torque) const { return 1.0 / strength(i, torque); }

  // Ancestors of link i including i itself, root first (the joints that move link i).
  const int* support_begin(int i) const { return support_.data() + support_offset_[static_cast<std::size_t>(i)]; }
  const int* support_end(int i) const { return support_.data() + support_offset_[static_cast<std::size_t>(i) + 1]; }
  int support_size(int i) const {
    return support_offset_[static_cast<std::size_t>(i) + 1] - support_offset_[static_cast<std::size_t>(i)];
  }
  bool is_ancestor(int a, int i) const;  // a is i or an ancestor of i

  // Frames, contacts, capsules.
  int frame_count() const { return static_cast<int>(frames_.size()); }
  const FrameSpec& frame(int f) const { return frames_[static_cast<std::size_t>(f)]; }
  const std::vector<ContactRectangle>& contacts() const { return contacts_; }
  const std::vector<Capsule>& capsules() const { return capsules_; }
  // Contact rectangle attached to frame f, or nullptr.
  const ContactRectangle* contact_of_frame(int f) const;

  // Name lookups: error naming the unknown item (with a close match when there is one).
  Result<int> joint_index(std::string_view name) const;
  Result<int> link_index(std::string_view name) const;
  Result<int> frame_index(std::string_view name) const;

  // Neutral configuration: exterior root at standing height (soles on z = 0, facing +x),
  // interior joints at their neutral value.
  Eigen::VectorXd neutral_configuration() const;
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  // Height of the lower-lumbar origin (mid hip joint centres) above the floor in the neutral
  // standing posture.
  double standing_root_height() const { return neutral_[2]; }
  // Upper bound of the distance between frames `frame_a` and `frame_b` (indices) over all
  // postures [m]: the lengths of the rigid offsets along the tree path between them; infinite
  // through the exterior root or a prismatic joint (the posture solver's reach checks, the
  // executor's "beyond reach of the feet" message).
  double max_frame_distance(int frame_a, int frame_b) const;

 private:
  ManikinModel() = default;

  std::string name_;
  Subject subject_;
  std::vector<int> parent_;
  std::vector<JointType> type_;
  std::vector<Eigen::Vector3d> axis_;
  std::vector<Eigen::Vector3d> axis_parent_;
  std::vector<int> axis_kind_;
  std::vector<double> axis_sign_;
  std::vector<char> identity_placement_;
  std::vector<Eigen::Matrix3d> rot0_;
  std::vector<Eigen::Vector3d> trans0_;
  std::vector<double> lower_, upper_, neutral_, strength_pos_, strength_neg_, strength_sd_pos_, strength_sd_neg_, mass_;
  std::vector<Eigen::Vector3d> com_;
  std::vector<std::string> joint_names_, link_names_;
  std::vector<int> support_;
  std::vector<int> support_offset_;
  std::vector<FrameSpec> frames_;
  std::vector<ContactRectangle> contacts_;
  std::vector<Capsule> capsules_;
  double total_mass_ = 0.0;
};

// Places the exterior root so that the neutral standing manikin has its lower lumbar above
// `floor_point` and faces the direction `yaw` (rad, about world z; 0 faces +x, pi/2 faces +y).
// Only q[0..5] are written.
void place_standing(const ManikinModel& model, Eigen::Ref<Eigen::VectorXd> q, const Eigen::Vector3d& floor_point,
                    double yaw);

// Closest name in `names` to `name` (edit distance <= 3), or empty.
std::string closest_name(std::string_view name, const std::vector<std::string>& names);

}  // namespace marionette::manikin
