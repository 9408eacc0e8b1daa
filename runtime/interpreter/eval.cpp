// Interpreter::Eval: lookup of names, expressions (arithmetic with dimensions, vectors,
// comparisons, logic, `in`), calls (built-ins go to builtins.cpp), overrides of materials and
// manikin models.
#include <algorithm>
#include <cmath>

#include "lang/limits.hpp"
#include "runtime/interpreter/internal/eval.hpp"

namespace marionette::runtime {

using namespace interp;

const Value* Interpreter::Eval::find_local(const Symbol* s) const {
  if (st_.activations.empty()) return nullptr;
  const auto& locals = st_.activations.back().locals;
  for (auto it = locals.rbegin(); it != locals.rend(); ++it)
    if (it->symbol == s) return &it->value;
  return nullptr;
}

Value* Interpreter::Eval::find_local_mut(const Symbol* s) {
  if (st_.activations.empty()) return nullptr;
  auto& locals = st_.activations.back().locals;
  for (auto it = locals.rbegin(); it != locals.rend(); ++it)
    if (it->symbol == s) return &it->value;
  return nullptr;
}

Value Interpreter::Eval::lookup(const Symbol* s, SourceRange r) {
  if (s == nullptr) fail(r, "internal error: a name the checker did not resolve");
  switch (s->kind) {
    case SymbolKind::let:
    case SymbolKind::parameter:
    case SymbolKind::loop_variable: {
      if (const Value* v = find_local(s)) return *v;
      if (auto it = st_.globals.find(s); it != st_.globals.end()) return it->second;
      fail(r, qn(s->name) + " has no value yet (its 'let' has not run)");
    }
    case SymbolKind::declaration:
    case SymbolKind::floor: {
      ensure_declared(s, r);
      if (auto it = st_.globals.find(s); it != st_.globals.end()) return it->second;
      fail(r, "internal error: declaration " + qn(s->name) + " has no value");
    }
    case SymbolKind::hand:
    case SymbolKind::foot: {
      std::uint32_t manikin = 0;
      if (s->owner != nullptr) {
        Value m = lookup(s->owner, r);
        manikin = m.as<EntityRef>().index;
      } else {
        manikin = only_manikin(r, s->name);
      }
      if (s->kind == SymbolKind::hand) {
        const Hand h = s->name == "left_hand" ? Hand::left : s->name == "both_hands" ? Hand::both : Hand::right;
        return Value(EntityRef{EntityKind::hand, manikin, static_cast<std::uint32_t>(h)});
      }
      const Foot f = s->name == "left_foot" ? Foot::left : Foot::right;
      return Value(EntityRef{EntityKind::foot, manikin, static_cast<std::uint32_t>(f)});
    }
    case SymbolKind::builtin: fail(r, "the built-in " + qn(s->name) + " is a function; call it: " + s->name + "(...)");
    case SymbolKind::proc: fail(r, "proc " + qn(s->name) + " is not a value; call it as a statement");
    case SymbolKind::task: fail(r, "task " + qn(s->name) + " is not a value");
  }
  fail(r, "internal error: unknown symbol kind");
}

std::uint32_t Interpreter::Eval::only_manikin(SourceRange r, const std::string& limb) {
  ensure_all_manikins_declared(r);
  if (st_.scene.manikins.size() == 1) return 0;
  if (st_.scene.manikins.empty()) fail(r, qn(limb) + " needs a manikin, and none is declared");
  fail(r, qn(limb) + " is ambiguous with " + std::to_string(st_.scene.manikins.size()) + " manikins; write " +
              st_.scene.manikins[0].name + "." + limb);
}

void Interpreter::Eval::ensure_all_manikins_declared(SourceRange r) {
  for (const Symbol* m : p_.manikins) ensure_declared(m, r);
}

void Interpreter::Eval::ensure_declared(const Symbol* s, SourceRange r) {
  if (st_.globals.count(s)) return;
  if (s->owner != nullptr) {  // a clip or segment: its cable declares it
    ensure_declared(s->owner, r);
    return;
  }
  if (s->decl == nullptr) fail(r, "internal error: " + qn(s->name) + " has no declaration");
  if (std::find(st_.declaring.begin(), st_.declaring.end(), s) != st_.declaring.end())
    fail(r, "declaration " + qn(s->name) + " refers to itself");
  st_.declaring.push_back(s);
  try {
    declare(*s->decl, *s);
  } catch (...) {
    st_.declaring.pop_back();
    throw;
  }
  st_.declaring.pop_back();
}

Value Interpreter::Eval::eval(const ast::Expr& e) {
  switch (e.kind) {
    case ast::ExprKind::number: {
      const auto& n = static_cast<const ast::NumberLiteral&>(e);
      if (!n.unit) return Value::number(n.value);
      bool ok = false;
      const lang::UnitValue u = unit_of(*n.unit, ok);
      if (!ok) fail(n.unit->range, "unknown unit " + qn(ast::unit_text(*n.unit)));
      return Value::number(n.value * u.factor, u.dimension);
    }
    case ast::ExprKind::string: return Value(static_cast<const ast::StringLiteral&>(e).value);
    case ast::ExprKind::boolean: return Value(static_cast<const ast::BoolLiteral&>(e).value);
    case ast::ExprKind::name: {
      const lang::ExprInfo* i = info(e);
      return lookup(i ? i->symbol : nullptr, e.range);
    }
    case ast::ExprKind::axis: {
      const auto& a = static_cast<const ast::AxisLiteral&>(e);
      Vec3 v{};
      v[std::clamp(a.axis - 'x', 0, 2)] = a.sign;
      return Value::vector(v);
    }
    case ast::ExprKind::vector: return eval_vector(static_cast<const ast::VectorLiteral&>(e));
    case ast::ExprKind::list: {
      const auto& l = static_cast<const ast::ListLiteral&>(e);
      std::vector<Value> items;
      items.reserve(l.elements.size());
      for (const auto& el : l.elements) {
        Value v = eval(*el);
        if (!items.empty() && !same_kind(items.front(), v))
          fail(el->range,
               "the elements of a list must have one type: " + describe(items.front()) + " and " + describe(v));
        items.push_back(std::move(v));
      }
      return Value::list(std::move(items));
    }
    case ast::ExprKind::group: {
      const auto& g = static_cast<const ast::Group&>(e);
      return eval(*g.inner);
    }
    case ast::ExprKind::call: return eval_call(static_cast<const ast::Call&>(e));
    case ast::ExprKind::member: return eval_member(static_cast<const ast::Member&>(e));
    case ast::ExprKind::index: return eval_index(static_cast<const ast::Index&>(e));
    case ast::ExprKind::unary: return eval_unary(static_cast<const ast::Unary&>(e));
    case ast::ExprKind::binary: return eval_binary(static_cast<const ast::Binary&>(e));
    case ast::ExprKind::convert: return eval_convert(static_cast<const ast::Convert&>(e));
  }
  fail(e.range, "internal error: unknown expression");
}

bool Interpreter::Eval::same_kind(const Value& a, const Value& b) {
  if (a.data.index() != b.data.index()) return false;
  if (const auto* n = a.get_if<Number>()) return n->dimension == b.as<Number>().dimension;
  if (const auto* v = a.get_if<Vector>()) return v->dimension == b.as<Vector>().dimension;
  if (const auto* x = a.get_if<EntityRef>()) return x->kind == b.as<EntityRef>().kind;
  return true;
}

Number Interpreter::Eval::number(const Value& v, SourceRange r, const std::string& what) {
  if (const auto* n = v.get_if<Number>()) return *n;
  fail(r, what + " expects a number, found " + describe(v));
}

Number Interpreter::Eval::number_of(const Value& v, Dimension d, SourceRange r, const std::string& what) {
  const Number n = number(v, r, what);
  if (!(n.dimension == d))
    fail(r, what + " expects " + (d.dimensionless() ? std::string("a dimensionless number") : dim_name(d)) +
                ", found " + describe(v));
  return n;
}

Vector Interpreter::Eval::vector(const Value& v, SourceRange r, const std::string& what) {
  if (const auto* x = v.get_if<Vector>()) return *x;
  fail(r, what + " expects a vector, found " + describe(v));
}

Vector Interpreter::Eval::vector_of(const Value& v, Dimension d, SourceRange r, const std::string& what) {
  const Vector x = vector(v, r, what);
  if (!(x.dimension == d))
    fail(r, what + " expects " +
                (d.dimensionless() ? std::string("a dimensionless vector") : "a vector of " + dim_name(d)) +
                ", found " + describe(v));
  return x;
}

Vec3 Interpreter::Eval::eval_point(const ast::Expr& e, const std::string& what) {
  return vector_of(eval(e), Dimension::of_length(), e.range, what).value;
}

// A direction: an axis literal or a dimensionless vector, normalised.
Vec3 Interpreter::Eval::eval_direction(const ast::Expr& e, const std::string& what) {
  const Vector v = vector_of(eval(e), Dimension::none(), e.range, what);
  const double n = norm(v.value);
  if (!(n > 0)) fail(e.range, what + ": a direction cannot be the zero vector");
  if (!std::isfinite(n)) fail(e.range, what + ": the direction is not finite");
  return v.value / n;
}

std::string Interpreter::Eval::eval_string(const ast::Expr& e, const std::string& what) {
  Value v = eval(e);
  if (const auto* s = v.get_if<std::string>()) return *s;
  fail(e.range, what + " expects a string, found " + describe(v));
}

EntityRef Interpreter::Eval::entity(const Value& v, EntityKind kind, SourceRange r, const std::string& what) {
  if (v.is_entity(kind)) return v.as<EntityRef>();
  fail(r, what + " expects a " + std::string(entity_kind_name(kind)) + ", found " + describe(v));
}

ClipRef Interpreter::Eval::eval_clip(const ast::Expr& e, const std::string& what) {
  const EntityRef c = entity(eval(e), EntityKind::clip, e.range, what);
  return {c.index, c.sub};
}

HandRef Interpreter::Eval::eval_hand(const ast::Expr& e, const std::string& what, bool allow_both) {
  const EntityRef h = entity(eval(e), EntityKind::hand, e.range, what);
  const HandRef ref{h.index, static_cast<Hand>(h.sub)};
  if (!allow_both && ref.hand == Hand::both) fail(e.range, what + " takes one hand, not 'both_hands'");
  return ref;
}

Value Interpreter::Eval::checked(Value v, SourceRange r) {
  if (const auto* n = v.get_if<Number>(); n && !std::isfinite(n->value))
    fail(r, "the result is not a finite number (overflow)");
  if (const auto* x = v.get_if<Vector>(); x && !finite(x->value))
    fail(r, "the result is not a finite vector (overflow)");
  return v;
}

Value Interpreter::Eval::eval_vector(const ast::VectorLiteral& v) {
  double factor = 1.0;
  Dimension unit{};
  if (v.unit) {
    bool ok = false;
    const lang::UnitValue u = unit_of(*v.unit, ok);
    if (!ok) fail(v.unit->range, "unknown unit " + qn(ast::unit_text(*v.unit)));
    factor = u.factor;
    unit = u.dimension;
  }
  Vec3 out{};
  std::optional<Dimension> dim;
  for (int i = 0; i < 3; ++i) {
    const ast::Expr& c = *v.components[static_cast<std::size_t>(i)];
    const Number n = number(eval(c), c.range, "a vector component");
    if (dim && !(*dim == n.dimension))
      fail(c.range,
           "the components of a vector must share one dimension: " + dim_name(*dim) + " and " + dim_name(n.dimension));
    dim = n.dimension;
    out[i] = n.value * factor;
  }
  return checked(Value::vector(out, (dim ? *dim : Dimension{}) * unit), v.range);
}

Value Interpreter::Eval::eval_member(const ast::Member& m) {
  const std::string& name = m.member.name;
  Value obj = eval(*m.object);
  if (const auto* e = obj.get_if<EntityRef>()) {
    switch (e->kind) {
      case EntityKind::cable: {
        const CableSpec& c = st_.scene.cables.at(e->index);
        for (std::uint32_t j = 0; j < c.clips.size(); ++j)
          if (c.clips[j].name == name) return Value(EntityRef{EntityKind::clip, e->index, j});
        for (std::uint32_t j = 0; j < c.segments.size(); ++j)
          if (c.segments[j].name == name) return Value(EntityRef{EntityKind::segment, e->index, j});
        std::vector<std::string> names;
        for (const auto& cl : c.clips) names.push_back(cl.name);
        std::string msg = "unknown clip " + qn(name) + " in cable " + qn(c.name);
        const std::string s = lang::closest_match(name, names);
        if (!s.empty()) msg += "; did you mean " + qn(s) + "?";
        fail(m.member.range, msg);
      }
      case EntityKind::manikin: {
        if (name == "right_hand" || name == "left_hand" || name == "both_hands") {
          const Hand h = name == "left_hand" ? Hand::left : name == "both_hands" ? Hand::both : Hand::right;
          return Value(EntityRef{EntityKind::hand, e->index, static_cast<std::uint32_t>(h)});
        }
        if (name == "right_foot" || name == "left_foot")
          return Value(EntityRef{EntityKind::foot, e->index,
                                 static_cast<std::uint32_t>(name == "left_foot" ? Foot::left : Foot::right)});
        break;
      }
      case EntityKind::clip:
        if (name == "at") {
          // The clip's arc length now: a sliding clip's as solved in the last frame, else as declared.
          const ClipRef c{e->index, e->sub};
          if (const Frame* f = st_.last_frame())
            if (const ClipFrame* cf = f->clip(c); cf && cf->arc_length)
              return Value::number(*cf->arc_length, Dimension::of_length());
          return Value::number(st_.scene.clip(c).arc_length, Dimension::of_length());
        }
        break;
      default: break;
    }
  } else if (const auto* v = obj.get_if<Vector>()) {
    if (name == "x" || name == "y" || name == "z") return Value::number(v->value[name[0] - 'x'], v->dimension);
  } else if (const auto* p = obj.get_if<Pose>()) {
    if (name == "at") return Value::vector(p->position, Dimension::of_length());
    if (name == "dir") return Value::vector(p->dir());
    if (name == "up") return Value::vector(p->up());
  } else if (const auto* mm = obj.get_if<ManikinModel>()) {
    if (name == "stature") return Value::number(mm->stature, Dimension::of_length());
    if (name == "mass") return Value::number(mm->mass, Dimension::of_mass());
    if (name == "sex") return Value(mm->sex);
  }
  fail(m.member.range, describe(obj) + " has no member " + qn(name));
}

Value Interpreter::Eval::eval_index(const ast::Index& ix) {
  Value obj = eval(*ix.object);
  Value idx = eval(*ix.index);
  const List* list = obj.get_if<List>();
  if (list == nullptr || !*list) fail(ix.object->range, "only a list can be indexed, found " + describe(obj));
  const Number n = number_of(idx, Dimension::none(), ix.index->range, "a list index");
  if (!is_integer(n.value) || n.value < 0)
    fail(ix.index->range, "a list index must be a non-negative integer; found " + format_real(n.value));
  if (n.value >= static_cast<double>((*list)->size()))
    fail(ix.index->range, "index " + format_real(n.value) + " is past the end of a list of " +
                              std::to_string((*list)->size()) + " (lists count from 0)");
  return (**list)[static_cast<std::size_t>(n.value)];
}

Value Interpreter::Eval::eval_unary(const ast::Unary& u) {
  Value v = eval(*u.operand);
  if (u.op == ast::UnaryOp::logical_not) {
    if (const bool* b = v.get_if<bool>()) return Value(!*b);
    fail(u.operand->range, "'not' expects a bool, found " + describe(v));
  }
  const double sign = u.op == ast::UnaryOp::negate ? -1.0 : 1.0;
  if (const auto* n = v.get_if<Number>()) return Value::number(sign * n->value, n->dimension);
  if (const auto* x = v.get_if<Vector>()) return Value::vector(x->value * sign, x->dimension);
  fail(u.operand->range,
       std::string("unary '") + ast::unary_op_text(u.op) + "' expects a number or a vector, found " + describe(v));
}

bool Interpreter::Eval::eval_bool(const ast::Expr& e, const std::string& what) {
  Value v = eval(e);
  if (const bool* b = v.get_if<bool>()) return *b;
  fail(e.range, what + " expects a bool, found " + describe(v));
}

Value Interpreter::Eval::eval_binary(const ast::Binary& b) {
  using Op = ast::BinaryOp;
  const Op op = b.op;
  if (op == Op::logical_or || op == Op::logical_and) {
    const std::string what = std::string("'") + ast::binary_op_text(op) + "'";
    const bool l = eval_bool(*b.lhs, what);
    if (op == Op::logical_or && l) return Value(true);
    if (op == Op::logical_and && !l) return Value(false);
    return Value(eval_bool(*b.rhs, what));
  }
  Value l = eval(*b.lhs);
  Value r = eval(*b.rhs);
  return binary(op, l, r, b);
}

Value Interpreter::Eval::binary(ast::BinaryOp op, const Value& l, const Value& r, const ast::Binary& b) {
  using Op = ast::BinaryOp;
  const auto* ln = l.get_if<Number>();
  const auto* rn = r.get_if<Number>();
  const auto* lv = l.get_if<Vector>();
  const auto* rv = r.get_if<Vector>();
  if (ast::is_comparison(op)) {
    const bool ordering = op != Op::equal && op != Op::not_equal;
    if (ln && rn) {
      if (!(ln->dimension == rn->dimension))
        fail(b.op_range, "cannot compare " + dim_name(ln->dimension) + " and " + dim_name(rn->dimension));
      const double x = ln->value, y = rn->value;
      switch (op) {
        case Op::equal: return Value(x == y);
        case Op::not_equal: return Value(x != y);
        case Op::less: return Value(x < y);
        case Op::less_equal: return Value(x <= y);
        case Op::greater: return Value(x > y);
        case Op::greater_equal: return Value(x >= y);
        default: break;
      }
    }
    if (ordering)
      fail(b.op_range,
           "cannot compare " + describe(l) + " and " + describe(r) + (lv ? " (compare norm(v) instead)" : ""));
    if (lv && rv && !(lv->dimension == rv->dimension))
      fail(b.op_range, "cannot compare " + describe(l) + " and " + describe(r));
    if (l.data.index() != r.data.index()) fail(b.op_range, "cannot compare " + describe(l) + " and " + describe(r));
    const bool eq = values_equal(l, r);
    return Value(op == Op::equal ? eq : !eq);
  }
  if (!(ln || lv))
    fail(b.lhs->range,
         std::string("'") + ast::binary_op_text(op) + "' expects numbers or vectors, found " + describe(l));
  if (!(rn || rv))
    fail(b.rhs->range,
         std::string("'") + ast::binary_op_text(op) + "' expects numbers or vectors, found " + describe(r));
  const Dimension ld = ln ? ln->dimension : lv->dimension;
  const Dimension rd = rn ? rn->dimension : rv->dimension;
  switch (op) {
    case Op::add:
    case Op::subtract: {
      const char* verb = op == Op::add ? "add" : "subtract";
      if ((ln != nullptr) != (rn != nullptr))
        fail(b.op_range, std::string("cannot ") + verb + " " + describe(l) + " and " + describe(r));
      if (!(ld == rd)) fail(b.op_range, std::string("cannot ") + verb + " " + dim_name(ld) + " and " + dim_name(rd));
      const double s = op == Op::add ? 1.0 : -1.0;
      if (ln) return checked(Value::number(ln->value + s * rn->value, ld), b.range);
      return checked(Value::vector(lv->value + rv->value * s, ld), b.range);
    }
    case Op::multiply: {
      if (lv && rv) fail(b.op_range, "cannot multiply two vectors; use dot(a, b) or cross(a, b)");
      const Dimension d = ld * rd;
      if (ln && rn) return checked(Value::number(ln->value * rn->value, d), b.range);
      if (lv) return checked(Value::vector(lv->value * rn->value, d), b.range);
      return checked(Value::vector(rv->value * ln->value, d), b.range);
    }
    case Op::divide: {
      if (rv) fail(b.op_range, "cannot divide by a vector");
      if (rn->value == 0.0) fail(b.rhs->range, "division by zero: " + text(*b.rhs) + " is 0");
      const Dimension d = ld / rd;
      if (ln) return checked(Value::number(ln->value / rn->value, d), b.range);
      return checked(Value::vector(lv->value / rn->value, d), b.range);
    }
    case Op::power: {
      if (lv || rv) fail(b.op_range, "'^' expects numbers, found " + describe(lv ? l : r));
      if (!rd.dimensionless()) fail(b.rhs->range, "an exponent must be dimensionless, found " + dim_name(rd));
      const double x = ln->value, n = rn->value;
      if (ld.dimensionless()) {
        if (x < 0 && !is_integer(n))
          fail(b.range, "a negative number (" + format_real(x) + ") to a non-integer power (" + format_real(n) +
                            ") has no real value");
        if (x == 0 && n < 0) fail(b.range, "division by zero: 0 to a negative power");
        return checked(Value::number(std::pow(x, n)), b.range);
      }
      if (!is_integer(n) || std::abs(n) > lang::kMaxDimensionExponent)
        fail(b.rhs->range, "the exponent of " + dim_name(ld) + " must be an integer in [-" +
                               std::to_string(lang::kMaxDimensionExponent) + ", " +
                               std::to_string(lang::kMaxDimensionExponent) + "]; found " + format_real(n));
      if (x == 0 && n < 0) fail(b.range, "division by zero: 0 to a negative power");
      return checked(Value::number(std::pow(x, n), lang::pow(ld, static_cast<int>(n))), b.range);
    }
    default: break;
  }
  fail(b.op_range, "internal error: unknown operator");
}

Value Interpreter::Eval::eval_convert(const ast::Convert& c) {
  Value v = eval(*c.value);
  bool ok = false;
  const lang::UnitValue u = unit_of(c.unit, ok);
  if (!ok) fail(c.unit.range, "unknown unit " + qn(ast::unit_text(c.unit)));
  const std::string unit = ast::unit_text(c.unit);
  if (const auto* n = v.get_if<Number>()) {
    if (!(n->dimension == u.dimension))
      fail(c.unit.range,
           "cannot convert " + dim_name(n->dimension) + " to " + unit + ", a unit of " + dim_name(u.dimension));
    return checked(Value::number(n->value / u.factor), c.range);
  }
  if (const auto* x = v.get_if<Vector>()) {
    if (!(x->dimension == u.dimension))
      fail(c.unit.range, "cannot convert " + describe(v) + " to " + unit + ", a unit of " + dim_name(u.dimension));
    return checked(Value::vector(x->value / u.factor), c.range);
  }
  fail(c.value->range, "'in' converts a number or a vector, found " + describe(v));
}

Value Interpreter::Eval::eval_call(const ast::Call& call) {
  const lang::ExprInfo* ci = call.callee ? info(*call.callee) : nullptr;
  const Symbol* s = ci ? ci->symbol : nullptr;
  if (s != nullptr && s->kind == SymbolKind::builtin) return call_builtin(*s, call);
  if (s != nullptr && s->kind == SymbolKind::proc)
    fail(call.range, "proc " + qn(s->name) + " does not return a value; call it as a statement");
  if (call.callee == nullptr) fail(call.range, "internal error: call without callee");
  Value base = eval(*call.callee);
  if (base.is<Material>()) return override_material(base.as<Material>(), call);
  if (base.is<ManikinModel>()) return override_model(base.as<ManikinModel>(), call);
  fail(call.callee->range, describe(base) + " cannot be called");
}

std::map<std::string, const ast::Expr*, std::less<>> Interpreter::Eval::named_args(const ast::Call& call,
                                                                                   const std::string& callee) {
  std::map<std::string, const ast::Expr*, std::less<>> out;
  for (const auto& a : call.args) {
    if (!a.name) fail(a.range, "the arguments of " + qn(callee) + " are named");
    if (!out.emplace(a.name->name, a.value.get()).second)
      fail(a.name->range, "argument " + qn(a.name->name) + " is given twice");
  }
  return out;
}

std::vector<Value> Interpreter::Eval::positional(const ast::Call& call, const std::string& callee, std::size_t min,
                                                 std::size_t max) {
  if (call.args.size() < min || call.args.size() > max) {
    const std::string count = min == max        ? std::to_string(min)
                              : max == SIZE_MAX ? "at least " + std::to_string(min)
                                                : std::to_string(min) + " to " + std::to_string(max);
    fail(call.range, qn(callee) + " takes " + count + " argument" + (min == 1 && max == 1 ? "" : "s") + ", found " +
                         std::to_string(call.args.size()));
  }
  std::vector<Value> out;
  for (const auto& a : call.args) {
    if (a.name) fail(a.name->range, qn(callee) + " takes its arguments by position");
    out.push_back(eval(*a.value));
  }
  return out;
}

void Interpreter::Eval::set_form(Material& m) {
  const bool iso = m.E || m.nu || m.density;
  const bool eff = m.EI || m.EI1 || m.EI2 || m.GJ || m.EA || m.linear_density;
  m.form = iso && !eff   ? lang::MaterialForm::isotropic
           : eff && !iso ? lang::MaterialForm::effective
                         : lang::MaterialForm::unknown;
}

// Sets one material property from a value; checks its dimension and range.
void Interpreter::Eval::set_material_property(Material& m, const std::string& name, const ast::Expr& e) {
  struct Spec {
    const char* name;
    Dimension dim;
    std::optional<double> Material::*field;
  };
  static const Spec specs[] = {
      {"E", Dimension::of_pressure(), &Material::E},
      {"nu", Dimension::none(), &Material::nu},
      {"density", Dimension::of_density(), &Material::density},
      {"EI", Dimension::of_bending_stiffness(), &Material::EI},
      {"EI1", Dimension::of_bending_stiffness(), &Material::EI1},
      {"EI2", Dimension::of_bending_stiffness(), &Material::EI2},
      {"GJ", Dimension::of_bending_stiffness(), &Material::GJ},
      {"EA", Dimension::of_force(), &Material::EA},
      {"linear_density", Dimension::of_linear_density(), &Material::linear_density},
  };
  for (const Spec& s : specs) {
    if (name != s.name) continue;
    const double v = eval_number(e, s.dim, "material property " + qn(name));
    if (name == "nu") {
      if (!(v > lang::kPoissonRatioLower && v < lang::kPoissonRatioUpper))
        fail(e.range, "Poisson's ratio 'nu' must lie in (" + format_real(lang::kPoissonRatioLower) + ", " +
                          format_real(lang::kPoissonRatioUpper) + "); found " + format_real(v));
    } else if (!(v > 0)) {
      fail(e.range, "material property " + qn(name) + " must be positive; found " + format_number({v, s.dim}));
    }
    m.*(s.field) = v;
    return;
  }
  fail(e.range, "a material has no property " + qn(name));
}

void Interpreter::Eval::check_form(const Material& before, const Material& after, SourceRange r,
                                   const std::string& what) {
  const bool iso = after.E || after.nu || after.density;
  const bool eff = after.EI || after.EI1 || after.EI2 || after.GJ || after.EA || after.linear_density;
  if (iso && eff) {
    const char* base = before.form == lang::MaterialForm::isotropic ? "isotropic (E, nu, density)"
                                                                    : "effective (EI, GJ, EA, linear_density)";
    fail(r, what + " mixes the isotropic and the effective form; " + qn(before.name) + " is of the " + base + " form");
  }
  if (after.EI && (after.EI1 || after.EI2)) fail(r, what + " gives both 'EI' and 'EI1'/'EI2'");
}

Value Interpreter::Eval::override_material(const Material& base, const ast::Call& call) {
  Material m = base;
  for (const auto& [name, e] : named_args(call, base.name)) set_material_property(m, name, *e);
  check_form(base, m, call.range, "material " + qn(base.name));
  set_form(m);
  return Value(std::move(m));
}

void Interpreter::Eval::set_model_property(ManikinModel& m, const std::string& name, const ast::Expr& e) {
  if (name == "sex") {
    const std::string s = eval_string(e, "'sex'");
    if (s != "male" && s != "female") fail(e.range, "'sex' must be \"male\" or \"female\"; found \"" + s + "\"");
    m.sex = s;
  } else if (name == "stature" || name == "mass") {
    const Dimension d = name == "stature" ? Dimension::of_length() : Dimension::of_mass();
    const double v = eval_number(e, d, qn(name));
    if (!(v > 0)) fail(e.range, qn(name) + " must be positive; found " + format_number({v, d}));
    (name == "stature" ? m.stature : m.mass) = v;
  } else {
    fail(e.range, "a manikin model has no property " + qn(name));
  }
}

Value Interpreter::Eval::override_model(const ManikinModel& base, const ast::Call& call) {
  ManikinModel m = base;
  for (const auto& [name, e] : named_args(call, base.name)) set_model_property(m, name, *e);
  return Value(std::move(m));
}

// The current position of a clip: the last frame's, else its declared pose.
std::optional<Vec3> Interpreter::Eval::clip_position(const ClipRef& c) const {
  if (const Frame* f = st_.last_frame())
    if (const ClipFrame* cf = f->clip(c); cf && cf->pose) return cf->pose->position;
  if (c.cable < st_.layout.cables.size() && c.clip < st_.layout.cables[c.cable].clip_positions.size())
    if (const auto& p = st_.layout.cables[c.cable].clip_positions[c.clip]) return p;  // the first equilibrium
  return st_.scene.clip(c).position;
}

}  // namespace marionette::runtime
