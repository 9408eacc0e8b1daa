#include "solver/cable/model.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <sstream>

namespace marionette::cable {
namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string cable_label(const NetworkSpec& s, int k) {
  if (k >= 0 && k < static_cast<int>(s.cables.size()) && !s.cables[k].name.empty())
    return "cable '" + s.cables[k].name + "'";
  return "cable #" + std::to_string(k);
}
std::string clip_label(const NetworkSpec& s, int c) {
  if (!s.clips[c].name.empty()) return "clip '" + s.clips[c].name + "'";
  return "clip #" + std::to_string(c);
}
std::string group_label(const NetworkSpec& s, int g) {
  if (!s.groups[g].name.empty()) return "clip group '" + s.groups[g].name + "'";
  return "clip group #" + std::to_string(g);
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void join(int a, int b) { parent[find(a)] = find(b); }
};

std::optional<Error> validate_contact(const NetworkSpec& spec) {
  const ContactSettings& c = spec.contact;
  if (!(c.stiffness > 0.0) || !std::isfinite(c.stiffness))
    return Error{"contact stiffness = " + fmt(c.stiffness) + " N/m is invalid (must be > 0)"};
  if (!(c.smoothing > 0.0) || !std::isfinite(c.smoothing))
    return Error{"contact smoothing depth = " + fmt(c.smoothing) + " m is invalid (must be > 0)"};
  if (!(c.slip > 0.0) || !std::isfinite(c.slip))
    return Error{"friction slip distance = " + fmt(c.slip) + " m is invalid (must be > 0)"};
  for (const geometry::Shape& s : c.shapes)
    if (auto e = geometry::validate(s)) return Error{"contact " + e->message};
  for (size_t k = 0; k < spec.cables.size(); ++k) {
    const double r = spec.cables[k].contact_radius;
    if (!(r >= 0.0) || !std::isfinite(r))
      return Error{cable_label(spec, static_cast<int>(k)) + ": contact radius = " + fmt(r) +
                   " m is invalid (must be >= 0)"};
    for (const CableSegment& seg : spec.cables[k].segments)
      if (seg.contact_radius && (!(*seg.contact_radius >= 0.0) || !std::isfinite(*seg.contact_radius)))
        return Error{cable_label(spec, static_cast<int>(k)) + " segment " + seg.name +
                     ": contact radius = " + fmt(*seg.contact_radius) + " m is invalid (must be >= 0)"};
    const double mu = spec.cables[k].friction;
    if (!(mu >= 0.0) || !std::isfinite(mu))
      return Error{cable_label(spec, static_cast<int>(k)) + ": friction coefficient = " + fmt(mu) +
                   " is invalid (must be >= 0)"};
  }
  return std::nullopt;
}

}  // namespace

Pose pose_with_direction(const Eigen::Vector3d& position, const Eigen::Vector3d& direction) {
  Pose p;
  p.position = position;
  p.orientation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), direction.normalized());
  return p;
}

Result<CableModel> CableModel::create(NetworkSpec spec) {
  if (!finite(spec.gravity)) return Error{"gravity vector is not finite"};
  const int ncables = static_cast<int>(spec.cables.size());
  const int nclips = static_cast<int>(spec.clips.size());
  const int ngroups = static_cast<int>(spec.groups.size());
  if (ncables == 0) return Error{"the network has no cable"};
  if (auto e = validate_contact(spec)) return *e;

  // Cables and segments.
  for (int k = 0; k < ncables; ++k) {
    CableSpec& c = spec.cables[k];
    if (c.segments.empty()) return Error{cable_label(spec, k) + " has no segment"};
    if (c.elements < 1 || c.elements > 100000)
      return Error{cable_label(spec, k) + ": element count " + std::to_string(c.elements) +
                   " is invalid (must be in [1, 100000])"};
    for (size_t s = 0; s < c.segments.size(); ++s) {
      CableSegment& seg = c.segments[s];
      std::string what = cable_label(spec, k);
      what.append(" segment ");
      if (seg.name.empty())
        what.append("#").append(std::to_string(s));
      else
        what.append("'").append(seg.name).append("'");
      if (!std::isfinite(seg.length) || seg.length <= 0.0)
        return Error{what + ": length = " + fmt(seg.length) + " m is invalid (must be > 0)"};
      auto st = validated_stiffness(seg.stiffness, what);
      if (!st) return st.error();
      seg.stiffness = st.value();
      if (!finite(seg.natural_curvature) || !finite(seg.natural_strain))
        return Error{what + ": natural curvature or strain is not finite"};
    }
  }
  for (int g = 0; g < ngroups; ++g) {
    ClipGroupSpec& gr = spec.groups[g];
    if (!finite(gr.pose.position) || !gr.pose.orientation.coeffs().allFinite() || gr.pose.orientation.norm() < 1e-12)
      return Error{group_label(spec, g) + ": pose is not finite or has a zero quaternion"};
    gr.pose.orientation.normalize();
    if (!std::isfinite(gr.mass) || gr.mass < 0.0)
      return Error{group_label(spec, g) + ": mass = " + fmt(gr.mass) + " kg is invalid (must be >= 0)"};
    if (!finite(gr.center_of_mass)) return Error{group_label(spec, g) + ": centre of mass is not finite"};
  }
  std::vector<int> group_clip_count(ngroups, 0);
  std::vector<double> cable_length(ncables, 0.0);
  for (int k = 0; k < ncables; ++k)
    for (const auto& seg : spec.cables[k].segments) cable_length[k] += seg.length;
  for (int c = 0; c < nclips; ++c) {
    ClipSpec& cl = spec.clips[c];
    if (cl.cable < 0 || cl.cable >= ncables)
      return Error{clip_label(spec, c) + ": cable index " + std::to_string(cl.cable) + " does not exist"};
    const double L = cable_length[cl.cable];
    if (!std::isfinite(cl.arc_length) || cl.arc_length < 0.0 || cl.arc_length > L)
      return Error{clip_label(spec, c) + " on " + cable_label(spec, cl.cable) + ": arc length " + fmt(cl.arc_length) +
                   " m is outside the cable [0, " + fmt(L) + "] m"};
    if (cl.group < -1 || cl.group >= ngroups)
      return Error{clip_label(spec, c) + ": group index " + std::to_string(cl.group) + " does not exist"};
    if (cl.group >= 0) ++group_clip_count[cl.group];
    if (!finite(cl.pose.position) || !cl.pose.orientation.coeffs().allFinite() || cl.pose.orientation.norm() < 1e-12)
      return Error{clip_label(spec, c) + ": pose is not finite or has a zero quaternion"};
    cl.pose.orientation.normalize();
    if (cl.sliding && (cl.arc_length <= 1e-9 * L || cl.arc_length >= L * (1.0 - 1e-9)))
      return Error{clip_label(spec, c) + ": a sliding clip must start strictly inside the cable (arc length " +
                   fmt(cl.arc_length) + " m, length " + fmt(L) + " m)"};
  }
  for (int g = 0; g < ngroups; ++g)
    if (group_clip_count[g] == 0) return Error{group_label(spec, g) + " holds no clip"};

  // Connectivity: every cable must be held, through clips and free groups, by a prescribed body.
  {
    // nodes: cables [0, ncables), groups [ncables, ncables + ngroups), "ground" last.
    UnionFind uf(ncables + ngroups + 1);
    const int ground = ncables + ngroups;
    for (int c = 0; c < nclips; ++c) {
      const ClipSpec& cl = spec.clips[c];
      if (cl.group < 0)
        uf.join(cl.cable, ground);
      else {
        uf.join(cl.cable, ncables + cl.group);
        if (!spec.groups[cl.group].free) uf.join(ncables + cl.group, ground);
      }
    }
    for (int k = 0; k < ncables; ++k)
      if (uf.find(k) != uf.find(ground))
        return Error{cable_label(spec, k) + " is not held by any prescribed clip or group (it would fall freely)"};
  }

  return mesh(std::move(spec));
}

Result<CableModel> CableModel::mesh(NetworkSpec spec) {
  CableModel m;
  const int ncables = static_cast<int>(spec.cables.size());
  const int nclips = static_cast<int>(spec.clips.size());
  std::vector<double> cable_length(ncables, 0.0);
  for (int k = 0; k < ncables; ++k)
    for (const auto& seg : spec.cables[k].segments) cable_length[k] += seg.length;
  // Mesh: special points per cable, intervals with near-uniform elements.
  m.clip_nodes_.assign(nclips, -1);
  m.clip_points_.assign(nclips, -1);
  int node_offset = 0;
  int edge_offset = 0;
  for (int k = 0; k < ncables; ++k) {
    const CableSpec& c = spec.cables[k];
    const double L = cable_length[k];
    struct Cand {
      double s;
      int clip;
      bool joint;
    };
    std::vector<Cand> cand;
    cand.push_back({0.0, -1, false});
    cand.push_back({L, -1, false});
    double acc = 0.0;
    for (size_t s = 0; s + 1 < c.segments.size(); ++s) {
      acc += c.segments[s].length;
      cand.push_back({acc, -1, true});
    }
    for (int cl = 0; cl < nclips; ++cl)
      if (spec.clips[cl].cable == k) cand.push_back({spec.clips[cl].arc_length, cl, false});
    std::stable_sort(cand.begin(), cand.end(), [](const Cand& a, const Cand& b) { return a.s < b.s; });
    // Merge coincident candidates.
    const double tol = 1e-9 * L;
    std::vector<SpecialPoint> pts;
    for (const Cand& cd : cand) {
      if (!pts.empty() && std::abs(cd.s - pts.back().arc_length) <= tol) {
        SpecialPoint& p = pts.back();
        if (cd.clip >= 0 && p.clip >= 0)
          return Error{clip_label(spec, p.clip) + " and " + clip_label(spec, cd.clip) + " on " + cable_label(spec, k) +
                       " are at the same arc length " + fmt(cd.s) + " m"};
        if (cd.clip >= 0) {
          p.clip = cd.clip;
          p.sliding = spec.clips[cd.clip].sliding;
        }
        p.joint = p.joint || cd.joint;
        if (p.sliding && p.joint)
          return Error{clip_label(spec, p.clip) + " on " + cable_label(spec, k) +
                       ": a sliding clip may not start at a material joint (arc length " + fmt(cd.s) + " m)"};
        continue;
      }
      SpecialPoint p;
      p.cable = k;
      p.arc_length = cd.s;
      p.clip = cd.clip;
      p.sliding = cd.clip >= 0 && spec.clips[cd.clip].sliding;
      p.joint = cd.joint;
      pts.push_back(p);
    }
    CableMesh mesh;
    mesh.first_node = node_offset;
    mesh.first_edge = edge_offset;
    mesh.length = L;
    const double h = L / c.elements;
    const int first_point = static_cast<int>(m.points_.size());
    int node = node_offset;
    std::vector<double> seg_end(c.segments.size());
    acc = 0.0;
    for (size_t s = 0; s < c.segments.size(); ++s) seg_end[s] = (acc += c.segments[s].length);
    for (size_t i = 0; i < pts.size(); ++i) {
      pts[i].node = node;
      if (i + 1 < pts.size()) {
        MeshInterval iv;
        iv.cable = k;
        const double len = pts[i + 1].arc_length - pts[i].arc_length;
        iv.elements = std::max(1, static_cast<int>(std::lround(len / h)));
        const double mid = 0.5 * (pts[i].arc_length + pts[i + 1].arc_length);
        iv.segment = 0;
        while (iv.segment + 1 < static_cast<int>(c.segments.size()) && mid > seg_end[iv.segment]) ++iv.segment;
        iv.first_edge = edge_offset;
        iv.start_point = first_point + static_cast<int>(i);
        iv.end_point = first_point + static_cast<int>(i) + 1;
        mesh.intervals.push_back(static_cast<int>(m.intervals_.size()));
        for (int e = 0; e < iv.elements; ++e) m.edge_interval_.push_back(static_cast<int>(m.intervals_.size()));
        m.intervals_.push_back(iv);
        edge_offset += iv.elements;
        node += iv.elements;
      }
    }
    for (size_t i = 0; i < pts.size(); ++i) {
      if (pts[i].clip >= 0) {
        m.clip_nodes_[pts[i].clip] = pts[i].node;
        m.clip_points_[pts[i].clip] = first_point + static_cast<int>(i);
      }
      m.points_.push_back(pts[i]);
    }
    mesh.nodes = node - node_offset + 1;
    mesh.edges = edge_offset - mesh.first_edge;
    node_offset = node + 1;
    m.cables_.push_back(mesh);
  }
  m.total_nodes_ = node_offset;
  m.total_edges_ = edge_offset;
  m.spec_ = std::move(spec);
  return m;
}

int CableModel::clip_index(const std::string& name) const {
  for (size_t i = 0; i < spec_.clips.size(); ++i)
    if (spec_.clips[i].name == name) return static_cast<int>(i);
  return -1;
}
int CableModel::cable_index(const std::string& name) const {
  for (size_t i = 0; i < spec_.cables.size(); ++i)
    if (spec_.cables[i].name == name) return static_cast<int>(i);
  return -1;
}
int CableModel::group_index(const std::string& name) const {
  for (size_t i = 0; i < spec_.groups.size(); ++i)
    if (spec_.groups[i].name == name) return static_cast<int>(i);
  return -1;
}

}  // namespace marionette::cable
