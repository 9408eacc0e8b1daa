// Rigid environment shapes and their signed distance with first and second derivatives.
//
// Closed forms (no iteration): the cable contact needs the exact gradient and Hessian of the
// distance of a point to a shape (docs/solver-cable.md, "Contact"). Outside a shape the distance
// is C1 and piecewise smooth (faces, edges, corners, rims); inside it is the (negative) depth
// below the nearest face, its Hessian zero except in the round parts.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "solver/geometry/surface.hpp"

namespace marionette::geometry {

enum class ShapeKind { Plane, Box, Sphere, Cylinder, Capsule, Mesh };
const char* shape_kind_name(ShapeKind kind);

/// One rigid shape in world coordinates [m].
struct Shape {
  std::string name;
  ShapeKind kind = ShapeKind::Plane;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();        ///< box, sphere, cylinder; plane: a point on it
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< box: local axes (columns) in the world
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();     ///< box: half edge lengths
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         ///< plane: unit normal; cylinder: unit axis
  double radius = 0.0;                                     ///< sphere, cylinder, capsule
  double half_length = 0.0;                                ///< cylinder: half its length
  Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();  ///< capsule axis ends
  std::shared_ptr<const TriangleSurface> surface;  ///< mesh: its triangles (shared, immutable)
  double friction = 0.0;                           ///< Coulomb coefficient of a cable on this shape
  /// The touching cable's coefficient (CableSpec::friction) instead of `friction`: a shape that
  /// declares none takes each cable's.
  bool friction_from_cable = false;
  /// Posed anew during a run (CableSolver::set_contact_shape: a manikin's body part). No clip is
  /// taken for a port in it (the clamp test of docs/solver-cable.md §9a looks at fixed shapes only).
  bool movable = false;

  static Shape plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, double friction = 0.0);
  static Shape box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, double friction = 0.0,
                   const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
  static Shape sphere(const Eigen::Vector3d& center, double radius, double friction = 0.0);
  static Shape cylinder(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double radius, double length,
                        double friction = 0.0);
  static Shape capsule(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double radius, double friction = 0.0);
  static Shape mesh(std::shared_ptr<const TriangleSurface> surface, double friction = 0.0);
};

/// A shape's invalid value, named (empty: valid).
std::optional<Error> validate(const Shape& shape);

/// Signed distance of a point to a shape's surface (negative inside), its gradient (the outward
/// unit normal at the closest surface point) and its Hessian.
struct Proximity {
  double distance = 0.0;                              ///< [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< d distance / d point (unit)
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();  ///< d^2 distance / d point^2 [1/m]
};

Proximity signed_distance(const Shape& shape, const Eigen::Vector3d& point);

/// Lower bound of the distance, cheap (bounding sphere; planes exact): skips far shapes.
double distance_lower_bound(const Shape& shape, const Eigen::Vector3d& point);

}  // namespace marionette::geometry
