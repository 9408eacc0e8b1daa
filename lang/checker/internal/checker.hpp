// The checker's passes (lang/checker.hpp is the interface), private to lang/checker*: what they
// share is one CheckContext, passed explicitly; each pass is a file of free functions.
//   scopes.cpp        symbols, scopes, modules (imports, hoisting), name lookup
//   statements.cpp    statements and instructions (types of their operands)
//   grasps.cpp        the grasp / release analysis (release-without-grasp)
//   declarations.cpp  declarations of the scene and their properties (schema.cpp: the schema)
//   expressions.cpp   expressions: types, dimensions, constants; what a context expects
//   calls.cpp         calls of procs and overrides; named / positional arguments; recursion
//   builtin_calls.cpp calls of built-ins (lang/builtins.hpp), one function per kind
#pragma once

#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lang/builtins.hpp"
#include "lang/diagnostics.hpp"
#include "lang/frontend.hpp"

namespace marionette::lang::check {

using ast::DeclKind;

inline constexpr const char* kHands[] = {"right_hand", "left_hand", "both_hands"};
inline constexpr const char* kFeet[] = {"right_foot", "left_foot"};

// ---------------------------------------------------------------------------------------------
// What a context expects of a value

enum class Check : std::uint8_t {
  none,
  positive,
  non_negative,
  poisson,
  friction,
  element_count,
  step_count,
  positive_components
};

struct Expected {
  std::vector<Type> alternatives;  // numbers / vectors with a dimension, or other kinds
  bool direction = false;          // an axis literal or a dimensionless vector
  bool facing = false;             // an axis literal or an angle
  std::string text;                // how to say it, when not derived from the alternatives

  static Expected number(Dimension d) { return {{Type::number(d)}, false, false, {}}; }
  static Expected vector(Dimension d) { return {{Type::vector(d)}, false, false, {}}; }
  static Expected point() { return vector(Dimension::of_length()); }
  static Expected kind(TypeKind k) { return {{Type::of(k)}, false, false, {}}; }
  static Expected kinds(std::vector<TypeKind> ks, std::string text) {
    Expected e;
    for (auto k : ks) e.alternatives.push_back(Type::of(k));
    e.text = std::move(text);
    return e;
  }
  static Expected dir() {
    Expected e{
        {Type::vector(Dimension::none())}, true, false, "a direction (an axis such as +x or a dimensionless vector)"};
    return e;
  }
  static Expected facing_dir() {
    Expected e{{Type::number(Dimension::of_angle())}, false, true, "an axis (+x, -y, ...) or an angle"};
    return e;
  }
  static Expected string() { return kind(TypeKind::string); }
  static Expected boolean() { return kind(TypeKind::boolean); }

  std::string describe_expected() const {
    if (!text.empty()) return text;
    std::string s;
    for (std::size_t i = 0; i < alternatives.size(); ++i) {
      if (i > 0) s += i + 1 == alternatives.size() ? " or " : ", ";
      s += describe(alternatives[i]);
    }
    return s;
  }
};

// ---------------------------------------------------------------------------------------------
// The semantic schema of declarations

enum class Value : std::uint8_t { quantity, flag, word, section, material, geometry, clip_list, string, manikin_model };

struct PropSpec {
  const char* name;
  Value value = Value::quantity;
  Expected (*expected)() = nullptr;  // for quantity properties
  bool required = false;
  Check check = Check::none;
};

Expected e_length();
Expected e_mass();
Expected e_pressure();
Expected e_none();
Expected e_density();
Expected e_linear_density();
Expected e_bending();
Expected e_force();
Expected e_point();
Expected e_angles();
Expected e_dir();
Expected e_facing();
Expected e_curvature();
Expected e_twist();

const std::vector<PropSpec>& prop_specs(DeclKind kind);
const PropSpec* find_spec(DeclKind kind, std::string_view name);
TypeKind decl_type_kind(DeclKind kind);
// The members of the types whose members are fixed (compute_member gives their types; the test
// Checker.EveryListedMemberIsAccepted keeps the two in step). Cables and manikins have the members
// their declarations give (clips, segments, hands and feet).
const std::vector<std::string>& fixed_members(TypeKind kind);
// "a, b, c"; past `most` names, the count of the others ("a, b, ... and 7 more").
std::string join_names(const std::vector<std::string>& names, std::size_t most = 12);
bool is_isotropic_property(std::string_view n);
bool is_effective_property(std::string_view n);
std::string quote_name(std::string_view s);
bool nearly_equal(double a, double b);

using PropertyMap = std::map<std::string, const ast::Property*, std::less<>>;

// ---------------------------------------------------------------------------------------------
// The state the passes share

// The grasp / release analysis (grasps.cpp): who holds what along the top level and the tasks.
struct GraspState {
  std::set<std::string> held;  // "manikin.hand" keys
  bool unknown = false;        // a grasp whose hand is not known statically: no release is checked
  std::map<const Symbol*, std::vector<const ast::Expr*>> in_procs;  // the hands each proc grasps with
  std::vector<const ast::Expr*> all;                                // every grasping or supporting hand
  std::vector<std::pair<const Symbol*, const ast::Release*>> releases_in_procs;
};

struct CheckContext {
  CheckContext(CheckedProgram& p, DiagnosticEngine& d, const SourceManager& s, const FrontendOptions& o)
      : program(p), diags(d), sources(s), options(o) {}

  CheckedProgram& program;
  DiagnosticEngine& diags;
  const SourceManager& sources;
  const FrontendOptions& options;

  // Scopes (scopes.cpp).
  Scope* builtins = nullptr;
  std::vector<const Scope*> module_scopes;
  std::size_t module = 0;
  std::uint32_t current_file = 0;
  Scope* top = nullptr;
  Scope* scope = nullptr;
  bool in_body = false;                         // in a task or proc body: every top-level let is visible
  bool snippet = false;                         // checking a REPL line (check_snippet)
  std::set<std::string, std::less<>> assigned;  // names some statement of the module assigns
  std::map<std::string, const ast::Let*, std::less<>> pending_lets;  // top-level lets not reached yet
  std::vector<const Symbol*> visible_manikins;
  const Symbol* scene = nullptr;  // the program's `scene` declaration, the first one hoisted

  // What is being checked.
  const Symbol* proc = nullptr;          // the proc whose body is checked
  const Symbol* current_decl = nullptr;  // the declaration whose properties are checked

  // Calls (calls.cpp): the call graph of procs, the material form of overrides.
  std::map<const Symbol*, std::vector<std::pair<const Symbol*, SourceRange>>> calls;
  std::vector<const Symbol*> top_calls;
  std::map<const ast::Expr*, MaterialForm> call_forms;
  std::map<const Symbol*, const ast::Declaration*> grouped_clips;

  GraspState grasps;
};

struct ParamSpec {
  const char* name;
  Expected (*expected)();
  bool required;
  Check check;
};

using BoundArgs = std::map<std::string, std::pair<ExprInfo, const ast::Argument*>, std::less<>>;

// ---------------------------------------------------------------------------------------------
// Scopes and modules (scopes.cpp)

const char* statement_word(const ast::Stmt& st);
Symbol& make_symbol(CheckContext& ctx, std::string name, SymbolKind kind, Type type, SourceRange range);
Scope& make_scope(CheckContext& ctx, const Scope* parent);
void make_builtins(CheckContext& ctx);
std::string where(CheckContext& ctx, SourceRange range);
// Declares `sym` in `scope`; on a clash reports a duplicate (note at the first) and returns false.
bool declare(CheckContext& ctx, Scope& scope, Symbol& sym, bool check_parent_imports = false);
void check_module(CheckContext& ctx, std::size_t index);
// The manikins declared in `from` and its parents (for unqualified hands), in declaration order
// (imported modules first).
void collect_visible_manikins(CheckContext& ctx, const Scope* from);
const Symbol* lookup(CheckContext& ctx, const std::string& name, SourceRange range, bool report);

// ---------------------------------------------------------------------------------------------
// Statements (statements.cpp)

void check_statement(CheckContext& ctx, const ast::Stmt& st);
void check_task(CheckContext& ctx, const ast::Task& task);
void check_proc(CheckContext& ctx, const ast::Proc& proc);

// ---------------------------------------------------------------------------------------------
// The grasp / release analysis (grasps.cpp)

// A grasp or a support with `hand`: recorded for the top level / task, or for the proc checked.
void note_grasp(CheckContext& ctx, const ast::Expr* hand);
// A release (of a hand, checked): reported when that hand has grasped nothing before (in a proc:
// noted for check_releases_in_procs).
void check_release_after_grasp(CheckContext& ctx, const ast::Release& r);
// The grasps a proc makes (transitively, through the procs it calls), applied to the task state.
void apply_proc_grasps(CheckContext& ctx, const Symbol* proc, std::set<const Symbol*>& visited);
// A release inside a proc is checked against every grasp of the program (the order of calls is
// not followed into procs).
void check_releases_in_procs(CheckContext& ctx);
// A hand or foot as written, resolved statically: its manikin (an unqualified one: the only visible
// manikin) and its name; `known` false when it cannot be resolved.
struct Limb {
  const Symbol* manikin = nullptr;
  std::string name;
  bool known = false;
};
Limb resolve_limb(CheckContext& ctx, const ast::Expr* e);
// "manikin.hand", the key the grasp analyses use.
std::string limb_key(const Symbol* manikin, std::string_view hand);
// What each hand does along the tasks in run order (hands.cpp): a grasp with a busy hand, a support
// with a holding hand, a second release, where the order is certain.
void check_hand_flow(CheckContext& ctx);

// ---------------------------------------------------------------------------------------------
// Declarations (declarations.cpp)

void check_declaration_stmt(CheckContext& ctx, const ast::Declaration& decl);
// Range checks on constants. `what` names the value ("property 'radius'").
void check_range(CheckContext& ctx, const ExprInfo& info, const ast::Expr* e, Check check, const std::string& what);
MaterialForm material_form_of(CheckContext& ctx, const Symbol* s, int depth = 0);

// ---------------------------------------------------------------------------------------------
// Expressions (expressions.cpp)

ExprInfo expect_value(CheckContext& ctx, const ast::ExprPtr& e, const Expected& expected, const std::string& what);
std::string found_text(const ExprInfo& info);
// Reports when `info` does not fit `expected`; returns info (type error() after a report).
ExprInfo expect_info(CheckContext& ctx, ExprInfo info, const ast::Expr* e, const Expected& expected,
                     const std::string& what);
ExprInfo check_direction(CheckContext& ctx, const ast::Expr* e, const std::string& what);
ExprInfo check_facing(CheckContext& ctx, const ast::Expr* e);
// `other` must have the type `t` (numbers: the same dimension).
void require_same(CheckContext& ctx, const Type& t, const ExprInfo& other, const ast::Expr* e, const std::string& what);
ExprInfo record(CheckContext& ctx, const ast::Expr& e, ExprInfo info);
ExprInfo of(Type t);
ExprInfo check_expr(CheckContext& ctx, const ast::Expr& e);

// ---------------------------------------------------------------------------------------------
// Calls (calls.cpp, builtin_calls.cpp)

// Named arguments against a parameter list; returns the argument infos by parameter name.
BoundArgs bind_named(CheckContext& ctx, const ast::Call& call, const std::string& callee,
                     const std::vector<ParamSpec>& params);
// Positional arguments: checks the count; returns their infos.
std::optional<std::vector<ExprInfo>> bind_positional(CheckContext& ctx, const ast::Call& call,
                                                     const std::string& callee, std::size_t min, std::size_t max);
ExprInfo check_call(CheckContext& ctx, const ast::Call& call, bool statement);
void check_recursion(CheckContext& ctx);
// A call of the built-in `b`: its arguments against the built-in's, its type and constant value.
ExprInfo check_builtin(CheckContext& ctx, const ast::Call& call, const BuiltinInfo& b);

}  // namespace marionette::lang::check
