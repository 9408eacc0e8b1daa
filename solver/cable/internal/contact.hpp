// Contact of a cable node with one rigid shape: smoothed penalty and regularised Coulomb friction
// (internal to the cable solver; docs/solver-cable.md, "Contact").
#pragma once

#include <Eigen/Core>

#include "solver/cable/model.hpp"
#include "solver/geometry/shapes.hpp"

namespace marionette::cable {

/// What a node remembers of its contact with a shape from the last converged frame: the stick
/// anchor, the normal and the normal force the friction of this frame uses (lagged).
struct FrictionMemory {
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double normal_force = 0.0;  ///< [N]; 0: no friction this frame
};

/// Energy of one node against one shape, its gradient and Hessian in the node position, and the
/// forces on the cable.
struct NodeContact {
  bool active = false;  ///< the penalty or the friction acts
  double energy = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  double gap = 0.0;  ///< surface distance minus the cable radius [m] (negative: penetration)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double normal_force = 0.0;                                 ///< [N], along `normal`, on the cable
  Eigen::Vector3d friction_force = Eigen::Vector3d::Zero();  ///< [N], on the cable
};

/// The penalty: gap g, p = smoothing / 2 - g, energy k psi(p) with psi C2 (cubic ramp of depth
/// `smoothing`, then quadratic), and friction of coefficient `mu` (the pair's: the shape's or the
/// cable's). Energy only when `hessian` is false.
NodeContact node_contact(const ContactSettings& settings, const geometry::Shape& shape, double radius,
                         const Eigen::Vector3d& x, const FrictionMemory& memory, double mu, bool hessian);

/// The normal force a node pressed to `gap` carries [N] (0 when apart).
double penalty_force(const ContactSettings& settings, double gap);

}  // namespace marionette::cable
