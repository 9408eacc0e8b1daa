#include "lang/ast.hpp"

#include <array>
#include <type_traits>

namespace marionette::lang::ast {

std::string_view Call::callee_name() const {
  if (const auto* n = callee ? callee->as<Name>() : nullptr) return n->id.name;
  return {};
}

const Property* Declaration::property(std::string_view property_name) const {
  for (const auto& p : properties) {
    if (p.name.name == property_name) return &p;
  }
  return nullptr;
}

const char* expr_kind_name(ExprKind kind) {
  switch (kind) {
    case ExprKind::number: return "number";
    case ExprKind::string: return "string";
    case ExprKind::boolean: return "bool";
    case ExprKind::name: return "name";
    case ExprKind::axis: return "axis";
    case ExprKind::vector: return "vector";
    case ExprKind::list: return "list";
    case ExprKind::group: return "group";
    case ExprKind::call: return "call";
    case ExprKind::member: return "member";
    case ExprKind::index: return "index";
    case ExprKind::unary: return "unary";
    case ExprKind::binary: return "binary";
    case ExprKind::convert: return "convert";
  }
  return "expression";
}

const char* stmt_kind_name(StmtKind kind) {
  switch (kind) {
#define MARIONETTE_STATEMENT_NAME(kind, node, name) \
  case StmtKind::kind: return name;
    MARIONETTE_STATEMENTS(MARIONETTE_STATEMENT_NAME)
#undef MARIONETTE_STATEMENT_NAME
  }
  return "statement";
}

bool is_instruction(const Stmt& statement) {
  return visit(statement,
               [](const auto& node) { return std::is_base_of_v<Instruction, std::decay_t<decltype(node)>>; });
}

namespace {
constexpr std::array<std::pair<DeclKind, const char*>, 19> kDeclKindNames{{
    {DeclKind::manikin, "manikin"}, {DeclKind::manikin_model, "manikin_model"},
    {DeclKind::floor, "floor"},     {DeclKind::box, "box"},
    {DeclKind::sphere, "sphere"},   {DeclKind::cylinder, "cylinder"},
    {DeclKind::capsule, "capsule"}, {DeclKind::plane, "plane"},
    {DeclKind::mesh, "mesh"},       {DeclKind::surface, "surface"},
    {DeclKind::fixture, "fixture"}, {DeclKind::material, "material"},
    {DeclKind::cable, "cable"},     {DeclKind::segment, "segment"},
    {DeclKind::clip, "clip"},       {DeclKind::clip_group, "clip_group"},
    {DeclKind::path, "path"},       {DeclKind::frame, "frame"},
    {DeclKind::scene, "scene"},
}};
}  // namespace

const char* decl_kind_name(DeclKind kind) {
  for (const auto& [k, name] : kDeclKindNames) {
    if (k == kind) return name;
  }
  return "declaration";
}

std::optional<DeclKind> decl_kind_from_name(std::string_view word) {
  for (const auto& [k, name] : kDeclKindNames) {
    if (word == name) return k;
  }
  return std::nullopt;
}

const char* unary_op_text(UnaryOp op) {
  switch (op) {
    case UnaryOp::negate: return "-";
    case UnaryOp::plus: return "+";
    case UnaryOp::logical_not: return "not";
  }
  return "?";
}

const char* binary_op_text(BinaryOp op) {
  switch (op) {
    case BinaryOp::logical_or: return "or";
    case BinaryOp::logical_and: return "and";
    case BinaryOp::equal: return "==";
    case BinaryOp::not_equal: return "!=";
    case BinaryOp::less: return "<";
    case BinaryOp::less_equal: return "<=";
    case BinaryOp::greater: return ">";
    case BinaryOp::greater_equal: return ">=";
    case BinaryOp::add: return "+";
    case BinaryOp::subtract: return "-";
    case BinaryOp::multiply: return "*";
    case BinaryOp::divide: return "/";
    case BinaryOp::power: return "^";
  }
  return "?";
}

int binary_op_precedence(BinaryOp op) {
  switch (op) {
    case BinaryOp::logical_or: return 2;
    case BinaryOp::logical_and: return 3;
    case BinaryOp::equal:
    case BinaryOp::not_equal:
    case BinaryOp::less:
    case BinaryOp::less_equal:
    case BinaryOp::greater:
    case BinaryOp::greater_equal: return 5;
    case BinaryOp::add:
    case BinaryOp::subtract: return 6;
    case BinaryOp::multiply:
    case BinaryOp::divide: return 7;
    case BinaryOp::power: return 9;
  }
  return 0;
}

bool is_comparison(BinaryOp op) { return binary_op_precedence(op) == 5; }

std::string string_literal_text(const std::string& value) {
  std::string out = "\"";
  for (char c : value) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default: out += c;
    }
  }
  out += '"';
  return out;
}

std::string unit_text(const UnitExpr& unit) {
  std::string out;
  bool first = true;
  for (const auto& f : unit.factors) {
    if (!first) out += f.divides ? "/" : "*";
    first = false;
    out += f.name;
    if (f.has_exponent) {
      out += '^';
      out += std::to_string(f.exponent);
    }
  }
  return out;
}

}  // namespace marionette::lang::ast
