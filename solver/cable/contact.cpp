// Smoothed penalty contact and regularised Coulomb friction of one cable node against one shape.
#include "solver/cable/internal/contact.hpp"

#include <cmath>

namespace marionette::cable {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

/// psi(p) / k, psi'(p) / k, psi''(p) / k of the penalty: 0 for p <= 0, p^3 / (6 e) up to the
/// smoothing depth e, then e^2 / 6 + e (p - e) / 2 + (p - e)^2 / 2 (C2 at 0 and e).
struct Penalty {
  double value = 0.0, slope = 0.0, curvature = 0.0;
};

Penalty penalty(double p, double e) {
  Penalty out;
  if (p <= 0.0) return out;
  if (p < e) {
    out.value = p * p * p / (6.0 * e);
    out.slope = p * p / (2.0 * e);
    out.curvature = p / e;
  } else {
    const double q = p - e;
    out.value = e * e / 6.0 + 0.5 * e * q + 0.5 * q * q;
    out.slope = 0.5 * e + q;
    out.curvature = 1.0;
  }
  return out;
}

/// Regularised Coulomb law of a slip z = |u| / s: the force is mu N f(z), f(z) = z (2 - z) up to
/// z = 1, then 1; its potential F(z) = z^2 - z^3 / 3, then 2/3 + (z - 1).
struct Slip {
  double potential = 0.0, force = 0.0, derivative = 0.0;
};

Slip slip_law(double z) {
  if (z >= 1.0) return {2.0 / 3.0 + (z - 1.0), 1.0, 0.0};
  return {z * z - z * z * z / 3.0, z * (2.0 - z), 2.0 - 2.0 * z};
}

}  // namespace

double penalty_force(const ContactSettings& c, double gap) {
  return c.stiffness * penalty(0.5 * c.smoothing - gap, c.smoothing).slope;
}

NodeContact node_contact(const ContactSettings& c, const geometry::Shape& shape, double radius, const Vector3d& x,
                         const FrictionMemory& mem, double mu, bool hessian) {
  NodeContact out;
  const double reach = 0.5 * c.smoothing + radius;
  const bool rubbing = mem.normal_force > 0.0 && mu > 0.0;
  if (!rubbing && geometry::distance_lower_bound(shape, x) > reach) return out;
  const geometry::Proximity pr = geometry::signed_distance(shape, x);
  out.gap = pr.distance - radius;
  out.normal = pr.normal;
  const double p = 0.5 * c.smoothing - out.gap;
  const Penalty ps = penalty(p, c.smoothing);
  if (ps.slope > 0.0) {
    out.active = true;
    out.energy = c.stiffness * ps.value;
    out.normal_force = c.stiffness * ps.slope;
    out.gradient = -out.normal_force * pr.normal;
    if (hessian)
      out.hessian = c.stiffness * ps.curvature * pr.normal * pr.normal.transpose() - out.normal_force * pr.hessian;
  }
  if (!rubbing) return out;
  // Friction: a tangential spring to the stick anchor in the plane of the lagged normal, its
  // force limited by mu N (N lagged): a potential of x for this frame, so the Hessian is exact.
  out.active = true;
  const double limit = mu * mem.normal_force;
  const Matrix3d T = Matrix3d::Identity() - mem.normal * mem.normal.transpose();
  const Vector3d u = T * (x - mem.anchor);
  const double y = u.norm();
  const double s = c.slip;
  const Slip law = slip_law(y / s);
  out.energy += limit * s * law.potential;
  // Near y = 0 the law is linear: force = (2 mu N / s) u.
  const double ratio = y > 1e-9 * s ? law.force / y : 2.0 / s;
  const Vector3d g = limit * ratio * u;
  out.gradient += g;
  out.friction_force = -g;
  if (hessian) {
    if (y > 1e-9 * s) {
      const Vector3d uh = u / y;
      const Matrix3d P = uh * uh.transpose();
      out.hessian += limit * (ratio * (T - P) + law.derivative / s * P);
    } else {
      out.hessian += limit * (2.0 / s) * T;
    }
  }
  return out;
}

}  // namespace marionette::cable
