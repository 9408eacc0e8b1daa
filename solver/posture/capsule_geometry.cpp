#include "solver/posture/capsule_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace marionette::posture {

namespace {

constexpr double kTiny = 1e-14;

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

// A unit vector perpendicular to `axis` (any, deterministic); UnitZ for a zero axis.
Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& axis) {
  const double n = axis.norm();
  if (n < kTiny) return Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d u = axis / n;
  const Eigen::Vector3d trial = std::abs(u.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  return (trial - trial.dot(u) * u).normalized();
}

}  // namespace

double closest_parameter_on_segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 < kTiny * kTiny) return 0.0;
  return clamp01((p - a).dot(ab) / len2);
}

double closest_points_segment_segment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                                      const Eigen::Vector3d& q1, double& s, double& t, Eigen::Vector3d& c1,
                                      Eigen::Vector3d& c2) {
  const Eigen::Vector3d d1 = p1 - p0;
  const Eigen::Vector3d d2 = q1 - q0;
  const Eigen::Vector3d r = p0 - q0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  constexpr double eps = 1e-28;
  if (a <= eps && e <= eps) {
    s = t = 0.0;
  } else if (a <= eps) {
    s = 0.0;
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      t = 0.0;
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;  // >= 0; zero for parallel segments
      s = denom > 1e-12 * a * e ? clamp01((b * f - c * e) / denom) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
    }
  }
  c1 = p0 + s * d1;
  c2 = q0 + t * d2;
  return (c1 - c2).norm();
}

void finish_from_normal(const LinkCapsule& capsule, double distance, double t, const Eigen::Vector3d& normal,
                        const Eigen::Vector3d& point_on_object, CapsuleDistance& out) {
  const Eigen::Vector3d s = capsule.a + t * (capsule.b - capsule.a);
  out.distance = distance;
  out.segment_parameter = t;
  out.normal = normal;
  out.point_on_object = point_on_object;
  out.point_on_capsule = s - capsule.radius * normal;
  out.gradient_a = (1.0 - t) * normal;
  out.gradient_b = t * normal;
}

void finish_separated(const LinkCapsule& capsule, const Eigen::Vector3d& point_on_object, CapsuleDistance& out) {
  const double t = closest_parameter_on_segment(capsule.a, capsule.b, point_on_object);
  const Eigen::Vector3d s = capsule.a + t * (capsule.b - capsule.a);
  const Eigen::Vector3d v = s - point_on_object;
  const double len = v.norm();
  const Eigen::Vector3d n = len > kTiny ? Eigen::Vector3d(v / len) : any_perpendicular(capsule.b - capsule.a);
  finish_from_normal(capsule, len - capsule.radius, t, n, point_on_object, out);
}

CapsuleDistance capsule_sphere_distance(const LinkCapsule& capsule, const Eigen::Vector3d& centre,
                                        double sphere_radius) {
  CapsuleDistance out;
  const double t = closest_parameter_on_segment(capsule.a, capsule.b, centre);
  const Eigen::Vector3d s = capsule.a + t * (capsule.b - capsule.a);
  const Eigen::Vector3d v = s - centre;
  const double len = v.norm();
  const Eigen::Vector3d n = len > kTiny ? Eigen::Vector3d(v / len) : any_perpendicular(capsule.b - capsule.a);
  finish_from_normal(capsule, len - capsule.radius - sphere_radius, t, n, centre + sphere_radius * n, out);
  return out;
}

CapsuleDistance capsule_half_space_distance(const LinkCapsule& capsule, const Eigen::Vector3d& unit_normal,
                                            double offset) {
  CapsuleDistance out;
  const double ha = unit_normal.dot(capsule.a) - offset;
  const double hb = unit_normal.dot(capsule.b) - offset;
  // Ties (a segment parallel to the plane): split the gradient evenly, a valid subgradient.
  const double t = ha < hb ? 0.0 : (hb < ha ? 1.0 : 0.5);
  const Eigen::Vector3d s = capsule.a + t * (capsule.b - capsule.a);
  const double h = unit_normal.dot(s) - offset;
  finish_from_normal(capsule, h - capsule.radius, t, unit_normal, s - h * unit_normal, out);
  return out;
}

CapsulePairDistance capsule_pair_distance(const LinkCapsule& first, const LinkCapsule& second) {
  CapsulePairDistance out;
  double s = 0.0;
  double t = 0.0;
  Eigen::Vector3d c1;
  Eigen::Vector3d c2;
  const double len = closest_points_segment_segment(first.a, first.b, second.a, second.b, s, t, c1, c2);
  Eigen::Vector3d n;
  if (len > kTiny) {
    n = (c1 - c2) / len;
  } else {
    // Intersecting axes: the normal of the plane spanned by both axes (any choice is a valid
    // subgradient of a non-smooth point).
    const Eigen::Vector3d cross = (first.b - first.a).cross(second.b - second.a);
    n = cross.norm() > kTiny ? Eigen::Vector3d(cross.normalized()) : any_perpendicular(first.b - first.a);
  }
  out.distance = len - first.radius - second.radius;
  out.normal = n;
  out.first_parameter = s;
  out.second_parameter = t;
  out.point_on_first = c1 - first.radius * n;
  out.point_on_second = c2 + second.radius * n;
  out.gradient_first_a = (1.0 - s) * n;
  out.gradient_first_b = s * n;
  out.gradient_second_a = -(1.0 - t) * n;
  out.gradient_second_b = -t * n;
  return out;
}

CapsuleDistance capsule_capsule_distance(const LinkCapsule& capsule, const LinkCapsule& obstacle) {
  const CapsulePairDistance pair = capsule_pair_distance(capsule, obstacle);
  return {.distance = pair.distance,
          .point_on_capsule = pair.point_on_first,
          .point_on_object = pair.point_on_second,
          .normal = pair.normal,
          .segment_parameter = pair.first_parameter,
          .gradient_a = pair.gradient_first_a,
          .gradient_b = pair.gradient_first_b};
}

}  // namespace marionette::posture

namespace marionette::posture {

namespace {

// Inside a convex object the signed distance field is the maximum of several pieces (one per face);
// where two pieces tie, `second` is the gradient of the other one (else zero). The caller needs it:
// the minimum along a segment lies on such a tie when the segment crosses the object.
struct SdfGradient {
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Vector3d second = Eigen::Vector3d::Zero();
};
constexpr double kTieTolerance = 1e-9;

// Signed distance of a local point to a box of half extents h; `gradient` = unit outward normal.
double box_sdf(const Eigen::Vector3d& p, const Eigen::Vector3d& h, SdfGradient& grad) {
  Eigen::Vector3d& gradient = grad.first;
  grad.second.setZero();
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  if ((q.array() > 0.0).any()) {
    const Eigen::Vector3d v = p - p.cwiseMax(-h).cwiseMin(h);
    const double d = v.norm();
    gradient = v / d;
    return d;
  }
  Eigen::Index k = 0;
  const double d = q.maxCoeff(&k);
  gradient = Eigen::Vector3d::Zero();
  gradient[k] = p[k] >= 0.0 ? 1.0 : -1.0;
  if (std::abs(p[k]) < kTieTolerance) {  // mid-plane: the two opposite faces tie
    grad.second = -gradient;
    return d;
  }
  for (Eigen::Index j = 0; j < 3; ++j)
    if (j != k && q[j] > d - kTieTolerance) {
      grad.second[j] = p[j] >= 0.0 ? 1.0 : -1.0;
      break;
    }
  return d;
}

// Signed distance to a cylinder along z (radius r, half length hz).
double cylinder_sdf(const Eigen::Vector3d& p, double r, double hz, SdfGradient& grad) {
  Eigen::Vector3d& gradient = grad.first;
  grad.second.setZero();
  const double rho = std::hypot(p.x(), p.y());
  const double qr = rho - r;
  const double qz = std::abs(p.z()) - hz;
  const Eigen::Vector3d radial =
      rho > kTiny ? Eigen::Vector3d(p.x() / rho, p.y() / rho, 0.0) : Eigen::Vector3d::UnitX();
  const double sz = p.z() >= 0.0 ? 1.0 : -1.0;
  if (qr > 0.0 || qz > 0.0) {
    const Eigen::Vector3d closest = std::min(rho, r) * radial + Eigen::Vector3d(0.0, 0.0, std::clamp(p.z(), -hz, hz));
    const Eigen::Vector3d v = p - closest;
    const double d = v.norm();
    gradient = v / d;
    return d;
  }
  if (std::abs(qr - qz) < kTieTolerance) grad.second = qr > qz ? Eigen::Vector3d(0.0, 0.0, sz) : radial;
  if (qr > qz) {
    if (rho < kTieTolerance) grad.second = -radial;  // on the axis: every radial direction ties
    gradient = radial;
    return qr;
  }
  if (std::abs(p.z()) < kTieTolerance) grad.second = -Eigen::Vector3d(0.0, 0.0, sz);  // mid-plane
  gradient = Eigen::Vector3d(0.0, 0.0, sz);
  return qz;
}

// Minimises the convex g(t) = sdf(a_l + t (b_l - a_l)) over [0, 1] and fills `out` (world frame).
template <class Sdf>
CapsuleDistance min_sdf_along_axis(const LinkCapsule& capsule, const Eigen::Isometry3d& pose, Sdf&& sdf) {
  const Eigen::Isometry3d inv = pose.inverse();
  const Eigen::Vector3d al = inv * capsule.a;
  const Eigen::Vector3d dl = inv.linear() * (capsule.b - capsule.a);
  SdfGradient g;
  const auto value = [&](double t) { return sdf(Eigen::Vector3d(al + t * dl), g); };
  constexpr double ratio = 0.6180339887498949;  // (sqrt 5 - 1) / 2
  double lo = 0.0, hi = 1.0;
  double x1 = hi - ratio * (hi - lo), x2 = lo + ratio * (hi - lo);
  double f1 = value(x1), f2 = value(x2);
  for (int i = 0; i < 80 && hi - lo > 1e-15; ++i) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - ratio * (hi - lo);
      f1 = value(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + ratio * (hi - lo);
      f2 = value(x2);
    }
  }
  double t = 0.5 * (lo + hi);
  double best = value(t);
  for (const double end : {0.0, 1.0}) {
    const double f = value(end);
    if (f < best) {
      best = f;
      t = end;
    }
  }
  value(t);  // leaves the gradient of the minimiser in g
  const Eigen::Vector3d n = pose.linear() * g.first;
  const Eigen::Vector3d s = capsule.a + t * (capsule.b - capsule.a);
  CapsuleDistance out;
  finish_from_normal(capsule, best - capsule.radius, t, n, s - best * n, out);
  if (g.second.squaredNorm() > 0.0 && t > 0.0 && t < 1.0) {
    // Minimum on a tie of two pieces with slopes of opposite signs along the axis: the value's
    // gradient is the convex combination of both piece gradients that makes the slope vanish
    // (the multipliers of min_t max(l1, l2)).
    const double s1 = g.first.dot(dl);
    const double s2 = g.second.dot(dl);
    if (s1 * s2 < 0.0) {
      const double l1 = s2 / (s2 - s1);
      const Eigen::Vector3d combined = pose.linear() * (l1 * g.first + (1.0 - l1) * g.second);
      out.gradient_a = (1.0 - t) * combined;
      out.gradient_b = t * combined;
    }
  }
  return out;
}

}  // namespace

CapsuleDistance capsule_box_distance(const LinkCapsule& capsule, const Eigen::Isometry3d& pose,
                                     const Eigen::Vector3d& size) {
  const Eigen::Vector3d half = 0.5 * size;
  return min_sdf_along_axis(capsule, pose,
                            [&](const Eigen::Vector3d& p, SdfGradient& g) { return box_sdf(p, half, g); });
}

CapsuleDistance capsule_cylinder_distance(const LinkCapsule& capsule, const Eigen::Isometry3d& pose, double radius,
                                          double length) {
  const double hz = 0.5 * length;
  return min_sdf_along_axis(capsule, pose,
                            [&](const Eigen::Vector3d& p, SdfGradient& g) { return cylinder_sdf(p, radius, hz, g); });
}

}  // namespace marionette::posture
