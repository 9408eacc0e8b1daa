// The parser's declarations: a declaration keyword, its name and its properties (against
// lang/syntax_schema.hpp), inline or in a block.
#include "lang/parser/internal/parser.hpp"

namespace marionette::lang::parsing {

std::unique_ptr<ast::Declaration> Parser::declaration() {
  const Token& kw = advance();
  const ast::DeclKind kind = decl_kind_of(kw.kind);
  auto d = std::make_unique<ast::Declaration>(range_of(kw));
  d->decl_kind = kind;
  d->kind_range = range_of(kw);
  d->name = name(std::string("a name after '") + ast::decl_kind_name(kind) + "'");
  try {
    if (accept(TK::assign)) d->init = expression().e;
    properties(*d, false);
    if (at(TK::lbrace)) declaration_block(*d);
  } catch (const ParseError&) {
    // Kept, incomplete, by the statement list (or the enclosing block) that catches the error.
    d->incomplete = true;
    d->range = span(kw.begin);
    salvaged_ = std::move(d);
    throw;
  }
  d->range = span(kw.begin);
  return d;
}

std::string Parser::property_list_text(ast::DeclKind kind) const {
  const auto names = property_names(kind);
  if (names.empty()) return "";
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i) list += (i ? ", " : "") + names[i];
  return " (" + list + ")";
}

// Properties on one line: stops at a line end, ';', '{', '}' or the end of the file.
void Parser::properties(ast::Declaration& d, bool in_block) {
  while (true) {
    const Token& t = peek();
    if (t.kind == TK::newline || t.kind == TK::semicolon || t.kind == TK::lbrace || t.kind == TK::rbrace ||
        t.kind == TK::end_of_file) {
      return;
    }
    if (!is_word(t)) {
      if (t.kind == TK::error) fail_found("a property");
      const auto& names = property_names(d.decl_kind);
      if (names.empty()) {
        fail("syntax", found_range(t),
             std::string("expected the end of the declaration, found ") + describe(t) + " ('" +
                 ast::decl_kind_name(d.decl_kind) + "' takes '= EXPR' and no properties)");
      }
      fail("syntax", found_range(t),
           std::string("expected a property of ") + ast::decl_kind_name(d.decl_kind) + property_list_text(d.decl_kind) +
               ", found " + describe(t));
    }
    const PropertySyntax* syntax = find_property(d.decl_kind, t.text);
    if (!syntax) {
      unknown_property(d, in_block);
      continue;
    }
    d.properties.push_back(property(*syntax, in_block));
  }
}

void Parser::unknown_property(const ast::Declaration& d, bool in_block) {
  const Token& t = peek();
  const char* kind = ast::decl_kind_name(d.decl_kind);
  std::string message;
  const char* code = "unknown-property";
  if ((tokens_[prev_index_].kind == TK::number || tokens_[prev_index_].kind == TK::rparen) && prev_index_ + 1 == pos_ &&
      !closest_match(t.text, unit_names()).empty() && closest_match(t.text, property_names(d.decl_kind)).empty()) {
    code = "unknown-unit";
    message = "unknown unit '" + t.text + "'; did you mean '" + closest_match(t.text, unit_names()) + "'?";
  } else {
    message = "unknown property '" + t.text + "' for " + kind;
    const std::string m = closest_match(t.text, property_names(d.decl_kind));
    if (!m.empty()) {
      message += "; did you mean '" + m + "'?";
    } else if (const auto nk = ast::decl_kind_from_name(t.text); nk && allows_nested(d.decl_kind, *nk)) {
      message += std::string(" (a '") + t.text + "' declaration goes on its own line inside the " + kind +
                 (in_block ? "'s block)" : "'s { } block)");
    } else if (!property_names(d.decl_kind).empty()) {
      message += property_list_text(d.decl_kind).replace(0, 2, "; its properties are ");
      message.pop_back();
    } else {
      message += std::string(" ('") + kind + "' takes '= EXPR' and no properties)";
    }
  }
  report(code, range_of(t), message);
  advance();
  const std::size_t first_skipped = pos_;
  // Skip the unknown property's value: up to the next known property name outside brackets, or
  // the end of the line.
  int groups = 0;
  while (true) {
    const Token& n = tokens_[pos_];
    if (n.kind == TK::end_of_file) return;
    if (groups == 0) {
      if (n.kind == TK::newline || n.kind == TK::semicolon || n.kind == TK::lbrace || n.kind == TK::rbrace) return;
      if (is_word(n) && tokens_[pos_ - 1].kind != TK::dot &&
          (find_property(d.decl_kind, n.text) || (pos_ > first_skipped && tokens_[pos_ - 1].kind != TK::lparen &&
                                                  !closest_match(n.text, property_names(d.decl_kind)).empty()))) {
        return;
      }
    } else if (n.kind == TK::rbrace || (n.kind == TK::newline && starts_statement(pos_ + 1))) {
      return;
    }
    if (n.kind == TK::lparen || n.kind == TK::lbracket) ++groups;
    if ((n.kind == TK::rparen || n.kind == TK::rbracket) && groups > 0) --groups;
    prev_index_ = pos_;
    prev_end_ = n.end;
    ++pos_;
  }
}

ast::Property Parser::property(const PropertySyntax& syntax, bool in_block) {
  const Token& word = advance();
  ast::Property p;
  p.name = identifier_of(word);
  p.in_block = in_block;
  const std::string where = "'" + word.text + "'";
  switch (syntax.shape) {
    case ValueShape::flag: break;
    case ValueShape::word: {
      const Token& v = peek();
      const bool ok = is_word(v) && std::find(syntax.words.begin(), syntax.words.end(), v.text) != syntax.words.end();
      if (!ok) {
        std::string words;
        for (std::size_t i = 0; i < syntax.words.size(); ++i) {
          words += (i == 0 ? "" : i + 1 == syntax.words.size() ? " or " : ", ");
          words.append("'").append(syntax.words[i]).append("'");
        }
        fail_found(words + " after " + where);
      }
      auto n = std::make_unique<ast::Name>(range_of(v));
      n->id = identifier_of(advance());
      p.values.push_back(std::move(n));
      break;
    }
    case ValueShape::value:
      if (!starts_expression(peek())) fail_found("a value after " + where);
      p.values.push_back(expression().e);
      break;
    case ValueShape::direction:
      if (!starts_expression(peek())) fail_found("a direction (+x, -y, ... or a vector) after " + where);
      p.values.push_back(direction().e);
      break;
    case ValueShape::list:
      do {
        if (!starts_expression(peek())) fail_found("a value after " + where);
        p.values.push_back(expression().e);
      } while (accept(TK::comma));
      break;
  }
  p.range = span(word.begin);
  return p;
}

void Parser::declaration_block(ast::Declaration& d) {
  DepthGuard depth(*this, peek().begin);
  const Token& opener = advance();
  const std::uint32_t begin = opener.begin;
  ModeGuard mode(*this, '{');
  while (true) {
    skip_terminators();
    const Token& t = peek();
    if (t.kind == TK::rbrace) {
      advance();
      break;
    }
    if (t.kind == TK::end_of_file) {
      unclosed_block(opener, t);
      break;
    }
    if (t.kind == TK::kw_task || t.kind == TK::kw_proc || t.kind == TK::kw_import) {
      unclosed_block(opener, t);
      break;
    }
    const std::size_t start = pos_;
    try {
      if (is_decl_keyword(t.kind) && !find_property(d.decl_kind, t.text)) {
        const ast::DeclKind nk = decl_kind_of(t.kind);
        if (!allows_nested(d.decl_kind, nk)) {
          if (decl_syntax(nk).top_level) {
            // Most likely the block was never closed and a new top-level declaration begins.
            unclosed_block(opener, t);
            break;
          }
          misplaced(range_of(t), std::string("a '") + ast::decl_kind_name(nk) + "' declaration cannot be inside a " +
                                     ast::decl_kind_name(d.decl_kind) +
                                     (d.decl_kind == ast::DeclKind::clip || d.decl_kind == ast::DeclKind::segment
                                          ? ""
                                          : " (only inside a cable)"));
        }
        d.nested.push_back(declaration());
      } else {
        properties(d, true);
      }
      const TK k = peek().kind;
      if (implicit_end_) {
        implicit_end_ = false;
      } else if (k != TK::newline && k != TK::semicolon && k != TK::rbrace && k != TK::end_of_file) {
        fail_found("the end of the line");
      }
    } catch (const ParseError&) {
      if (salvaged_ && salvaged_->kind == ast::StmtKind::declaration) {
        d.nested.emplace_back(static_cast<ast::Declaration*>(salvaged_.release()));  // a nested clip or segment
      } else {
        d.incomplete = true;  // one of its own property lines
      }
      salvaged_.reset();
      implicit_end_ = false;
      synchronize();
      if (pos_ == start && tokens_[pos_].kind != TK::end_of_file && tokens_[pos_].kind != TK::rbrace) ++pos_;
    }
  }
  d.block = span(begin);
}

}  // namespace marionette::lang::parsing
