// Triangle surfaces: nearest feature by a bounding-box tree, closed-form distance derivatives.
#include "solver/geometry/surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <utility>

#include "solver/geometry/shapes.hpp"

namespace marionette::geometry {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kTiny = 1e-12;
constexpr int kLeafSize = 4;

/// The nearest feature of a triangle (a, b, c) to p: 0-2 the vertex, 3-5 the edge (i, i+1), 6 the
/// face; and the nearest point (Ericson, Real-Time Collision Detection, 5.1.5: Voronoi regions).
struct Nearest {
  int feature = 6;
  Vector3d point;
};

Nearest nearest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {0, a};
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {1, b};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return {3, a + (d1 / (d1 - d3)) * ab};
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {2, c};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return {5, a + (d2 / (d2 - d6)) * ac};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) return {4, b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)};
  const double denom = 1.0 / (va + vb + vc);
  return {6, a + ab * (vb * denom) + ac * (vc * denom)};
}

}  // namespace

Result<std::shared_ptr<const TriangleSurface>> TriangleSurface::make(
    std::vector<Vector3d> vertices, const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  auto s = std::make_shared<TriangleSurface>();
  for (const Vector3d& v : vertices)
    if (!v.allFinite()) return Error{"a vertex with a non-finite coordinate"};
  s->vertices_ = std::move(vertices);
  const auto nv = s->vertices_.size();
  for (const auto& t : triangles) {
    for (std::uint32_t i : t)
      if (i >= nv)
        return Error{"a triangle with vertex index " + std::to_string(i) + " (" + std::to_string(nv) + " vertices)"};
    const Vector3d& a = s->vertices_[t[0]];
    const Vector3d n = (s->vertices_[t[1]] - a).cross(s->vertices_[t[2]] - a);
    if (!(n.norm() > kTiny * std::max(1.0, a.norm()))) continue;  // degenerate: no face, no normal
    Triangle tri;
    tri.v = {static_cast<int>(t[0]), static_cast<int>(t[1]), static_cast<int>(t[2])};
    tri.normal = n.normalized();
    s->tris_.push_back(tri);
  }
  if (s->tris_.empty()) return Error{"no triangle with an area"};
  // Pseudo-normals: edges by the sum of their triangles' normals, vertices angle-weighted.
  std::map<std::pair<int, int>, std::vector<int>> edge_tris;
  for (std::size_t t = 0; t < s->tris_.size(); ++t)
    for (int i = 0; i < 3; ++i) {
      const int a = s->tris_[t].v[i], b = s->tris_[t].v[(i + 1) % 3];
      edge_tris[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(t));
    }
  s->vertex_normal_.assign(nv, Vector3d::Zero());
  s->vertex_boundary_.assign(nv, 0);
  for (Triangle& tri : s->tris_) {
    for (int i = 0; i < 3; ++i) {
      const int a = tri.v[i], b = tri.v[(i + 1) % 3];
      const std::vector<int>& ts = edge_tris[{std::min(a, b), std::max(a, b)}];
      Vector3d n = Vector3d::Zero();
      for (int t : ts) n += s->tris_[t].normal;
      tri.boundary[i] = ts.size() == 1;
      tri.edge_normal[i] = n.norm() > kTiny ? Vector3d(n.normalized()) : tri.normal;
      if (tri.boundary[i]) s->vertex_boundary_[a] = s->vertex_boundary_[b] = 1;
      const int c = tri.v[(i + 2) % 3];
      const Vector3d e1 = (s->vertices_[b] - s->vertices_[a]).normalized();
      const Vector3d e2 = (s->vertices_[c] - s->vertices_[a]).normalized();
      s->vertex_normal_[a] += std::acos(std::clamp(e1.dot(e2), -1.0, 1.0)) * tri.normal;
    }
  }
  for (Vector3d& n : s->vertex_normal_)
    if (n.norm() > kTiny) n.normalize();
  s->order_.resize(s->tris_.size());
  std::iota(s->order_.begin(), s->order_.end(), 0);
  s->nodes_.reserve(2 * s->tris_.size() / kLeafSize + 2);
  s->build(0, static_cast<int>(s->tris_.size()));
  s->bounds_ = s->nodes_[0].box;
  return std::shared_ptr<const TriangleSurface>(std::move(s));
}

int TriangleSurface::build(int first, int count) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, centres;
  for (int k = first; k < first + count; ++k) {
    const Triangle& t = tris_[order_[k]];
    Vector3d c = Vector3d::Zero();
    for (int v : t.v) {
      box.extend(vertices_[v]);
      c += vertices_[v] / 3.0;
    }
    centres.extend(c);
  }
  nodes_[index].box = box;
  if (count <= kLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  int axis = 0;
  centres.sizes().maxCoeff(&axis);
  auto centre = [&](int t) {
    const Triangle& tri = tris_[t];
    return vertices_[tri.v[0]][axis] + vertices_[tri.v[1]][axis] + vertices_[tri.v[2]][axis];
  };
  const int half = count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + first + half, order_.begin() + first + count,
                   [&](int a, int b) {
                     const double ca = centre(a), cb = centre(b);
                     return ca < cb || (ca == cb && a < b);
                   });
  const int left = build(first, half);
  const int right = build(first + half, count - half);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

void TriangleSurface::nearest(int node, const Vector3d& p, double& best2, int& best) const {
  const Node& n = nodes_[node];
  if (n.left < 0) {
    for (int k = n.first; k < n.first + n.count; ++k) {
      const Triangle& t = tris_[order_[k]];
      const Nearest q = nearest_on_triangle(p, vertices_[t.v[0]], vertices_[t.v[1]], vertices_[t.v[2]]);
      const double d2 = (p - q.point).squaredNorm();
      if (d2 < best2 || (d2 == best2 && order_[k] < best)) {
        best2 = d2;
        best = order_[k];
      }
    }
    return;
  }
  const double dl = nodes_[n.left].box.squaredExteriorDistance(p);
  const double dr = nodes_[n.right].box.squaredExteriorDistance(p);
  const int first = dl <= dr ? n.left : n.right;
  const int second = dl <= dr ? n.right : n.left;
  if (std::min(dl, dr) <= best2) nearest(first, p, best2, best);
  if (std::max(dl, dr) <= best2) nearest(second, p, best2, best);
}

double TriangleSurface::lower_bound(const Vector3d& p) const {
  const double outside = bounds_.squaredExteriorDistance(p);
  // Inside the bounds no point is deeper below the surface than the bounds' diagonal.
  return outside > 0.0 ? std::sqrt(outside) : -bounds_.diagonal().norm();
}

Proximity TriangleSurface::distance(const Vector3d& p) const {
  double best2 = std::numeric_limits<double>::infinity();
  int best = 0;
  nearest(0, p, best2, best);
  const Triangle& t = tris_[best];
  const Vector3d& a = vertices_[t.v[0]];
  const Vector3d& b = vertices_[t.v[1]];
  const Vector3d& c = vertices_[t.v[2]];
  const Nearest q = nearest_on_triangle(p, a, b, c);
  const Vector3d v = p - q.point;
  const double u = v.norm();
  Proximity out;
  if (q.feature == 6) {  // the face: the plane's distance, signed by the winding
    out.distance = v.dot(t.normal);
    out.normal = t.normal;
    return out;
  }
  const bool edge = q.feature >= 3;
  const int i = edge ? q.feature - 3 : q.feature;
  const Vector3d pseudo = edge ? t.edge_normal[i] : vertex_normal_[t.v[i]];
  const bool unsigned_feature = edge ? t.boundary[i] : vertex_boundary_[t.v[i]] != 0;
  if (u < kTiny) {  // on the feature itself
    out.distance = 0.0;
    out.normal = pseudo;
    return out;
  }
  const double sign = unsigned_feature || v.dot(pseudo) >= 0.0 ? 1.0 : -1.0;
  const Vector3d w = v / u;
  out.distance = sign * u;
  out.normal = sign * w;
  Matrix3d H = Matrix3d::Identity() - w * w.transpose();
  if (edge) {
    const Vector3d e = (vertices_[t.v[(i + 1) % 3]] - vertices_[t.v[i]]).normalized();
    H -= e * e.transpose();
  }
  out.hessian = (sign / u) * H;
  return out;
}

}  // namespace marionette::geometry
