// Closed-form signed distances of a point to planes, boxes, spheres, cylinders and capsules.
#include "solver/geometry/shapes.hpp"

#include <algorithm>
#include <cmath>

namespace marionette::geometry {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kTiny = 1e-12;

/// A unit vector perpendicular to `a` (deterministic).
Vector3d perpendicular(const Vector3d& a) {
  const Vector3d t = std::abs(a.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  return a.cross(t).normalized();
}

/// Distance to a point `q` of a locus whose own derivative dq/dp is `dq` (projector-like).
Proximity around(const Vector3d& p, const Vector3d& q, double radius, const Matrix3d& dq, const Vector3d& fallback) {
  Proximity out;
  const Vector3d v = p - q;
  const double r = v.norm();
  if (r < kTiny) {  // on the locus itself: the normal is arbitrary, the Hessian unbounded (not used)
    out.distance = -radius;
    out.normal = fallback;
    return out;
  }
  out.distance = r - radius;
  out.normal = v / r;
  out.hessian = (Matrix3d::Identity() - out.normal * out.normal.transpose()) * (Matrix3d::Identity() - dq) / r;
  out.hessian = 0.5 * (out.hessian + out.hessian.transpose()).eval();
  return out;
}

Proximity box_distance(const Shape& s, const Vector3d& p) {
  const Vector3d l = s.rotation.transpose() * (p - s.center);
  Vector3d q, sign;
  for (int i = 0; i < 3; ++i) {
    sign[i] = l[i] < 0.0 ? -1.0 : 1.0;
    q[i] = std::abs(l[i]) - s.half_size[i];
  }
  Proximity out;
  Vector3d nl = Vector3d::Zero();
  Matrix3d Hl = Matrix3d::Zero();
  if ((q.array() > 0.0).any()) {
    Vector3d v = Vector3d::Zero();
    Matrix3d P = Matrix3d::Zero();
    for (int i = 0; i < 3; ++i)
      if (q[i] > 0.0) {
        v[i] = sign[i] * q[i];
        P(i, i) = 1.0;
      }
    const double d = v.norm();
    out.distance = d;
    nl = v / d;
    Hl = (P - nl * nl.transpose()) / d;
  } else {
    int i = 0;
    q.maxCoeff(&i);
    out.distance = q[i];
    nl[i] = sign[i];
  }
  out.normal = s.rotation * nl;
  out.hessian = s.rotation * Hl * s.rotation.transpose();
  return out;
}

Proximity cylinder_distance(const Shape& s, const Vector3d& p) {
  const Vector3d& a = s.axis;
  const Vector3d w = p - s.center;
  const double z = w.dot(a);
  const Vector3d radial = w - z * a;
  const double rho = radial.norm();
  const Vector3d e = rho > kTiny ? Vector3d(radial / rho) : perpendicular(a);
  const Vector3d ephi = a.cross(e);
  const double sz = z < 0.0 ? -1.0 : 1.0;
  const double dr = rho - s.radius;
  const double dz = std::abs(z) - s.half_length;
  Proximity out;
  const Matrix3d side_h = rho > kTiny ? Matrix3d(ephi * ephi.transpose() / rho) : Matrix3d::Zero();
  if (dr > 0.0 && dz > 0.0) {  // the rim circle
    const Vector3d v = dr * e + dz * sz * a;
    const double d = v.norm();
    out.distance = d;
    out.normal = v / d;
    out.hessian =
        (Matrix3d::Identity() - out.normal * out.normal.transpose() - (s.radius / rho) * ephi * ephi.transpose()) / d;
  } else if (dr > dz) {  // the side (outside, or the nearer face from inside)
    out.distance = dr;
    out.normal = e;
    out.hessian = side_h;
  } else {  // a flat end
    out.distance = dz;
    out.normal = sz * a;
  }
  return out;
}

}  // namespace

const char* shape_kind_name(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::Plane: return "plane";
    case ShapeKind::Box: return "box";
    case ShapeKind::Sphere: return "sphere";
    case ShapeKind::Cylinder: return "cylinder";
    case ShapeKind::Capsule: return "capsule";
    case ShapeKind::Mesh: return "mesh";
  }
  return "shape";
}

Shape Shape::plane(const Vector3d& point, const Vector3d& normal, double friction) {
  Shape s;
  s.kind = ShapeKind::Plane;
  s.center = point;
  s.axis = normal.normalized();
  s.friction = friction;
  return s;
}

Shape Shape::box(const Vector3d& center, const Vector3d& size, double friction, const Matrix3d& rotation) {
  Shape s;
  s.kind = ShapeKind::Box;
  s.center = center;
  s.half_size = 0.5 * size;
  s.rotation = rotation;
  s.friction = friction;
  return s;
}

Shape Shape::sphere(const Vector3d& center, double radius, double friction) {
  Shape s;
  s.kind = ShapeKind::Sphere;
  s.center = center;
  s.radius = radius;
  s.friction = friction;
  return s;
}

Shape Shape::cylinder(const Vector3d& center, const Vector3d& axis, double radius, double length, double friction) {
  Shape s;
  s.kind = ShapeKind::Cylinder;
  s.center = center;
  s.axis = axis.normalized();
  s.radius = radius;
  s.half_length = 0.5 * length;
  s.friction = friction;
  return s;
}

Shape Shape::capsule(const Vector3d& from, const Vector3d& to, double radius, double friction) {
  Shape s;
  s.kind = ShapeKind::Capsule;
  s.from = from;
  s.to = to;
  s.center = 0.5 * (from + to);
  s.radius = radius;
  s.friction = friction;
  return s;
}

Shape Shape::mesh(std::shared_ptr<const TriangleSurface> surface, double friction) {
  Shape s;
  s.kind = ShapeKind::Mesh;
  if (surface) s.center = surface->bounds().center();
  s.surface = std::move(surface);
  s.friction = friction;
  return s;
}

std::optional<Error> validate(const Shape& s) {
  const std::string what = std::string(shape_kind_name(s.kind)) + (s.name.empty() ? "" : " '" + s.name + "'");
  if (!s.center.allFinite() || !s.rotation.allFinite() || !s.half_size.allFinite() || !s.axis.allFinite() ||
      !std::isfinite(s.radius) || !std::isfinite(s.half_length) || !s.from.allFinite() || !s.to.allFinite())
    return Error{what + ": a non-finite value"};
  if (!(s.friction >= 0.0) || !std::isfinite(s.friction))
    return Error{what + ": friction coefficient " + std::to_string(s.friction) + " (must be >= 0)"};
  switch (s.kind) {
    case ShapeKind::Plane:
    case ShapeKind::Cylinder:
      if (std::abs(s.axis.norm() - 1.0) > 1e-9) return Error{what + ": its normal/axis is not a unit vector"};
      if (s.kind == ShapeKind::Cylinder && !(s.radius > 0.0 && s.half_length > 0.0))
        return Error{what + ": radius and length must be > 0"};
      break;
    case ShapeKind::Box:
      if (!(s.half_size.array() > 0.0).all()) return Error{what + ": every edge length must be > 0"};
      if (!(s.rotation.transpose() * s.rotation).isIdentity(1e-9))
        return Error{what + ": its rotation is not orthonormal"};
      break;
    case ShapeKind::Sphere:
    case ShapeKind::Capsule:
      if (!(s.radius > 0.0)) return Error{what + ": radius must be > 0"};
      break;
    case ShapeKind::Mesh:
      if (!s.surface) return Error{what + ": no triangles"};
      break;
  }
  return std::nullopt;
}

Proximity signed_distance(const Shape& s, const Vector3d& p) {
  switch (s.kind) {
    case ShapeKind::Plane: {
      Proximity out;
      out.distance = s.axis.dot(p - s.center);
      out.normal = s.axis;
      return out;
    }
    case ShapeKind::Box: return box_distance(s, p);
    case ShapeKind::Sphere: return around(p, s.center, s.radius, Matrix3d::Zero(), Vector3d::UnitZ());
    case ShapeKind::Cylinder: return cylinder_distance(s, p);
    case ShapeKind::Capsule: {
      const Vector3d ab = s.to - s.from;
      const double l2 = ab.squaredNorm();
      const double t = l2 > 0.0 ? std::clamp((p - s.from).dot(ab) / l2, 0.0, 1.0) : 0.0;
      // Inside the span the closest point follows p along the axis: dq/dp = e e^T.
      const Matrix3d dq = t > 0.0 && t < 1.0 ? Matrix3d(ab * ab.transpose() / l2) : Matrix3d::Zero();
      return around(p, s.from + t * ab, s.radius, dq, l2 > 0.0 ? perpendicular(ab / std::sqrt(l2)) : Vector3d::UnitZ());
    }
    case ShapeKind::Mesh: return s.surface->distance(p);
  }
  return {};
}

double distance_lower_bound(const Shape& s, const Vector3d& p) {
  switch (s.kind) {
    case ShapeKind::Plane: return s.axis.dot(p - s.center);
    case ShapeKind::Box: return (p - s.center).norm() - s.half_size.norm();
    case ShapeKind::Sphere: return (p - s.center).norm() - s.radius;
    case ShapeKind::Cylinder:
      return (p - s.center).norm() - std::sqrt(s.radius * s.radius + s.half_length * s.half_length);
    case ShapeKind::Capsule: return (p - s.center).norm() - 0.5 * (s.to - s.from).norm() - s.radius;
    case ShapeKind::Mesh: return s.surface->lower_bound(p);
  }
  return 0.0;
}

}  // namespace marionette::geometry
