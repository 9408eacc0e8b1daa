// What each hand does along the tasks, in the order they run: holding a clip, supporting on a
// surface, free. A grasp with a hand that supports or holds another clip, a support with a hand
// that holds a clip, and a second release are errors the run would stop at; they are reported
// before it, wherever the order is certain: straight-line instructions of the task bodies. After an
// `if`, a `for` or a proc call the state of every hand is unknown until it is set again (a grasp,
// a support, a release, a `reset`).
#include "lang/checker/internal/checker.hpp"

#include <map>

namespace marionette::lang::check {

namespace {

struct HandState {
  enum class Kind { free, released, holding, supporting, unknown };
  Kind kind = Kind::free;
  std::string what;  // the clip or surface ("" when not known statically)
  SourceRange where{};
};

class HandFlow {
 public:
  explicit HandFlow(CheckContext& ctx) : ctx_(ctx) {}

  void task(const ast::Task& task) {
    for (const auto& st : task.body.statements)
      if (st) statement(*st);
  }

 private:
  // The hands a limb expression names (both_hands: two), each as its limb_key, and the text a
  // message names it by; empty when not known statically.
  std::vector<std::pair<std::string, std::string>> hands(const ast::Expr* e) const {
    const Limb limb = resolve_limb(ctx_, e);
    if (!limb.known || limb.manikin == nullptr ||
        (limb.name != "right_hand" && limb.name != "left_hand" && limb.name != "both_hands"))
      return {};
    const bool qualified = ctx_.visible_manikins.size() > 1;
    std::vector<std::pair<std::string, std::string>> out;
    for (const char* h : {"right_hand", "left_hand"})
      if (limb.name == h || limb.name == "both_hands")
        out.emplace_back(limb_key(limb.manikin, h), qualified ? limb.manikin->name + "." + h : std::string(h));
    return out;
  }
  std::string name_of(const ast::Expr* e) const {
    const ExprInfo* info = e ? ctx_.program.info(*e) : nullptr;
    if (info == nullptr || info->symbol == nullptr) return "";
    const Symbol* s = info->symbol;
    return s->owner != nullptr && s->type.kind == TypeKind::clip ? s->owner->name + "." + s->name : s->name;
  }
  HandState& at(const std::string& key) { return state_[key]; }
  void forget_all() {
    for (auto& [key, s] : state_) s.kind = HandState::Kind::unknown;
    unknown_ = true;
  }
  HandState state_of(const std::string& key) const {
    auto it = state_.find(key);
    if (it != state_.end()) return it->second;
    HandState s;
    if (unknown_) s.kind = HandState::Kind::unknown;
    return s;
  }

  void statement(const ast::Stmt& st) {
    switch (st.kind) {
      case ast::StmtKind::grasp: grasp(static_cast<const ast::Grasp&>(st)); break;
      case ast::StmtKind::support: support(static_cast<const ast::Support&>(st)); break;
      case ast::StmtKind::release: release(static_cast<const ast::Release&>(st)); break;
      case ast::StmtKind::reset:
        state_.clear();
        unknown_ = false;
        break;
      case ast::StmtKind::if_:
      case ast::StmtKind::for_:
      case ast::StmtKind::call: forget_all(); break;
      default: break;
    }
  }

  void grasp(const ast::Grasp& g) {
    const std::string clip = name_of(g.clip.get());
    for (const auto& [key, text] : hands(g.hand.get())) {
      const HandState s = state_of(key);
      if (s.kind == HandState::Kind::supporting)
        ctx_.diags.error("hand-busy", g.hand->range,
                         text + " is supporting on " + s.what + " (" + where(ctx_, s.where) + "); release it first");
      else if (s.kind == HandState::Kind::holding && !s.what.empty() && !clip.empty() && s.what != clip)
        ctx_.diags.error("hand-busy", g.hand->range,
                         text + " already holds " + s.what + " (" + where(ctx_, s.where) + "); release it first");
      at(key) = {HandState::Kind::holding, clip, g.range};
    }
  }

  void support(const ast::Support& sp) {
    const std::string surface = name_of(sp.surface.get());
    for (const auto& [key, text] : hands(sp.hand.get())) {
      const HandState s = state_of(key);
      if (s.kind == HandState::Kind::holding)
        ctx_.diags.error("hand-busy", sp.hand->range,
                         text + " holds " + (s.what.empty() ? std::string("a clip") : s.what) + " (" +
                             where(ctx_, s.where) + "); release it before it can support");
      at(key) = {HandState::Kind::supporting, surface, sp.range};
    }
  }

  void release(const ast::Release& r) {
    const auto hs = hands(r.hand.get());
    bool all_released = !hs.empty();
    SourceRange released_at{};
    for (const auto& [key, text] : hs) {
      const HandState s = state_of(key);
      if (s.kind == HandState::Kind::released) released_at = s.where;
      all_released = all_released && s.kind == HandState::Kind::released;
    }
    // Only a hand released before (never used is the grasp analysis's error, release-without-grasp).
    if (all_released)
      ctx_.diags.error(
          "release-without-grasp", r.hand->range,
          "release of " + hs.front().second + (hs.size() > 1 ? " and " + hs.back().second : std::string()) +
              ", which holds nothing and supports on nothing here: released at " + where(ctx_, released_at));
    for (const auto& [key, text] : hs) at(key) = {HandState::Kind::released, "", r.range};
  }

  CheckContext& ctx_;
  std::map<std::string, HandState> state_;
  bool unknown_ = false;  // a statement after which every hand not set since is unknown
};

}  // namespace

void check_hand_flow(CheckContext& ctx) {
  HandFlow flow(ctx);
  for (const Symbol* t : ctx.program.tasks) {
    if (t == nullptr || t->stmt == nullptr || t->stmt->kind != ast::StmtKind::task) continue;
    // An unqualified hand means the manikin its own module sees (an imported task's module).
    if (t->module < ctx.module_scopes.size() && ctx.module_scopes[t->module] != nullptr)
      collect_visible_manikins(ctx, ctx.module_scopes[t->module]);
    flow.task(static_cast<const ast::Task&>(*t->stmt));
  }
}

}  // namespace marionette::lang::check
