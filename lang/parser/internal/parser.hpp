// Private to the parser (lang/parser.cpp, lang/parser/*.cpp): the recursive-descent Parser
// class and the helpers its parts share. parser.cpp: the entry points, tokens, diagnostics and
// nesting; statements.cpp: statements; instructions.cpp: the instructions (one parse function
// and one table row each); declarations.cpp: declarations and their properties;
// expressions.cpp: expressions and units.
#pragma once

#include <algorithm>
#include <charconv>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lang/lexer.hpp"
#include "lang/parser.hpp"
#include "lang/syntax_schema.hpp"
#include "lang/token.hpp"
#include "lang/units.hpp"

namespace marionette::lang::parsing {

using TK = TokenKind;

// Thrown after a diagnostic has been reported; caught where the parser resynchronises.
struct ParseError {};
// Thrown when the error limit is reached; caught at the top.
struct StopParsing {};

// An expression being built, with the height of its tree (to bound nesting).
struct PExpr {
  ast::ExprPtr e;
  int h = 1;
};

enum class Ctx {
  top,        // the top level of a file
  top_block,  // the block of a top-level for / if
  body,       // a task or proc body (and for / if inside one)
};

bool is_decl_keyword(TK k);
bool is_instruction_keyword(TK k);
// Keywords that begin a statement and cannot appear inside an expression.
bool is_statement_keyword(TK k);
// Words a misspelt statement keyword is compared against.
const std::vector<std::string>& statement_words();
ast::DeclKind decl_kind_of(TK k);
std::optional<ast::BinaryOp> infix_op(TK k);
bool is_integer_text(const std::string& s);

class Parser {
 public:
  Parser(const SourceFile& file, DiagnosticEngine& diagnostics, ParseOptions options);
  ~Parser() { flush_lexical(UINT32_MAX); }
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;
  std::unique_ptr<ast::Script> script();
  ast::ExprPtr whole_expression();
  // Whether parser/instructions.cpp has a parse function for the keyword `k`.
  static bool has_instruction_parser(TK k);

 private:
  // ------------------------------------------------------------------------------------------
  // Tokens (parser.cpp)

  bool skipping_newlines() const { return !nl_mode_.empty() && nl_mode_.back() != '{'; }
  const Token& peek();
  const Token& peek_n(std::size_t n);
  bool at(TK k) { return peek().kind == k; }
  bool at_word(std::string_view w);
  const Token& advance();
  bool accept(TK k);
  SourceRange range_of(const Token& t) const { return SourceRange{file_.id(), t.begin, t.end}; }
  SourceRange span(std::uint32_t begin) const { return SourceRange{file_.id(), begin, std::max(begin, prev_end_)}; }
  SourceRange point(std::uint32_t offset) const { return SourceRange{file_.id(), offset, offset}; }
  std::uint32_t line_of(std::uint32_t offset) const { return file_.line_column(offset).line; }
  bool crossed_newline();

  // ------------------------------------------------------------------------------------------
  // Diagnostics (parser.cpp)

  void flush_lexical(std::uint32_t up_to);
  Diagnostic& report(const char* code, SourceRange range, std::string message);
  int open_groups() const;
  [[noreturn]] void fail(const char* code, SourceRange range, std::string message);
  std::string describe(const Token& t) const;
  SourceRange found_range(const Token& t) const;
  [[noreturn]] void fail_found(const std::string& what);
  static const std::vector<std::string>& contextual_words();
  std::string contextual_hint() const;
  void check_misspelt_unit();
  void expect(TK k, const std::string& what);
  void expect_word(std::string_view w, const std::string& what);
  void expect_closer(TK closer, const Token& opener, const std::string& what_else);
  void synchronize();
  bool starts_statement(std::size_t i) const;

  // ------------------------------------------------------------------------------------------
  // Nesting (parser.cpp)

  struct DepthGuard {
    Parser& p;
    explicit DepthGuard(Parser& parser, std::uint32_t at) : p(parser) {
      if (++p.depth_ > kMaxNestingDepth) p.nesting_error(at);
    }
    ~DepthGuard() { --p.depth_; }
    DepthGuard(const DepthGuard&) = delete;
    DepthGuard& operator=(const DepthGuard&) = delete;
  };
  [[noreturn]] void nesting_error(std::uint32_t at);
  void check_height(int h, std::uint32_t at);
  // Newline mode: inside ( ) and [ ] line breaks are ignored; inside { } they separate statements.
  struct ModeGuard {
    Parser& p;
    bool active = true;
    ModeGuard(Parser& parser, char mode) : p(parser) { p.nl_mode_.push_back(mode); }
    void release() {
      if (active) p.nl_mode_.pop_back();
      active = false;
    }
    ~ModeGuard() { release(); }
    ModeGuard(const ModeGuard&) = delete;
    ModeGuard& operator=(const ModeGuard&) = delete;
  };

  // ------------------------------------------------------------------------------------------
  // Statements (parser/statements.cpp)

  void skip_terminators();
  void statement_list(std::vector<ast::StmtPtr>& out, Ctx ctx, const Token* opener);
  void unclosed_block(const Token& opener, const Token& found);
  void end_of_statement();
  ast::Block block(Ctx ctx, const std::string& after);
  bool body_without_brace() const;
  void misplaced(SourceRange at, std::string message) { report("misplaced-statement", at, std::move(message)); }
  ast::StmtPtr statement(Ctx ctx);
  ast::StmtPtr identifier_statement();
  ast::Identifier identifier_of(const Token& t) const { return ast::Identifier{t.text, range_of(t)}; }
  ast::Identifier name(const std::string& what);
  ast::StmtPtr import_statement();
  ast::StmtPtr task();
  ast::StmtPtr proc();
  ast::StmtPtr let();
  ast::StmtPtr for_statement(Ctx ctx);
  ast::StmtPtr if_statement(Ctx ctx);
  ast::StmtPtr print();
  ast::StmtPtr expect_statement();
  ast::ExprPtr operand(const std::string& what, std::initializer_list<std::string_view> words);
  bool starts_expression(const Token& t) const;
  void unknown_option(const char* instruction, const std::vector<std::string>& options);
  void once(const ast::ExprPtr& slot, const Token& word);
  void via_points(std::vector<ast::ExprPtr>& via);

  // ------------------------------------------------------------------------------------------
  // Instructions (parser/instructions.cpp): the parse function of the instruction keyword at the
  // cursor, from that file's table (the functions are members of Instructions, which it defines).

  ast::StmtPtr instruction();
  struct Instructions;

  // ------------------------------------------------------------------------------------------
  // Declarations (parser/declarations.cpp)

  static bool is_word(const Token& t) { return t.kind == TK::identifier || is_keyword(t.kind); }
  std::unique_ptr<ast::Declaration> declaration();
  std::string property_list_text(ast::DeclKind kind) const;
  void properties(ast::Declaration& d, bool in_block);
  void unknown_property(const ast::Declaration& d, bool in_block);
  ast::Property property(const PropertySyntax& syntax, bool in_block);
  void declaration_block(ast::Declaration& d);

  // ------------------------------------------------------------------------------------------
  // Expressions (parser/expressions.cpp)

  PExpr expression();
  PExpr binary(int min_prec);
  PExpr prefix(int min_prec);
  PExpr postfix();
  int arguments(std::vector<ast::Argument>& args, const Token& open);
  PExpr direction();
  PExpr primary();
  PExpr parenthesised();
  PExpr list();

  // ------------------------------------------------------------------------------------------
  // Units (parser/expressions.cpp)

  bool is_unit_token(const Token& t) const;
  bool unit_starts();
  ast::UnitExpr unit_expr();
  ast::UnitFactor unit_factor(bool divides);
  ast::UnitExpr unit_after_in();
  // ------------------------------------------------------------------------------------------
  // State

  const SourceFile& file_;
  DiagnosticEngine& diagnostics_;
  ParseOptions options_;
  std::vector<Diagnostic> lex_diagnostics_;
  std::size_t lex_next_ = 0;
  std::size_t errors_ = 0;  // reported by the parser
  std::vector<Token> tokens_;
  std::vector<ast::Comment> comments_;
  bool lexer_stopped_ = false;
  std::size_t pos_ = 0;
  std::size_t prev_index_ = 0;
  std::uint32_t prev_end_ = 0;
  std::vector<char> nl_mode_;
  int depth_ = 0;
  int block_depth_ = 0;
  int open_at_error_ = 0;
  bool implicit_end_ = false;  // a block was closed implicitly: the statement ends there
  ast::StmtPtr salvaged_;      // a `let` that failed after its name, kept (value null) by statement_list
  bool eof_reported_ = false;  // a block left open at the end of the file was reported
};

}  // namespace marionette::lang::parsing
