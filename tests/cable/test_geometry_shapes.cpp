// Signed distances of the contact shapes: values at known points, gradient and Hessian against
// central finite differences in every region (faces, edges, corners, rims, inside).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "solver/geometry/shapes.hpp"

using namespace marionette::geometry;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

void expect_derivatives(const Shape& s, const Vector3d& p) {
  const Proximity pr = signed_distance(s, p);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Vector3d e = Vector3d::Zero();
    e[k] = h;
    const Proximity a = signed_distance(s, p + e);
    const Proximity b = signed_distance(s, p - e);
    EXPECT_NEAR(pr.normal[k], (a.distance - b.distance) / (2 * h), 1e-6)
        << shape_kind_name(s.kind) << " at " << p.transpose();
    const Vector3d col = (a.normal - b.normal) / (2 * h);
    EXPECT_LT((pr.hessian.col(k) - col).norm(), 1e-4 * (1.0 + col.norm()))
        << shape_kind_name(s.kind) << " at " << p.transpose();
  }
  EXPECT_NEAR(pr.normal.norm(), 1.0, 1e-12);
  EXPECT_TRUE(pr.hessian.isApprox(pr.hessian.transpose(), 1e-12) || pr.hessian.isZero(1e-12));
}

std::vector<Shape> shapes() {
  const Matrix3d R = Eigen::AngleAxisd(0.4, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  return {Shape::plane(Vector3d(0, 0, 0.1), Vector3d(0.1, 0.2, 1.0)),
          Shape::box(Vector3d(0.1, -0.2, 0.3), Vector3d(0.4, 0.2, 0.3), 0.0, R),
          Shape::sphere(Vector3d(0.2, 0.1, 0.0), 0.15),
          Shape::cylinder(Vector3d(0.0, 0.1, 0.2), Vector3d(1, 1, 0), 0.1, 0.4),
          Shape::capsule(Vector3d(-0.2, 0, 0), Vector3d(0.2, 0.1, 0.1), 0.05)};
}

}  // namespace

TEST(GeometryShapes, KnownDistances) {
  EXPECT_NEAR(signed_distance(Shape::plane(Vector3d::Zero(), Vector3d::UnitZ()), Vector3d(3, 4, 0.2)).distance, 0.2,
              1e-15);
  const Shape box = Shape::box(Vector3d::Zero(), Vector3d(2, 4, 6));
  EXPECT_NEAR(signed_distance(box, Vector3d(2, 0, 0)).distance, 1.0, 1e-15);             // face
  EXPECT_NEAR(signed_distance(box, Vector3d(2, 3, 0)).distance, std::sqrt(2.0), 1e-15);  // edge
  EXPECT_NEAR(signed_distance(box, Vector3d(0.5, 0, 0)).distance, -0.5, 1e-15);          // inside
  const Shape cyl = Shape::cylinder(Vector3d::Zero(), Vector3d::UnitZ(), 1.0, 2.0);
  EXPECT_NEAR(signed_distance(cyl, Vector3d(2, 0, 0)).distance, 1.0, 1e-15);
  EXPECT_NEAR(signed_distance(cyl, Vector3d(0, 0, 3)).distance, 2.0, 1e-15);
  EXPECT_NEAR(signed_distance(cyl, Vector3d(4, 0, 5)).distance, 5.0, 1e-14);  // rim: (3, 4)
  const Shape cap = Shape::capsule(Vector3d::Zero(), Vector3d(0, 0, 1), 0.5);
  EXPECT_NEAR(signed_distance(cap, Vector3d(2, 0, 0.5)).distance, 1.5, 1e-15);
  EXPECT_NEAR(signed_distance(cap, Vector3d(0, 0, 3)).distance, 1.5, 1e-15);
}

TEST(GeometryShapes, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (const Shape& s : shapes())
    for (int i = 0; i < 200; ++i) expect_derivatives(s, Vector3d(u(rng), u(rng), u(rng)));
}

TEST(GeometryShapes, LowerBoundNeverExceedsTheDistance) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Shape& s : shapes())
    for (int i = 0; i < 500; ++i) {
      const Vector3d p(u(rng), u(rng), u(rng));
      EXPECT_LE(distance_lower_bound(s, p), signed_distance(s, p).distance + 1e-12);
    }
}

TEST(GeometryShapes, InvalidShapesAreNamed) {
  Shape b = Shape::box(Vector3d::Zero(), Vector3d(1, 0, 1));
  b.name = "tray";
  ASSERT_TRUE(validate(b).has_value());
  EXPECT_NE(validate(b)->message.find("box 'tray'"), std::string::npos);
  EXPECT_TRUE(validate(Shape::sphere(Vector3d::Zero(), 1.0, -0.1)).has_value());
  EXPECT_FALSE(validate(Shape::cylinder(Vector3d::Zero(), Vector3d::UnitX(), 0.1, 0.2, 0.3)).has_value());
}
