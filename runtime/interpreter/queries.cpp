// The queries of the last frame of the motion (docs/runtime.md §5.2): force / torque / position
// of a clip, joint_torque / load / peak_load of a joint, comfort and com of the (first) manikin,
// contact_force of a limb, time and compute_time. Dispatched from builtins.cpp's table.
#include <algorithm>
#include <cmath>

#include "runtime/interpreter/internal/eval.hpp"

namespace marionette::runtime::interp {

using lang::BuiltinId;
using Eval = Interpreter::Eval;

namespace {

// How a query names itself in its messages: "force(hose.c1)".
std::string query_text(const Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  return std::string(b.name) + "(" + (call.args.empty() ? "" : ev.text(*call.args[0].value)) + ")";
}

std::string no_frame(const std::string& what) {
  return what + ": no frame has been computed yet (queries read the last frame of the motion)";
}

std::vector<Value> args_of(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  return ev.positional(call, std::string(b.name), b.min_args, b.max_args);
}

// A joint named "manikin.joint", or "joint" with one manikin.
struct JointRef {
  std::uint32_t manikin = 0;
  std::size_t joint = 0;
  std::string key;  // "manikin.joint"
};

// A name of a manikin's part, "manikin.name" or "name" with one manikin (`kind`: "joint", "body
// part"): the manikin's index and the name without the manikin.
std::pair<std::uint32_t, std::string> qualified_name(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b,
                                                     const Value& arg, const std::string& what, const char* kind) {
  const RunState& st = ev.st_;
  if (!arg.is<std::string>())
    ev.fail(ev.arg_range(call, 0), qn(b.name) + " expects a " + kind + " name (a string), found " + describe(arg));
  const std::string text = arg.as<std::string>();
  if (auto dot = text.find('.'); dot != std::string::npos) {
    auto m = st.scene.find_manikin(text.substr(0, dot));
    if (!m) ev.fail(ev.arg_range(call, 0), what + ": no manikin " + qn(text.substr(0, dot)));
    return {*m, text.substr(dot + 1)};
  }
  if (st.scene.manikins.size() != 1)
    ev.fail(ev.arg_range(call, 0), what + ": with " + std::to_string(st.scene.manikins.size()) + " manikins the " +
                                       kind + " must be qualified: \"MANIKIN." + text + "\"");
  return {0, text};
}

JointRef resolve_joint(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b, const Value& arg,
                       const std::string& what) {
  const RunState& st = ev.st_;
  const auto [manikin, jname] = qualified_name(ev, call, b, arg, what, "joint");
  if (manikin >= st.layout.manikins.size() || st.layout.manikins[manikin].joint_names.empty())
    ev.fail(call.range, what + ": the executor reports no joints for manikin " + qn(st.scene.manikins[manikin].name) +
                            (st.prepared ? "" : " (no operation has run yet)"));
  const auto& names = st.layout.manikins[manikin].joint_names;
  auto it = std::find(names.begin(), names.end(), jname);
  if (it == names.end()) {
    std::string msg = what + ": unknown joint " + qn(jname);
    const std::string s = lang::closest_match(jname, names);
    if (!s.empty()) msg += "; did you mean " + qn(s) + "?";
    ev.fail(ev.arg_range(call, 0), msg);
  }
  return {manikin, static_cast<std::size_t>(it - names.begin()), st.scene.manikins[manikin].name + "." + jname};
}

}  // namespace

Value query_time(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  args_of(ev, call, b);
  const Frame* last = ev.st_.last_frame();
  return Value::number(last ? last->time : 0.0, Dimension::of_time());
}

// The process CPU time the executor spent computing the frames of this run so far (not the
// motion clock `time()`): differences of it measure a part of a script, e.g. the paper's Table 1
// computation time. CPU rather than wall time: on a shared machine the wall time counts the other
// processes too. Still not deterministic, so never compare it in an `expect` against a fixed
// number, nor print it into a golden.
Value query_compute_time(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  args_of(ev, call, b);
  double seconds = 0.0;
  for (const FramePtr& f : ev.st_.frames) seconds += f->cpu_time.value_or(0.0);
  return Value::number(seconds, Dimension::of_time());
}

Value query_clip(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  const std::string what = query_text(ev, call, b);
  const RunState& st = ev.st_;
  auto a = args_of(ev, call, b);
  const EntityRef e = ev.entity(a[0], EntityKind::clip, ev.arg_range(call, 0), qn(b.name));
  const ClipRef c{e.index, e.sub};
  if (b.id == BuiltinId::position) {
    if (auto p = ev.clip_position(c)) return Value::vector(*p, Dimension::of_length());
    ev.fail(call.range, what + ": the clip's position is not known: no frame has been computed yet and " +
                            st.scene.clip_name(c) + " has no declared pose");
  }
  const Frame* last = st.last_frame();
  if (last == nullptr) {  // before the first frame: the scene's first equilibrium
    const std::optional<Wrench>* w0 = nullptr;
    if (c.cable < st.layout.cables.size() && c.clip < st.layout.cables[c.cable].clip_wrenches.size())
      w0 = &st.layout.cables[c.cable].clip_wrenches[c.clip];
    if (w0 == nullptr) ev.fail(call.range, no_frame(what));
    if (!w0->has_value())
      ev.fail(call.range, what + ": nothing holds " + st.scene.clip_name(c) +
                              " (a mark: no pose, no group), so the cable exerts no wrench there");
    return b.id == BuiltinId::force ? Value::vector((*w0)->force, Dimension::of_force())
                                    : Value::vector((*w0)->torque, Dimension::of_torque());
  }
  const ClipFrame* cf = last->clip(c);
  if (cf == nullptr || !cf->wrench)
    ev.fail(call.range, what + ": the last frame (" + std::to_string(last->index) + ") has no wrench for clip " +
                            st.scene.clip_name(c) + " (the executor did not compute it)");
  return b.id == BuiltinId::force ? Value::vector(cf->wrench->force, Dimension::of_force())
                                  : Value::vector(cf->wrench->torque, Dimension::of_torque());
}

Value query_joint(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  const std::string what = query_text(ev, call, b);
  const RunState& st = ev.st_;
  auto a = args_of(ev, call, b);
  const JointRef j = resolve_joint(ev, call, b, a[0], what);
  if (b.id == BuiltinId::peak_load) {
    auto pk = st.peak_loads.find(j.key);
    if (pk == st.peak_loads.end()) ev.fail(call.range, what + ": no frame so far has a load for this joint");
    return Value::number(pk->second);
  }
  const Frame* last = st.last_frame();
  if (last == nullptr) ev.fail(call.range, no_frame(what));
  const bool load = b.id == BuiltinId::load;
  const ManikinFrame* mf = last->manikin(j.manikin);
  const std::vector<double>* values = mf ? (load ? &mf->joint_loads : &mf->joint_torques) : nullptr;
  if (values == nullptr || values->size() <= j.joint)
    ev.fail(call.range, what + ": the last frame (" + std::to_string(last->index) + ") has no joint " +
                            (load ? "loads" : "torques") + " (the executor did not compute them)");
  return load ? Value::number((*values)[j.joint]) : Value::number((*values)[j.joint], Dimension::of_torque());
}

// With several manikins: the first declared one (docs/runtime.md §5.2).
Value query_manikin(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  const std::string what = query_text(ev, call, b);
  const RunState& st = ev.st_;
  args_of(ev, call, b);
  if (st.scene.manikins.empty()) ev.fail(call.range, what + " needs a manikin, and none is declared");
  const Frame* last = st.last_frame();
  if (last == nullptr) ev.fail(call.range, no_frame(what));
  const ManikinFrame* mf = last->manikin(0);
  if (b.id == BuiltinId::comfort) {
    if (mf == nullptr || !mf->comfort)
      ev.fail(call.range, what + ": the last frame has no comfort value (the executor did not compute it)");
    return Value::number(*mf->comfort);
  }
  if (mf == nullptr || !mf->com)
    ev.fail(call.range, what + ": the last frame has no centre of mass (the executor did not compute it)");
  return Value::vector(*mf->com, Dimension::of_length());
}

Value query_contact_force(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  const std::string what = query_text(ev, call, b);
  auto a = args_of(ev, call, b);
  std::string limb;
  std::uint32_t manikin = 0;
  if (const auto* e = a[0].get_if<EntityRef>(); e && e->kind == EntityKind::hand) {
    if (static_cast<Hand>(e->sub) == Hand::both)
      ev.fail(ev.arg_range(call, 0), what + " takes one hand, not 'both_hands'");
    limb = hand_name(static_cast<Hand>(e->sub));
    manikin = e->index;
  } else if (e && e->kind == EntityKind::foot) {
    limb = foot_name(static_cast<Foot>(e->sub));
    manikin = e->index;
  } else {
    ev.fail(ev.arg_range(call, 0), qn(b.name) + " expects a hand or a foot, found " + describe(a[0]));
  }
  const Frame* last = ev.st_.last_frame();
  if (last == nullptr) ev.fail(call.range, no_frame(what));
  const ManikinFrame* mf = last->manikin(manikin);
  if (mf != nullptr)
    for (const auto& c : mf->contacts)
      if (c.limb == limb) return Value::vector(c.wrench.force, Dimension::of_force());
  ev.fail(call.range, what + ": the last frame (" + std::to_string(last->index) + ") has no contact force for " + limb +
                          " (not in contact, or not computed by the executor)");
}

// The force the cables lying on a body part put on it in the last frame (the motion file's
// `cable_contact` loads on that link, summed; zero when no cable touches it). The part is a link
// of the manikin, "left_forearm", or "op.left_forearm" with several manikins.
Value query_body_contact_force(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  const std::string what = query_text(ev, call, b);
  const RunState& st = ev.st_;
  auto a = args_of(ev, call, b);
  const auto [manikin, link] = qualified_name(ev, call, b, a[0], what, "body part");
  if (manikin < st.layout.manikins.size()) {
    const auto& names = st.layout.manikins[manikin].link_names;
    if (!names.empty() && std::find(names.begin(), names.end(), link) == names.end()) {
      std::string msg = what + ": unknown body part " + qn(link);
      const std::string s = lang::closest_match(link, names);
      if (!s.empty()) msg += "; did you mean " + qn(s) + "?";
      ev.fail(ev.arg_range(call, 0), msg);
    }
  }
  const Frame* last = st.last_frame();
  if (last == nullptr) ev.fail(call.range, no_frame(what));
  Vec3 sum{0.0, 0.0, 0.0};
  if (const ManikinFrame* mf = last->manikin(manikin))
    for (const ExternalLoadRecord& l : mf->external_loads)
      if (l.kind == "cable_contact" && l.link == link)
        for (std::size_t i = 0; i < 3; ++i) sum[i] += l.wrench.force[i];
  return Value::vector(sum, Dimension::of_force());
}

// The force the cables lying on a solid put on it in the last frame: minus the sum of the motion
// file's contact forces (normal and friction) on the cables at that solid; zero when none touches
// it. The solid is a geometry, the floor, or a surface declared on a geometry.
Value query_solid_contact_force(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  const std::string what = query_text(ev, call, b);
  const RunState& st = ev.st_;
  auto a = args_of(ev, call, b);
  const auto* e = a[0].get_if<EntityRef>();
  std::string solid;
  if (e && e->kind == EntityKind::geometry && e->index < st.scene.geometry.size()) {
    solid = st.scene.geometry[e->index].name;
  } else if (e && e->kind == EntityKind::surface && e->index < st.scene.surfaces.size()) {
    const SurfaceSpec& s = st.scene.surfaces[e->index];
    if (s.is_floor)
      solid = "floor";
    else if (s.geometry && *s.geometry < st.scene.geometry.size())
      solid = st.scene.geometry[*s.geometry].name;
    else
      ev.fail(ev.arg_range(call, 0), what + ": surface " + qn(s.name) +
                                         " is a plane given by a point and a normal, not a solid the cables touch");
  } else {
    ev.fail(ev.arg_range(call, 0), qn(b.name) + " expects a solid, found " + describe(a[0]));
  }
  const Frame* last = st.last_frame();
  if (last == nullptr) ev.fail(call.range, no_frame(what));
  Vec3 sum{0.0, 0.0, 0.0};
  for (const CableFrame& c : last->cables)
    for (const CableContactFrame& k : c.contacts)
      if (k.geometry == solid)
        for (std::size_t i = 0; i < 3; ++i) sum[i] -= k.normal_force[i] + k.friction_force[i];
  return Value::vector(sum, Dimension::of_force());
}

}  // namespace marionette::runtime::interp

namespace marionette::runtime::interp {

// The ergonomic verdicts (docs/language.md §6, docs/ergonomics.md) of the last frame, or peak_rula
// over the frames so far: of the manikin (or the side of the hand) the argument names, else of the
// first manikin (its worse side).
Value query_ergonomics(Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b) {
  const std::string what = query_text(ev, call, b);
  const RunState& st = ev.st_;
  auto a = args_of(ev, call, b);
  if (st.scene.manikins.empty()) ev.fail(call.range, what + " needs a manikin, and none is declared");
  std::uint32_t manikin = 0;
  std::optional<Hand> side;
  std::size_t joint = 0;
  if (b.id == BuiltinId::percent_capable) {
    const JointRef j = resolve_joint(ev, call, b, a[0], what);
    manikin = j.manikin;
    joint = j.joint;
  } else if (!a.empty()) {
    const auto* e = a[0].get_if<EntityRef>();
    if (e && e->kind == EntityKind::hand && (b.id == BuiltinId::rula || b.id == BuiltinId::peak_rula)) {
      if (static_cast<Hand>(e->sub) == Hand::both)
        ev.fail(ev.arg_range(call, 0), what + " takes one side (a hand), not 'both_hands'");
      side = static_cast<Hand>(e->sub);
      manikin = e->index;
    } else if (e && e->kind == EntityKind::manikin) {
      manikin = e->index;
    } else {
      ev.fail(ev.arg_range(call, 0), qn(b.name) + " expects " +
                                         (b.id == BuiltinId::rula || b.id == BuiltinId::peak_rula ? "a hand or " : "") +
                                         "a manikin, found " + describe(a[0]));
    }
  }
  const std::string& name = st.scene.manikins.at(manikin).name;
  if (b.id == BuiltinId::peak_rula) {
    int peak = 0;
    bool any = false;
    for (Hand h : {Hand::right, Hand::left}) {
      if (side && *side != h) continue;
      if (auto it = st.peak_rula.find(name + "." + hand_name(h)); it != st.peak_rula.end()) {
        peak = std::max(peak, it->second);
        any = true;
      }
    }
    if (!any) ev.fail(call.range, what + ": no frame so far has an ergonomic assessment of " + name);
    return Value::number(peak);
  }
  const Frame* last = st.last_frame();
  if (last == nullptr) ev.fail(call.range, no_frame(what));
  const ManikinFrame* mf = last->manikin(manikin);
  if (mf == nullptr || !mf->ergonomics)
    ev.fail(call.range, what + ": the last frame (" + std::to_string(last->index) +
                            ") has no ergonomic assessment of " + name + " (the executor did not compute it)");
  const ErgonomicsFrame& e = *mf->ergonomics;
  switch (b.id) {
    case BuiltinId::rula: return Value::number(!side ? e.rula() : *side == Hand::right ? e.rula_right : e.rula_left);
    case BuiltinId::reba: return Value::number(e.reba);
    case BuiltinId::min_percent_capable: return Value::number(e.min_percent_capable);
    case BuiltinId::min_percent_capable_women: return Value::number(e.min_percent_capable_women);
    case BuiltinId::l4l5_compression: return Value::number(e.l4l5_compression, Dimension::of_force());
    default: break;
  }
  if (joint >= e.percent_capable.size())
    ev.fail(call.range,
            what + ": the last frame has no percent capable for this joint (the executor did not compute it)");
  return Value::number(e.percent_capable[joint]);
}

}  // namespace marionette::runtime::interp
