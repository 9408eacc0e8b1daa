// The REPL's `show`: the values of the last frame, with their units (runtime/internal/repl_show.hpp).
#include "runtime/internal/repl_show.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <sstream>
#include <vector>

#include "lang/diagnostics.hpp"
#include "runtime/geometry.hpp"
#include "runtime/value.hpp"

namespace marionette::runtime::show {

namespace {

// `show loads`: how many joints, highest load first.
constexpr std::size_t kLoadsShown = 10;

std::string vec_text(const Vec3& v, const char* unit) {
  std::string s(1, '(');
  for (int i = 0; i < 3; ++i) {
    if (i > 0) s.append(", ");
    s.append(format_real(v[static_cast<std::size_t>(i)]));
  }
  s.append(") ");
  s.append(unit);
  return s;
}

// Prints one kind of value of frame f.
struct FramePrinter {
  std::ostream& out_;
  const RunState& st;
  const Scene& scene;
  const Frame& f;

  std::string manikin_name(std::uint32_t m) const {
    return m < scene.manikins.size() ? scene.manikins[m].name : "manikin " + std::to_string(m);
  }

  std::string joint_name(std::uint32_t m, std::size_t j) const {
    if (m < st.layout.manikins.size() && j < st.layout.manikins[m].joint_names.size())
      return st.layout.manikins[m].joint_names[j];
    return "joint " + std::to_string(j);
  }

  std::string clip_name(const ClipRef& c) const {
    if (c.cable < scene.cables.size() && c.clip < scene.cables[c.cable].clips.size())
      return scene.cables[c.cable].name + "." + scene.cables[c.cable].clips[c.clip].name;
    return std::string("clip ?");
  }

  // pose, torques or loads: per manikin, per joint.
  void joint_values(const std::string& what, bool all) const {
    for (const ManikinFrame& m : f.manikins) {
      const std::vector<double>& v = what == "pose"      ? m.joint_values
                                     : what == "torques" ? m.joint_torques
                                                         : m.joint_loads;
      out_ << manikin_name(m.manikin) << ":";
      if (v.empty()) out_ << " (not computed by the executor)";
      out_ << "\n";
      // Loads: the highest |load| first, the top kLoadsShown unless `show loads all`.
      std::vector<std::size_t> order(v.size());
      for (std::size_t j = 0; j < v.size(); ++j) order[j] = j;
      if (what == "loads")
        std::stable_sort(order.begin(), order.end(),
                         [&](std::size_t a, std::size_t b) { return std::abs(v[a]) > std::abs(v[b]); });
      const std::size_t shown = what == "loads" && !all ? std::min(order.size(), kLoadsShown) : order.size();
      for (std::size_t i = 0; i < shown; ++i) {
        const std::size_t j = order[i];
        const std::string jn = joint_name(m.manikin, j);
        out_ << "  " << jn << std::string(jn.size() < 28 ? 28 - jn.size() : 1, ' ') << format_real(v[j]);
        if (what == "loads") {
          auto peak = st.peak_loads.find(manikin_name(m.manikin) + "." + jn);
          if (peak != st.peak_loads.end()) out_ << "   (peak " << format_real(peak->second) << ")";
        }
        out_ << "\n";
      }
      if (shown < order.size())
        out_ << "  ... " << order.size() - shown << " more joints, |load| at most "
             << format_real(std::abs(v[order[shown]])) << " ('show loads all' lists every joint)\n";
      if (what == "pose" && m.com) out_ << "  centre of mass " << vec_text(*m.com, "m") << "\n";
    }
    if (f.manikins.empty()) out_ << "(no manikin in the frame)\n";
    if (what == "pose") out_ << "(joint values in rad, translations in m)\n";
    if (what == "torques") out_ << "(N*m; N for translations)\n";
    if (what == "loads") out_ << "(torque / strength)\n";
  }

  void forces() const {
    std::size_t n = 0;
    for (const ClipFrame& c : f.clips) {
      if (!c.wrench) continue;
      ++n;
      out_ << "  " << clip_name(c.clip)
           << ": |F| = " << format_number({norm(c.wrench->force), lang::Dimension::of_force()})
           << "  F = " << vec_text(c.wrench->force, "N") << "  M = " << vec_text(c.wrench->torque, "N*m") << "\n";
    }
    if (n == 0)
      out_ << "(no clip forces in the frame)\n";
    else
      out_ << "(the cable's wrench on whatever holds each clip, at the clip, world frame)\n";
  }

  void contacts() const {
    std::size_t n = 0;
    for (const ManikinFrame& m : f.manikins)
      for (const ContactForce& c : m.contacts) {
        ++n;
        out_ << "  " << manikin_name(m.manikin) << "." << c.limb << ": F = " << vec_text(c.wrench.force, "N")
             << "  M = " << vec_text(c.wrench.torque, "N*m");
        if (c.point) out_ << "  at " << vec_text(*c.point, "m");
        out_ << "\n";
      }
    // A cable lying on a body part (docs/coupling.md, "Body contact"): its load on the body.
    for (const ManikinFrame& m : f.manikins)
      for (const ExternalLoadRecord& l : m.external_loads) {
        if (l.kind != "cable_contact") continue;
        ++n;
        out_ << "  " << manikin_name(m.manikin) << "." << l.link << ": cable " << l.source
             << " lies on it, F = " << vec_text(l.wrench.force, "N") << "  at " << vec_text(l.point, "m") << "\n";
      }
    if (n == 0) out_ << "(no contact forces in the frame)\n";
  }

  void comfort() const {
    for (const ManikinFrame& m : f.manikins) {
      out_ << manikin_name(m.manikin) << ": comfort "
           << (m.comfort ? format_real(*m.comfort) : std::string("(not computed)")) << "\n";
      for (const ComfortTerm& t : m.comfort_terms) out_ << "  " << t.name << " " << format_real(t.value) << "\n";
    }
    if (f.manikins.empty()) out_ << "(no manikin in the frame)\n";
  }

  void clip(const ClipRef& clip) const {
    const ClipFrame* c = f.clip(clip);
    out_ << clip_name(clip) << ":";
    if (c == nullptr) {
      out_ << " (not in the frame)\n";
      return;
    }
    out_ << "\n";
    if (c->pose) {
      out_ << "  position " << vec_text(c->pose->position, "m") << "\n";
      out_ << "  dir " << vec_text(c->pose->dir(), "") << " up " << vec_text(c->pose->up(), "") << "\n";
    }
    if (c->arc_length) out_ << "  arc length " << format_number({*c->arc_length, lang::Dimension::of_length()}) << "\n";
    if (c->wrench)
      out_ << "  force " << vec_text(c->wrench->force, "N")
           << " (|F| = " << format_number({norm(c->wrench->force), lang::Dimension::of_force()}) << ")\n  torque "
           << vec_text(c->wrench->torque, "N*m") << "\n";
    for (const HandRef& h : st.scene_state.holders(clip)) out_ << "  held by " << scene.hand_name(h) << "\n";
  }

  void cable(std::uint32_t cable) const {
    const CableFrame* cf = nullptr;
    for (const CableFrame& c : f.cables)
      if (c.cable == cable) cf = &c;
    out_ << scene.cables[cable].name << ": length "
         << format_number({scene.cables[cable].length, lang::Dimension::of_length()});
    if (cf == nullptr) {
      out_ << " (not in the frame)\n";
      return;
    }
    out_ << ", " << cf->nodes.size() << " nodes\n";
    if (!cf->nodes.empty()) {
      out_ << "  first node " << vec_text(cf->nodes.front(), "m") << "\n  last node  "
           << vec_text(cf->nodes.back(), "m") << "\n";
      double lowest = cf->nodes.front()[2];
      for (const Vec3& n : cf->nodes) lowest = std::min(lowest, n[2]);
      out_ << "  lowest z " << format_number({lowest, lang::Dimension::of_length()}) << "\n";
    }
    if (cf->energy) out_ << "  energy " << format_real(*cf->energy) << " J\n";
    if (cf->stable) out_ << "  " << (*cf->stable ? "stable equilibrium" : "UNSTABLE equilibrium") << "\n";
  }
};

}  // namespace

Result<ClipRef> find_clip(const Scene& scene, const std::string& name) {
  const auto dot = name.find('.');
  std::vector<ClipRef> found;
  std::vector<std::string> all;
  for (std::uint32_t c = 0; c < scene.cables.size(); ++c)
    for (std::uint32_t k = 0; k < scene.cables[c].clips.size(); ++k) {
      const std::string full = scene.cables[c].name + "." + scene.cables[c].clips[k].name;
      all.push_back(full);
      if (dot != std::string::npos ? full == name : scene.cables[c].clips[k].name == name) found.push_back({c, k});
    }
  if (found.size() == 1) return found[0];
  std::ostringstream e;
  e << (found.empty() ? "no clip '" : "ambiguous clip '") << name << "'";
  if (found.empty()) {
    const std::string s = lang::closest_match(name, all);
    if (!s.empty())
      e << "; did you mean '" << s << "'?";
    else if (all.empty())
      e << " (no cable is declared yet)";
  } else {
    e << "; write CABLE." << name;
  }
  return Error{e.str()};
}

Result<std::uint32_t> find_cable(const Scene& scene, const std::string& name) {
  std::vector<std::string> all;
  for (std::uint32_t c = 0; c < scene.cables.size(); ++c) {
    if (scene.cables[c].name == name) return c;
    all.push_back(scene.cables[c].name);
  }
  std::string e = "no cable '" + name + "'";
  const std::string s = lang::closest_match(name, all);
  if (!s.empty()) e += "; did you mean '" + s + "'?";
  return Error{e};
}

void frame(std::ostream& out, const RunState& st, const Frame& f, const std::string& what, bool all,
           const std::optional<ClipRef>& clip, const std::optional<std::uint32_t>& cable) {
  const FramePrinter p{out, st, st.scene, f};
  if (what == "pose" || what == "torques" || what == "loads") return p.joint_values(what, all);
  if (what == "forces") return p.forces();
  if (what == "contacts") return p.contacts();
  if (what == "comfort") return p.comfort();
  if (what == "clip") return p.clip(*clip);
  p.cable(*cable);
}

}  // namespace marionette::runtime::show
