// Triangle surfaces (meshes) as contact shapes: the signed distance of a point to the nearest
// triangle with its gradient and Hessian in closed form (the nearest feature: a face, an edge or a
// vertex), over a bounding-volume tree built once.
//
// Sign: a triangle's front is the side its counter-clockwise winding faces (the OBJ/STL
// convention). Behind an interior feature is inside (negative), judged by the feature's normal: the
// face normal, or the angle-weighted pseudo-normal of an edge or vertex (Baerentzen & Aanaes 2005),
// which makes the sign exact for a closed, consistently wound mesh. A boundary edge of an open
// surface (a floor sheet) and its vertices have no inside: the distance to them is unsigned.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "solver/common/result.hpp"

namespace marionette::geometry {

struct Proximity;

class TriangleSurface {
 public:
  /// Vertices in world coordinates [m]; triangles as vertex indices. Checked: indices in range,
  /// finite vertices, at least one triangle with an area (degenerate triangles are skipped).
  static Result<std::shared_ptr<const TriangleSurface>> make(
      std::vector<Eigen::Vector3d> vertices, const std::vector<std::array<std::uint32_t, 3>>& triangles);

  /// Signed distance, normal (gradient) and Hessian at p (see the header comment for the sign).
  Proximity distance(const Eigen::Vector3d& p) const;
  /// Distance from p to the box that bounds every triangle (minus its diagonal inside it): <= distance(p).
  double lower_bound(const Eigen::Vector3d& p) const;
  std::size_t triangle_count() const { return tris_.size(); }
  const Eigen::AlignedBox3d& bounds() const { return bounds_; }

 private:
  struct Triangle {
    std::array<int, 3> v{};                                              // vertex indices
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();                   // unit, from the winding
    std::array<Eigen::Vector3d, 3> edge_normal{normal, normal, normal};  // edge (v[i], v[i+1]) pseudo-normal
    std::array<bool, 3> boundary{};  // edge (v[i], v[i+1]) belongs to this triangle only
  };
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children (-1: a leaf)
    int first = 0, count = 0;   // leaf: order_[first, first + count)
  };
  int build(int first, int count);
  void nearest(int node, const Eigen::Vector3d& p, double& best2, int& best) const;

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Eigen::Vector3d> vertex_normal_;  // angle-weighted pseudo-normal
  std::vector<char> vertex_boundary_;           // on a boundary edge
  std::vector<Triangle> tris_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  Eigen::AlignedBox3d bounds_;
};

}  // namespace marionette::geometry
