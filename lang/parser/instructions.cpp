// The parser's instructions, one parse function each (grasp, release, move, support, snap, look,
// wait, feedback, feet, reset), found by their keyword in the table of Instructions::parser_of. A new instruction
// adds its keyword to lang/token.hpp (role `instruction`) and its function and row here: nothing
// else in the parser changes (docs/architecture.md, "Adding an instruction").
#include <stdexcept>
#include <utility>

#include "lang/parser/internal/parser.hpp"

namespace marionette::lang::parsing {

// The parse functions see the parser's private helpers as a nested class of it.
struct Parser::Instructions {
  Parser& p;
  ast::StmtPtr grasp();
  ast::StmtPtr release();
  ast::StmtPtr move();
  ast::StmtPtr support();
  ast::StmtPtr snap();
  ast::StmtPtr look();
  ast::StmtPtr wait();
  ast::StmtPtr feedback();
  ast::StmtPtr feet();
  ast::StmtPtr reset();

  using Parse = ast::StmtPtr (Instructions::*)();
  // The parse function of the instruction keyword `k`, nullptr for any other token.
  static Parse parser_of(TK k);
};

Parser::Instructions::Parse Parser::Instructions::parser_of(TK k) {
  static constexpr std::pair<TK, Parse> kInstructionParsers[] = {
      {TK::kw_grasp, &Instructions::grasp}, {TK::kw_release, &Instructions::release},
      {TK::kw_move, &Instructions::move},   {TK::kw_support, &Instructions::support},
      {TK::kw_snap, &Instructions::snap},   {TK::kw_look, &Instructions::look},
      {TK::kw_wait, &Instructions::wait},   {TK::kw_feedback, &Instructions::feedback},
      {TK::kw_feet, &Instructions::feet},   {TK::kw_reset, &Instructions::reset},
  };
  for (const auto& [keyword, parse] : kInstructionParsers)
    if (keyword == k) return parse;
  return nullptr;
}

ast::StmtPtr Parser::instruction() {
  if (const Instructions::Parse parse = Instructions::parser_of(peek().kind)) {
    Instructions instructions{*this};
    return (instructions.*parse)();
  }
  // A keyword with the role `instruction` in lang/token.hpp and no row in the table: a build of
  // the language that is incomplete (tests/lang: Parser.EveryInstructionKeywordHasAParseFunction).
  throw std::logic_error("the parser has no parse function for the instruction '" + peek().text + "'");
}

bool Parser::has_instruction_parser(TK k) { return Instructions::parser_of(k) != nullptr; }

ast::StmtPtr Parser::Instructions::grasp() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Grasp>(p.range_of(kw));
  s->clip = p.operand("the clip to grasp after 'grasp'", {"with"});
  p.expect_word("with", "'with' and a hand after the clip");
  s->hand = p.operand("a hand after 'with'", {"offset", "free", "via"});
  while (true) {
    if (p.at_word("via")) {
      p.via_points(s->via);
    } else if (p.at_word("offset")) {
      const Token& w = p.advance();
      p.once(s->offset, w);
      s->offset = p.operand("an offset vector after 'offset'", {});
    } else if (p.at_word("free")) {
      const Token& w = p.advance();
      p.once(s->free_about, w);
      p.expect_word("about", "'about' after 'free'");
      s->free_about = p.direction().e;
    } else {
      p.unknown_option("grasp", {"offset", "free", "via"});
      break;
    }
  }
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::release() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Release>(p.range_of(kw));
  s->hand = p.operand("a hand after 'release'", {});
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::move() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Move>(p.range_of(kw));
  s->clip = p.operand("the clip to move after 'move'", {});
  if (p.accept(TK::kw_along)) {
    s->mode = ast::MoveMode::along;
  } else if (p.accept(TK::kw_to)) {
    s->mode = ast::MoveMode::to;
  } else {
    p.fail_found("'along' or 'to' after the clip");
  }
  s->target = p.operand(s->mode == ast::MoveMode::along ? "a path after 'along'" : "a frame or point after 'to'",
                        {"steps", "via"});
  while (true) {
    if (p.at_word("via")) {
      if (s->mode == ast::MoveMode::along)
        p.fail("syntax", p.range_of(p.peek()),
               "'via' is for 'move ... to'; a path after 'along' gives the whole way already");
      p.via_points(s->via);
    } else if (p.at(TK::kw_tolerance)) {
      const Token& w = p.advance();
      p.once(s->tolerance_from, w);
      s->tolerance_from = p.operand("the starting tolerance after 'tolerance'", {});
      p.expect(TK::arrow, "'->' and the final tolerance (tolerance FROM -> TO)");
      s->tolerance_to = p.operand("the final tolerance after '->'", {});
    } else if (p.at_word("steps")) {
      const Token& w = p.advance();
      p.once(s->steps, w);
      s->steps = p.operand("a number of steps after 'steps'", {});
    } else {
      p.unknown_option("move", {"tolerance", "steps", "via"});
      break;
    }
  }
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::support() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Support>(p.range_of(kw));
  s->hand = p.operand("a hand after 'support'", {"on"});
  p.expect_word("on", "'on' and a surface after the hand");
  s->surface = p.operand("a surface after 'on'", {});
  if (p.accept(TK::kw_at)) s->at = p.operand("a point after 'at'", {});
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::snap() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Snap>(p.range_of(kw));
  s->clip = p.operand("the clip to snap after 'snap'", {});
  p.expect(TK::kw_into, "'into' and a fixture after the clip");
  s->fixture = p.operand("a fixture after 'into'", {"over"});
  p.expect(TK::kw_force, "'force' and the snap force after the fixture");
  s->force = p.operand("a force after 'force'", {"over"});
  if (p.at_word("over")) {
    p.advance();
    s->over = p.operand("a length after 'over'", {});
  }
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::look() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Look>(p.range_of(kw));
  p.expect(TK::kw_at, "'at' after 'look'");
  s->target = p.operand("a point or clip after 'look at'", {});
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::wait() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Wait>(p.range_of(kw));
  s->duration = p.operand("a duration after 'wait'", {});
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::feedback() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Feedback>(p.range_of(kw));
  if (p.at_word("on") || p.at_word("off")) {
    const Token& w = p.advance();
    s->on = w.text == "on";
    s->word_range = p.range_of(w);
  } else {
    p.fail_found("'on' or 'off' after 'feedback'");
  }
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::feet() {
  const Token& kw = p.advance();
  auto s = std::make_unique<ast::Feet>(p.range_of(kw));
  if (p.at_word("fixed") || p.at_word("sliding")) {
    const Token& w = p.advance();
    s->mode = w.text == "fixed" ? ast::FeetMode::fixed : ast::FeetMode::sliding;
    s->word_range = p.range_of(w);
  } else {
    p.fail_found("'fixed' or 'sliding' after 'feet'");
  }
  s->range = p.span(kw.begin);
  return s;
}

ast::StmtPtr Parser::Instructions::reset() {
  const Token& kw = p.advance();
  return std::make_unique<ast::Reset>(p.range_of(kw));
}

}  // namespace marionette::lang::parsing
