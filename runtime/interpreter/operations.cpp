// Instructions -> Operation (validated against the SceneState: who holds what), one function per
// instruction; and the effect of a completed operation on the SceneState.
#include <algorithm>
#include <cmath>

#include "lang/limits.hpp"
#include "runtime/interpreter/internal/eval.hpp"

namespace marionette::runtime {

using namespace interp;
using Eval = Interpreter::Eval;

namespace {

// `both_hands` is the right and the left hand.
std::vector<HandRef> hands_of(const HandRef& h) {
  return h.hand == Hand::both ? std::vector<HandRef>{{h.manikin, Hand::right}, {h.manikin, Hand::left}}
                              : std::vector<HandRef>{h};
}

// The checks the instructions share.
struct OpChecks {
  Eval& ev;

  void require_held(const ClipRef& c, SourceRange r, const char* verb) const {
    if (ev.st_.scene_state.holders(c).empty())
      ev.fail(r,
              std::string(verb) + " " + ev.st_.scene.clip_name(c) + ": the clip is not held by a hand; grasp it first");
  }
  std::optional<Tolerance> tolerance(const ast::Expr* from, const ast::Expr* to) const {
    const Dimension L = Dimension::of_length();
    if (from == nullptr || to == nullptr) return std::nullopt;
    Tolerance t;
    t.from = ev.eval_number(*from, L, "the start tolerance");
    t.to = ev.eval_number(*to, L, "the final tolerance");
    if (!(t.from > 0)) ev.fail(from->range, "a tolerance must be positive; found " + format_number({t.from, L}));
    if (!(t.to > 0)) ev.fail(to->range, "a tolerance must be positive; found " + format_number({t.to, L}));
    return t;
  }
  std::optional<int> steps(const ast::Expr* e) const {
    if (e == nullptr) return std::nullopt;
    const double n = ev.eval_number(*e, Dimension::none(), "'steps'");
    if (!is_integer(n) || n < lang::kMinMoveSteps || n > lang::kMaxMoveSteps)
      ev.fail(e->range, "'steps' must be an integer from " + std::to_string(lang::kMinMoveSteps) + " to " +
                            std::to_string(lang::kMaxMoveSteps) + "; found " + format_real(n));
    return static_cast<int>(n);
  }
};

OperationKind grasp_op(Eval& ev, const ast::Grasp& g) {
  const Scene& scene = ev.st_.scene;
  const SceneState& ss = ev.st_.scene_state;
  GraspOp k;
  k.clip = ev.eval_clip(*g.clip, "grasp");
  k.hand = ev.eval_hand(*g.hand, "grasp ... with", true);
  if (g.offset) k.offset = ev.eval_point(*g.offset, "the offset of 'grasp'");
  if (g.free_about) k.free_axis = ev.eval_direction(*g.free_about, "'free about'");
  for (const ast::ExprPtr& v : g.via) k.via.push_back(ev.eval_point(*v, "a via point of 'grasp'"));
  if (!k.via.empty() && k.hand.hand == Hand::both)
    ev.fail(g.via.front()->range, "via points are for one hand: grasp with one hand, then the other");
  for (const HandRef& h : hands_of(k.hand)) {
    const HandState& hs = ss.manikins.at(h.manikin).hand(h.hand);
    if (hs.holding && !(*hs.holding == k.clip))
      ev.fail(g.hand->range,
              scene.hand_name(h) + " already holds " + scene.clip_name(*hs.holding) + "; release it first");
    if (hs.support)
      ev.fail(g.hand->range,
              scene.hand_name(h) + " is supporting on " + scene.entity_name(*hs.support) + "; release it first");
  }
  return k;
}

OperationKind release_op(Eval& ev, const ast::Release& r) {
  const Scene& scene = ev.st_.scene;
  const SceneState& ss = ev.st_.scene_state;
  ReleaseOp k;
  k.hand = ev.eval_hand(*r.hand, "release", true);
  bool any = false;
  for (const HandRef& h : hands_of(k.hand)) {
    const HandState& hs = ss.manikins.at(h.manikin).hand(h.hand);
    any = any || hs.holding || hs.support;
  }
  if (!any)
    ev.fail(r.hand->range, "release " + scene.hand_name(k.hand) + ": the hand holds nothing and supports on nothing");
  return k;
}

OperationKind move_op(Eval& ev, const OpChecks& x, const ast::Move& m) {
  const Dimension L = Dimension::of_length();
  const Scene& scene = ev.st_.scene;
  const ClipRef clip = ev.eval_clip(*m.clip, "move");
  const auto tol = x.tolerance(m.tolerance_from.get(), m.tolerance_to.get());
  const auto n = x.steps(m.steps.get());
  if (m.mode == ast::MoveMode::along) {
    Value path = ev.eval(*m.target);
    if (!path.is<PathPtr>()) ev.fail(m.target->range, "move ... along expects a path, found " + describe(path));
    // A clip no hand holds is moved as a prescribed motion (a fixture, jig or gripper moves it).
    return MoveAlongOp{clip, path.as<PathPtr>(), tol, n};
  } else {
    Value target = ev.eval(*m.target);
    MoveToOp k;
    k.clip = clip;
    k.tolerance = tol;
    k.steps = n;
    for (const ast::ExprPtr& v : m.via) k.via.push_back(ev.eval_point(*v, "a via point of 'move ... to'"));
    if (const auto* p = target.get_if<Pose>()) {
      k.position = p->position;
      k.orientation = p->rotation;
    } else if (const auto* v = target.get_if<Vector>(); v && v->dimension == L) {
      k.position = v->value;
    } else if (target.is_entity(EntityKind::fixture)) {
      const std::uint32_t f = target.as<EntityRef>().index;
      const FixtureSpec& fx = scene.fixtures.at(f);
      k.fixture = f;
      k.position = fx.position;
      if (fx.dir) {
        const Vec3 d = *fx.dir;
        Vec3 u = fx.up ? *fx.up : (std::abs(d.z) < 0.999 ? Vec3{0, 0, 1} : Vec3{1, 0, 0});
        u = u - d * runtime::dot(u, d);
        u = u / norm(u);
        k.orientation = Rotation::from_columns(d, runtime::cross(u, d), u);
      }
    } else {
      ev.fail(m.target->range,
              "move ... to expects a frame, a point (length vector) or a fixture, found " + describe(target));
    }
    return k;
  }
}

OperationKind support_op(Eval& ev, const ast::Support& s) {
  const Scene& scene = ev.st_.scene;
  const SceneState& ss = ev.st_.scene_state;
  SupportOp k;
  Value limb = ev.eval(*s.hand);
  if (limb.is_entity(EntityKind::hand)) {
    const HandRef h = ev.eval_hand(*s.hand, "support", false);
    const HandState& hs = ss.manikins.at(h.manikin).hand(h.hand);
    if (hs.holding)
      ev.fail(s.hand->range,
              scene.hand_name(h) + " holds " + scene.clip_name(*hs.holding) + "; release it before it can support");
  } else if (!limb.is_entity(EntityKind::foot)) {
    ev.fail(s.hand->range, "support expects a hand or a foot, found " + describe(limb));
  }
  k.limb = limb.as<EntityRef>();
  Value surface = ev.eval(*s.surface);
  if (!surface.is_entity(EntityKind::surface) && !surface.is_entity(EntityKind::geometry))
    ev.fail(s.surface->range, "support ... on expects a surface or a geometry, found " + describe(surface));
  k.surface = surface.as<EntityRef>();
  if (s.at) k.at = ev.eval_point(*s.at, "support ... at");
  return k;
}

OperationKind snap_op(Eval& ev, const OpChecks& x, const ast::Snap& s) {
  const Dimension L = Dimension::of_length();
  SnapOp k;
  k.clip = ev.eval_clip(*s.clip, "snap");
  k.fixture = ev.entity(ev.eval(*s.fixture), EntityKind::fixture, s.fixture->range, "snap ... into").index;
  k.force = ev.eval_number(*s.force, Dimension::of_force(), "the snap force");
  if (k.force < 0)
    ev.fail(s.force->range,
            "the snap force must not be negative; found " + format_number({k.force, Dimension::of_force()}));
  if (s.over) {
    k.over = ev.eval_number(*s.over, L, "snap ... over");
    if (!(k.over > 0))
      ev.fail(s.over->range, "the snap distance must be positive; found " + format_number({k.over, L}));
  }
  x.require_held(k.clip, s.clip->range, "snap");
  return k;
}

OperationKind look_op(Eval& ev, const ast::Look& l) {
  const Dimension L = Dimension::of_length();
  const Scene& scene = ev.st_.scene;
  LookAtOp k;
  Value t = ev.eval(*l.target);
  if (const auto* v = t.get_if<Vector>(); v && v->dimension == L) {
    k.point = v->value;
  } else if (t.is_entity(EntityKind::clip)) {
    const EntityRef e = t.as<EntityRef>();
    k.target = e;
    if (auto p = ev.clip_position({e.index, e.sub}))
      k.point = *p;
    else
      ev.fail(l.target->range,
              "look at " + scene.entity_name(e) + ": its position is not known yet (no frame and no declared pose)");
  } else if (t.is_entity(EntityKind::fixture)) {
    k.target = t.as<EntityRef>();
    k.point = scene.fixtures.at(k.target->index).position;
  } else {
    ev.fail(l.target->range, "look at expects a point (length vector), a clip or a fixture, found " + describe(t));
  }
  return k;
}

OperationKind wait_op(Eval& ev, const ast::Wait& w) {
  WaitOp k;
  k.duration = ev.eval_number(*w.duration, Dimension::of_time(), "wait");
  if (k.duration < 0)
    ev.fail(w.duration->range,
            "the duration of 'wait' must not be negative; found " + format_number({k.duration, Dimension::of_time()}));
  return k;
}

// The Operation of an instruction node: one overload per instruction, so that a new Instruction
// without one does not compile; the template takes only the statements that are not instructions.
struct ToOperation {
  Eval& ev;
  const OpChecks& x;
  const ast::Stmt& statement;
  OperationKind operator()(const ast::Grasp& s) const { return grasp_op(ev, s); }
  OperationKind operator()(const ast::Release& s) const { return release_op(ev, s); }
  OperationKind operator()(const ast::Move& s) const { return move_op(ev, x, s); }
  OperationKind operator()(const ast::Support& s) const { return support_op(ev, s); }
  OperationKind operator()(const ast::Snap& s) const { return snap_op(ev, x, s); }
  OperationKind operator()(const ast::Look& s) const { return look_op(ev, s); }
  OperationKind operator()(const ast::Wait& s) const { return wait_op(ev, s); }
  OperationKind operator()(const ast::Feedback& s) const { return FeedbackOp{s.on}; }
  OperationKind operator()(const ast::Feet& s) const { return FeetOp{s.mode == ast::FeetMode::sliding}; }
  OperationKind operator()(const ast::Reset&) const { return ResetOp{}; }
  template <class T>
  requires(!std::is_base_of_v<ast::Instruction, T>) OperationKind operator()(const T&) const {
    return not_an_instruction();
  }
  OperationKind not_an_instruction() const;
};

}  // namespace

OperationKind ToOperation::not_an_instruction() const {
  ev.fail(statement.range, "internal error: not an instruction");
}

Operation Interpreter::Eval::operation(const ast::Stmt& st) {
  Operation op;
  op.range = st.range;
  op.text = source_text(in_.sources_, st.range);
  for (auto it = st_.activations.rbegin(); it != st_.activations.rend(); ++it)
    if (it->task) {
      op.task = it->task->name;
      break;
    }
  const OpChecks x{*this};
  op.kind = ast::visit(st, ToOperation{*this, x, st});
  return op;
}

void Interpreter::apply_operation(const Operation& operation, const Scene& scene, SceneState& state) {
  std::visit(
      [&](const auto& k) {
        using T = std::decay_t<decltype(k)>;
        if constexpr (std::is_same_v<T, GraspOp>) {
          for (const HandRef& h : hands_of(k.hand)) {
            HandState& hs = state.manikins.at(h.manikin).hand(h.hand);
            hs.holding = k.clip;
            hs.offset = k.offset;
            hs.free_axis = k.free_axis;
          }
        } else if constexpr (std::is_same_v<T, ReleaseOp>) {
          for (const HandRef& h : hands_of(k.hand)) state.manikins.at(h.manikin).hand(h.hand) = HandState{};
        } else if constexpr (std::is_same_v<T, SupportOp>) {
          ManikinState& m = state.manikins.at(k.limb.index);
          if (k.limb.kind == EntityKind::hand) {
            HandState& hs = m.hand(static_cast<Hand>(k.limb.sub));
            hs.support = k.surface;
            hs.support_at = k.at;
          } else {
            const Foot f = static_cast<Foot>(k.limb.sub);
            auto it = std::find_if(m.foot_supports.begin(), m.foot_supports.end(),
                                   [&](const auto& p) { return p.first == f; });
            if (it != m.foot_supports.end())
              it->second = k.surface;
            else
              m.foot_supports.push_back({f, k.surface});
          }
        } else if constexpr (std::is_same_v<T, SnapOp>) {
          auto it = std::find_if(state.snapped.begin(), state.snapped.end(),
                                 [&](const SnappedClip& s) { return s.clip == k.clip; });
          if (it != state.snapped.end())
            it->fixture = k.fixture;
          else
            state.snapped.push_back({k.clip, k.fixture});
        } else if constexpr (std::is_same_v<T, LookAtOp>) {
          for (std::size_t i = 0; i < state.manikins.size(); ++i) {
            if (k.manikin && *k.manikin != i) continue;
            state.manikins[i].look_at = k.point;
            state.manikins[i].look_at_entity = k.target;
          }
        } else if constexpr (std::is_same_v<T, FeedbackOp>) {
          state.feedback = k.on;
        } else if constexpr (std::is_same_v<T, FeetOp>) {
          for (auto& m : state.manikins) m.feet_sliding = k.sliding;
        } else if constexpr (std::is_same_v<T, ResetOp>) {
          state = initial_scene_state(scene);
        }
      },
      operation.kind);
}

}  // namespace marionette::runtime
