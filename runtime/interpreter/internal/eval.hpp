// The interpreter's private header (runtime/interpreter.hpp is the interface): Interpreter::Eval,
// one evaluation against one RunState, and the helpers its parts share. The parts:
//   runtime/interpreter.cpp                  the Interpreter's statements (let, assign, print, expect,
//                                            proc calls, loop sources)
//   runtime/interpreter/eval.cpp             lookup and expressions; overrides of materials / models
//   runtime/interpreter/builtins.cpp         the built-ins: the dispatch table {id, function}, the
//                                            math functions and the constructors
//   runtime/interpreter/queries.cpp          the queries of the last frame (force, joint_torque, ...)
//   runtime/interpreter/scene_builder.cpp    declarations -> Scene entries, one function per kind
//   runtime/interpreter/operations.cpp       instructions -> Operation, and their effect on the
//                                            SceneState
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lang/builtins.hpp"
#include "lang/diagnostics.hpp"
#include "runtime/interpreter.hpp"

namespace marionette::runtime {

namespace ast = lang::ast;
using lang::SourceRange;
using lang::Symbol;
using lang::SymbolKind;

namespace interp {

inline std::string qn(std::string_view s) {
  std::string out;
  out += '\'';
  out += s;
  out += '\'';
  return out;
}

inline std::string describe(const Value& v) {
  if (const auto* n = v.get_if<Number>()) {
    return n->dimension.dimensionless() ? "a dimensionless number" : lang::dimension_name(n->dimension);
  }
  if (const auto* x = v.get_if<Vector>()) {
    return x->dimension.dimensionless() ? "a dimensionless vector"
                                        : "a vector of " + lang::dimension_name(x->dimension);
  }
  return value_kind(v);
}

inline std::string dim_name(Dimension d) { return lang::dimension_name(d); }

inline bool is_integer(double v) { return std::isfinite(v) && v == std::floor(v); }

// The unit factors of an AST unit expression, evaluated.
inline lang::UnitValue unit_of(const ast::UnitExpr& unit, bool& ok) {
  std::vector<lang::UnitFactor> factors;
  factors.reserve(unit.factors.size());
  for (const auto& f : unit.factors) factors.push_back({f.name, f.exponent, f.divides});
  auto v = lang::evaluate_unit(factors);
  ok = v.has_value();
  return v ? *v : lang::UnitValue{};
}

struct Props {
  std::map<std::string, const ast::Property*, std::less<>> by_name;
  explicit Props(const ast::Declaration& d) {
    for (const auto& p : d.properties) by_name.emplace(p.name.name, &p);
  }
  const ast::Property* get(std::string_view name) const {
    auto it = by_name.find(name);
    return it == by_name.end() ? nullptr : it->second;
  }
  const ast::Expr* value(std::string_view name) const {
    const ast::Property* p = get(name);
    return p && !p->values.empty() ? p->values.front().get() : nullptr;
  }
  bool flag(std::string_view name) const { return get(name) != nullptr; }
  // A word-valued property (`feet sliding`, `type ring`): the word.
  std::optional<std::string> word(std::string_view name) const {
    const ast::Expr* e = value(name);
    if (e == nullptr) return std::nullopt;
    if (const auto* n = e->as<ast::Name>()) return n->id.name;
    return std::nullopt;
  }
};

}  // namespace interp

class Interpreter::Eval {
 public:
  Eval(const Interpreter& in, RunState& st) : in_(in), p_(in.program_), st_(st) {}

  [[noreturn]] void fail(SourceRange r, std::string message, std::vector<std::string> notes = {}) const {
    in_.fail(st_, r, std::move(message), std::move(notes));
  }

  std::string text(const ast::Expr& e) const { return source_text(in_.sources_, e.range); }

  // ----- lookup ------------------------------------------------------------------------------

  const Value* find_local(const Symbol* s) const;
  Value* find_local_mut(const Symbol* s);
  Value lookup(const Symbol* s, SourceRange r);
  std::uint32_t only_manikin(SourceRange r, const std::string& limb);
  void ensure_all_manikins_declared(SourceRange r);
  void ensure_declared(const Symbol* s, SourceRange r);

  // ----- expressions -------------------------------------------------------------------------

  const lang::ExprInfo* info(const ast::Expr& e) const { return p_.info(e); }

  Value eval(const ast::Expr& e);
  static bool same_kind(const Value& a, const Value& b);
  Number number(const Value& v, SourceRange r, const std::string& what);
  Number number_of(const Value& v, Dimension d, SourceRange r, const std::string& what);
  Vector vector(const Value& v, SourceRange r, const std::string& what);
  Vector vector_of(const Value& v, Dimension d, SourceRange r, const std::string& what);
  double eval_number(const ast::Expr& e, Dimension d, const std::string& what) {
    return number_of(eval(e), d, e.range, what).value;
  }

  Vec3 eval_point(const ast::Expr& e, const std::string& what);
  // A direction: an axis literal or a dimensionless vector, normalised.
  Vec3 eval_direction(const ast::Expr& e, const std::string& what);
  std::string eval_string(const ast::Expr& e, const std::string& what);
  EntityRef entity(const Value& v, EntityKind kind, SourceRange r, const std::string& what);
  ClipRef eval_clip(const ast::Expr& e, const std::string& what);
  HandRef eval_hand(const ast::Expr& e, const std::string& what, bool allow_both);
  Value checked(Value v, SourceRange r);
  Value eval_vector(const ast::VectorLiteral& v);
  Value eval_member(const ast::Member& m);
  Value eval_index(const ast::Index& ix);
  Value eval_unary(const ast::Unary& u);
  bool eval_bool(const ast::Expr& e, const std::string& what);
  Value eval_binary(const ast::Binary& b);
  Value binary(ast::BinaryOp op, const Value& l, const Value& r, const ast::Binary& b);
  Value eval_convert(const ast::Convert& c);

  // ----- calls -------------------------------------------------------------------------------

  Value eval_call(const ast::Call& call);
  std::map<std::string, const ast::Expr*, std::less<>> named_args(const ast::Call& call, const std::string& callee);
  std::vector<Value> positional(const ast::Call& call, const std::string& callee, std::size_t min, std::size_t max);
  SourceRange arg_range(const ast::Call& call, std::size_t i) const { return call.args.at(i).value->range; }

  static void set_form(Material& m);
  // Sets one material property from a value; checks its dimension and range.
  void set_material_property(Material& m, const std::string& name, const ast::Expr& e);
  void check_form(const Material& before, const Material& after, SourceRange r, const std::string& what);
  Value override_material(const Material& base, const ast::Call& call);
  void set_model_property(ManikinModel& m, const std::string& name, const ast::Expr& e);
  Value override_model(const ManikinModel& base, const ast::Call& call);

  // A call of a built-in: dispatched on its id (Symbol::builtin) through the table of
  // runtime/interpreter/builtins.cpp.
  Value call_builtin(const Symbol& s, const ast::Call& call);

  // ----- declarations ------------------------------------------------------------------------

  // A declaration -> its Scene entry and global value (scene_builder.cpp).
  void declare(const ast::Declaration& d, const Symbol& s);
  struct DeclProps;
  struct CableParts;
  void declare_manikin(const DeclProps& dp, const Symbol& s);
  void declare_manikin_model(const DeclProps& dp, const Symbol& s);
  void declare_floor(const DeclProps& dp, const Symbol& s);
  void declare_scene(const DeclProps& dp, const Symbol& s);
  void declare_geometry(const DeclProps& dp, const Symbol& s);
  void declare_surface(const DeclProps& dp, const Symbol& s);
  void declare_fixture(const DeclProps& dp, const Symbol& s);
  void declare_material(const DeclProps& dp, const Symbol& s);
  void declare_clip_group(const DeclProps& dp, const Symbol& s);
  void declare_path(const DeclProps& dp, const Symbol& s);
  void declare_frame(const DeclProps& dp, const Symbol& s);
  void declare_cable(const DeclProps& dp, const Symbol& s);
  void declare_segments(const DeclProps& dp, CableParts& cable);
  void cable_properties(const DeclProps& dp, CableSpec& c);
  void declare_clips(const DeclProps& dp, CableParts& cable);
  std::optional<Material> material_value(const ast::Expr* e);  // null: none
  std::optional<Section> section_value(const ast::Expr* e);    // null: none
  ResolvedMaterial resolve_material(const Material& m, SourceRange r, const std::string& where);
  void bind_global(const Symbol* s, Value v) { st_.globals[s] = std::move(v); }

  // ----- instructions ------------------------------------------------------------------------

  // An instruction -> its Operation, validated against the SceneState (operations.cpp).
  Operation operation(const ast::Stmt& st);
  // The current position of a clip: the last frame's, else its declared pose.
  std::optional<Vec3> clip_position(const ClipRef& c) const;

  const Interpreter& in_;
  const lang::CheckedProgram& p_;
  RunState& st_;
};

namespace interp {

// One built-in's implementation (builtins.cpp, queries.cpp): `b` is the table's entry.
using BuiltinFn = Value (*)(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);

// The queries of the last frame (queries.cpp).
Value query_time(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_compute_time(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_clip(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_joint(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_manikin(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_contact_force(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_body_contact_force(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_solid_contact_force(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);
Value query_ergonomics(Interpreter::Eval& ev, const ast::Call& call, const lang::BuiltinInfo& b);

}  // namespace interp

}  // namespace marionette::runtime
