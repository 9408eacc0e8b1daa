// The grasp / release analysis: which hands have grasped (or supported on) something before a
// release, along the top level and the tasks, through the procs they call.
#include "lang/checker/internal/checker.hpp"

#include <functional>

#include "lang/limits.hpp"
#include "lang/units.hpp"

namespace marionette::lang::check {

namespace {
void record_grasp(CheckContext& ctx, const ast::Expr* hand);
}  // namespace

Limb resolve_limb(CheckContext& ctx, const ast::Expr* e) {
  Limb limb;
  if (e == nullptr) return limb;
  const ExprInfo* info = ctx.program.info(*e);
  if (info == nullptr || info->symbol == nullptr) return limb;
  const Symbol* s = info->symbol;
  if (s->kind != SymbolKind::hand && s->kind != SymbolKind::foot) return limb;
  limb.name = s->name;
  limb.manikin = s->owner;
  if (limb.manikin == nullptr) {
    if (ctx.visible_manikins.size() != 1) return limb;  // already reported: no or several manikins
    limb.manikin = ctx.visible_manikins[0];
  }
  limb.known = true;
  return limb;
}

std::string limb_key(const Symbol* manikin, std::string_view hand) {
  std::string key = manikin ? manikin->name : std::string();
  key += '.';
  key += hand;
  return key;
}

namespace {
void record_grasp(CheckContext& ctx, const ast::Expr* hand) {
  Limb limb = resolve_limb(ctx, hand);
  if (!limb.known) {
    ctx.grasps.unknown = true;
    return;
  }
  if (limb.name == "both_hands") {
    ctx.grasps.held.insert(limb_key(limb.manikin, "right_hand"));
    ctx.grasps.held.insert(limb_key(limb.manikin, "left_hand"));
  } else {
    ctx.grasps.held.insert(limb_key(limb.manikin, limb.name));
  }
}
}  // namespace

// The grasps a proc makes (transitively, through the procs it calls), applied to the task state.
void apply_proc_grasps(CheckContext& ctx, const Symbol* proc, std::set<const Symbol*>& visited) {
  if (!visited.insert(proc).second) return;
  const auto* decl = static_cast<const ast::Proc*>(proc->stmt);
  if (decl == nullptr) return;
  std::function<void(const ast::Block&)> walk = [&](const ast::Block& block) {
    for (const auto& st : block.statements) {
      if (const auto* g = st->as<ast::Grasp>()) {
        const ast::Expr* h = g->hand.get();
        // The proc body may not be checked yet: resolve the hand syntactically.
        const ast::Name* n = h ? h->as<ast::Name>() : nullptr;
        const ast::Member* m = h ? h->as<ast::Member>() : nullptr;
        bool param = false;
        if (n)
          for (const auto& p : decl->params) param = param || p.name.name == n->id.name;
        if (n && !param && (n->id.name == "right_hand" || n->id.name == "left_hand" || n->id.name == "both_hands")) {
          const Symbol* man = ctx.visible_manikins.size() == 1 ? ctx.visible_manikins[0] : nullptr;
          if (n->id.name == "both_hands") {
            ctx.grasps.held.insert(limb_key(man, "right_hand"));
            ctx.grasps.held.insert(limb_key(man, "left_hand"));
          } else {
            ctx.grasps.held.insert(limb_key(man, n->id.name));
          }
        } else if (m && m->object && m->object->as<ast::Name>()) {
          const Symbol* man = ctx.scope->find(m->object->as<ast::Name>()->id.name);
          if (man && man->type.kind == TypeKind::manikin) {
            if (m->member.name == "both_hands") {
              ctx.grasps.held.insert(limb_key(man, "right_hand"));
              ctx.grasps.held.insert(limb_key(man, "left_hand"));
            } else {
              ctx.grasps.held.insert(limb_key(man, m->member.name));
            }
          } else {
            ctx.grasps.unknown = true;
          }
        } else {
          ctx.grasps.unknown = true;
        }
      } else if (const auto* c = st->as<ast::CallStmt>()) {
        if (c->call) {
          const std::string_view name = c->call->callee_name();
          const Symbol* callee = ctx.scope->find(name);
          if (callee && callee->kind == SymbolKind::proc) apply_proc_grasps(ctx, callee, visited);
        }
      } else if (const auto* f = st->as<ast::For>()) {
        walk(f->body);
      } else if (const auto* i = st->as<ast::If>()) {
        for (const auto& b : i->branches) walk(b.body);
        if (i->else_block) walk(*i->else_block);
      }
    }
  };
  walk(decl->body);
}

// A release inside a proc is checked against every grasp of the program (the order of calls is
// not followed into procs).
void check_releases_in_procs(CheckContext& ctx) {
  if (ctx.grasps.releases_in_procs.empty()) return;
  std::set<std::string> all;
  bool unknown = false;
  for (const ast::Expr* h : ctx.grasps.all) {
    const ExprInfo* info = h ? ctx.program.info(*h) : nullptr;
    if (info == nullptr || info->symbol == nullptr || info->symbol->kind != SymbolKind::hand) {
      unknown = true;
      continue;
    }
    const Symbol* man = info->symbol->owner;
    if (man == nullptr && ctx.program.manikins.size() == 1) man = ctx.program.manikins[0];
    if (info->symbol->name == "both_hands") {
      all.insert(limb_key(man, "right_hand"));
      all.insert(limb_key(man, "left_hand"));
    } else {
      all.insert(limb_key(man, info->symbol->name));
    }
  }
  if (unknown) return;
  for (const auto& [proc, release] : ctx.grasps.releases_in_procs) {
    const ExprInfo* info = release->hand ? ctx.program.info(*release->hand) : nullptr;
    if (info == nullptr || info->symbol == nullptr || info->symbol->kind != SymbolKind::hand) continue;
    const Symbol* man = info->symbol->owner;
    if (man == nullptr && ctx.program.manikins.size() == 1) man = ctx.program.manikins[0];
    const std::string& h = info->symbol->name;
    const bool grasped = h == "both_hands"
                             ? (all.count(limb_key(man, "right_hand")) || all.count(limb_key(man, "left_hand")))
                             : all.count(limb_key(man, h)) > 0;
    if (!grasped)
      ctx.diags.error("release-without-grasp", release->hand->range,
                      "release of " + quote_name(h) + ", which is never used for a grasp or a support");
  }
}

void note_grasp(CheckContext& ctx, const ast::Expr* hand) {
  if (ctx.proc == nullptr) {
    record_grasp(ctx, hand);
  } else {
    ctx.grasps.in_procs[ctx.proc].push_back(hand);
  }
  ctx.grasps.all.push_back(hand);
}

void check_release_after_grasp(CheckContext& ctx, const ast::Release& r) {
  if (ctx.proc != nullptr) {
    ctx.grasps.releases_in_procs.push_back({ctx.proc, &r});
    return;
  }
  if (ctx.grasps.unknown) return;
  Limb limb = resolve_limb(ctx, r.hand.get());
  if (!limb.known) return;
  bool grasped = false;
  if (limb.name == "both_hands") {
    grasped = ctx.grasps.held.count(limb_key(limb.manikin, "right_hand")) ||
              ctx.grasps.held.count(limb_key(limb.manikin, "left_hand"));
  } else {
    grasped = ctx.grasps.held.count(limb_key(limb.manikin, limb.name)) > 0;
  }
  if (!grasped) {
    ctx.diags.error("release-without-grasp", r.hand->range,
                    "release of " + quote_name(limb.name) + ", which has not grasped or supported on anything before");
  }
}

}  // namespace marionette::lang::check
