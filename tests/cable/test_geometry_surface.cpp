// Triangle surfaces as contact shapes: a closed box mesh gives the box's own distances, normals
// and Hessians; a triangulated sphere's gradient and Hessian against central differences in the
// face, edge and vertex regions, outside and inside; an open sheet is one-sided over its faces
// and unsigned beyond its boundary; bad meshes are named.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "solver/geometry/shapes.hpp"

using namespace marionette::geometry;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Triangles = std::vector<std::array<std::uint32_t, 3>>;

namespace {

std::shared_ptr<const TriangleSurface> surface(std::vector<Vector3d> v, const Triangles& t) {
  auto s = TriangleSurface::make(std::move(v), t);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return s.ok() ? s.value() : nullptr;
}

/// The box centre c, half sizes h as 12 outward-wound triangles.
Shape box_mesh(const Vector3d& c, const Vector3d& h) {
  std::vector<Vector3d> v;
  for (int i = 0; i < 8; ++i)
    v.push_back(c + Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()));
  // Faces as corner quads (counter-clockwise seen from outside).
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  Triangles t;
  for (const auto& q : quads) {
    t.push_back({std::uint32_t(q[0]), std::uint32_t(q[1]), std::uint32_t(q[2])});
    t.push_back({std::uint32_t(q[0]), std::uint32_t(q[2]), std::uint32_t(q[3])});
  }
  return Shape::mesh(surface(v, t));
}

/// An icosahedron of radius R subdivided once (80 faces), outward wound.
Shape ball_mesh(double R) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3d> v = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                             {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  Triangles t = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (Vector3d& p : v) p = R * p.normalized();
  Triangles fine;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
  auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
    const auto key = std::make_pair(std::min(a, b), std::max(a, b));
    if (auto it = mid.find(key); it != mid.end()) return it->second;
    v.push_back(R * (v[a] + v[b]).normalized());
    return mid[key] = static_cast<std::uint32_t>(v.size() - 1);
  };
  for (const auto& f : t) {
    const std::uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
    fine.push_back({f[0], a, c});
    fine.push_back({f[1], b, a});
    fine.push_back({f[2], c, b});
    fine.push_back({a, b, c});
  }
  return Shape::mesh(surface(v, fine));
}

}  // namespace

TEST(GeometrySurface, AClosedBoxMeshIsTheBox) {
  const Vector3d c(0.1, -0.2, 0.3), h(0.2, 0.1, 0.15);
  const Shape mesh = box_mesh(c, h);
  const Shape box = Shape::box(c, 2.0 * h);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p = c + Vector3d(u(rng), u(rng), u(rng));
    const Proximity m = signed_distance(mesh, p), b = signed_distance(box, p);
    ASSERT_NEAR(m.distance, b.distance, 1e-12) << p.transpose();
    ASSERT_LE(distance_lower_bound(mesh, p), m.distance + 1e-12);
    if (b.distance > 1e-9) {  // outside: the same normal and Hessian (faces, edges, corners)
      EXPECT_LT((m.normal - b.normal).norm(), 1e-9) << p.transpose();
      EXPECT_LT((m.hessian - b.hessian).norm(), 1e-9 * (1.0 + b.hessian.norm())) << p.transpose();
    }
  }
}

TEST(GeometrySurface, GradientAndHessianMatchFiniteDifferences) {
  const Shape ball = ball_mesh(0.3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  int checked = 0, inside = 0;
  for (int i = 0; i < 3000 && checked < 400; ++i) {
    const Vector3d p(u(rng), u(rng), u(rng));
    const Proximity pr = signed_distance(ball, p);
    if (std::abs(pr.distance) < 1e-3) continue;  // the surface itself: the sign changes there
    const double h = 1e-6;
    bool smooth = true;  // away from the medial axis (where the nearest feature jumps)
    Vector3d grad;
    Matrix3d hess;
    for (int k = 0; k < 3 && smooth; ++k) {
      Vector3d e = Vector3d::Zero();
      e[k] = h;
      const Proximity a = signed_distance(ball, p + e), b = signed_distance(ball, p - e);
      grad[k] = (a.distance - b.distance) / (2 * h);
      hess.col(k) = (a.normal - b.normal) / (2 * h);
      smooth = (a.normal - b.normal).norm() < 1e-2;
    }
    if (!smooth) continue;
    ++checked;
    inside += pr.distance < 0.0;
    EXPECT_LT((pr.normal - grad).norm(), 1e-6) << p.transpose();
    EXPECT_LT((pr.hessian - hess).norm(), 1e-4 * (1.0 + hess.norm())) << p.transpose();
    EXPECT_NEAR(pr.normal.norm(), 1.0, 1e-12);
  }
  EXPECT_GE(checked, 400);
  EXPECT_GT(inside, 20);
}

TEST(GeometrySurface, AnOpenSheetIsOneSidedOverItsFacesAndUnsignedBeyondItsEdges) {
  // A 1 m x 1 m floor sheet at z = 0.2, wound to face +z.
  const Shape sheet =
      Shape::mesh(surface({{0, 0, 0.2}, {1, 0, 0.2}, {1, 1, 0.2}, {0, 1, 0.2}}, {{0, 1, 2}, {0, 2, 3}}));
  EXPECT_NEAR(signed_distance(sheet, Vector3d(0.3, 0.6, 0.25)).distance, 0.05, 1e-15);
  EXPECT_NEAR(signed_distance(sheet, Vector3d(0.3, 0.6, 0.15)).distance, -0.05, 1e-15);  // behind a face
  const Proximity beyond = signed_distance(sheet, Vector3d(1.3, 0.5, 0.16));             // past an edge, lower
  EXPECT_NEAR(beyond.distance, std::hypot(0.3, 0.04), 1e-15);
  EXPECT_GT(beyond.normal.x(), 0.99);
  const Proximity corner = signed_distance(sheet, Vector3d(-0.3, -0.4, 0.2));
  EXPECT_NEAR(corner.distance, 0.5, 1e-15);
  EXPECT_EQ(sheet.surface->triangle_count(), 2u);
}

TEST(GeometrySurface, BadMeshesAreNamed) {
  auto e = TriangleSurface::make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 3}});
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("vertex index 3 (3 vertices)"), std::string::npos) << e.error().message;
  e = TriangleSurface::make({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}});
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("no triangle with an area"), std::string::npos) << e.error().message;
  e = TriangleSurface::make({{0, 0, NAN}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("non-finite"), std::string::npos) << e.error().message;
  Shape none = Shape::mesh(nullptr);
  none.name = "cab";
  ASSERT_TRUE(validate(none).has_value());
  EXPECT_NE(validate(none)->message.find("mesh 'cab'"), std::string::npos);
}
