#include "runtime/golden.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "runtime/ergonomic_summary.hpp"
#include "runtime/operation.hpp"

namespace marionette::runtime {

namespace {

constexpr int kGoldenFormat = 1;
constexpr double kPi = 3.14159265358979323846;

// x rounded to `decimals` decimal places (negative: tens, hundreds, ...). Dividing by an exact
// power of ten gives the double nearest to the decimal, so the shortest printed form is short.
double round_decimals(double x, int decimals) {
  if (!std::isfinite(x)) return 0.0;
  const double p = std::pow(10.0, std::abs(decimals));
  const double r = decimals >= 0 ? std::round(x * p) / p : std::round(x / p) * p;
  return r == 0.0 ? 0.0 : r;  // no "-0"
}

// Four significant digits, at least 1e-3 resolution (forces in N).
double round_significant(double x) {
  if (x == 0.0 || !std::isfinite(x)) return 0.0;
  const int magnitude = static_cast<int>(std::floor(std::log10(std::fabs(x))));
  return round_decimals(x, std::min(3, 3 - magnitude));
}

nlohmann::json vec_json(const Vec3& v, int decimals) {
  return nlohmann::json::array(
      {round_decimals(v.x, decimals), round_decimals(v.y, decimals), round_decimals(v.z, decimals)});
}

std::string number_text(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return buffer;
}

bool is_scalar(const nlohmann::json& j) { return !j.is_object() && !j.is_array(); }

// Arrays of numbers go on one line; objects have one key per line (diffs show one number each).
bool is_leaf(const nlohmann::json& j) {
  return j.empty() ||
         (j.is_array() && std::all_of(j.begin(), j.end(), [](const nlohmann::json& e) { return is_scalar(e); }));
}

void write_json(std::ostringstream& os, const nlohmann::json& j, int indent) {
  if (is_scalar(j) || is_leaf(j)) {
    os << j.dump();
    return;
  }
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  const bool object = j.is_object();
  os << (object ? "{" : "[") << "\n";
  bool first = true;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!first) os << ",\n";
    first = false;
    os << pad;
    if (object) os << nlohmann::json(it.key()).dump() << ": ";
    write_json(os, *it, indent + 2);
  }
  os << "\n" << std::string(static_cast<std::size_t>(indent), ' ') << (object ? "}" : "]");
}

struct HandKey {
  std::uint32_t manikin;
  int hand;
  bool operator<(const HandKey& o) const { return manikin != o.manikin ? manikin < o.manikin : hand < o.hand; }
};

std::vector<HandKey> hands_of(const HandRef& h) {
  if (h.hand == Hand::both)
    return {{h.manikin, static_cast<int>(Hand::right)}, {h.manikin, static_cast<int>(Hand::left)}};
  return {{h.manikin, static_cast<int>(h.hand)}};
}

std::string joint_key(const RunState& state, std::size_t manikin, const std::string& joint) {
  if (state.layout.manikins.size() <= 1) return joint;
  return state.layout.manikins[manikin].manikin + "." + joint;
}

}  // namespace

Result<GoldenTolerance> parse_golden_tolerance(const std::string& text) {
  GoldenTolerance t;
  std::istringstream is(text);
  std::vector<std::string> words;
  for (std::string w; is >> w;) words.push_back(w);
  if (words.empty()) {
    return Error{"empty golden tolerance (write e.g. `# golden tolerance: 2% 1 mm 0.5 N 0.01 load 1 deg`)"};
  }
  for (std::size_t i = 0; i < words.size(); ++i) {
    std::string number = words[i];
    std::string unit;
    if (!number.empty() && number.back() == '%') {
      number.pop_back();
      unit = "%";
    }
    char* end = nullptr;
    const double value = std::strtod(number.c_str(), &end);
    if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(value) || value < 0.0) {
      return Error{"golden tolerance: '" + words[i] + "' is not a non-negative number"};
    }
    if (unit.empty()) {
      if (i + 1 >= words.size()) {
        return Error{"golden tolerance: '" + words[i] + "' has no unit (%, mm, cm, m, N, load, deg, rad)"};
      }
      unit = words[++i];
    }
    if (unit == "%")
      t.relative = value / 100.0;
    else if (unit == "mm")
      t.length = value * 1e-3;
    else if (unit == "cm")
      t.length = value * 1e-2;
    else if (unit == "m")
      t.length = value;
    else if (unit == "N")
      t.force = value;
    else if (unit == "load")
      t.load = value;
    else if (unit == "deg")
      t.angle = value * kPi / 180.0;
    else if (unit == "rad")
      t.angle = value;
    else {
      return Error{"golden tolerance: unknown unit '" + unit + "' after " + words[i - 1] +
                   " (%, mm, cm, m, N, load, deg, rad)"};
    }
  }
  return t;
}

// The worst ergonomic verdicts of an operation's frames per manikin (docs/ergonomics.md): the
// RULA and REBA scores (compared exactly), the minimum percent capable and the largest L4/L5
// compression (within the tolerance).
static nlohmann::json ergonomic_verdicts(const RunState& state, const OperationRecord& r) {
  nlohmann::json out = nlohmann::json::object();
  for (std::uint32_t m = 0; m < state.scene.manikins.size(); ++m) {
    const ErgonomicPeaks p = ergonomic_peaks(state, r.first_frame, r.first_frame + r.frame_count, m);
    if (!p.any) continue;
    const double women = p.women().percent;
    out[state.scene.manikins[m].name] = {{"peak_rula", p.rula},
                                         {"peak_reba", p.reba},
                                         {"min_percent_capable", round_decimals(std::min(100.0, p.capable.percent), 1)},
                                         {"min_percent_capable_women", round_decimals(std::min(100.0, women), 1)},
                                         {"peak_l4l5_compression", round_significant(std::max(0.0, p.l4l5))}};
  }
  return out;
}

nlohmann::json golden_summary(const RunState& state, const lang::SourceManager& sources,
                              const std::string& script_name) {
  nlohmann::json summary;
  summary["format"] = kGoldenFormat;
  summary["script"] = script_name;
  summary["frames"] = state.frames.size();
  summary["expectations"] = state.expectations.size();
  summary["failed_expectations"] = state.failed_expectations();
  summary["status"] = state.error ? "runtime error" : state.finished ? "finished" : "stopped";

  std::map<HandKey, ClipRef> held;
  nlohmann::json operations = nlohmann::json::array();
  for (const OperationRecord& r : state.operations) {
    nlohmann::json op;
    op["index"] = r.operation.index;
    op["kind"] = operation_name(r.operation.kind);
    if (sources.valid(r.operation.range.file))
      op["line"] = sources.file(r.operation.range.file).line_column(r.operation.range.begin).line;
    op["frames"] = r.frame_count;
    op["status"] = r.status == OperationStatus::done     ? "done"
                   : r.status == OperationStatus::failed ? "failed"
                                                         : "running";

    // Who holds what after the operation (the state changes when it completes).
    if (r.status == OperationStatus::done) {
      if (const auto* g = std::get_if<GraspOp>(&r.operation.kind))
        for (const HandKey& h : hands_of(g->hand)) held[h] = g->clip;
      if (const auto* rel = std::get_if<ReleaseOp>(&r.operation.kind))
        for (const HandKey& h : hands_of(rel->hand)) held.erase(h);
    }

    std::map<std::string, double> loads;
    std::map<std::string, double> forces;
    for (std::size_t f = r.first_frame; f < r.first_frame + r.frame_count && f < state.frames.size(); ++f) {
      const Frame& frame = *state.frames[f];
      for (const ManikinFrame& m : frame.manikins) {
        if (m.manikin >= state.layout.manikins.size()) continue;
        const auto& names = state.layout.manikins[m.manikin].joint_names;
        for (std::size_t j = 0; j < m.joint_loads.size() && j < names.size(); ++j) {
          double& peak = loads[joint_key(state, m.manikin, names[j])];
          peak = std::max(peak, std::fabs(m.joint_loads[j]));
        }
      }
      for (const ClipFrame& c : frame.clips) {
        if (!c.wrench) continue;
        double& peak = forces[state.scene.clip_name(c.clip)];
        peak = std::max(peak, norm(c.wrench->force));
      }
    }
    nlohmann::json peak_load = nlohmann::json::object();
    for (const auto& [joint, value] : loads)
      if (value >= kGoldenLoadFloor) peak_load[joint] = round_decimals(value, 4);
    op["peak_load"] = peak_load;
    nlohmann::json peak_force = nlohmann::json::object();
    for (const auto& [clip, value] : forces) peak_force[clip] = round_significant(value);
    op["peak_clip_force"] = peak_force;
    op["ergonomics"] = ergonomic_verdicts(state, r);

    nlohmann::json held_json = nlohmann::json::object();
    if (r.frame_count > 0 && r.first_frame + r.frame_count <= state.frames.size()) {
      const Frame& last = *state.frames[r.first_frame + r.frame_count - 1];
      std::set<std::string> done;
      for (const auto& entry : held) {
        const ClipRef& clip = entry.second;
        const ClipFrame* cf = last.clip(clip);
        if (cf == nullptr || !cf->pose) continue;
        const std::string name = state.scene.clip_name(clip);
        if (!done.insert(name).second) continue;
        nlohmann::json pose;
        pose["position"] = vec_json(cf->pose->position, 4);
        pose["dir"] = vec_json(cf->pose->dir(), 4);
        pose["up"] = vec_json(cf->pose->up(), 4);
        held_json[name] = pose;
      }
    }
    op["held"] = held_json;
    operations.push_back(op);
  }
  summary["operations"] = operations;
  return summary;
}

std::string golden_text(const nlohmann::json& summary) {
  std::ostringstream os;
  write_json(os, summary, 0);
  os << "\n";
  return os.str();
}

namespace {

// The keys of two objects, sorted, each once.
std::set<std::string> key_union(const nlohmann::json& a, const nlohmann::json& b) {
  std::set<std::string> keys;
  for (const nlohmann::json* j : {&a, &b})
    for (auto it = j->begin(); it != j->end(); ++it) keys.insert(it.key());
  return keys;
}

struct Comparer {
  const GoldenTolerance& tol;
  std::vector<GoldenDrift>& drifts;

  static std::string pct(double r) { return number_text(100.0 * r) + "%"; }

  void exact(const std::string& where, const nlohmann::json& a, const nlohmann::json& b) {
    if (a != b)
      drifts.push_back({where, a.is_null() ? "(absent)" : a.dump(), b.is_null() ? "(absent)" : b.dump(), "exact"});
  }

  // A relative-or-absolute comparison; `unit` is appended to the printed values.
  void number(const std::string& where, double a, double b, double absolute, const std::string& unit) {
    const double allowed = std::max(tol.relative * std::fabs(a), absolute);
    if (std::fabs(b - a) > allowed)
      drifts.push_back({where, number_text(a) + unit, number_text(b) + unit,
                        "±" + number_text(allowed) + unit + " (max of " + pct(tol.relative) + ", " +
                            number_text(absolute) + unit + ")"});
  }

  void loads(const std::string& where, const nlohmann::json& a, const nlohmann::json& b) {
    for (const std::string& k : key_union(a, b)) {
      const std::string w = where + ": peak load " + k;
      const bool in_a = a.contains(k), in_b = b.contains(k);
      if (in_a && in_b) {
        number(w, a[k].get<double>(), b[k].get<double>(), tol.load, "");
      } else {
        // The absent one is below the floor: the drift is how far the other lies above it.
        const double present = in_a ? a[k].get<double>() : b[k].get<double>();
        const double allowed = std::max(tol.relative * present, tol.load);
        if (present - kGoldenLoadFloor > allowed) {
          const std::string below = "< " + number_text(kGoldenLoadFloor) + " (not recorded)";
          drifts.push_back({w, in_a ? number_text(present) : below, in_b ? number_text(present) : below,
                            "±" + number_text(allowed)});
        }
      }
    }
  }

  void forces(const std::string& where, const nlohmann::json& a, const nlohmann::json& b) {
    for (const std::string& k : key_union(a, b)) {
      const std::string w = where + ": peak clip force " + k;
      if (a.contains(k) && b.contains(k))
        number(w, a[k].get<double>(), b[k].get<double>(), tol.force, " N");
      else
        exact(w, a.value(k, nlohmann::json()), b.value(k, nlohmann::json()));
    }
  }

  void ergonomics(const std::string& where, const nlohmann::json& a, const nlohmann::json& b) {
    for (const std::string& k : key_union(a, b)) {
      const std::string w = where + ": ergonomics of " + k;
      if (!a.contains(k) || !b.contains(k)) {
        exact(w, a.value(k, nlohmann::json()), b.value(k, nlohmann::json()));
        continue;
      }
      exact(w + ": peak RULA", a[k].value("peak_rula", nlohmann::json()), b[k].value("peak_rula", nlohmann::json()));
      exact(w + ": peak REBA", a[k].value("peak_reba", nlohmann::json()), b[k].value("peak_reba", nlohmann::json()));
      // Percent capable is a share already: within 0.5 points, not 1 % of itself.
      for (const auto& [key, label] :
           {std::pair<const char*, const char*>{"min_percent_capable", "min percent capable"},
            {"min_percent_capable_women", "min percent capable of women"}}) {
        const double pa = a[k].value(key, 0.0), pb = b[k].value(key, 0.0);
        if (std::fabs(pb - pa) > 0.5)
          drifts.push_back({w + ": " + label, number_text(pa) + " %", number_text(pb) + " %", "±0.5 %"});
      }
      number(w + ": peak L4/L5 compression", a[k].value("peak_l4l5_compression", 0.0),
             b[k].value("peak_l4l5_compression", 0.0), 10.0 * tol.force, " N");
    }
  }

  static Vec3 vec(const nlohmann::json& j) {
    return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
  }

  void held(const std::string& where, const nlohmann::json& a, const nlohmann::json& b) {
    for (const std::string& k : key_union(a, b)) {
      const std::string w = where + ": held clip " + k;
      if (!a.contains(k) || !b.contains(k)) {
        exact(w, a.value(k, nlohmann::json()), b.value(k, nlohmann::json()));
        continue;
      }
      const Vec3 pa = vec(a[k].at("position")), pb = vec(b[k].at("position"));
      const double d = norm(pb - pa);
      if (d > tol.length)
        drifts.push_back({w + " position", a[k].at("position").dump() + " m", b[k].at("position").dump() + " m",
                          "±" + number_text(tol.length * 1e3) + " mm (moved " + number_text(d * 1e3) + " mm)"});
      for (const char* axis : {"dir", "up"}) {
        const Vec3 da = vec(a[k].at(axis)), db = vec(b[k].at(axis));
        const double na = norm(da), nb = norm(db);
        const double c = na > 0 && nb > 0 ? std::clamp(dot(da, db) / (na * nb), -1.0, 1.0) : 1.0;
        const double angle = std::acos(c);
        if (angle > tol.angle)
          drifts.push_back({w + " " + axis, a[k].at(axis).dump(), b[k].at(axis).dump(),
                            "±" + number_text(tol.angle * 180.0 / kPi) + " deg (turned " +
                                number_text(angle * 180.0 / kPi) + " deg)"});
      }
    }
  }
};

}  // namespace

std::vector<GoldenDrift> compare_golden(const nlohmann::json& old_summary, const nlohmann::json& new_summary,
                                        const GoldenTolerance& tolerance) {
  std::vector<GoldenDrift> drifts;
  Comparer c{tolerance, drifts};
  auto get = [](const nlohmann::json& j, const char* key) {
    return j.is_object() ? j.value(key, nlohmann::json()) : nlohmann::json();
  };
  c.exact("format", get(old_summary, "format"), get(new_summary, "format"));
  if (!drifts.empty()) return drifts;
  for (const char* key : {"status", "frames", "expectations", "failed_expectations"})
    c.exact(key, get(old_summary, key), get(new_summary, key));
  const nlohmann::json oa = get(old_summary, "operations"), ob = get(new_summary, "operations");
  if (!oa.is_array() || !ob.is_array()) {
    c.exact("operations", oa, ob);
    return drifts;
  }
  if (oa.size() != ob.size())
    drifts.push_back({"number of operations", std::to_string(oa.size()), std::to_string(ob.size()), "exact"});
  const std::size_t n = std::min(oa.size(), ob.size());
  for (std::size_t i = 0; i < n; ++i) {
    const nlohmann::json& a = oa[i];
    const nlohmann::json& b = ob[i];
    std::string where = "operation " + std::to_string(i) + " (" + b.value("kind", std::string("?"));
    if (b.contains("line")) where += ", line " + b["line"].dump();
    where += ")";
    c.exact(where + ": kind", get(a, "kind"), get(b, "kind"));
    c.exact(where + ": frames", get(a, "frames"), get(b, "frames"));
    c.exact(where + ": status", get(a, "status"), get(b, "status"));
    c.loads(where, a.value("peak_load", nlohmann::json::object()), b.value("peak_load", nlohmann::json::object()));
    c.forces(where, a.value("peak_clip_force", nlohmann::json::object()),
             b.value("peak_clip_force", nlohmann::json::object()));
    c.held(where, a.value("held", nlohmann::json::object()), b.value("held", nlohmann::json::object()));
    c.ergonomics(where, a.value("ergonomics", nlohmann::json::object()),
                 b.value("ergonomics", nlohmann::json::object()));
  }
  return drifts;
}

std::string drift_text(const GoldenDrift& drift) {
  return "golden drift: " + drift.where + ": old " + drift.old_value + ", new " + drift.new_value + ", tolerance " +
         drift.tolerance;
}

}  // namespace marionette::runtime
