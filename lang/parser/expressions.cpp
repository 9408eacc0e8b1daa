// The parser's expressions (precedence climbing: binary, prefix, postfix, primary; calls,
// lists, directions) and unit expressions.
#include "lang/parser/internal/parser.hpp"

namespace marionette::lang::parsing {

// expr = logic_or [ "in" unit_expr ]
PExpr Parser::expression() {
  PExpr e = binary(0);
  if (at(TK::kw_in)) {
    advance();
    const std::uint32_t begin = e.e->range.begin;
    auto c = std::make_unique<ast::Convert>(e.e->range);
    c->value = std::move(e.e);
    c->unit = unit_after_in();
    c->range = span(begin);
    const int h = e.h + 1;
    check_height(h, begin);
    return {std::move(c), h};
  }
  return e;
}

PExpr Parser::binary(int min_prec) {
  DepthGuard depth(*this, peek().begin);
  PExpr lhs = prefix(min_prec);
  while (true) {
    const Token& t = peek();
    const auto op = infix_op(t.kind);
    if (!op) break;
    const int prec = ast::binary_op_precedence(*op);
    if (prec < min_prec) break;
    const SourceRange op_range = range_of(advance());
    // `^` is right-associative and its exponent may carry a sign (`2 ^ -1`); the others are
    // left-associative.
    PExpr rhs = *op == ast::BinaryOp::power ? binary(8) : binary(prec + 1);
    const std::uint32_t begin = lhs.e->range.begin;
    auto b = std::make_unique<ast::Binary>(lhs.e->range);
    b->op = *op;
    b->op_range = op_range;
    b->lhs = std::move(lhs.e);
    b->rhs = std::move(rhs.e);
    b->range = span(begin);
    lhs.h = std::max(lhs.h, rhs.h) + 1;
    check_height(lhs.h, op_range.begin);
    lhs.e = std::move(b);
    if (ast::is_comparison(*op)) {
      const auto next = infix_op(peek().kind);
      if (next && ast::is_comparison(*next)) {
        fail("syntax", range_of(peek()), "comparisons do not chain: write 'a < b and b < c' instead of 'a < b < c'");
      }
    }
  }
  return lhs;
}

PExpr Parser::prefix(int min_prec) {
  const Token& t = peek();
  if (t.kind == TK::kw_not) {
    if (min_prec > 4) {
      fail("syntax", range_of(t), "expected an expression, found 'not' (put 'not ...' in parentheses here)");
    }
    const std::uint32_t begin = t.begin;
    const SourceRange op_range = range_of(advance());
    PExpr operand = binary(4);
    auto u = std::make_unique<ast::Unary>(op_range);
    u->op = ast::UnaryOp::logical_not;
    u->op_range = op_range;
    u->operand = std::move(operand.e);
    u->range = span(begin);
    check_height(operand.h + 1, begin);
    return {std::move(u), operand.h + 1};
  }
  if (t.kind == TK::minus || t.kind == TK::plus) {
    const std::uint32_t begin = t.begin;
    const bool neg = t.kind == TK::minus;
    const SourceRange op_range = range_of(advance());
    PExpr operand = binary(9);
    auto u = std::make_unique<ast::Unary>(op_range);
    u->op = neg ? ast::UnaryOp::negate : ast::UnaryOp::plus;
    u->op_range = op_range;
    u->operand = std::move(operand.e);
    u->range = span(begin);
    check_height(operand.h + 1, begin);
    return {std::move(u), operand.h + 1};
  }
  return postfix();
}

PExpr Parser::postfix() {
  PExpr e = primary();
  while (true) {
    const Token& t = peek();
    const std::uint32_t begin = e.e->range.begin;
    if (t.kind == TK::lparen) {
      const Token& open = advance();
      auto c = std::make_unique<ast::Call>(e.e->range);
      c->open_paren = range_of(open);
      c->callee = std::move(e.e);
      int h = e.h;
      {
        ModeGuard mode(*this, '(');
        h = std::max(h, arguments(c->args, open));
        mode.release();
      }
      c->range = span(begin);
      e.h = h + 1;
      check_height(e.h, open.begin);
      e.e = std::move(c);
    } else if (t.kind == TK::dot) {
      advance();
      // A member name may be a reserved word (`f.at`, the position of a frame): after '.' a word
      // can only be a member.
      const Token& m = peek();
      if (!is_word(m)) fail_found("a member name after '.'");
      auto mem = std::make_unique<ast::Member>(e.e->range);
      mem->object = std::move(e.e);
      mem->member = identifier_of(advance());
      mem->range = span(begin);
      e.h += 1;
      check_height(e.h, m.begin);
      e.e = std::move(mem);
    } else if (t.kind == TK::lbracket) {
      const Token& open = advance();
      auto ix = std::make_unique<ast::Index>(e.e->range);
      ix->object = std::move(e.e);
      int h = e.h;
      {
        ModeGuard mode(*this, '[');
        if (at(TK::rbracket)) fail_found("an index inside '[ ]'");
        PExpr i = expression();
        h = std::max(h, i.h);
        ix->index = std::move(i.e);
        expect_closer(TK::rbracket, open, "");
        mode.release();
      }
      ix->range = span(begin);
      e.h = h + 1;
      check_height(e.h, open.begin);
      e.e = std::move(ix);
    } else {
      break;
    }
  }
  return e;
}

// Arguments up to and including ')'. Returns the greatest height among them.
int Parser::arguments(std::vector<ast::Argument>& args, const Token& open) {
  int h = 0;
  while (!at(TK::rparen)) {
    ast::Argument a;
    const Token& t = peek();
    const std::uint32_t begin = t.begin;
    PExpr value;
    if (is_word(t) && peek_n(1).kind == TK::assign) {
      // `circle(diameter = 10 mm)`: the user meant a named argument.
      const Token& eq = peek_n(1);
      fail("syntax", range_of(eq),
           "a named argument is written with ':', not '=': '" + t.text + ": ...' (as in circle(diameter: 10 mm))");
    }
    if (is_word(t) && peek_n(1).kind == TK::colon) {
      a.name = identifier_of(advance());
      advance();  // ':'
      value = is_direction_name(a.name->name) ? direction() : expression();
    } else {
      if (!starts_expression(t)) {
        if (t.kind == TK::comma) fail("syntax", range_of(t), "expected an argument before ','");
        expect_closer(TK::rparen, open, "an argument");
      }
      value = expression();
    }
    h = std::max(h, value.h);
    a.value = std::move(value.e);
    a.range = span(begin);
    args.push_back(std::move(a));
    if (!accept(TK::comma)) break;
  }
  expect_closer(TK::rparen, open, "','");
  return h;
}

// A direction: an axis literal `+x` ... `-z`, or an expression.
PExpr Parser::direction() {
  const Token& t = peek();
  if (t.kind == TK::minus || t.kind == TK::plus) {
    const Token& w = peek_n(1);
    if (w.kind == TK::identifier && (w.text == "x" || w.text == "y" || w.text == "z")) {
      const std::uint32_t begin = t.begin;
      const int sign = t.kind == TK::minus ? -1 : 1;
      advance();
      const Token& axis = advance();
      auto a = std::make_unique<ast::AxisLiteral>(span(begin));
      a->axis = axis.text[0];
      a->sign = sign;
      return {std::move(a), 1};
    }
  }
  return expression();
}

PExpr Parser::primary() {
  const Token& t = peek();
  switch (t.kind) {
    case TK::number: {
      const Token& n = advance();
      auto lit = std::make_unique<ast::NumberLiteral>(range_of(n));
      lit->value = n.number;
      lit->text = n.text;
      lit->number_range = range_of(n);
      if (unit_starts()) lit->unit = unit_expr();
      lit->range = span(n.begin);
      return {std::move(lit), 1};
    }
    case TK::string: {
      const Token& s = advance();
      auto lit = std::make_unique<ast::StringLiteral>(range_of(s));
      lit->value = s.text;
      return {std::move(lit), 1};
    }
    case TK::kw_true:
    case TK::kw_false: {
      const Token& b = advance();
      auto lit = std::make_unique<ast::BoolLiteral>(range_of(b));
      lit->value = b.kind == TK::kw_true;
      return {std::move(lit), 1};
    }
    case TK::identifier: {
      const Token& id = advance();
      auto n = std::make_unique<ast::Name>(range_of(id));
      n->id = identifier_of(id);
      return {std::move(n), 1};
    }
    case TK::kw_floor: {
      // The declared floor is a surface named `floor` (`support right_foot on floor`); a
      // statement that begins with `floor` is the declaration.
      const Token& id = advance();
      auto n = std::make_unique<ast::Name>(range_of(id));
      n->id = identifier_of(id);
      return {std::move(n), 1};
    }
    case TK::kw_frame:
    case TK::kw_force:
      if (peek_n(1).kind == TK::lparen) {
        const Token& id = advance();
        auto n = std::make_unique<ast::Name>(range_of(id));
        n->id = identifier_of(id);
        return {std::move(n), 1};
      }
      break;
    case TK::lparen: return parenthesised();
    case TK::lbracket: return list();
    default: break;
  }
  fail_found("an expression");
}

// `( e )` or `( e1, e2, e3 ) [unit]`
PExpr Parser::parenthesised() {
  const Token& open = advance();
  const std::uint32_t begin = open.begin;
  ModeGuard mode(*this, '(');
  if (at(TK::rparen)) fail_found("an expression inside '( )'");
  PExpr first = expression();
  if (!at(TK::comma)) {
    expect_closer(TK::rparen, open, "',' (a vector has three components)");
    mode.release();
    auto g = std::make_unique<ast::Group>(span(begin));
    g->inner = std::move(first.e);
    check_height(first.h + 1, begin);
    return {std::move(g), first.h + 1};
  }
  std::vector<PExpr> comps;
  comps.push_back(std::move(first));
  while (accept(TK::comma)) {
    if (at(TK::rparen)) break;
    comps.push_back(expression());
  }
  expect_closer(TK::rparen, open, "','");
  mode.release();
  if (comps.size() != 3) {
    fail("syntax", span(begin),
         "a vector literal has three components (x, y, z), this one has " + std::to_string(comps.size()));
  }
  auto v = std::make_unique<ast::VectorLiteral>(span(begin));
  int h = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    h = std::max(h, comps[i].h);
    v->components[i] = std::move(comps[i].e);
  }
  if (unit_starts()) v->unit = unit_expr();
  v->range = span(begin);
  check_height(h + 1, begin);
  return {std::move(v), h + 1};
}

PExpr Parser::list() {
  const Token& open = advance();
  const std::uint32_t begin = open.begin;
  auto l = std::make_unique<ast::ListLiteral>(range_of(open));
  int h = 0;
  {
    ModeGuard mode(*this, '[');
    while (!at(TK::rbracket)) {
      if (!starts_expression(peek())) {
        if (at(TK::comma)) fail("syntax", range_of(peek()), "expected a list element before ','");
        expect_closer(TK::rbracket, open, "a list element");
      }
      PExpr e = expression();
      h = std::max(h, e.h);
      l->elements.push_back(std::move(e.e));
      if (!accept(TK::comma)) break;
    }
    expect_closer(TK::rbracket, open, "','");
    mode.release();
  }
  l->range = span(begin);
  check_height(h + 1, begin);
  return {std::move(l), h + 1};
}

bool Parser::is_unit_token(const Token& t) const {
  return (t.kind == TK::identifier && is_unit_name(t.text)) || t.kind == TK::percent;
}

// Whether a unit expression follows (after a number or a vector literal's ')').
bool Parser::unit_starts() {
  const Token& t = peek();
  if (is_unit_token(t)) return true;
  return t.kind == TK::number && t.text == "1" && peek_n(1).kind == TK::slash && is_unit_token(peek_n(2));
}

ast::UnitExpr Parser::unit_expr() {
  ast::UnitExpr u;
  const std::uint32_t begin = peek().begin;
  if (at(TK::number)) {  // the reciprocal form `1/m`
    const Token& one = advance();
    u.factors.push_back(ast::UnitFactor{"1", 1, false, false, range_of(one)});
    advance();  // '/'
    u.factors.push_back(unit_factor(true));
  } else {
    u.factors.push_back(unit_factor(false));
  }
  while ((at(TK::star) || at(TK::slash)) && is_unit_token(peek_n(1))) {
    const bool divides = advance().kind == TK::slash;
    u.factors.push_back(unit_factor(divides));
  }
  u.range = span(begin);
  return u;
}

ast::UnitFactor Parser::unit_factor(bool divides) {
  const Token& t = advance();
  ast::UnitFactor f;
  f.name = t.kind == TK::percent ? "%" : t.text;
  f.divides = divides;
  // `^N` or `^-N` with an integer N; anything else after '^' is the power operator.
  if (at(TK::caret)) {
    const Token& a = peek_n(1);
    const bool negative = a.kind == TK::minus;
    const Token& digits = negative ? peek_n(2) : a;
    if (digits.kind == TK::number && is_integer_text(digits.text)) {
      advance();
      if (negative) advance();
      const Token& d = advance();
      int value = 0;
      const auto [ptr, ec] = std::from_chars(d.text.data(), d.text.data() + d.text.size(), value);
      if (ec != std::errc() || ptr != d.text.data() + d.text.size() || value > 99) {
        fail("syntax", range_of(d), "unit exponent '" + d.text + "' is too large (at most 99)");
      }
      f.exponent = negative ? -value : value;
      f.has_exponent = true;
    }
  }
  f.range = span(t.begin);
  return f;
}

ast::UnitExpr Parser::unit_after_in() {
  if (unit_starts()) return unit_expr();
  const Token& t = peek();
  if (t.kind == TK::identifier || is_keyword(t.kind)) {
    const std::string m = closest_match(t.text, unit_names());
    fail("unknown-unit", range_of(t),
         "unknown unit '" + t.text + "'" + (m.empty() ? "" : "; did you mean '" + m + "'?"));
  }
  fail_found("a unit after 'in'");
}

}  // namespace marionette::lang::parsing
