// The syntax tree of a marionette task script (docs/language.md).
//
// Every node carries the SourceRange of exactly the construct it stands for (file id, [begin, end)
// byte offsets); identifiers keep their own ranges. Nothing is converted or resolved here: number
// literals keep their value and the unit expression as written, names are plain text. The checker
// resolves and converts; the formatter prints the tree back.
//
// Two node families, each a small class hierarchy with a `kind` tag:
//   ast::Expr  (ExprKind)  — literals, names, operators, calls, ...
//   ast::Stmt  (StmtKind)  — import, declarations, task, proc, core statements, instructions
// Walk them with a switch on `kind` and `static_cast` (or `node.as<T>()`, which checks the tag),
// or with ast::visit(node, overloaded-lambda), which calls the lambda with the concrete type.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lang/source.hpp"

namespace marionette::lang::ast {

// A name as written, with its own range (for "unknown name" carets).
struct Identifier {
  std::string name;
  SourceRange range{};
};

// A `#` comment: the text from '#' to the end of the line (trailing whitespace removed).
struct Comment {
  std::string text;
  SourceRange range{};
};

// ---------------------------------------------------------------------------------------------
// Units, as written: `kg/m^3` is {kg}, {m, exponent 3, divides}; `1/m` is {"1"}, {m, divides}.

struct UnitFactor {
  std::string name;           // a unit name (see syntax_schema.hpp is_unit_name), "%", or "1"
  int exponent = 1;           // the integer after '^' as written (may be negative); 1 without '^'
  bool has_exponent = false;  // a '^' was written
  bool divides = false;       // preceded by '/' (the first factor never is)
  SourceRange range{};        // the name and its exponent
  // The signed power of this factor in the product: `/m^2` gives -2, `"1"` contributes nothing.
  int power() const { return divides ? -exponent : exponent; }
  bool is_one() const { return name == "1"; }
};

struct UnitExpr {
  std::vector<UnitFactor> factors;  // never empty
  SourceRange range{};
};

// ---------------------------------------------------------------------------------------------
// Expressions

enum class ExprKind {
  number,   // NumberLiteral   12, 1.5 mm, 1100 kg/m^3
  string,   // StringLiteral   "female"
  boolean,  // BoolLiteral     true / false
  name,     // Name            hose, right_hand (also the callee `frame` / `force`)
  axis,     // AxisLiteral     +x ... -z (only in direction contexts)
  vector,   // VectorLiteral   (a, b, c) [unit]
  list,     // ListLiteral     [a, b, c]
  group,    // Group           (e)   — kept so the formatter reproduces it; semantically transparent
  call,     // Call            f(a, name: b)
  member,   // Member          a.b
  index,    // Index           a[i]
  unary,    // Unary           -a, +a, not a
  binary,   // Binary          a + b, a and b, a < b, a ^ b, ...
  convert,  // Convert         e in UNIT
};

// What every node of both families has: its kind tag and its range. Not copyable.
template <class Kind>
struct TaggedNode {
  const Kind kind;
  SourceRange range{};

  TaggedNode(Kind k, SourceRange r) : kind(k), range(r) {}
  TaggedNode(const TaggedNode&) = delete;
  TaggedNode& operator=(const TaggedNode&) = delete;
  virtual ~TaggedNode() = default;

  // The node as its concrete type, or nullptr when the tag differs: `if (auto* n = e.as<Name>())`.
  template <class T>
  const T* as() const {
    return kind == T::static_kind ? static_cast<const T*>(this) : nullptr;
  }
  template <class T>
  T* as() {
    return kind == T::static_kind ? static_cast<T*>(this) : nullptr;
  }
};

struct Expr : TaggedNode<ExprKind> {
  Expr(ExprKind k, SourceRange r) : TaggedNode(k, r) {}
};
using ExprPtr = std::unique_ptr<Expr>;

struct NumberLiteral final : Expr {
  static constexpr ExprKind static_kind = ExprKind::number;
  double value = 0;              // the number as written, NOT converted by the unit
  std::string text;              // the digits as written ("4e4", "0.50")
  std::optional<UnitExpr> unit;  // the unit written after it, if any
  SourceRange number_range{};    // the digits only (range covers digits and unit)
  explicit NumberLiteral(SourceRange r) : Expr(static_kind, r) {}
};

struct StringLiteral final : Expr {
  static constexpr ExprKind static_kind = ExprKind::string;
  std::string value;  // escapes resolved
  explicit StringLiteral(SourceRange r) : Expr(static_kind, r) {}
};

struct BoolLiteral final : Expr {
  static constexpr ExprKind static_kind = ExprKind::boolean;
  bool value = false;
  explicit BoolLiteral(SourceRange r) : Expr(static_kind, r) {}
};

struct Name final : Expr {
  static constexpr ExprKind static_kind = ExprKind::name;
  Identifier id;  // id.range == range
  explicit Name(SourceRange r) : Expr(static_kind, r) {}
};

// A world axis `+x -x +y -y +z -z`; only produced where a direction is expected.
struct AxisLiteral final : Expr {
  static constexpr ExprKind static_kind = ExprKind::axis;
  char axis = 'x';  // 'x', 'y' or 'z'
  int sign = 1;     // +1 or -1
  explicit AxisLiteral(SourceRange r) : Expr(static_kind, r) {}
};

// `(e1, e2, e3) [UNIT]`: the unit multiplies every component.
struct VectorLiteral final : Expr {
  static constexpr ExprKind static_kind = ExprKind::vector;
  std::array<ExprPtr, 3> components;
  std::optional<UnitExpr> unit;
  explicit VectorLiteral(SourceRange r) : Expr(static_kind, r) {}
};

struct ListLiteral final : Expr {
  static constexpr ExprKind static_kind = ExprKind::list;
  std::vector<ExprPtr> elements;
  explicit ListLiteral(SourceRange r) : Expr(static_kind, r) {}
};

struct Group final : Expr {
  static constexpr ExprKind static_kind = ExprKind::group;
  ExprPtr inner;
  explicit Group(SourceRange r) : Expr(static_kind, r) {}
};

struct Argument {
  std::optional<Identifier> name;  // `name: value`; absent for a positional argument
  ExprPtr value;
  SourceRange range{};  // name (if any) through value
};

struct Call final : Expr {
  static constexpr ExprKind static_kind = ExprKind::call;
  ExprPtr callee;  // usually a Name
  std::vector<Argument> args;
  SourceRange open_paren{};  // the '(' (its range)
  explicit Call(SourceRange r) : Expr(static_kind, r) {}
  // The callee's name when it is a plain Name, else an empty view.
  std::string_view callee_name() const;
};

struct Member final : Expr {
  static constexpr ExprKind static_kind = ExprKind::member;
  ExprPtr object;
  Identifier member;
  explicit Member(SourceRange r) : Expr(static_kind, r) {}
};

struct Index final : Expr {
  static constexpr ExprKind static_kind = ExprKind::index;
  ExprPtr object;
  ExprPtr index;
  explicit Index(SourceRange r) : Expr(static_kind, r) {}
};

enum class UnaryOp { negate, plus, logical_not };

struct Unary final : Expr {
  static constexpr ExprKind static_kind = ExprKind::unary;
  UnaryOp op = UnaryOp::negate;
  SourceRange op_range{};
  ExprPtr operand;
  explicit Unary(SourceRange r) : Expr(static_kind, r) {}
};

enum class BinaryOp {
  logical_or,
  logical_and,
  equal,
  not_equal,
  less,
  less_equal,
  greater,
  greater_equal,
  add,
  subtract,
  multiply,
  divide,
  power,
};

struct Binary final : Expr {
  static constexpr ExprKind static_kind = ExprKind::binary;
  BinaryOp op = BinaryOp::add;
  SourceRange op_range{};
  ExprPtr lhs;
  ExprPtr rhs;
  explicit Binary(SourceRange r) : Expr(static_kind, r) {}
};

// `value in UNIT`: the quantity as a plain number in that unit.
struct Convert final : Expr {
  static constexpr ExprKind static_kind = ExprKind::convert;
  ExprPtr value;
  UnitExpr unit;
  explicit Convert(SourceRange r) : Expr(static_kind, r) {}
};

// ---------------------------------------------------------------------------------------------
// Statements

// Every statement node: X(its StmtKind, its node type, its name as stmt_kind_name spells it). The
// kind enum, stmt_kind_name and ast::visit are made from this list, so a new statement adds its
// node below and one row here (the nested segment / clip of a cable are Declarations; Move is both
// `move ... along` and `move ... to`).
#define MARIONETTE_STATEMENTS(X)             \
  X(import_, Import, "import")               \
  X(declaration, Declaration, "declaration") \
  X(task, Task, "task")                      \
  X(proc, Proc, "proc")                      \
  X(let, Let, "let")                         \
  X(assign, Assign, "assign")                \
  X(for_, For, "for")                        \
  X(if_, If, "if")                           \
  X(print, Print, "print")                   \
  X(expect, Expect, "expect")                \
  X(call, CallStmt, "call")                  \
  X(grasp, Grasp, "grasp")                   \
  X(release, Release, "release")             \
  X(move, Move, "move")                      \
  X(support, Support, "support")             \
  X(snap, Snap, "snap")                      \
  X(look, Look, "look")                      \
  X(wait, Wait, "wait")                      \
  X(feedback, Feedback, "feedback")          \
  X(feet, Feet, "feet")                      \
  X(reset, Reset, "reset")

enum class StmtKind {
#define MARIONETTE_STATEMENT_KIND(kind, node, name) kind,
  MARIONETTE_STATEMENTS(MARIONETTE_STATEMENT_KIND)
#undef MARIONETTE_STATEMENT_KIND
};

struct Stmt : TaggedNode<StmtKind> {
  Stmt(StmtKind k, SourceRange r) : TaggedNode(k, r) {}
};
using StmtPtr = std::unique_ptr<Stmt>;

// `{ statement* }`; range covers both braces.
struct Block {
  std::vector<StmtPtr> statements;
  SourceRange range{};
};

struct Import final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::import_;
  std::string path;  // the string's value
  SourceRange path_range{};
  explicit Import(SourceRange r) : Stmt(static_kind, r) {}
};

enum class DeclKind {
  manikin,
  manikin_model,
  floor,
  box,
  sphere,
  cylinder,
  capsule,
  plane,
  mesh,
  surface,
  fixture,
  material,
  cable,
  segment,
  clip,
  clip_group,
  path,
  frame,
  scene,
};

// One property of a declaration: `length 1.6 m`, `fixed`, `dir +x`, `clips a.b, c.d`.
struct Property {
  Identifier name;
  // Flags have no value; valued properties one; list properties (`clips`) one or more. A
  // word-valued property (`feet sliding`, `type ring`) holds a Name; a direction an AxisLiteral
  // or an expression.
  std::vector<ExprPtr> values;
  bool in_block = false;  // written inside the declaration's { } (else on its header line)
  SourceRange range{};    // name through the last value
};

// `KIND NAME [= EXPR] PROPERTY* [{ (PROPERTY | nested declaration) ... }]`
struct Declaration final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::declaration;
  DeclKind decl_kind = DeclKind::box;
  SourceRange kind_range{};                          // the kind keyword
  Identifier name;                                   // for `floor z = 0 m` the name is "z"
  ExprPtr init;                                      // `= EXPR`, or null
  std::vector<Property> properties;                  // in source order, header-line ones first
  std::vector<std::unique_ptr<Declaration>> nested;  // segment / clip of a cable, in source order
  std::optional<SourceRange> block;                  // the `{ ... }` when written
  // A syntax error cut it short (its header line or one of its block's property lines): kept with
  // what was read so that its name stays declared (no cascade of "unknown name" at its uses), and
  // the checker asks for no property the error may have swallowed.
  bool incomplete = false;
  explicit Declaration(SourceRange r) : Stmt(static_kind, r) {}

  // The first property of that name, or nullptr.
  const Property* property(std::string_view property_name) const;
};

struct Task final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::task;
  Identifier name;
  Block body;
  explicit Task(SourceRange r) : Stmt(static_kind, r) {}
};

struct Param {
  Identifier name;
  ExprPtr default_value;  // null when none
  SourceRange range{};
};

struct Proc final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::proc;
  Identifier name;
  std::vector<Param> params;
  Block body;
  explicit Proc(SourceRange r) : Stmt(static_kind, r) {}
};

struct Let final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::let;
  Identifier name;
  // Null only in the tree of a script with syntax errors: the parser keeps a `let` whose '=' or
  // expression failed so that its name stays bound (the checker gives it the error type).
  ExprPtr value;
  explicit Let(SourceRange r) : Stmt(static_kind, r) {}
};

struct Assign final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::assign;
  Identifier target;
  ExprPtr value;
  explicit Assign(SourceRange r) : Stmt(static_kind, r) {}
};

// `for VAR in SOURCE { }` or `for VAR in SOURCE .. RANGE_END [step STEP] { }`
struct For final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::for_;
  Identifier variable;
  ExprPtr source;     // the list, or the first value of a range
  ExprPtr range_end;  // null for a list loop; the last value (inclusive) of a range
  ExprPtr step;       // null unless `step` was written
  Block body;
  bool is_range() const { return range_end != nullptr; }
  explicit For(SourceRange r) : Stmt(static_kind, r) {}
};

// `if C { } else if C { } else { }` — flat: one branch per `if` / `else if`.
struct IfBranch {
  ExprPtr condition;
  Block body;
  SourceRange range{};  // from `if` (or `else`) through the block
};

struct If final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::if_;
  std::vector<IfBranch> branches;  // at least one
  std::optional<Block> else_block;
  explicit If(SourceRange r) : Stmt(static_kind, r) {}
};

struct Print final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::print;
  std::vector<ExprPtr> values;
  explicit Print(SourceRange r) : Stmt(static_kind, r) {}
};

// `expect COND` (only `value` set) or `expect VALUE ~= EXPECTED within TOLERANCE`.
struct Expect final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::expect;
  ExprPtr value;               // the condition, or the left side of `~=`
  ExprPtr expected;            // null for a plain `expect COND`
  ExprPtr tolerance;           // set iff expected is
  SourceRange approx_range{};  // the `~=` token when present
  bool is_approx() const { return expected != nullptr; }
  explicit Expect(SourceRange r) : Stmt(static_kind, r) {}
};

// A proc call used as a statement: `clip_in(c: harness.c1, f: clip_a)`.
struct CallStmt final : Stmt {
  static constexpr StmtKind static_kind = StmtKind::call;
  std::unique_ptr<Call> call;
  explicit CallStmt(SourceRange r) : Stmt(static_kind, r) {}
};

// An instruction: a statement that runs as an operation (runtime/sequencer.cpp), allowed only inside a
// task or proc. Each instruction's node derives from Instruction and lists what it is made of, for
// the AST dump (lang/ast_printer.cpp), in `void parts(auto& p) const`:
// p.operand(e) an operand, p.option(label, e), p.option(label, a, b) and p.option(label, list) an
// option dumped as "(label e)" / "(label a b)" / "(label e1 e2 ...)" when written, p.word(w) a word, p.name(n) the dump's head instead of the
// statement's name. The dump is "(name part part ...)".
struct Instruction : Stmt {
  using Stmt::Stmt;
};

// `grasp CLIP with HAND [offset VECTOR] [free about DIRECTION]`
struct Grasp final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::grasp;
  ExprPtr clip;
  ExprPtr hand;
  ExprPtr offset;            // null when absent
  ExprPtr free_about;        // null when absent; AxisLiteral or expression
  std::vector<ExprPtr> via;  // `via P, Q, ...`: points the hand passes through in order (empty when absent)
  explicit Grasp(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const {
    p.operand(clip).operand(hand).option("offset", offset).option("free-about", free_about).option("via", via);
  }
};

// `release HAND`
struct Release final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::release;
  ExprPtr hand;
  explicit Release(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const { p.operand(hand); }
};

enum class MoveMode { along, to };

// `move CLIP along PATH | to TARGET [tolerance FROM -> TO] [steps N]`
struct Move final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::move;
  ExprPtr clip;
  MoveMode mode = MoveMode::along;
  ExprPtr target;          // the path (along) or frame / point (to)
  ExprPtr tolerance_from;  // null when no `tolerance` (then tolerance_to is null too)
  ExprPtr tolerance_to;
  ExprPtr steps;             // null when absent
  std::vector<ExprPtr> via;  // `move ... to T via P, Q, ...`: points the clip passes through in order
  explicit Move(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const {
    p.name(mode == MoveMode::along ? "move-along" : "move-to")
        .operand(clip)
        .operand(target)
        .option("tolerance", tolerance_from, tolerance_to)
        .option("steps", steps)
        .option("via", via);
  }
};

// `support HAND on SURFACE [at POINT]`
struct Support final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::support;
  ExprPtr hand;
  ExprPtr surface;
  ExprPtr at;  // null when absent
  explicit Support(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const { p.operand(hand).operand(surface).option("at", at); }
};

// `snap CLIP into FIXTURE force FORCE [over LENGTH]`
struct Snap final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::snap;
  ExprPtr clip;
  ExprPtr fixture;
  ExprPtr force;
  ExprPtr over;  // null when absent
  explicit Snap(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const { p.operand(clip).operand(fixture).option("force", force).option("over", over); }
};

// `look at TARGET`
struct Look final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::look;
  ExprPtr target;
  explicit Look(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const { p.operand(target); }
};

// `wait DURATION`
struct Wait final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::wait;
  ExprPtr duration;
  explicit Wait(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const { p.operand(duration); }
};

// `feedback on` / `feedback off`
struct Feedback final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::feedback;
  bool on = true;
  SourceRange word_range{};
  explicit Feedback(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const { p.word(on ? "on" : "off"); }
};

enum class FeetMode { fixed, sliding };

// `feet fixed` / `feet sliding`
struct Feet final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::feet;
  FeetMode mode = FeetMode::fixed;
  SourceRange word_range{};
  explicit Feet(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto& p) const { p.word(mode == FeetMode::fixed ? "fixed" : "sliding"); }
};

// `reset`: the scene returns to its state before the run's first instruction (docs/language.md)
struct Reset final : Instruction {
  static constexpr StmtKind static_kind = StmtKind::reset;
  explicit Reset(SourceRange r) : Instruction(static_kind, r) {}
  void parts(auto&) const {}
};

// One parsed file.
struct Script {
  std::uint32_t file = 0;
  std::vector<StmtPtr> statements;
  std::vector<Comment> comments;  // every comment of the file, in source order
  SourceRange range{};            // the whole file
};

// ---------------------------------------------------------------------------------------------
// Names of operators and kinds (as written in source).

const char* expr_kind_name(ExprKind kind);
const char* stmt_kind_name(StmtKind kind);   // "import", "declaration", "grasp", ...
bool is_instruction(const Stmt& statement);  // its node derives from Instruction
const char* decl_kind_name(DeclKind kind);   // "manikin", "clip_group", ...
std::optional<DeclKind> decl_kind_from_name(std::string_view word);
const char* unary_op_text(UnaryOp op);    // "-", "+", "not"
const char* binary_op_text(BinaryOp op);  // "or", "and", "==", "+", "^", ...
// Binding strength per docs/language.md §6 (2 = or ... 9 = ^).
int binary_op_precedence(BinaryOp op);
bool is_comparison(BinaryOp op);

// The unit expression as canonical text: "kg/m^3", "N*m^2", "1/m", "%".
std::string unit_text(const UnitExpr& unit);
// A string as a literal of the language: in double quotes, with \" \\ \n \t escaped (docs/language.md §1).
std::string string_literal_text(const std::string& value);

// ---------------------------------------------------------------------------------------------
// Visiting: ast::visit(expr, f) calls f(const Concrete&) with the node's concrete type.

template <class F>
decltype(auto) visit(const Expr& e, F&& f) {
  switch (e.kind) {
    case ExprKind::number: return f(static_cast<const NumberLiteral&>(e));
    case ExprKind::string: return f(static_cast<const StringLiteral&>(e));
    case ExprKind::boolean: return f(static_cast<const BoolLiteral&>(e));
    case ExprKind::name: return f(static_cast<const Name&>(e));
    case ExprKind::axis: return f(static_cast<const AxisLiteral&>(e));
    case ExprKind::vector: return f(static_cast<const VectorLiteral&>(e));
    case ExprKind::list: return f(static_cast<const ListLiteral&>(e));
    case ExprKind::group: return f(static_cast<const Group&>(e));
    case ExprKind::call: return f(static_cast<const Call&>(e));
    case ExprKind::member: return f(static_cast<const Member&>(e));
    case ExprKind::index: return f(static_cast<const Index&>(e));
    case ExprKind::unary: return f(static_cast<const Unary&>(e));
    case ExprKind::binary: return f(static_cast<const Binary&>(e));
    case ExprKind::convert: break;
  }
  return f(static_cast<const Convert&>(e));
}

template <class F>
decltype(auto) visit(const Stmt& s, F&& f) {
  switch (s.kind) {
#define MARIONETTE_VISIT_STATEMENT(kind, node, name) \
  case StmtKind::kind: return f(static_cast<const node&>(s));
    MARIONETTE_STATEMENTS(MARIONETTE_VISIT_STATEMENT)
#undef MARIONETTE_VISIT_STATEMENT
  }
  __builtin_unreachable();  // a node's kind is one of the list's: set by its constructor
}

// Helper for visit with several lambdas: ast::visit(e, ast::overloaded{[](const Name&) {...}, ...}).
template <class... Ts>
struct overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
overloaded(Ts...) -> overloaded<Ts...>;

}  // namespace marionette::lang::ast
