// Statements and instructions: the types of their operands, blocks and their scopes.
#include "lang/checker/internal/checker.hpp"

#include "lang/limits.hpp"
#include "lang/units.hpp"

namespace marionette::lang::check {

namespace {

void check_block(CheckContext& ctx, const ast::Block& block);
void check_let(CheckContext& ctx, const ast::Let& let);
void check_assign(CheckContext& ctx, const ast::Assign& a);
void check_range_size(CheckContext& ctx, const ast::For& f, const ExprInfo& from, const ExprInfo& to,
                      const ExprInfo* step);
void check_for(CheckContext& ctx, const ast::For& f);
void check_if(CheckContext& ctx, const ast::If& i);
void check_expect(CheckContext& ctx, const ast::Expect& e);
ExprInfo expect_hand(CheckContext& ctx, const ast::ExprPtr& e, const char* what, bool allow_both);
void check_grasp(CheckContext& ctx, const ast::Grasp& g);
void check_release(CheckContext& ctx, const ast::Release& r);
void check_move(CheckContext& ctx, const ast::Move& m);
void check_support(CheckContext& ctx, const ast::Support& s);
void check_snap(CheckContext& ctx, const ast::Snap& s);

void check_block(CheckContext& ctx, const ast::Block& block) {
  Scope& inner = make_scope(ctx, ctx.scope);
  Scope* saved = ctx.scope;
  ctx.scope = &inner;
  for (const auto& st : block.statements) check_statement(ctx, *st);
  ctx.scope = saved;
}
}  // namespace

void check_statement(CheckContext& ctx, const ast::Stmt& st) {
  ast::visit(st, ast::overloaded{
                     [&](const ast::Import&) {},
                     [&](const ast::Declaration& d) { check_declaration_stmt(ctx, d); },
                     [&](const ast::Task& t) { check_task(ctx, t); },
                     [&](const ast::Proc& p) { check_proc(ctx, p); },
                     [&](const ast::Let& l) { check_let(ctx, l); },
                     [&](const ast::Assign& a) { check_assign(ctx, a); },
                     [&](const ast::For& f) { check_for(ctx, f); },
                     [&](const ast::If& i) { check_if(ctx, i); },
                     [&](const ast::Print& p) {
                       for (const auto& v : p.values) {
                         ExprInfo info = check_expr(ctx, *v);
                         if (info.type.kind == TypeKind::none)
                           ctx.diags.error("no-value", v->range, "this call has no value to print");
                       }
                     },
                     [&](const ast::Expect& e) { check_expect(ctx, e); },
                     [&](const ast::CallStmt& c) {
                       if (c.call) record(ctx, *c.call, check_call(ctx, *c.call, true));
                     },
                     [&](const ast::Grasp& g) { check_grasp(ctx, g); },
                     [&](const ast::Release& r) { check_release(ctx, r); },
                     [&](const ast::Move& m) { check_move(ctx, m); },
                     [&](const ast::Support& s) { check_support(ctx, s); },
                     [&](const ast::Snap& s) { check_snap(ctx, s); },
                     [&](const ast::Look& l) {
                       expect_value(ctx, l.target,
                                    Expected{{Type::vector(Dimension::of_length()), Type::of(TypeKind::clip),
                                              Type::of(TypeKind::fixture)},
                                             false,
                                             false,
                                             "a point (length vector), a clip or a fixture"},
                                    "look at");
                     },
                     [&](const ast::Wait& w) {
                       ExprInfo info = expect_value(ctx, w.duration, Expected::number(Dimension::of_time()), "wait");
                       check_range(ctx, info, w.duration.get(), Check::non_negative, "the duration of 'wait'");
                     },
                     [&](const ast::Feedback&) {},
                     [&](const ast::Feet&) {},
                     [&](const ast::Reset&) {},
                 });
}

void check_task(CheckContext& ctx, const ast::Task& task) {
  const bool saved_body = ctx.in_body;
  ctx.in_body = true;
  ctx.proc = nullptr;
  check_block(ctx, task.body);
  ctx.in_body = saved_body;
}

void check_proc(CheckContext& ctx, const ast::Proc& proc) {
  const Symbol* sym = ctx.program.symbol_of(&proc);
  const bool saved_body = ctx.in_body;
  Scope& params = make_scope(ctx, ctx.scope);
  Scope* saved = ctx.scope;
  ctx.scope = &params;
  std::uint32_t index = 0;
  for (const auto& param : proc.params) {
    Type type = Type::any();
    if (param.default_value) {
      ExprInfo info = check_expr(ctx, *param.default_value);
      if (info.type.kind == TypeKind::none) {
        ctx.diags.error("no-value", param.default_value->range, "a proc call has no value");
      } else {
        type = info.type;
      }
    }
    Symbol& ps = make_symbol(ctx, param.name.name, SymbolKind::parameter, type, param.name.range);
    ps.param = &param;
    ps.param_index = index++;
    ps.stmt = &proc;
    declare(ctx, params, ps);
  }
  ctx.in_body = true;
  ctx.proc = sym;
  check_block(ctx, proc.body);
  ctx.proc = nullptr;
  ctx.in_body = saved_body;
  ctx.scope = saved;
}

namespace {
void check_let(CheckContext& ctx, const ast::Let& let) {
  ExprInfo info = let.value ? check_expr(ctx, *let.value) : ExprInfo{};
  if (ctx.scope == ctx.top) ctx.pending_lets.erase(let.name.name);
  if (info.type.kind == TypeKind::none) {
    ctx.diags.error("no-value", let.value->range, "a proc call has no value");
    info.type = Type::error();
  }
  Symbol& s = make_symbol(ctx, let.name.name, SymbolKind::let, info.type, let.name.range);
  s.stmt = &let;
  s.assignable = true;
  // At the prompt any later line may assign it: never a constant there.
  if (!ctx.assigned.count(let.name.name) && !ctx.snippet) s.constant = info.constant;
  ctx.program.bindings[&let] = &s;
  declare(ctx, *ctx.scope, s, ctx.scope == ctx.top && !ctx.snippet);
}

void check_assign(CheckContext& ctx, const ast::Assign& a) {
  ExprInfo value = a.value ? check_expr(ctx, *a.value) : ExprInfo{};
  const Symbol* target = lookup(ctx, a.target.name, a.target.range, /*report=*/true);
  if (target == nullptr) return;
  // At the prompt the target may be a let of an earlier line, which no name lookup of the run
  // finds: the interpreter takes the checker's symbol.
  if (ctx.snippet) ctx.program.bindings[&a] = target;
  if (target->kind != SymbolKind::let) {
    std::string what = target->kind == SymbolKind::parameter       ? "the parameter "
                       : target->kind == SymbolKind::loop_variable ? "the loop variable "
                                                                   : "";
    if (what.empty()) what = describe(target->type) + " ";
    ctx.diags.error("not-assignable", a.target.range,
                    "cannot assign to " + what + quote_name(target->name) + "; only a 'let' binding can be assigned");
    return;
  }
  if (value.type.kind == TypeKind::none) {
    ctx.diags.error("no-value", a.value->range, "a proc call has no value");
    return;
  }
  if (value.type.unknown() || target->type.unknown()) return;
  if (!(value.type == target->type)) {
    const bool dims = value.type.kind == target->type.kind;
    ctx.diags.error(dims ? "dimension-mismatch" : "type-mismatch", a.value->range,
                    "cannot assign " + describe(value.type) + " to " + quote_name(target->name) + ", which holds " +
                        describe(target->type));
  }
}

// A constant range larger than the interpreter runs (lang/limits.hpp). A step of 1 when none is
// given (a range of dimensioned numbers without a step is an error of its own at run time).
void check_range_size(CheckContext& ctx, const ast::For& f, const ExprInfo& from, const ExprInfo& to,
                      const ExprInfo* step) {
  auto constant = [](const ExprInfo& info) { return info.constant && info.constant->is_number(); };
  if (!constant(from) || !constant(to) || (step != nullptr && !constant(*step))) return;
  const double s = step != nullptr ? step->constant->number() : 1.0;
  if (s == 0.0) return;
  const double n = range_element_count(from.constant->number(), to.constant->number(), s);
  const ast::Expr* last = step != nullptr ? f.step.get() : f.range_end.get();
  const SourceRange range{f.source->range.file, f.source->range.begin, last->range.end};
  if (n < 0) {
    ctx.diags.error("out-of-range", range, "the range has no finite number of elements");
  } else if (n > kMaxRangeElements) {
    ctx.diags.error(
        "out-of-range", range,
        "the range has " + format_number(n) + " elements; the limit is " + format_number(kMaxRangeElements));
  }
}

void check_for(CheckContext& ctx, const ast::For& f) {
  Type element = Type::any();
  if (f.is_range()) {
    ExprInfo from = f.source ? check_expr(ctx, *f.source) : ExprInfo{};
    ExprInfo to = f.range_end ? check_expr(ctx, *f.range_end) : ExprInfo{};
    Type t = Type::any();
    if (!from.type.unknown() && from.type.kind != TypeKind::number) {
      ctx.diags.error("type-mismatch", f.source->range,
                      "the start of a range must be a number, found " + found_text(from));
    } else if (!from.type.unknown()) {
      t = from.type;
    }
    if (t.kind == TypeKind::number) {
      require_same(ctx, t, to, f.range_end.get(), "the end of the range");
    } else if (!to.type.unknown() && to.type.kind != TypeKind::number) {
      ctx.diags.error("type-mismatch", f.range_end->range,
                      "the end of a range must be a number, found " + found_text(to));
    }
    if (f.step) {
      ExprInfo step = check_expr(ctx, *f.step);
      if (t.kind == TypeKind::number) require_same(ctx, t, step, f.step.get(), "the step of the range");
      if (step.constant && step.constant->is_number() && step.constant->number() == 0.0)
        ctx.diags.error("out-of-range", f.step->range, "the step of a range must not be zero");
      check_range_size(ctx, f, from, to, &step);
    } else {
      check_range_size(ctx, f, from, to, nullptr);
    }
    element = t;
  } else {
    ExprInfo src = check_expr(ctx, *f.source);
    if (src.type.kind == TypeKind::list) {
      element = src.type.element ? *src.type.element : Type::any();
    } else if (!src.type.unknown()) {
      ctx.diags.error("type-mismatch", f.source->range,
                      "'for' expects a list or a range (a .. b), found " + describe(src.type));
      element = Type::error();
    }
  }
  Scope& loop = make_scope(ctx, ctx.scope);
  Scope* saved = ctx.scope;
  ctx.scope = &loop;
  Symbol& v = make_symbol(ctx, f.variable.name, SymbolKind::loop_variable, element, f.variable.range);
  v.stmt = &f;
  ctx.program.bindings[&f] = &v;
  declare(ctx, loop, v);
  check_block(ctx, f.body);
  ctx.scope = saved;
}

void check_if(CheckContext& ctx, const ast::If& i) {
  for (const auto& b : i.branches) {
    expect_value(ctx, b.condition, Expected::boolean(), "the condition of 'if'");
    check_block(ctx, b.body);
  }
  if (i.else_block) check_block(ctx, *i.else_block);
}

void check_expect(CheckContext& ctx, const ast::Expect& e) {
  if (!e.is_approx()) {
    expect_value(ctx, e.value, Expected::boolean(), "'expect'");
    return;
  }
  ExprInfo a = check_expr(ctx, *e.value);
  ExprInfo b = e.expected ? check_expr(ctx, *e.expected) : ExprInfo{};
  ExprInfo tol = e.tolerance ? check_expr(ctx, *e.tolerance) : ExprInfo{};
  if (!a.type.unknown() && !a.type.is_quantity()) {
    ctx.diags.error("type-mismatch", e.value->range, "'~=' compares numbers or vectors, found " + describe(a.type));
    return;
  }
  if (!b.type.unknown() && !b.type.is_quantity()) {
    ctx.diags.error("type-mismatch", e.expected->range, "'~=' compares numbers or vectors, found " + describe(b.type));
    return;
  }
  if (!a.type.unknown() && !b.type.unknown() && !(a.type.dimension == b.type.dimension)) {
    ctx.diags.error("dimension-mismatch", e.approx_range,
                    "cannot compare " + dimension_name(a.type.dimension) + " and " + dimension_name(b.type.dimension) +
                        angle_only_hint(a.type.dimension, b.type.dimension));
    return;
  }
  if (e.tolerance && !tol.type.unknown()) {
    const Dimension want = !a.type.unknown() ? a.type.dimension : b.type.dimension;
    const bool known = !a.type.unknown() || !b.type.unknown();
    if (tol.type.kind != TypeKind::number) {
      ctx.diags.error("type-mismatch", e.tolerance->range,
                      "the tolerance of '~=' must be a number, found " + describe(tol.type));
    } else if (known && !tol.type.dimension.dimensionless() && !(tol.type.dimension == want)) {
      ctx.diags.error("dimension-mismatch", e.tolerance->range,
                      "the tolerance of '~=' must be a percentage or " + dimension_name(want) + ", found " +
                          dimension_name(tol.type.dimension));
    } else if (tol.constant && tol.constant->is_number() && tol.constant->number() < 0) {
      ctx.diags.error("out-of-range", e.tolerance->range, "the tolerance of '~=' must not be negative");
    }
  }
}

ExprInfo expect_hand(CheckContext& ctx, const ast::ExprPtr& e, const char* what, bool allow_both) {
  ExprInfo info = expect_value(ctx, e, Expected::kind(TypeKind::hand), what);
  if (e && info.symbol && info.symbol->kind == SymbolKind::hand && !allow_both && info.symbol->name == "both_hands")
    ctx.diags.error("type-mismatch", e->range, std::string(what) + " takes one hand, not 'both_hands'");
  return info;
}

void check_grasp(CheckContext& ctx, const ast::Grasp& g) {
  expect_value(ctx, g.clip, Expected::kind(TypeKind::clip), "grasp");
  expect_hand(ctx, g.hand, "grasp ... with", true);
  if (g.offset) expect_value(ctx, g.offset, Expected::point(), "the offset of 'grasp'");
  if (g.free_about) check_direction(ctx, g.free_about.get(), "'free about'");
  for (const ast::ExprPtr& v : g.via) expect_value(ctx, v, Expected::point(), "a via point of 'grasp'");
  note_grasp(ctx, g.hand.get());
}

void check_release(CheckContext& ctx, const ast::Release& r) {
  ExprInfo info = expect_hand(ctx, r.hand, "release", true);
  if (info.type.kind != TypeKind::hand) return;
  check_release_after_grasp(ctx, r);
}

void check_move(CheckContext& ctx, const ast::Move& m) {
  expect_value(ctx, m.clip, Expected::kind(TypeKind::clip), "move");
  if (m.mode == ast::MoveMode::along) {
    expect_value(ctx, m.target, Expected::kind(TypeKind::path), "move ... along");
  } else {
    expect_value(
        ctx, m.target,
        Expected{{Type::of(TypeKind::frame), Type::vector(Dimension::of_length()), Type::of(TypeKind::fixture)},
                 false,
                 false,
                 "a frame, a point (length vector) or a fixture"},
        "move ... to");
  }
  if (m.tolerance_from) {
    ExprInfo a = expect_value(ctx, m.tolerance_from, Expected::number(Dimension::of_length()), "the start tolerance");
    check_range(ctx, a, m.tolerance_from.get(), Check::positive, "a tolerance");
  }
  if (m.tolerance_to) {
    ExprInfo b = expect_value(ctx, m.tolerance_to, Expected::number(Dimension::of_length()), "the final tolerance");
    check_range(ctx, b, m.tolerance_to.get(), Check::positive, "a tolerance");
  }
  if (m.steps) {
    ExprInfo s = expect_value(ctx, m.steps, Expected::number(Dimension::none()), "'steps'");
    check_range(ctx, s, m.steps.get(), Check::step_count, "'steps'");
  }
  for (const ast::ExprPtr& v : m.via) expect_value(ctx, v, Expected::point(), "a via point of 'move ... to'");
}

void check_support(CheckContext& ctx, const ast::Support& s) {
  ExprInfo limb = expect_value(
      ctx, s.hand, Expected{{Type::of(TypeKind::hand), Type::of(TypeKind::foot)}, false, false, "a hand or a foot"},
      "support");
  if (s.hand && limb.symbol && limb.symbol->name == "both_hands")
    ctx.diags.error("type-mismatch", s.hand->range, "support takes one hand, not 'both_hands'");
  expect_value(
      ctx, s.surface,
      Expected{{Type::of(TypeKind::surface), Type::of(TypeKind::geometry)}, false, false, "a surface or a geometry"},
      "support ... on");
  if (s.at) expect_value(ctx, s.at, Expected::point(), "support ... at");
  // A supporting hand is released like a holding one (`release HAND` ends the support).
  if (limb.type.kind == TypeKind::hand) {
    note_grasp(ctx, s.hand.get());
  }
}

void check_snap(CheckContext& ctx, const ast::Snap& s) {
  expect_value(ctx, s.clip, Expected::kind(TypeKind::clip), "snap");
  expect_value(ctx, s.fixture, Expected::kind(TypeKind::fixture), "snap ... into");
  ExprInfo f = expect_value(ctx, s.force, Expected::number(Dimension::of_force()), "the snap force");
  check_range(ctx, f, s.force.get(), Check::non_negative, "the snap force");
  if (s.over) {
    ExprInfo o = expect_value(ctx, s.over, Expected::number(Dimension::of_length()), "snap ... over");
    check_range(ctx, o, s.over.get(), Check::positive, "the snap distance");
  }
}
}  // namespace

}  // namespace marionette::lang::check
