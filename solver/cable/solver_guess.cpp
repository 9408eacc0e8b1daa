// CableSolver: smooth initial guess through the current clip poses.
#include <algorithm>
#include <cmath>
#include <vector>

#include "solver/cable/internal/solver_impl.hpp"
#include "solver/cable/rotation.hpp"

namespace marionette::cable {

using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

Vector3d any_perpendicular(const Vector3d& v) {
  const Vector3d a = std::abs(v.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  return v.cross(a).normalized();
}

// Hermite basis and bulge factor at u; the curve is evaluated from them in one fixed order.
struct GuessBasis {
  double h00, h10, h01, h11, sn;
  explicit GuessBasis(double u) {
    const double u2 = u * u;
    const double u3 = u2 * u;
    h00 = 2 * u3 - 3 * u2 + 1;
    h10 = u3 - 2 * u2 + u;
    h01 = -2 * u3 + 3 * u2;
    h11 = u3 - u2;
    sn = std::sin(3.14159265358979323846 * u);
  }
};

constexpr int kLengthSamples = 256;

// The basis at the length samples u = i / 256, computed once (the bisections for the tangent
// scale and the bulge evaluate the length ~10^4 times per span).
const std::vector<GuessBasis>& length_basis() {
  static const std::vector<GuessBasis> table = [] {
    std::vector<GuessBasis> t;
    for (int i = 0; i <= kLengthSamples; ++i) t.emplace_back(static_cast<double>(i) / kLengthSamples);
    return t;
  }();
  return table;
}

// Hermite curve from pa (tangent ta) to pb (tangent tb) plus a sin^2 bulge along n of amplitude A.
struct GuessCurve {
  Vector3d pa, pb, ta, tb, n;
  double T = 0.0;
  double A = 0.0;
  Vector3d at(const GuessBasis& b) const {
    return b.h00 * pa + b.h10 * T * ta + b.h01 * pb + b.h11 * T * tb + A * b.sn * b.sn * n;
  }
  Vector3d at(double u) const { return at(GuessBasis(u)); }
  double length() const {
    const std::vector<GuessBasis>& basis = length_basis();
    double L = 0.0;
    Vector3d prev = at(basis[0]);
    for (int i = 1; i <= kLengthSamples; ++i) {
      const Vector3d p = at(basis[i]);
      L += (p - prev).norm();
      prev = p;
    }
    return L;
  }
};

}  // namespace

// Number of clip-to-clip spans of cable k (one guess parameter each).
int CableSolver::Impl::guess_spans(int k) const {
  int clips = 0;
  for (const SpecialPoint& sp : model.points())
    if (sp.cable == k && sp.clip >= 0) ++clips;
  return std::max(0, clips - 1);
}

void CableSolver::Impl::initial_guess(SolverState& st, double forced_share, bool keep_free_poses) const {
  const NetworkSpec& spec = model.spec();
  for (size_t b = 0; b < bodies.size(); ++b)
    if (!bodies[b].prescribed && !keep_free_poses) {
      st.P[b] = spec.groups[bodies[b].group].pose.position;
      st.R[b] = spec.groups[bodies[b].group].pose.orientation;
    }
  for (size_t p = 0; p < model.points().size(); ++p) st.s[p] = model.points()[p].arc_length;
  for (auto& phi : st.phi) phi = 0.0;
  update_dependents(st);
  // Every span between consecutive clips is a Hermite curve through the clip poses that has the
  // span's arc length. The excess length over the chord is taken up partly by the tangent scale
  // (a loop in the clip directions) and partly by a bulge in the gravity direction (a sag); the
  // share w of the tangent scale is chosen per span among a few candidates by the lowest total
  // energy (elastic + gravity) of the guess, one span after the other (deterministic).
  static constexpr double kShares[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  std::vector<std::vector<double>> share(model.cables().size());
  for (size_t k = 0; k < model.cables().size(); ++k)
    share[k].assign(guess_spans(static_cast<int>(k)), forced_share >= 0.0 ? forced_share : 1.0);
  for (size_t k = 0; k < model.cables().size(); ++k) guess_cable(st, static_cast<int>(k), share[k]);
  guess_node_frames(st);
  if (forced_share >= 0.0) return;
  for (size_t k = 0; k < model.cables().size(); ++k)
    for (size_t span = 0; span < share[k].size(); ++span) {
      double best_energy = evaluate_energy(st);
      double best = share[k][span];
      for (double w : kShares) {
        if (w == best) continue;
        share[k][span] = w;
        guess_cable(st, static_cast<int>(k), share[k]);
        guess_node_frames(st);
        const double e = evaluate_energy(st);
        if (std::isfinite(e) && e < best_energy) {
          best_energy = e;
          best = w;
        }
      }
      share[k][span] = best;
      guess_cable(st, static_cast<int>(k), share[k]);
      guess_node_frames(st);
    }
}

namespace {

// A clip of the cable being guessed, in arc-length order: its node, arc length, position and the
// cable's direction there (the clip's d3, or for a free clip frame the mean chord to its
// neighbours).
struct GuessAnchor {
  int clip;
  int node;
  double s;
  Vector3d p, t;
  bool has_direction;
};

using Impl = CableSolver::Impl;

// Arc length of every node of cable mesh cm (intervals split evenly between their points).
std::vector<double> node_arc_lengths(const Impl& im, const SolverState& st, const CableMesh& cm) {
  std::vector<double> s_node(cm.nodes, 0.0);
  for (int iv_index : cm.intervals) {
    const MeshInterval& iv = im.model.intervals()[iv_index];
    const double s0 = st.s[iv.start_point];
    const double l = (st.s[iv.end_point] - s0) / iv.elements;
    const int n0 = im.model.points()[iv.start_point].node - cm.first_node;
    for (int j = 0; j <= iv.elements; ++j) s_node[n0 + j] = s0 + j * l;
  }
  return s_node;
}

std::vector<GuessAnchor> guess_anchors(const Impl& im, const SolverState& st, int k, const CableMesh& cm,
                                       const Vector3d& gdir) {
  std::vector<GuessAnchor> anchors;
  for (size_t p = 0; p < im.model.points().size(); ++p) {
    const SpecialPoint& sp = im.model.points()[p];
    if (sp.cable != k || sp.clip < 0 || im.bodies[im.clip_body[sp.clip]].mark) continue;
    const NodeFrame& f = im.frames[im.clip_frame[sp.clip]];
    GuessAnchor a;
    a.clip = sp.clip;
    a.node = sp.node - cm.first_node;
    a.s = st.s[p];
    a.p = st.x[sp.node];
    a.has_direction = f.kind != FrameKind::Free;
    a.t = a.has_direction ? Vector3d(st.frame[im.clip_frame[sp.clip]] * Vector3d::UnitZ()) : Vector3d::Zero();
    anchors.push_back(a);
  }
  for (size_t i = 0; i < anchors.size(); ++i) {
    if (anchors[i].has_direction) continue;
    Vector3d t = Vector3d::Zero();
    if (i + 1 < anchors.size()) t += anchors[i + 1].p - anchors[i].p;
    if (i > 0) t += anchors[i].p - anchors[i - 1].p;
    anchors[i].t = t.norm() > 1e-12 ? Vector3d(t.normalized()) : gdir;
  }
  return anchors;
}

// Free ends in their natural shape (at the current curvature scale) from the outermost clip's
// frame: each bending half term turns the frame by its share of K0 (the discrete angle
// 2 asin(|K| l/2) that makes the Darboux vector equal K0), edges along d3.
void guess_natural_free_ends(const Impl& im, const SolverState& st, const CableMesh& cm,
                             const std::vector<GuessAnchor>& anchors, const std::vector<double>& s_node,
                             std::vector<Vector3d>& x) {
  const GuessAnchor& first = anchors.front();
  const GuessAnchor& last = anchors.back();
  auto natural_k = [&](int local_edge) {
    const Vector3d k = im.interval_segment(im.model.edge_interval()[cm.first_edge + local_edge]).natural_curvature;
    return Vector3d(im.curvature_scale * k.x(), im.curvature_scale * k.y(), k.z());
  };
  auto turn = [](const Vector3d& v) {
    const double n = v.norm();
    return n > 0.0 ? Vector3d(v * (2.0 * std::asin(std::min(1.0, 0.5 * n)) / n)) : v;
  };
  if (last.has_direction && last.node < cm.edges) {
    Quaterniond q = st.frame[im.clip_frame[last.clip]];
    for (int i = last.node; i < cm.edges; ++i) {
      const double l = s_node[i + 1] - s_node[i];
      Vector3d v = 0.5 * l * natural_k(i);
      if (i > last.node) v += 0.5 * (s_node[i] - s_node[i - 1]) * natural_k(i - 1);
      q = (q * quat_exp(turn(v))).normalized();
      x[i + 1] = x[i] + l * (q * Vector3d::UnitZ());
    }
  }
  if (first.has_direction && first.node > 0) {
    Quaterniond q = st.frame[im.clip_frame[first.clip]];
    for (int i = first.node; i > 0; --i) {
      const double l = s_node[i] - s_node[i - 1];
      Vector3d v = 0.5 * l * natural_k(i - 1);
      if (i < first.node) v += 0.5 * (s_node[i + 1] - s_node[i]) * natural_k(i);
      q = (q * quat_exp(-turn(v))).normalized();
      x[i - 1] = x[i] - l * (q * Vector3d::UnitZ());
    }
  }
}

// The shape a point of the cable (contact radius r) would be inside of, closest first: the index
// of the shape with the smallest d - r < 0, or -1.
int penetrated_shape(const ContactSettings& contact, const Vector3d& p, double r, geometry::Proximity& out) {
  int best = -1;
  double best_gap = 0.0;
  for (size_t j = 0; j < contact.shapes.size(); ++j) {
    if (geometry::distance_lower_bound(contact.shapes[j], p) - r >= 0.0) continue;
    const geometry::Proximity pr = geometry::signed_distance(contact.shapes[j], p);
    if (pr.distance - r < best_gap) {
      best_gap = pr.distance - r;
      best = static_cast<int>(j);
      out = pr;
    }
  }
  return best;
}

// A free end dropped from its outermost clip: it hangs along gravity and, where it meets a
// contact shape, lies on it and runs along its surface in the direction the clip points (its
// horizontal part; any horizontal direction when the clip points along gravity). The edges keep
// their rest lengths; each node keeps its own contact radius (radius[i]) off the surface. A guess
// only (a kink where it lands): Newton rounds it off.
void drop_free_end(const ContactSettings& contact, const std::vector<double>& radius, const Vector3d& gdir,
                   const Vector3d& clip_t, const std::vector<double>& s_node, int from, int step, int end,
                   std::vector<Vector3d>& x) {
  Vector3d lay = clip_t - clip_t.dot(gdir) * gdir;
  lay = lay.norm() > 1e-6 ? Vector3d(lay.normalized()) : any_perpendicular(gdir);
  for (int i = from + step; i != end; i += step) {
    const double l = std::abs(s_node[i] - s_node[i - step]);
    const double r = radius[i];
    const Vector3d& prev = x[i - step];
    Vector3d p = prev + l * gdir;
    geometry::Proximity pr;
    if (penetrated_shape(contact, p, r, pr) >= 0) {
      // Along the surface it would fall into, then back onto it: down a steep surface (a wall, round
      // an edge), else on in the laying direction.
      const Vector3d n = pr.normal;
      const Vector3d down = gdir - gdir.dot(n) * n;
      Vector3d t = down.norm() > 0.1 ? down : Vector3d(lay - lay.dot(n) * n);
      t = t.norm() > 1e-6 ? Vector3d(t.normalized()) : any_perpendicular(n);
      p = prev + l * t;
      // Out of the shape, keeping the edge's rest length (a few projections round an edge).
      for (int k = 0; k < 4 && penetrated_shape(contact, p, r, pr) >= 0; ++k) {
        p += (r - pr.distance) * pr.normal;
        p = prev + l * (p - prev).normalized();
      }
    }
    x[i] = p;
  }
}

// One span between consecutive clips A and B: a Hermite curve through their positions with their
// directions that has the span's arc length (share: part of the excess length over the chord taken
// by the tangent scale, the rest by a bulge along gravity), nodes at equal arc length on it.
void guess_span(const GuessAnchor& A, const GuessAnchor& B, double share, const Vector3d& gdir,
                const std::vector<double>& s_node, std::vector<Vector3d>& x) {
  const double arc = B.s - A.s;
  const Vector3d chord = B.p - A.p;
  const double c = chord.norm();
  GuessCurve cv;
  cv.pa = A.p;
  cv.pb = B.p;
  cv.ta = A.t;
  cv.tb = B.t;
  const double T0 = std::max(c, 1e-3 * arc);
  cv.T = T0;
  const Vector3d ch = c > 1e-12 ? Vector3d(chord / c) : any_perpendicular(gdir);
  Vector3d n = gdir - gdir.dot(ch) * ch;
  cv.n = n.norm() > 1e-6 ? Vector3d(n.normalized()) : any_perpendicular(ch);
  // Tangent scale that alone gives the arc length (bisection; the length grows ~ T).
  if (share > 0.0 && cv.length() < arc) {
    double lo = T0;
    double hi = T0;
    for (int it = 0; it < 60 && cv.length() < arc; ++it) cv.T = (hi *= 2.0);
    for (int it = 0; it < 60; ++it) {
      cv.T = 0.5 * (lo + hi);
      if (cv.length() < arc)
        lo = cv.T;
      else
        hi = cv.T;
    }
    cv.T = T0 + share * (0.5 * (lo + hi) - T0);
  }
  if (cv.length() < arc) {
    double hi = arc;
    cv.A = hi;
    for (int it = 0; it < 60 && cv.length() < arc; ++it) cv.A = (hi *= 2.0);
    double lo = 0.0;
    for (int it = 0; it < 60; ++it) {
      cv.A = 0.5 * (lo + hi);
      if (cv.length() < arc)
        lo = cv.A;
      else
        hi = cv.A;
    }
    cv.A = 0.5 * (lo + hi);
  }
  // Arc-length parametrisation of the curve.
  const int M = 64 * std::max(1, B.node - A.node);
  std::vector<double> cum(M + 1, 0.0);
  std::vector<Vector3d> pts(M + 1);
  pts[0] = cv.at(0.0);
  for (int i = 1; i <= M; ++i) {
    pts[i] = cv.at(static_cast<double>(i) / M);
    cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
  }
  for (int i = A.node + 1; i < B.node; ++i) {
    const double target = (s_node[i] - A.s) / arc * cum[M];
    const int j = static_cast<int>(std::lower_bound(cum.begin(), cum.end(), target) - cum.begin());
    const int j1 = std::clamp(j, 1, M);
    const double seg = cum[j1] - cum[j1 - 1];
    const double t = seg > 0.0 ? (target - cum[j1 - 1]) / seg : 0.0;
    x[i] = pts[j1 - 1] + std::clamp(t, 0.0, 1.0) * (pts[j1] - pts[j1 - 1]);
  }
}

// Edge frames of cable k from its node positions: parallel transport along the edges, the natural
// twist built in, the roll mismatch at each fixed clip distributed linearly (modulo 2 pi) around it.
void guess_edge_frames(const Impl& im, SolverState& st, int k, const CableMesh& cm) {
  std::vector<Vector3d> t(cm.edges);
  for (int i = 0; i < cm.edges; ++i) {
    const Vector3d e = st.x[cm.first_node + i + 1] - st.x[cm.first_node + i];
    t[i] = e.norm() > 1e-14 ? Vector3d(e.normalized()) : (i > 0 ? t[i - 1] : Vector3d::UnitZ());
  }
  std::vector<Quaterniond> q(cm.edges);
  q[0] = Quaterniond::FromTwoVectors(Vector3d::UnitZ(), t[0]);
  for (int i = 1; i < cm.edges; ++i) q[i] = (Quaterniond::FromTwoVectors(t[i - 1], t[i]) * q[i - 1]).normalized();
  // Natural twist accumulated along the cable (K0_3 at each node over the mean edge length).
  std::vector<double> natural(cm.edges, 0.0);
  for (int i = 1; i < cm.edges; ++i) {
    const int e = cm.first_edge + i;
    const double ka = im.interval_segment(im.model.edge_interval()[e - 1]).natural_curvature.z();
    const double kb = im.interval_segment(im.model.edge_interval()[e]).natural_curvature.z();
    natural[i] = natural[i - 1] + 0.5 * (ka * im.rest_length(st, e - 1) + kb * im.rest_length(st, e));
  }
  // Twist mismatch at each fixed clip (measured on the edge after it, or before at the end).
  std::vector<std::pair<double, double>> twist;  // (edge index, angle)
  for (size_t p = 0; p < im.model.points().size(); ++p) {
    const SpecialPoint& sp = im.model.points()[p];
    if (sp.cable != k || sp.clip < 0 || im.bodies[im.clip_body[sp.clip]].mark) continue;
    const NodeFrame& f = im.frames[im.clip_frame[sp.clip]];
    if (f.kind != FrameKind::Fixed) continue;
    const int local = sp.node - cm.first_node;
    const int e = std::min(local, cm.edges - 1);
    const Eigen::Matrix3d Re = q[e].toRotationMatrix();
    const Vector3d d1c = st.frame[im.clip_frame[sp.clip]] * Vector3d::UnitX();
    double ang = std::atan2(d1c.dot(Re.col(1)), d1c.dot(Re.col(0))) - natural[e];
    if (!twist.empty()) {
      while (ang - twist.back().second > M_PI) ang -= 2 * M_PI;
      while (ang - twist.back().second < -M_PI) ang += 2 * M_PI;
    }
    twist.emplace_back(e, ang);
  }
  for (int i = 0; i < cm.edges; ++i) {
    double ang = 0.0;
    if (!twist.empty()) {
      if (i <= twist.front().first)
        ang = twist.front().second;
      else if (i >= twist.back().first)
        ang = twist.back().second;
      else
        for (size_t j = 0; j + 1 < twist.size(); ++j)
          if (i >= twist[j].first && i <= twist[j + 1].first) {
            const double u = (i - twist[j].first) / std::max(1.0, twist[j + 1].first - twist[j].first);
            ang = (1 - u) * twist[j].second + u * twist[j + 1].second;
            break;
          }
    }
    st.q[cm.first_edge + i] = (quat_exp((ang + natural[i]) * t[i]) * q[i]).normalized();
  }
}

// Each mark of cable k where the guess puts its node, in the frame of the edge there.
void place_marks(const Impl& im, SolverState& st, int k, const CableMesh& cm, const std::vector<Vector3d>& x) {
  for (const SpecialPoint& sp : im.model.points()) {
    if (sp.cable != k || sp.clip < 0 || !im.bodies[im.clip_body[sp.clip]].mark) continue;
    const int b = im.clip_body[sp.clip];
    const int local = sp.node - cm.first_node;
    const int e = cm.first_edge + std::min(local, cm.edges - 1);
    st.R[b] = (st.q[e] * im.frames[im.clip_frame[sp.clip]].relative.conjugate()).normalized();
    st.P[b] = x[local] - st.R[b] * im.clip_offset[sp.clip];
  }
}

}  // namespace

bool CableSolver::Impl::free_end_lands_on_a_shape() const {
  const NetworkSpec& spec = model.spec();
  if (spec.contact.shapes.empty()) return false;
  const Vector3d gdir = spec.gravity.norm() > 0.0 ? Vector3d(spec.gravity.normalized()) : Vector3d(-Vector3d::UnitZ());
  for (size_t k = 0; k < model.cables().size(); ++k) {
    if (!spec.cables[k].contact) continue;
    const CableMesh& cm = model.cables()[k];
    const std::vector<GuessAnchor> anchors = guess_anchors(*this, cur, static_cast<int>(k), cm, gdir);
    if (anchors.empty()) continue;
    const double free_lengths[2] = {anchors.front().s, cm.length - anchors.back().s};
    const Vector3d from[2] = {anchors.front().p, anchors.back().p};
    // The radius of the cable's end beyond each outermost clip (its segment's, as the contact uses).
    const double radii[2] = {node_contact_radius(k, 0), node_contact_radius(k, cm.nodes - 1)};
    for (int e = 0; e < 2; ++e) {
      const double free_length = free_lengths[e];
      const double r = radii[e];
      if (free_length <= 4.0 * r) continue;
      // Samples along the dropped line, from a few radii below the clip (a clip in a port is
      // not a landing) to the end's length.
      constexpr int kSamples = 32;
      for (int i = 1; i <= kSamples; ++i) {
        const Vector3d p = from[e] + (free_length * i / kSamples) * gdir;
        geometry::Proximity pr;
        if (free_length * i / kSamples > 3.0 * r && penetrated_shape(spec.contact, p, r, pr) >= 0) return true;
      }
    }
  }
  return false;
}

void CableSolver::Impl::guess_cable(SolverState& st, int k, const std::vector<double>& share) const {
  const NetworkSpec& spec = model.spec();
  const Vector3d gdir = spec.gravity.norm() > 0.0 ? Vector3d(spec.gravity.normalized()) : Vector3d(-Vector3d::UnitZ());
  const CableMesh& cm = model.cables()[k];
  const std::vector<double> s_node = node_arc_lengths(*this, st, cm);
  const std::vector<GuessAnchor> anchors = guess_anchors(*this, st, k, cm, gdir);
  std::vector<Vector3d> x(cm.nodes);
  if (!anchors.empty()) {
    const GuessAnchor& first = anchors.front();
    const GuessAnchor& last = anchors.back();
    for (int i = 0; i <= first.node; ++i) x[i] = first.p - (first.s - s_node[i]) * first.t;
    for (int i = last.node; i < cm.nodes; ++i) x[i] = last.p + (s_node[i] - last.s) * last.t;
    if (natural_free_ends) guess_natural_free_ends(*this, st, cm, anchors, s_node, x);
    if (dropped_free_ends && spec.cables[k].contact) {
      // Laid out in the direction the clip points in its body (declared also for a ball clip,
      // whose frame is otherwise free).
      std::vector<double> radius(cm.nodes);
      for (int i = 0; i < cm.nodes; ++i) radius[i] = node_contact_radius(static_cast<size_t>(k), i);
      auto declared_d3 = [&](int clip) {
        const NodeFrame& f = frames[clip_frame[clip]];
        return Vector3d(st.R[f.body] * (f.relative * Vector3d::UnitZ()));
      };
      const Vector3d last_d3 = declared_d3(last.clip);
      const Vector3d first_d3 = declared_d3(first.clip);
      drop_free_end(spec.contact, radius, gdir, last_d3, s_node, last.node, +1, cm.nodes, x);
      drop_free_end(spec.contact, radius, gdir, -first_d3, s_node, first.node, -1, -1, x);
    }
    for (size_t a = 0; a + 1 < anchors.size(); ++a)
      guess_span(anchors[a], anchors[a + 1], a < share.size() ? share[a] : 0.0, gdir, s_node, x);
  }
  for (int i = 0; i < cm.nodes; ++i)
    if (node_clip[cm.first_node + i] < 0) st.x[cm.first_node + i] = x[i];
  guess_edge_frames(*this, st, k, cm);
  place_marks(*this, st, k, cm, x);
}

void CableSolver::Impl::guess_node_frames(SolverState& st) const {
  // Node frames: free ones copy the adjacent edge, rings take the twist of the adjacent edge.
  for (size_t f = 0; f < frames.size(); ++f) {
    const NodeFrame& fr = frames[f];
    int k = 0;
    while (k + 1 < static_cast<int>(model.cables().size()) && fr.node >= model.cables()[k + 1].first_node) ++k;
    const CableMesh& cm = model.cables()[k];
    const int local = fr.node - cm.first_node;
    const int e = cm.first_edge + std::min(local, cm.edges - 1);
    if (fr.kind == FrameKind::Free)
      st.frame[f] = st.q[e];
    else if (fr.kind == FrameKind::Ring) {
      const Quaterniond F0 = st.R[fr.body] * fr.relative;
      const Eigen::Matrix3d R0 = F0.toRotationMatrix();
      const Vector3d d1e = st.q[e] * Vector3d::UnitX();
      st.phi[f] = std::atan2(d1e.dot(R0.col(1)), d1e.dot(R0.col(0)));
    }
  }
  update_dependents(st);
}

}  // namespace marionette::cable
