// The parser's statements: statement lists and blocks, task / proc / let / for / if / print /
// expect, and the helpers the instructions share (parser/instructions.cpp).
#include "lang/parser/internal/parser.hpp"

namespace marionette::lang::parsing {

void Parser::skip_terminators() {
  while (at(TK::newline) || at(TK::semicolon)) advance();
}

void Parser::statement_list(std::vector<ast::StmtPtr>& out, Ctx ctx, const Token* opener) {
  while (true) {
    skip_terminators();
    const Token& t = peek();
    if (t.kind == TK::end_of_file) {
      if (opener) unclosed_block(*opener, t);
      return;
    }
    if (t.kind == TK::rbrace) {
      if (opener) return;
      report("syntax", range_of(t), "unexpected '}': there is no open '{' to close");
      advance();
      continue;
    }
    if (opener && ctx == Ctx::body && (t.kind == TK::kw_task || t.kind == TK::kw_proc || t.kind == TK::kw_import)) {
      // A task inside a task: the previous block was most likely never closed.
      unclosed_block(*opener, t);
      return;
    }
    const std::size_t start = pos_;
    const std::size_t built = out.size();
    try {
      ast::StmtPtr s = statement(ctx);
      if (s) out.push_back(std::move(s));
      end_of_statement();
    } catch (const ParseError&) {
      if (salvaged_) {
        out.push_back(std::move(salvaged_));
      } else if (out.size() > built) {
        // Trailing junk after a `let` (`let a = 3 inch`): its value is not what was meant, so
        // the name stays bound without one (no cascade from the wrong value's type).
        if (auto* l = out.back()->as<ast::Let>()) l->value = nullptr;
      }
      implicit_end_ = false;
      synchronize();
      if (pos_ == start && tokens_[pos_].kind != TK::end_of_file && tokens_[pos_].kind != TK::rbrace) ++pos_;
    }
  }
}

void Parser::unclosed_block(const Token& opener, const Token& found) {
  implicit_end_ = true;
  if (found.kind == TK::end_of_file) {
    // Only the innermost of several blocks left open at the end of the file is reported.
    if (eof_reported_) return;
    eof_reported_ = true;
  }
  const SourceRange at = found.kind == TK::end_of_file ? point(prev_end_) : point(found.begin);
  Diagnostic& d = report("unclosed-delimiter", at,
                         "expected '}' to close '{' opened at line " + std::to_string(line_of(opener.begin)) +
                             (found.kind == TK::end_of_file ? "" : ", found " + describe(found)));
  d.notes.push_back(DiagnosticNote{"'{' opened here", range_of(opener)});
  implicit_end_ = true;
}

void Parser::end_of_statement() {
  if (implicit_end_) {
    implicit_end_ = false;
    return;
  }
  const TK k = peek().kind;
  if (k == TK::newline || k == TK::semicolon || k == TK::rbrace || k == TK::end_of_file) return;
  fail_found("the end of the statement");
}

// A `{ statements }` block; `ctx` is the context of the statements inside.
ast::Block Parser::block(Ctx ctx, const std::string& after) {
  ast::Block b;
  const bool braceless = !at(TK::lbrace) && body_without_brace();
  if (!at(TK::lbrace) && !braceless) fail_found("'{' " + after);
  if (braceless) {
    // `task t` NEWLINE body `}`: one error, then the lines up to the unmatched '}' are the body.
    report("syntax", found_range(peek()), "expected '{' " + after + ", found " + describe(peek()));
  }
  DepthGuard depth(*this, peek().begin);  // before the '{', so that recovery skips the whole block
  const Token& opener = braceless ? tokens_[pos_] : advance();
  const std::uint32_t begin = opener.begin;
  ModeGuard mode(*this, '{');
  ++block_depth_;
  struct BlockDepth {
    int& d;
    ~BlockDepth() { --d; }
  } restore{block_depth_};
  statement_list(b.statements, ctx, &opener);
  if (at(TK::rbrace)) advance();
  b.range = span(begin);
  return b;
}

// At a line end where a top-level block's '{' is missing: whether the lines that follow look
// like its body, i.e. an unmatched '}' comes before the end of the file and before any `task`,
// `proc`, `import` or top-level declaration outside braces. Nested blocks are not guessed at:
// there the '}' found might close the enclosing block.
bool Parser::body_without_brace() const {
  if (tokens_[pos_].kind != TK::newline || block_depth_ != 0) return false;
  int braces = 0;
  bool line_start = true;
  for (std::size_t i = pos_; tokens_[i].kind != TK::end_of_file; ++i) {
    const TK k = tokens_[i].kind;
    if (k == TK::newline) {
      line_start = true;
      continue;
    }
    if (braces == 0 && line_start &&
        (k == TK::kw_task || k == TK::kw_proc || k == TK::kw_import ||
         (is_decl_keyword(k) && tokens_[i + 1].kind != TK::lparen))) {
      return false;
    }
    line_start = false;
    if (k == TK::lbrace) ++braces;
    if (k == TK::rbrace && braces-- == 0) return true;
  }
  return false;
}

ast::StmtPtr Parser::statement(Ctx ctx) {
  const Token& t = peek();
  const TK k = t.kind;
  if (is_decl_keyword(k)) {
    const ast::DeclKind kind = decl_kind_of(k);
    if (!decl_syntax(kind).top_level) {
      misplaced(range_of(t),
                std::string("a '") + ast::decl_kind_name(kind) + "' declaration belongs inside a cable's { } block");
    } else if (ctx != Ctx::top) {
      misplaced(range_of(t), std::string("declarations are only allowed at the top level of a file, not inside a "
                                         "block ('") +
                                 ast::decl_kind_name(kind) + "')");
    }
    return declaration();
  }
  if (is_instruction_keyword(k)) {
    if (ctx != Ctx::body && !options_.instructions_at_top_level)
      misplaced(range_of(t), "'" + t.text + "' is an instruction: it is only allowed inside a task or proc");
    return instruction();
  }
  switch (k) {
    case TK::kw_import:
      if (ctx != Ctx::top) misplaced(range_of(t), "'import' is only allowed at the top level of a file");
      return import_statement();
    case TK::kw_task:
      if (ctx != Ctx::top) misplaced(range_of(t), "'task' is only allowed at the top level of a file");
      return task();
    case TK::kw_proc:
      if (ctx != Ctx::top) misplaced(range_of(t), "'proc' is only allowed at the top level of a file");
      return proc();
    case TK::kw_let: return let();
    case TK::kw_for: return for_statement(ctx);
    case TK::kw_if: return if_statement(ctx);
    case TK::kw_print: return print();
    case TK::kw_expect: return expect_statement();
    case TK::kw_else:
      fail("syntax", range_of(t),
           "'else' without 'if' (an 'else' goes on the line of the '}' that closes the if block)");
    case TK::identifier: return identifier_statement();
    default: break;
  }
  if (k == TK::error) fail_found("a statement");
  fail("syntax", found_range(t), "expected a statement, found " + describe(t));
}

ast::StmtPtr Parser::identifier_statement() {
  const Token& t = peek();
  const std::uint32_t begin = t.begin;
  if (peek_n(1).kind == TK::assign) {
    auto s = std::make_unique<ast::Assign>(range_of(t));
    s->target = identifier_of(advance());
    advance();  // '='
    s->value = expression().e;
    s->range = span(begin);
    return s;
  }
  const TK next = peek_n(1).kind;
  if (next != TK::lparen && next != TK::dot && next != TK::lbracket) {
    const std::string suggestion = closest_match(t.text, statement_words());
    if (!suggestion.empty()) {
      fail("syntax", range_of(t), "unknown statement '" + t.text + "'; did you mean '" + suggestion + "'?");
    }
  }
  PExpr e = expression();
  if (at(TK::assign)) {
    fail("syntax", e.e->range,
         "cannot assign to '" + std::string(file_.text().substr(e.e->range.begin, e.e->range.end - e.e->range.begin)) +
             "': only a name bound with 'let' can be assigned");
  }
  if (e.e->kind != ast::ExprKind::call) {
    fail("syntax", e.e->range,
         "expected a statement; an expression on its own is not one (a statement that starts with a name is "
         "an assignment 'NAME = ...' or a call 'NAME(...)')");
  }
  auto s = std::make_unique<ast::CallStmt>(e.e->range);
  s->call.reset(static_cast<ast::Call*>(e.e.release()));
  return s;
}

// A name being declared or bound: an identifier, not a reserved word.
ast::Identifier Parser::name(const std::string& what) {
  const Token& t = peek();
  if (t.kind == TK::identifier) return identifier_of(advance());
  if (is_keyword(t.kind)) {
    fail("syntax", range_of(t), "expected " + what + ", found '" + t.text + "', which is a reserved word");
  }
  fail_found(what);
}

ast::StmtPtr Parser::import_statement() {
  const Token& kw = advance();
  auto s = std::make_unique<ast::Import>(range_of(kw));
  if (!at(TK::string)) fail_found("a module name or file path in double quotes after 'import'");
  const Token& path = advance();
  s->path = path.text;
  s->path_range = range_of(path);
  s->range = span(kw.begin);
  return s;
}

ast::StmtPtr Parser::task() {
  const Token& kw = advance();
  auto s = std::make_unique<ast::Task>(range_of(kw));
  s->name = name("a task name after 'task'");
  s->body = block(Ctx::body, "to begin the task body");
  s->range = span(kw.begin);
  return s;
}

ast::StmtPtr Parser::proc() {
  const Token& kw = advance();
  auto s = std::make_unique<ast::Proc>(range_of(kw));
  s->name = name("a proc name after 'proc'");
  if (!at(TK::lparen)) fail_found("'(' and the parameters of proc '" + s->name.name + "'");
  const Token& open = advance();
  {
    ModeGuard mode(*this, '(');
    while (!at(TK::rparen)) {
      ast::Param p;
      p.name = name("a parameter name");
      if (accept(TK::colon)) p.default_value = expression().e;
      p.range = span(p.name.range.begin);
      s->params.push_back(std::move(p));
      if (!accept(TK::comma)) break;
    }
    expect_closer(TK::rparen, open, "','");
  }
  s->body = block(Ctx::body, "to begin the body of proc '" + s->name.name + "'");
  s->range = span(kw.begin);
  return s;
}

ast::StmtPtr Parser::let() {
  const Token& kw = advance();
  auto s = std::make_unique<ast::Let>(range_of(kw));
  s->name = name("a name after 'let'");
  try {
    expect(TK::assign, "'=' after 'let " + s->name.name + "'");
    s->value = expression().e;
  } catch (const ParseError&) {
    // The name stays bound (with no value) so that its uses raise no second error.
    s->value = nullptr;
    s->range = span(kw.begin);
    salvaged_ = std::move(s);
    throw;
  }
  s->range = span(kw.begin);
  return s;
}

ast::StmtPtr Parser::for_statement(Ctx ctx) {
  const Token& kw = advance();
  auto s = std::make_unique<ast::For>(range_of(kw));
  s->variable = name("a loop variable after 'for'");
  expect(TK::kw_in, "'in' after 'for " + s->variable.name + "'");
  s->source = expression().e;
  if (accept(TK::dot_dot)) {
    s->range_end = expression().e;
    if (at_word("step")) {
      advance();
      s->step = expression().e;
    }
  }
  s->body = block(ctx == Ctx::top ? Ctx::top_block : ctx, "to begin the loop body");
  s->range = span(kw.begin);
  return s;
}

ast::StmtPtr Parser::if_statement(Ctx ctx) {
  const Token& kw = advance();
  auto s = std::make_unique<ast::If>(range_of(kw));
  const Ctx inner = ctx == Ctx::top ? Ctx::top_block : ctx;
  std::uint32_t branch_begin = kw.begin;
  while (true) {
    ast::IfBranch branch;
    branch.condition = expression().e;
    branch.body = block(inner, "after the condition of 'if'");
    branch.range = span(branch_begin);
    s->branches.push_back(std::move(branch));
    if (!at(TK::kw_else)) {
      if (at(TK::newline) && tokens_[pos_ + 1].kind == TK::kw_else) {
        ++pos_;  // resynchronise after the 'else' line
        fail("syntax", range_of(tokens_[pos_]),
             "'else' must be on the same line as the '}' that closes the 'if' block");
      }
      break;
    }
    const Token& else_kw = advance();
    if (accept(TK::kw_if)) {
      branch_begin = else_kw.begin;
      continue;
    }
    s->else_block = block(inner, "or 'if' after 'else'");
    break;
  }
  s->range = span(kw.begin);
  return s;
}

ast::StmtPtr Parser::print() {
  const Token& kw = advance();
  auto s = std::make_unique<ast::Print>(range_of(kw));
  do {
    s->values.push_back(expression().e);
  } while (accept(TK::comma));
  s->range = span(kw.begin);
  return s;
}

ast::StmtPtr Parser::expect_statement() {
  const Token& kw = advance();
  auto s = std::make_unique<ast::Expect>(range_of(kw));
  s->value = expression().e;
  if (at(TK::approx)) {
    s->approx_range = range_of(advance());
    s->expected = expression().e;
    expect(TK::kw_within, "'within' and a tolerance after 'expect A ~= B'");
    s->tolerance = expression().e;
  }
  s->range = span(kw.begin);
  return s;
}

// An instruction operand. A contextual word of the instruction in its place (`grasp with h`)
// means the operand is missing.
ast::ExprPtr Parser::operand(const std::string& what, std::initializer_list<std::string_view> words) {
  const Token& t = peek();
  if (t.kind == TK::identifier) {
    for (auto w : words) {
      if (t.text == w) fail("syntax", range_of(t), "expected " + what + ", found '" + t.text + "'");
    }
  }
  if (!starts_expression(t)) fail_found(what);
  return expression().e;
}

bool Parser::starts_expression(const Token& t) const {
  switch (t.kind) {
    case TK::identifier:
    case TK::number:
    case TK::string:
    case TK::kw_true:
    case TK::kw_false:
    case TK::kw_not:
    case TK::lparen:
    case TK::lbracket:
    case TK::minus:
    case TK::plus:
    case TK::kw_frame:
    case TK::kw_force:
    case TK::kw_floor: return true;
    default: return false;
  }
}

// Reports an unknown option word of an instruction with a suggestion, if the current token is a
// name; otherwise returns.
void Parser::unknown_option(const char* instruction, const std::vector<std::string>& options) {
  const Token& t = peek();
  if (t.kind != TK::identifier && !is_keyword(t.kind)) return;
  const std::string m = closest_match(t.text, options);
  if (!m.empty()) {
    fail("syntax", range_of(t), "unknown option '" + t.text + "' for '" + instruction + "'; did you mean '" + m + "'?");
  }
}

void Parser::once(const ast::ExprPtr& slot, const Token& word) {
  if (slot) fail("syntax", range_of(word), "'" + word.text + "' is given twice");
}

// `via P [, Q ...]` of grasp and move ... to: one or more points, separated by commas.
void Parser::via_points(std::vector<ast::ExprPtr>& via) {
  const Token& w = advance();
  if (!via.empty()) fail("syntax", range_of(w), "'via' is given twice; list every via point after one 'via'");
  do {
    via.push_back(operand("a via point (a length vector) after 'via'", {}));
  } while (accept(TK::comma));
}

}  // namespace marionette::lang::parsing
