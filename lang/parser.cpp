// The parser's entry points and its core: tokens, diagnostics (with the lexer's, in source order),
// resynchronisation, nesting limits. The grammar areas are in lang/parser/ (internal/parser.hpp).
#include "lang/parser.hpp"

#include "lang/parser/internal/parser.hpp"

namespace marionette::lang {

namespace parsing {

// A declaration keyword is one lang/syntax_schema.cpp has a declaration kind for.
bool is_decl_keyword(TK k) {
  const Keyword* kw = keyword(k);
  return kw && find_decl_syntax(kw->spelling) != nullptr;
}

bool is_instruction_keyword(TK k) {
  const Keyword* kw = keyword(k);
  return kw && kw->role == KeywordRole::instruction;
}

// Keywords that begin a statement and cannot appear inside an expression.
bool is_statement_keyword(TK k) {
  if (is_instruction_keyword(k)) return true;
  if (is_decl_keyword(k)) return k != TK::kw_frame;  // frame(...) is also a constructor call
  switch (k) {
    case TK::kw_import:
    case TK::kw_task:
    case TK::kw_proc:
    case TK::kw_let:
    case TK::kw_if:
    case TK::kw_for:
    case TK::kw_print:
    case TK::kw_expect: return true;
    default: return false;
  }
}

// Words a misspelt statement keyword is compared against: `import`, the top-level declarations,
// the core statements, then every instruction (MARIONETTE_KEYWORDS).
const std::vector<std::string>& statement_words() {
  static const std::vector<std::string> words = [] {
    std::vector<std::string> w{"import"};
    for (const DeclSyntax& d : decl_syntaxes())
      if (d.top_level) w.emplace_back(d.keyword);
    for (const char* core : {"task", "proc", "let", "if", "for", "print", "expect"}) w.emplace_back(core);
    for (const Keyword& k : keywords()) {
      if (k.role == KeywordRole::instruction) w.emplace_back(k.spelling);
    }
    return w;
  }();
  return words;
}

// Precondition: is_decl_keyword(k).
ast::DeclKind decl_kind_of(TK k) {
  const Keyword* kw = keyword(k);
  const DeclSyntax* d = kw ? find_decl_syntax(kw->spelling) : nullptr;
  return d ? d->kind : ast::DeclKind::frame;
}

std::optional<ast::BinaryOp> infix_op(TK k) {
  switch (k) {
    case TK::kw_or: return ast::BinaryOp::logical_or;
    case TK::kw_and: return ast::BinaryOp::logical_and;
    case TK::equal_equal: return ast::BinaryOp::equal;
    case TK::not_equal: return ast::BinaryOp::not_equal;
    case TK::less: return ast::BinaryOp::less;
    case TK::less_equal: return ast::BinaryOp::less_equal;
    case TK::greater: return ast::BinaryOp::greater;
    case TK::greater_equal: return ast::BinaryOp::greater_equal;
    case TK::plus: return ast::BinaryOp::add;
    case TK::minus: return ast::BinaryOp::subtract;
    case TK::star: return ast::BinaryOp::multiply;
    case TK::slash: return ast::BinaryOp::divide;
    case TK::caret: return ast::BinaryOp::power;
    default: return std::nullopt;
  }
}

bool is_integer_text(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

Parser::Parser(const SourceFile& file, DiagnosticEngine& diagnostics, ParseOptions options)
    : file_(file), diagnostics_(diagnostics), options_(options) {
  // The lexer's diagnostics are held back and merged with the parser's in source order.
  SourceManager no_sources;
  DiagnosticEngine lexical(no_sources);
  LexResult lexed = lex(file, lexical, kMaxSyntaxErrors);
  tokens_ = std::move(lexed.tokens);
  comments_ = std::move(lexed.comments);
  lexer_stopped_ = lexed.error_count > kMaxSyntaxErrors;
  lex_diagnostics_ = lexical.diagnostics();
}

std::unique_ptr<ast::Script> Parser::script() {
  auto s = std::make_unique<ast::Script>();
  s->file = file_.id();
  s->range = SourceRange{file_.id(), 0, static_cast<std::uint32_t>(file_.text().size())};
  try {
    statement_list(s->statements, Ctx::top, nullptr);
  } catch (const StopParsing&) {
  } catch (const ParseError&) {}
  s->comments = std::move(comments_);
  return s;
}

ast::ExprPtr Parser::whole_expression() {
  try {
    skip_terminators();
    PExpr e = expression();
    skip_terminators();
    if (peek().kind != TK::end_of_file) fail_found("the end of the expression");
    return std::move(e.e);
  } catch (const StopParsing&) {
  } catch (const ParseError&) {}
  return nullptr;
}

const Token& Parser::peek() {
  if (skipping_newlines()) {
    while (tokens_[pos_].kind == TK::newline) ++pos_;
  }
  return tokens_[pos_];
}

// The n-th token after the current one (n = 0 is peek()).
const Token& Parser::peek_n(std::size_t n) {
  std::size_t i = (peek(), pos_);
  const bool skip = skipping_newlines();
  while (n > 0 && tokens_[i].kind != TK::end_of_file) {
    ++i;
    if (skip) {
      while (tokens_[i].kind == TK::newline) ++i;
    }
    --n;
  }
  return tokens_[i];
}

bool Parser::at_word(std::string_view w) {
  const Token& t = peek();
  return t.kind == TK::identifier && t.text == w;
}

const Token& Parser::advance() {
  const Token& t = peek();
  if (t.kind == TK::newline) {
    ++pos_;  // a line end is not "the previous token" of what follows
  } else if (t.kind != TK::end_of_file) {
    prev_index_ = pos_;
    prev_end_ = t.end;
    ++pos_;
  }
  return t;
}

bool Parser::accept(TK k) {
  if (!at(k)) return false;
  advance();
  return true;
}

// Whether a line break lies between the last consumed token and the current one.
bool Parser::crossed_newline() {
  peek();
  return pos_ > 0 && tokens_[pos_ - 1].kind == TK::newline && prev_index_ < pos_ - 1;
}

void Parser::flush_lexical(std::uint32_t up_to) {
  while (lex_next_ < lex_diagnostics_.size() && lex_diagnostics_[lex_next_].range.begin <= up_to) {
    diagnostics_.add(lex_diagnostics_[lex_next_++]);
  }
}

Diagnostic& Parser::report(const char* code, SourceRange range, std::string message) {
  if (lexer_stopped_ && tokens_[pos_].kind == TK::end_of_file) throw StopParsing{};
  if (tokens_[pos_].kind == TK::error && std::string_view(code) == "syntax") {
    // The trouble is the lexer's, already reported: say nothing more about this statement.
    open_at_error_ = open_groups();
    throw ParseError{};
  }
  flush_lexical(range.begin);
  if (errors_ + lex_diagnostics_.size() >= kMaxSyntaxErrors) {
    flush_lexical(UINT32_MAX);
    if (!lexer_stopped_) {
      diagnostics_.error("too-many-errors", range, "too many errors; stopping here");
    }
    throw StopParsing{};
  }
  ++errors_;
  return diagnostics_.error(code, range, std::move(message));
}

// The number of '(' and '[' open in the current statement (innermost block).
int Parser::open_groups() const {
  int n = 0;
  for (auto it = nl_mode_.rbegin(); it != nl_mode_.rend() && *it != '{'; ++it) ++n;
  return n;
}

[[noreturn]] void Parser::fail(const char* code, SourceRange range, std::string message) {
  report(code, range, std::move(message));
  open_at_error_ = open_groups();
  throw ParseError{};
}

std::string Parser::describe(const Token& t) const {
  switch (t.kind) {
    case TK::identifier:
    case TK::number: return "'" + t.text + "'";
    case TK::string: return "a string";
    default:
      if (is_keyword(t.kind)) return "'" + t.text + "'";
      return token_kind_spelling(t.kind);
  }
}

// The range to point at for "found X": the token, or just after the previous token when the
// statement ended.
SourceRange Parser::found_range(const Token& t) const {
  if (t.kind == TK::newline || t.kind == TK::end_of_file) return point(prev_end_);
  return range_of(t);
}

// "expected WHAT, found X" at the current token. An error token was already reported by the
// lexer: then nothing more is said.
[[noreturn]] void Parser::fail_found(const std::string& what) {
  const Token& t = peek();
  if (t.kind == TK::error) {
    open_at_error_ = open_groups();
    throw ParseError{};
  }
  check_misspelt_unit();
  if (t.kind == TK::approx) {
    fail("syntax", range_of(t), "'~=' is only allowed in 'expect A ~= B within TOLERANCE'");
  }
  fail("syntax", found_range(t), "expected " + what + ", found " + describe(t) + contextual_hint());
}

// The words that may follow a number in some statement (`step 5 mm`, `steps 20`, `over 10 mm`).
const std::vector<std::string>& Parser::contextual_words() {
  static const std::vector<std::string> words{"with",  "offset", "free", "about", "over",   "step",
                                              "steps", "on",     "off",  "fixed", "sliding"};
  return words;
}

// "; did you mean 'step'?" for a name right after a number that is close to a contextual word
// (`3 stepp 1`), else "".
std::string Parser::contextual_hint() const {
  const Token& t = tokens_[pos_];
  if (t.kind != TK::identifier || tokens_[prev_index_].kind != TK::number || prev_index_ + 1 != pos_) return "";
  const std::string m = closest_match(t.text, contextual_words());
  return m.empty() ? "" : "; did you mean '" + m + "'?";
}

// A misspelt unit right after a number or vector: `12 mmm`. A name directly after a number (on
// its line) that is neither a unit nor close to a contextual word can only be meant as a unit:
// `3 inch` is an unknown unit, not a statement that goes on.
void Parser::check_misspelt_unit() {
  const Token& t = peek();
  const TK before = tokens_[prev_index_].kind;
  if (t.kind != TK::identifier || (before != TK::number && before != TK::rparen) || prev_index_ + 1 != pos_) return;
  if (is_unit_name(t.text)) {
    fail("syntax", range_of(t),
         "unexpected unit '" + t.text + "': a unit must follow a number or a vector literal directly");
  }
  const std::string unit = closest_match(t.text, unit_names());
  if (!unit.empty()) {
    fail("unknown-unit", range_of(t), "unknown unit '" + t.text + "'; did you mean '" + unit + "'?");
  }
  const std::vector<std::string>& contextual = contextual_words();
  if (before == TK::number && std::find(contextual.begin(), contextual.end(), t.text) == contextual.end() &&
      closest_match(t.text, contextual).empty()) {
    fail("unknown-unit", range_of(t), "unknown unit '" + t.text + "'");
  }
}

void Parser::expect(TK k, const std::string& what) {
  if (!accept(k)) fail_found(what);
}

void Parser::expect_word(std::string_view w, const std::string& what) {
  if (at_word(w)) {
    advance();
    return;
  }
  fail_found(what);
}

// The closer of a group: `)` `]` `}`. When the group was left open at the end of the line (or
// of the file), the error says so and points at the opener.
void Parser::expect_closer(TK closer, const Token& opener, const std::string& what_else) {
  if (accept(closer)) return;
  const Token& t = peek();
  if (t.kind == TK::error) {
    open_at_error_ = open_groups();
    throw ParseError{};
  }
  const std::string closer_text = token_kind_spelling(closer);
  const std::string opener_text = token_kind_spelling(opener.kind);
  const bool left_open = t.kind == TK::end_of_file || t.kind == TK::rbrace || crossed_newline() ||
                         (is_statement_keyword(t.kind) && peek_n(1).kind != TK::colon);
  if (left_open) {
    Diagnostic& d = report("unclosed-delimiter", point(prev_end_),
                           "expected " + closer_text + " to close " + opener_text + " opened at line " +
                               std::to_string(line_of(opener.begin)));
    d.notes.push_back(DiagnosticNote{opener_text + " opened here", range_of(opener)});
    // Resume at the end of the line where the group was left open.
    if (t.kind != TK::end_of_file && t.kind != TK::rbrace) pos_ = prev_index_ + 1;
    open_at_error_ = 0;
    throw ParseError{};
  }
  check_misspelt_unit();
  Diagnostic& d =
      report("syntax", found_range(t),
             "expected " + (what_else.empty() ? "" : what_else + " or ") + closer_text + " to close " + opener_text +
                 " opened at line " + std::to_string(line_of(opener.begin)) + ", found " + describe(t));
  d.notes.push_back(DiagnosticNote{opener_text + " opened here", range_of(opener)});
  open_at_error_ = open_groups();
  throw ParseError{};
}

// Skips to the end of the statement in which an error occurred: the next line break, ';' or
// unmatched '}' outside brackets opened in it. A line break inside brackets ends it anyway
// when the next line starts a statement (the bracket was probably never closed).
void Parser::synchronize() {
  int groups = open_at_error_;
  int braces = 0;
  open_at_error_ = 0;
  while (true) {
    const Token& t = tokens_[pos_];
    switch (t.kind) {
      case TK::end_of_file: return;
      case TK::lparen:
      case TK::lbracket: ++groups; break;
      case TK::rparen:
      case TK::rbracket:
        if (groups > 0) --groups;
        break;
      case TK::lbrace:
        ++braces;
        groups = 0;
        break;
      case TK::rbrace:
        if (braces == 0) return;
        --braces;
        break;
      case TK::semicolon:
        if (groups == 0 && braces == 0) return;
        break;
      case TK::newline:
        // A line that starts with '{' still belongs to the broken statement (`if a` / `{`).
        if (braces == 0 && tokens_[pos_ + 1].kind != TK::lbrace && (groups == 0 || starts_statement(pos_ + 1))) return;
        break;
      default: break;
    }
    ++pos_;
  }
}

bool Parser::starts_statement(std::size_t i) const {
  const TK k = tokens_[i].kind;
  return is_statement_keyword(k) && tokens_[i + 1].kind != TK::colon;
}

[[noreturn]] void Parser::nesting_error(std::uint32_t at) {
  fail("nesting-too-deep", point(at),
       "nesting too deep: blocks and expressions may nest at most " + std::to_string(kMaxNestingDepth) + " levels");
}

void Parser::check_height(int h, std::uint32_t at) {
  if (block_depth_ + h > kMaxNestingDepth) nesting_error(at);
}

}  // namespace parsing

using parsing::Parser;

std::unique_ptr<ast::Script> parse(const SourceFile& file, DiagnosticEngine& diagnostics, const ParseOptions& options) {
  try {
    return Parser(file, diagnostics, options).script();
  } catch (...) {
    // Only std::bad_alloc could get here; still honour "never throws".
    auto s = std::make_unique<ast::Script>();
    s->file = file.id();
    return s;
  }
}

std::unique_ptr<ast::Script> parse_snippet(const SourceFile& file, DiagnosticEngine& diagnostics) {
  ParseOptions options;
  options.instructions_at_top_level = true;
  return parse(file, diagnostics, options);
}

ast::ExprPtr parse_expression(const SourceFile& file, DiagnosticEngine& diagnostics) {
  try {
    return Parser(file, diagnostics, ParseOptions{}).whole_expression();
  } catch (...) {
    return nullptr;
  }
}

}  // namespace marionette::lang
