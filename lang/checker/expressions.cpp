// Expressions: types, dimensions and constant values; what a context expects of a value.
#include "lang/checker/internal/checker.hpp"

#include <algorithm>
#include <cmath>

#include "lang/limits.hpp"
#include "lang/units.hpp"

namespace marionette::lang::check {

namespace {

ExprInfo constant_number(double v, Dimension d);
ExprInfo constant_vector(std::array<double, 3> v, Dimension d);
std::optional<UnitValue> unit_value(CheckContext& ctx, const ast::UnitExpr& unit);
void warn_unit_named_like_a_value(CheckContext& ctx, const ast::UnitExpr& unit, const std::string& literal);
ExprInfo compute(CheckContext& ctx, const ast::Expr& e);
ExprInfo compute_name(CheckContext& ctx, const ast::Name& n);
ExprInfo compute_vector(CheckContext& ctx, const ast::VectorLiteral& v);
ExprInfo compute_list(CheckContext& ctx, const ast::ListLiteral& l);
ExprInfo compute_member(CheckContext& ctx, const ast::Member& m);
ExprInfo compute_index(CheckContext& ctx, const ast::Index& ix);
ExprInfo compute_unary(CheckContext& ctx, const ast::Unary& u);
const char* verb(ast::BinaryOp op);
ExprInfo compute_binary(CheckContext& ctx, const ast::Binary& b);
ExprInfo compute_convert(CheckContext& ctx, const ast::Convert& c);

}  // namespace

ExprInfo expect_value(CheckContext& ctx, const ast::ExprPtr& e, const Expected& expected, const std::string& what) {
  if (!e) return {};
  if (expected.direction) return check_direction(ctx, e.get(), what);
  return expect_info(ctx, check_expr(ctx, *e), e.get(), expected, what);
}

std::string found_text(const ExprInfo& info) {
  std::string s = describe(info.type);
  if (info.symbol && info.symbol->kind != SymbolKind::let && info.symbol->kind != SymbolKind::parameter &&
      info.symbol->kind != SymbolKind::loop_variable && !info.type.is_quantity()) {
    std::string name = info.symbol->name;
    if (info.symbol->owner && info.symbol->type.kind != TypeKind::hand && info.symbol->type.kind != TypeKind::foot)
      name = info.symbol->owner->name + "." + name;
    s += " " + quote_name(name);
  }
  return s;
}

// Reports when `info` does not fit `expected`; returns info (type error() after a report).
ExprInfo expect_info(CheckContext& ctx, ExprInfo info, const ast::Expr* e, const Expected& expected,
                     const std::string& what) {
  if (e == nullptr || info.type.unknown()) return info;
  for (const auto& alt : expected.alternatives) {
    if (alt.kind != info.type.kind) continue;
    if (!alt.is_quantity() || alt.dimension == info.type.dimension) return info;
  }
  bool same_kind = false;
  for (const auto& alt : expected.alternatives)
    same_kind = same_kind || (alt.kind == info.type.kind && alt.is_quantity());
  ctx.diags.error(same_kind ? "dimension-mismatch" : "type-mismatch", e->range,
                  what + " expects " + expected.describe_expected() + ", found " + found_text(info));
  info.type = Type::error();
  info.constant.reset();
  return info;
}

ExprInfo check_direction(CheckContext& ctx, const ast::Expr* e, const std::string& what) {
  if (e == nullptr) return {};
  ExprInfo info = check_expr(ctx, *e);
  if (info.type.unknown()) return info;
  if (info.type.kind != TypeKind::vector || !info.type.dimension.dimensionless()) {
    const bool dims = info.type.kind == TypeKind::vector;
    ctx.diags.error(dims ? "dimension-mismatch" : "type-mismatch", e->range,
                    what + " expects " + Expected::dir().describe_expected() + ", found " + found_text(info));
    return ExprInfo{Type::error(), std::nullopt, info.symbol};
  }
  if (info.constant && info.constant->is_vector()) {
    const auto& v = info.constant->vector();
    if (v[0] == 0 && v[1] == 0 && v[2] == 0)
      ctx.diags.error("invalid-direction", e->range, what + ": a direction cannot be the zero vector");
  }
  return info;
}

ExprInfo check_facing(CheckContext& ctx, const ast::Expr* e) {
  ExprInfo info = check_expr(ctx, *e);
  if (info.type.unknown()) return info;
  if (e->as<ast::AxisLiteral>()) {
    if (e->as<ast::AxisLiteral>()->axis == 'z')
      ctx.diags.error("invalid-direction", e->range,
                      "a manikin faces a horizontal direction (+x, -x, +y, -y), not " +
                          std::string(e->as<ast::AxisLiteral>()->sign > 0 ? "+z" : "-z"));
    return info;
  }
  return expect_info(ctx, info, e, Expected::facing_dir(), "property 'facing'");
}

// `other` must have the type `t` (numbers: the same dimension).
void require_same(CheckContext& ctx, const Type& t, const ExprInfo& other, const ast::Expr* e,
                  const std::string& what) {
  if (e == nullptr || other.type.unknown() || t.unknown()) return;
  if (other.type.kind != t.kind) {
    ctx.diags.error("type-mismatch", e->range, what + " expects " + describe(t) + ", found " + describe(other.type));
  } else if (t.is_quantity() && !(other.type.dimension == t.dimension)) {
    ctx.diags.error("dimension-mismatch", e->range,
                    what + " expects " + describe(t) + ", found " + describe(other.type));
  }
}

ExprInfo record(CheckContext& ctx, const ast::Expr& e, ExprInfo info) {
  ctx.program.expressions[&e] = info;
  return info;
}

ExprInfo of(Type t) { return ExprInfo{std::move(t), std::nullopt, nullptr}; }

namespace {
ExprInfo constant_number(double v, Dimension d) {
  ExprInfo info = of(Type::number(d));
  info.constant = ConstValue{v, d};
  return info;
}

ExprInfo constant_vector(std::array<double, 3> v, Dimension d) {
  ExprInfo info = of(Type::vector(d));
  info.constant = ConstValue{ConstValue::Vector{v}, d};
  return info;
}
}  // namespace

ExprInfo check_expr(CheckContext& ctx, const ast::Expr& e) { return record(ctx, e, compute(ctx, e)); }

namespace {
std::optional<UnitValue> unit_value(CheckContext& ctx, const ast::UnitExpr& unit) {
  std::vector<UnitFactor> factors;
  for (const auto& f : unit.factors) factors.push_back({f.name, f.exponent, f.divides});
  std::size_t bad = 0;
  auto v = evaluate_unit(factors, &bad);
  if (!v) {
    const auto& f = unit.factors[std::min(bad, unit.factors.size() - 1)];
    std::string message = "unknown unit " + quote_name(f.name);
    const std::string s = closest_match(f.name, unit_names());
    if (!s.empty()) message += "; did you mean " + quote_name(s) + "?";
    ctx.diags.error("unknown-unit", f.range, message);
  } else if (std::any_of(unit.factors.begin(), unit.factors.end(),
                         [](const ast::UnitFactor& f) { return std::abs(f.exponent) > 20; })) {
    ctx.diags.error("invalid-exponent", unit.range, "unit exponents are limited to 20");
    return std::nullopt;
  }
  return v;
}

// A unit right after a number or a vector literal is a unit even where a name of the script is
// spelt the same (`let g = 9.81 m/s^2` then `2 g` is two grams): said as a warning, with the
// spelling that means the name. Only names that hold values (lets, parameters, loop variables);
// built-ins (`min`) are not names a script chose.
void warn_unit_named_like_a_value(CheckContext& ctx, const ast::UnitExpr& unit, const std::string& literal) {
  for (const auto& f : unit.factors) {
    const Symbol* s = ctx.scope != nullptr ? ctx.scope->find(f.name) : nullptr;
    if (s == nullptr || !ctx.sources.valid(s->range.file)) continue;
    const char* what = s->kind == SymbolKind::let             ? "let"
                       : s->kind == SymbolKind::parameter     ? "parameter"
                       : s->kind == SymbolKind::loop_variable ? "loop variable"
                                                              : nullptr;
    if (what == nullptr) continue;
    auto& diag = ctx.diags.warning("unit-named-like-a-value", f.range,
                                   quote_name(f.name) + " after " + literal + " is the unit " + quote_name(f.name) +
                                       ", not the " + what + " " + quote_name(f.name) + " declared at " +
                                       where(ctx, s->range) + "; to multiply by it write " + literal + " * " + f.name);
    diag.notes.push_back({"the " + quote_name(f.name) + " declared here", s->range});
  }
}

ExprInfo compute(CheckContext& ctx, const ast::Expr& e) {
  switch (e.kind) {
    case ast::ExprKind::number: {
      const auto& n = static_cast<const ast::NumberLiteral&>(e);
      if (!n.unit) return constant_number(n.value, {});
      warn_unit_named_like_a_value(ctx, *n.unit, n.text);
      auto u = unit_value(ctx, *n.unit);
      if (!u) return of(Type::error());
      return constant_number(n.value * u->factor, u->dimension);
    }
    case ast::ExprKind::string: {
      ExprInfo info = of(Type::string());
      info.constant = ConstValue{static_cast<const ast::StringLiteral&>(e).value, {}};
      return info;
    }
    case ast::ExprKind::boolean: {
      ExprInfo info = of(Type::boolean());
      info.constant = ConstValue{static_cast<const ast::BoolLiteral&>(e).value, {}};
      return info;
    }
    case ast::ExprKind::name: return compute_name(ctx, static_cast<const ast::Name&>(e));
    case ast::ExprKind::axis: {
      const auto& a = static_cast<const ast::AxisLiteral&>(e);
      std::array<double, 3> v{0, 0, 0};
      v[static_cast<std::size_t>(std::clamp(a.axis - 'x', 0, 2))] = a.sign;
      return constant_vector(v, {});
    }
    case ast::ExprKind::vector: return compute_vector(ctx, static_cast<const ast::VectorLiteral&>(e));
    case ast::ExprKind::list: return compute_list(ctx, static_cast<const ast::ListLiteral&>(e));
    case ast::ExprKind::group: {
      const auto& g = static_cast<const ast::Group&>(e);
      return g.inner ? check_expr(ctx, *g.inner) : of(Type::error());
    }
    case ast::ExprKind::call: return check_call(ctx, static_cast<const ast::Call&>(e), false);
    case ast::ExprKind::member: return compute_member(ctx, static_cast<const ast::Member&>(e));
    case ast::ExprKind::index: return compute_index(ctx, static_cast<const ast::Index&>(e));
    case ast::ExprKind::unary: return compute_unary(ctx, static_cast<const ast::Unary&>(e));
    case ast::ExprKind::binary: return compute_binary(ctx, static_cast<const ast::Binary&>(e));
    case ast::ExprKind::convert: return compute_convert(ctx, static_cast<const ast::Convert&>(e));
  }
  return of(Type::error());
}

ExprInfo compute_name(CheckContext& ctx, const ast::Name& n) {
  const Symbol* s = lookup(ctx, n.id.name, n.id.range, true);
  if (s == nullptr) return of(Type::error());
  if (s == ctx.current_decl && s->owner == nullptr) {
    ctx.diags.error("circular-definition", n.range, quote_name(s->name) + " is used in its own declaration");
    return of(Type::error());
  }
  if (s->type.kind == TypeKind::scene) {
    ctx.diags.error("type-mismatch", n.range,
                    quote_name(s->name) + " names the scene declaration (its scene-wide defaults), not a value");
    return of(Type::error());
  }
  ExprInfo info = of(s->type);
  info.symbol = s;
  if (s->kind == SymbolKind::let && s->constant) info.constant = s->constant;
  if ((s->kind == SymbolKind::hand || s->kind == SymbolKind::foot) && s->owner == nullptr) {
    if (ctx.visible_manikins.empty()) {
      ctx.diags.error("no-manikin", n.range, quote_name(s->name) + " needs a manikin, and none is declared");
    } else if (ctx.visible_manikins.size() > 1) {
      std::string options;
      for (std::size_t i = 0; i < ctx.visible_manikins.size(); ++i) {
        if (i > 0) options += i + 1 == ctx.visible_manikins.size() ? " or " : ", ";
        options += ctx.visible_manikins[i]->name + "." + s->name;
      }
      ctx.diags.error("ambiguous-hand", n.range,
                      quote_name(s->name) + " is ambiguous with " + std::to_string(ctx.visible_manikins.size()) +
                          " manikins; write " + options);
    }
  }
  return info;
}

ExprInfo compute_vector(CheckContext& ctx, const ast::VectorLiteral& v) {
  std::array<ExprInfo, 3> c;
  for (std::size_t i = 0; i < 3; ++i) c[i] = v.components[i] ? check_expr(ctx, *v.components[i]) : of(Type::error());
  Dimension unit_dim{};
  double factor = 1.0;
  if (v.unit) {
    warn_unit_named_like_a_value(ctx, *v.unit, "(x, y, z)");
    auto u = unit_value(ctx, *v.unit);
    if (!u) return of(Type::error());
    unit_dim = u->dimension;
    factor = u->factor;
  }
  std::optional<Dimension> dim;
  bool unknown = false;
  for (std::size_t i = 0; i < 3; ++i) {
    if (c[i].type.unknown()) {
      unknown = true;
      continue;
    }
    if (c[i].type.kind != TypeKind::number) {
      ctx.diags.error("type-mismatch", v.components[i]->range,
                      "a vector component must be a number, found " + describe(c[i].type));
      return of(Type::error());
    }
    if (!dim) {
      dim = c[i].type.dimension;
    } else if (!(*dim == c[i].type.dimension)) {
      ctx.diags.error("dimension-mismatch", v.components[i]->range,
                      "the components of a vector must share one dimension: " + dimension_name(*dim) + " and " +
                          dimension_name(c[i].type.dimension));
      return of(Type::error());
    }
  }
  const Dimension d = (dim ? *dim : Dimension{}) * unit_dim;
  if (unknown && !dim) return of(Type::vector(unit_dim));
  if (!unknown && c[0].constant && c[1].constant && c[2].constant && c[0].constant->is_number() &&
      c[1].constant->is_number() && c[2].constant->is_number()) {
    return constant_vector(
        {c[0].constant->number() * factor, c[1].constant->number() * factor, c[2].constant->number() * factor}, d);
  }
  return of(Type::vector(d));
}

ExprInfo compute_list(CheckContext& ctx, const ast::ListLiteral& l) {
  std::optional<Type> element;
  for (const auto& el : l.elements) {
    ExprInfo info = check_expr(ctx, *el);
    if (info.type.unknown()) continue;
    if (info.type.kind == TypeKind::none) {
      ctx.diags.error("no-value", el->range, "a proc call has no value");
      continue;
    }
    if (!element) {
      element = info.type;
    } else if (!(*element == info.type)) {
      const bool dims = element->kind == info.type.kind;
      ctx.diags.error(
          dims ? "dimension-mismatch" : "type-mismatch", el->range,
          "the elements of a list must have one type: " + describe(*element) + " and " + describe(info.type));
      return of(Type::list(Type::error()));
    }
  }
  return of(Type::list(element ? *element : Type::any()));
}

// `s.name` where `s` is a cable or a manikin: its clip, segment, hand or foot (null: none).
std::optional<ExprInfo> declared_member(const Symbol& s, const std::string& name) {
  auto it = s.members.find(name);
  if (it == s.members.end()) return std::nullopt;
  ExprInfo info = of(it->second->type);
  info.symbol = it->second;
  return info;
}

// Reports an unknown clip of cable `s` (or one of another cable).
ExprInfo unknown_cable_member(CheckContext& ctx, const ast::Member& m, const Symbol* s) {
  const std::string& name = m.member.name;
  // A clip of another cable?
  for (const Scope* sc = ctx.scope; sc != nullptr; sc = sc->parent) {
    for (const auto& [cname, other] : sc->symbols) {
      if (other == s || other->type.kind != TypeKind::cable) continue;
      if (auto it = other->members.find(name); it != other->members.end()) {
        auto& diag = ctx.diags.error("wrong-cable", m.member.range,
                                     std::string(it->second->type.kind == TypeKind::clip ? "clip " : "segment ") +
                                         quote_name(name) + " belongs to cable " + quote_name(other->name) +
                                         ", not to " + quote_name(s->name));
        diag.notes.push_back({"write " + other->name + "." + name, {}});
        return of(Type::error());
      }
    }
  }
  std::vector<std::string> clip_names;
  bool segments = false;
  for (const auto& [n, sym] : s->members) {
    clip_names.push_back(n);
    segments = segments || sym->type.kind != TypeKind::clip;
  }
  std::string message = "unknown clip " + quote_name(name) + " in cable " + quote_name(s->name);
  const std::string suggestion = closest_match(name, clip_names);
  if (!suggestion.empty())
    message += "; did you mean " + quote_name(suggestion) + "?";
  else if (clip_names.empty())
    message += " (it has no clips)";
  else
    message += std::string(segments ? "; its clips and segments: " : "; its clips: ") + join_names(clip_names);
  ctx.diags.error("unknown-clip", m.member.range, message);
  return of(Type::error());
}

// Reports an unknown hand or foot of manikin `s`.
ExprInfo unknown_manikin_member(CheckContext& ctx, const ast::Member& m, const Symbol* s) {
  const std::string& name = m.member.name;
  std::vector<std::string> limbs;
  for (const auto& [n, sym] : s->members) limbs.push_back(n);
  std::string message = "manikin " + quote_name(s->name) + " has no hand or foot " + quote_name(name);
  const std::string suggestion = closest_match(name, limbs);
  if (!suggestion.empty())
    message += "; did you mean " + quote_name(suggestion) + "?";
  else
    message += "; valid members: " + join_names(limbs);
  ctx.diags.error("unknown-member", m.member.range, message);
  return of(Type::error());
}

ExprInfo compute_member(CheckContext& ctx, const ast::Member& m) {
  ExprInfo obj = m.object ? check_expr(ctx, *m.object) : of(Type::error());
  const std::string& name = m.member.name;
  if (obj.type.unknown()) return of(obj.type);
  const Symbol* s = obj.symbol;
  switch (obj.type.kind) {
    case TypeKind::cable:
    case TypeKind::manikin: {
      if (s == nullptr) return of(Type::error());
      if (auto member = declared_member(*s, name)) return *member;
      return obj.type.kind == TypeKind::cable ? unknown_cable_member(ctx, m, s) : unknown_manikin_member(ctx, m, s);
    }
    case TypeKind::vector: {
      if (name == "x" || name == "y" || name == "z") {
        ExprInfo info = of(Type::number(obj.type.dimension));
        if (obj.constant && obj.constant->is_vector())
          info.constant =
              ConstValue{obj.constant->vector()[static_cast<std::size_t>(name[0] - 'x')], obj.type.dimension};
        return info;
      }
      break;
    }
    case TypeKind::frame:
      if (name == "at") return of(Type::vector(Dimension::of_length()));
      if (name == "dir" || name == "up") return of(Type::vector(Dimension::none()));
      break;
    case TypeKind::manikin_model:
      if (name == "stature") return of(Type::number(Dimension::of_length()));
      if (name == "mass") return of(Type::number(Dimension::of_mass()));
      if (name == "sex") return of(Type::string());
      break;
    case TypeKind::clip:
      if (name == "at") return of(Type::number(Dimension::of_length()));
      break;
    default: break;
  }
  // The valid members (at most three: the list says more than a did-you-mean).
  std::string message = describe(obj.type) + " has no member " + quote_name(name);
  const std::vector<std::string>& members = fixed_members(obj.type.kind);
  if (members.empty())
    message += " (values of this type have no members)";
  else
    message += "; valid members: " + join_names(members);
  ctx.diags.error("unknown-member", m.member.range, message);
  return of(Type::error());
}

ExprInfo compute_index(CheckContext& ctx, const ast::Index& ix) {
  ExprInfo obj = ix.object ? check_expr(ctx, *ix.object) : of(Type::error());
  ExprInfo idx = ix.index ? check_expr(ctx, *ix.index) : of(Type::error());
  if (!idx.type.unknown() && !(idx.type.kind == TypeKind::number && idx.type.dimension.dimensionless()))
    ctx.diags.error(idx.type.kind == TypeKind::number ? "dimension-mismatch" : "type-mismatch", ix.index->range,
                    "a list index must be a dimensionless number, found " + describe(idx.type));
  else if (idx.constant && idx.constant->is_number() &&
           (idx.constant->number() < 0 || idx.constant->number() != std::floor(idx.constant->number())))
    ctx.diags.error("out-of-range", ix.index->range,
                    "a list index must be a non-negative integer; found " + format_constant(*idx.constant));
  if (obj.type.unknown()) return of(obj.type);
  if (obj.type.kind != TypeKind::list) {
    ctx.diags.error("type-mismatch", ix.object->range, "only a list can be indexed, found " + describe(obj.type));
    return of(Type::error());
  }
  if (const auto* list = ix.object->as<ast::ListLiteral>();
      list && idx.constant && idx.constant->is_number() &&
      idx.constant->number() >= static_cast<double>(list->elements.size()))
    ctx.diags.error("out-of-range", ix.index->range,
                    "index " + format_constant(*idx.constant) + " is past the end of a list of " +
                        std::to_string(list->elements.size()));
  return of(obj.type.element ? *obj.type.element : Type::any());
}

ExprInfo compute_unary(CheckContext& ctx, const ast::Unary& u) {
  ExprInfo v = u.operand ? check_expr(ctx, *u.operand) : of(Type::error());
  if (v.type.unknown()) return of(v.type);
  if (u.op == ast::UnaryOp::logical_not) {
    if (v.type.kind != TypeKind::boolean) {
      ctx.diags.error("type-mismatch", u.operand->range, "'not' expects a bool, found " + describe(v.type));
      return of(Type::error());
    }
    ExprInfo out = of(Type::boolean());
    if (v.constant && v.constant->is_bool()) out.constant = ConstValue{!std::get<bool>(v.constant->value), {}};
    return out;
  }
  if (!v.type.is_quantity()) {
    ctx.diags.error("type-mismatch", u.operand->range,
                    std::string("unary '") + ast::unary_op_text(u.op) + "' expects a number or a vector, found " +
                        describe(v.type));
    return of(Type::error());
  }
  ExprInfo out = of(v.type);
  if (v.constant && u.op == ast::UnaryOp::negate) {
    if (v.constant->is_number()) out.constant = ConstValue{-v.constant->number(), v.type.dimension};
    if (v.constant->is_vector()) {
      auto c = v.constant->vector();
      out.constant = ConstValue{ConstValue::Vector{{-c[0], -c[1], -c[2]}}, v.type.dimension};
    }
  } else if (v.constant) {
    out.constant = v.constant;
  }
  return out;
}

const char* verb(ast::BinaryOp op) {
  switch (op) {
    case ast::BinaryOp::add: return "add";
    case ast::BinaryOp::subtract: return "subtract";
    default: return "compare";
  }
}

// 'or' / 'and': bools.
ExprInfo binary_logical(CheckContext& ctx, const ast::Binary& b, const ExprInfo& l, const ExprInfo& r) {
  using Op = ast::BinaryOp;
  const Op op = b.op;
  for (auto* side : {&l, &r}) {
    const ast::Expr* ex = side == &l ? b.lhs.get() : b.rhs.get();
    if (!side->type.unknown() && side->type.kind != TypeKind::boolean)
      ctx.diags.error("type-mismatch", ex->range,
                      std::string("'") + ast::binary_op_text(op) + "' expects a bool, found " + describe(side->type));
  }
  ExprInfo out = of(Type::boolean());
  if (l.constant && r.constant && l.constant->is_bool() && r.constant->is_bool()) {
    const bool a = std::get<bool>(l.constant->value), c = std::get<bool>(r.constant->value);
    out.constant = ConstValue{op == Op::logical_or ? (a || c) : (a && c), {}};
  }
  return out;
}

// Comparisons: numbers of one dimension; equality of other values of one type.
ExprInfo binary_comparison(CheckContext& ctx, const ast::Binary& b, const ExprInfo& l, const ExprInfo& r) {
  using Op = ast::BinaryOp;
  const Op op = b.op;
  const bool ordering = op != Op::equal && op != Op::not_equal;
  if (l.type.kind == TypeKind::number && r.type.kind == TypeKind::number) {
    if (!(l.type.dimension == r.type.dimension)) {
      ctx.diags.error("dimension-mismatch", b.op_range,
                      "cannot compare " + dimension_name(l.type.dimension) + " and " +
                          dimension_name(r.type.dimension) + angle_only_hint(l.type.dimension, r.type.dimension));
      return of(Type::boolean());
    }
    ExprInfo out = of(Type::boolean());
    if (l.constant && r.constant && l.constant->is_number() && r.constant->is_number()) {
      const double x = l.constant->number(), y = r.constant->number();
      bool v = false;
      switch (op) {
        case Op::equal: v = x == y; break;
        case Op::not_equal: v = x != y; break;
        case Op::less: v = x < y; break;
        case Op::less_equal: v = x <= y; break;
        case Op::greater: v = x > y; break;
        case Op::greater_equal: v = x >= y; break;
        default: break;
      }
      out.constant = ConstValue{v, {}};
    }
    return out;
  }
  if (!ordering && l.type == r.type && !l.type.is_quantity()) return of(Type::boolean());
  if (!ordering && l.type.kind == TypeKind::vector && r.type.kind == TypeKind::vector) {
    if (!(l.type.dimension == r.type.dimension))
      ctx.diags.error("dimension-mismatch", b.op_range,
                      "cannot compare " + describe(l.type) + " and " + describe(r.type));
    return of(Type::boolean());
  }
  ctx.diags.error("type-mismatch", b.op_range,
                  std::string("cannot compare ") + describe(l.type) + " and " + describe(r.type) +
                      (ordering && l.type.kind == TypeKind::vector ? " (compare norm(v) instead)" : ""));
  return of(Type::boolean());
}

// '+' / '-': numbers or vectors of one dimension.
ExprInfo binary_add_subtract(CheckContext& ctx, const ast::Binary& b, const ExprInfo& l, const ExprInfo& r) {
  using Op = ast::BinaryOp;
  const Op op = b.op;
  const bool lv = l.type.kind == TypeKind::vector, rv = r.type.kind == TypeKind::vector;
  if (lv != rv) {
    ctx.diags.error("type-mismatch", b.op_range,
                    std::string("cannot ") + verb(op) + " " + describe(l.type) + " and " + describe(r.type));
    return of(Type::error());
  }
  if (!(l.type.dimension == r.type.dimension)) {
    ctx.diags.error("dimension-mismatch", b.op_range,
                    std::string("cannot ") + verb(op) + " " + dimension_name(l.type.dimension) + " and " +
                        dimension_name(r.type.dimension) + angle_only_hint(l.type.dimension, r.type.dimension));
    return of(Type::error());
  }
  ExprInfo out = of(l.type);
  const double sign = op == Op::add ? 1.0 : -1.0;
  if (l.constant && r.constant) {
    if (l.constant->is_number() && r.constant->is_number())
      out.constant = ConstValue{l.constant->number() + sign * r.constant->number(), l.type.dimension};
    if (l.constant->is_vector() && r.constant->is_vector()) {
      auto a = l.constant->vector(), c = r.constant->vector();
      out.constant = ConstValue{ConstValue::Vector{{a[0] + sign * c[0], a[1] + sign * c[1], a[2] + sign * c[2]}},
                                l.type.dimension};
    }
  }
  return out;
}

// '*' / '/': dimensions multiply / divide; a vector only scaled.
ExprInfo binary_multiply_divide(CheckContext& ctx, const ast::Binary& b, const ExprInfo& l, const ExprInfo& r) {
  using Op = ast::BinaryOp;
  const Op op = b.op;
  const bool lv = l.type.kind == TypeKind::vector, rv = r.type.kind == TypeKind::vector;
  const bool mul = op == Op::multiply;
  if (lv && rv) {
    ctx.diags.error(
        "type-mismatch", b.op_range,
        std::string("cannot ") + (mul ? "multiply" : "divide") + " two vectors; use dot(a, b) or cross(a, b)");
    return of(Type::error());
  }
  if (!mul && rv) {
    ctx.diags.error("type-mismatch", b.op_range, "cannot divide by a vector");
    return of(Type::error());
  }
  const Dimension d = mul ? l.type.dimension * r.type.dimension : l.type.dimension / r.type.dimension;
  ExprInfo out = of(lv || rv ? Type::vector(d) : Type::number(d));
  if (!mul && r.constant && r.constant->is_number() && r.constant->number() == 0.0) {
    ctx.diags.error("division-by-zero", b.rhs->range, "division by zero");
    return out;
  }
  if (l.constant && r.constant) {
    auto scale = [&](const std::array<double, 3>& v, double s) {
      return ConstValue{
          ConstValue::Vector{{mul ? v[0] * s : v[0] / s, mul ? v[1] * s : v[1] / s, mul ? v[2] * s : v[2] / s}}, d};
    };
    if (l.constant->is_number() && r.constant->is_number())
      out.constant = ConstValue{
          mul ? l.constant->number() * r.constant->number() : l.constant->number() / r.constant->number(), d};
    else if (l.constant->is_vector() && r.constant->is_number())
      out.constant = scale(l.constant->vector(), r.constant->number());
    else if (l.constant->is_number() && r.constant->is_vector() && mul)
      out.constant = scale(r.constant->vector(), l.constant->number());
  }
  return out;
}

// '^': a dimensionless base, or a constant integer exponent of a quantity.
ExprInfo binary_power(CheckContext& ctx, const ast::Binary& b, const ExprInfo& l, const ExprInfo& r) {
  const bool lv = l.type.kind == TypeKind::vector, rv = r.type.kind == TypeKind::vector;
  if (lv || rv) {
    ctx.diags.error("type-mismatch", b.op_range, "'^' expects numbers, found " + describe(lv ? l.type : r.type));
    return of(Type::error());
  }
  if (!r.type.dimension.dimensionless()) {
    ctx.diags.error("dimension-mismatch", b.rhs->range,
                    "an exponent must be dimensionless, found " + dimension_name(r.type.dimension));
    return of(Type::error());
  }
  if (l.type.dimension.dimensionless()) {
    ExprInfo out = of(Type::number());
    if (l.constant && r.constant && l.constant->is_number() && r.constant->is_number())
      out.constant = ConstValue{std::pow(l.constant->number(), r.constant->number()), {}};
    return out;
  }
  if (!r.constant || !r.constant->is_number() || r.constant->number() != std::floor(r.constant->number())) {
    ctx.diags.error("invalid-exponent", b.rhs->range,
                    "the exponent of " + dimension_name(l.type.dimension) + " must be a constant integer");
    return of(Type::error());
  }
  const double n = r.constant->number();
  if (std::abs(n) > kMaxDimensionExponent) {
    ctx.diags.error(
        "invalid-exponent", b.rhs->range,
        "an exponent of a quantity with a dimension is limited to " + std::to_string(kMaxDimensionExponent));
    return of(Type::error());
  }
  const Dimension d = pow(l.type.dimension, static_cast<int>(n));
  ExprInfo out = of(Type::number(d));
  if (l.constant && l.constant->is_number()) out.constant = ConstValue{std::pow(l.constant->number(), n), d};
  return out;
}

ExprInfo compute_binary(CheckContext& ctx, const ast::Binary& b) {
  ExprInfo l = b.lhs ? check_expr(ctx, *b.lhs) : of(Type::error());
  ExprInfo r = b.rhs ? check_expr(ctx, *b.rhs) : of(Type::error());
  using Op = ast::BinaryOp;
  const Op op = b.op;
  if (op == Op::logical_or || op == Op::logical_and) return binary_logical(ctx, b, l, r);
  if (l.type.unknown() || r.type.unknown()) {
    if (ast::is_comparison(op)) return of(Type::boolean());
    if (op == Op::add || op == Op::subtract) return of(l.type.unknown() ? r.type : l.type);
    return of(Type::any());
  }
  if (ast::is_comparison(op)) return binary_comparison(ctx, b, l, r);
  if (!l.type.is_quantity() || !r.type.is_quantity()) {
    const ast::Expr* bad = !l.type.is_quantity() ? b.lhs.get() : b.rhs.get();
    const ExprInfo& bi = !l.type.is_quantity() ? l : r;
    ctx.diags.error(
        "type-mismatch", bad->range,
        std::string("'") + ast::binary_op_text(op) + "' expects numbers or vectors, found " + found_text(bi));
    return of(Type::error());
  }
  switch (op) {
    case Op::add:
    case Op::subtract: return binary_add_subtract(ctx, b, l, r);
    case Op::multiply:
    case Op::divide: return binary_multiply_divide(ctx, b, l, r);
    case Op::power: return binary_power(ctx, b, l, r);
    default: break;
  }
  return of(Type::error());
}

ExprInfo compute_convert(CheckContext& ctx, const ast::Convert& c) {
  ExprInfo v = c.value ? check_expr(ctx, *c.value) : of(Type::error());
  auto u = unit_value(ctx, c.unit);
  if (!u) return of(Type::error());
  if (v.type.unknown()) return of(v.type.kind == TypeKind::vector ? Type::vector() : Type::number());
  if (!v.type.is_quantity()) {
    ctx.diags.error("type-mismatch", c.value->range, "'in' converts a number or a vector, found " + describe(v.type));
    return of(Type::error());
  }
  if (!(v.type.dimension == u->dimension)) {
    ctx.diags.error("dimension-mismatch", c.unit.range,
                    "cannot convert " + dimension_name(v.type.dimension) + " to " + ast::unit_text(c.unit) +
                        ", a unit of " + dimension_name(u->dimension));
    return of(Type::error());
  }
  ExprInfo out = of(v.type.kind == TypeKind::vector ? Type::vector() : Type::number());
  if (v.constant && v.constant->is_number()) out.constant = ConstValue{v.constant->number() / u->factor, {}};
  if (v.constant && v.constant->is_vector()) {
    auto a = v.constant->vector();
    out.constant = ConstValue{ConstValue::Vector{{a[0] / u->factor, a[1] / u->factor, a[2] / u->factor}}, {}};
  }
  return out;
}
}  // namespace

}  // namespace marionette::lang::check
