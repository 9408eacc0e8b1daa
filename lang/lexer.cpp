#include "lang/lexer.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <utility>

namespace marionette::lang {

namespace {

#define MARIONETTE_KEYWORD_ROW(kind, spelling, role) Keyword{spelling, TokenKind::kind, KeywordRole::role},
constexpr Keyword kKeywords[] = {MARIONETTE_KEYWORDS(MARIONETTE_KEYWORD_ROW)};
#undef MARIONETTE_KEYWORD_ROW

// kKeywords[i] is the keyword of TokenKind `string` + 1 + i (keyword() relies on it).
constexpr bool keywords_in_token_order() {
  std::size_t i = static_cast<std::size_t>(TokenKind::string) + 1;
  for (const Keyword& k : kKeywords) {
    if (static_cast<std::size_t>(k.kind) != i++) return false;
  }
  return i == static_cast<std::size_t>(TokenKind::lparen);
}
static_assert(keywords_in_token_order());

constexpr std::size_t longest_keyword() {
  std::size_t n = 0;
  for (const Keyword& k : kKeywords) n = std::max(n, k.spelling.size());
  return n;
}

bool is_ident_start(unsigned char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool is_digit(unsigned char c) { return c >= '0' && c <= '9'; }
bool is_ident_char(unsigned char c) { return is_ident_start(c) || is_digit(c); }

// Length of the valid UTF-8 sequence starting at text[i], or 0 when it is not valid UTF-8.
std::size_t utf8_length(std::string_view text, std::size_t i, std::uint32_t* code_point) {
  const auto b0 = static_cast<unsigned char>(text[i]);
  std::size_t n;
  std::uint32_t cp;
  if (b0 < 0x80) {
    n = 1;
    cp = b0;
  } else if (b0 >= 0xC2 && b0 <= 0xDF) {
    n = 2;
    cp = b0 & 0x1F;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    cp = b0 & 0x0F;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4;
    cp = b0 & 0x07;
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto b = static_cast<unsigned char>(text[i + k]);
    if ((b & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b & 0x3F);
  }
  // Overlong forms, surrogates and values past U+10FFFF are invalid.
  if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF)) {
    return 0;
  }
  if (code_point) *code_point = cp;
  return n;
}

std::string hex_byte(unsigned char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned>(c));
  return buf;
}

std::string code_point_name(std::uint32_t cp) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "U+%04X", static_cast<unsigned>(cp));
  return buf;
}

class Lexer {
 public:
  Lexer(const SourceFile& file, DiagnosticEngine& diagnostics, std::size_t max_errors)
      : file_(file), text_(file.text()), diagnostics_(diagnostics), max_errors_(max_errors) {}

  LexResult run() {
    result_.tokens.reserve(text_.size() / 3 + 16);
    std::size_t i = 0;
    if (text_.size() >= 3 && text_.compare(0, 3, "\xEF\xBB\xBF") == 0) i = 3;  // byte-order mark
    while (i < text_.size() && !stopped_) {
      const auto c = static_cast<unsigned char>(text_[i]);
      if (c == ' ' || c == '\t' || c == '\r') {
        ++i;
      } else if (c == '\n') {
        if (result_.tokens.empty() || result_.tokens.back().kind != TokenKind::newline) {
          push(TokenKind::newline, i, i + 1);
        }
        ++i;
      } else if (c == '#') {
        i = comment(i);
      } else if (is_ident_start(c)) {
        i = identifier(i);
      } else if (is_digit(c)) {
        i = number(i);
      } else if (c == '"') {
        i = string(i);
      } else {
        i = punctuation(i);
      }
    }
    const auto end = static_cast<std::uint32_t>(stopped_ ? stop_offset_ : text_.size());
    result_.tokens.push_back(Token{TokenKind::end_of_file, end, end, {}, 0});
    return std::move(result_);
  }

 private:
  SourceRange range(std::size_t begin, std::size_t end) const {
    return SourceRange{file_.id(), static_cast<std::uint32_t>(begin), static_cast<std::uint32_t>(end)};
  }

  Token& push(TokenKind kind, std::size_t begin, std::size_t end) {
    result_.tokens.push_back(Token{kind, static_cast<std::uint32_t>(begin), static_cast<std::uint32_t>(end), {}, 0});
    return result_.tokens.back();
  }

  void error(const char* code, std::size_t begin, std::size_t end, std::string message) {
    ++result_.error_count;
    if (stopped_) return;
    if (result_.error_count > max_errors_) {
      diagnostics_.error("too-many-errors", range(begin, begin), "too many errors; stopping here");
      stopped_ = true;
      stop_offset_ = begin;
      return;
    }
    diagnostics_.error(code, range(begin, end), std::move(message));
  }

  // Checks the bytes [begin, end) of a string or comment: NUL bytes and invalid UTF-8 are errors.
  void check_text(std::size_t begin, std::size_t end, const char* what) {
    std::size_t i = begin;
    while (i < end) {
      const auto c = static_cast<unsigned char>(text_[i]);
      if (c == 0) {
        error("unexpected-character", i, i + 1, std::string("NUL byte in ") + what);
        ++i;
      } else if (c < 0x80) {
        ++i;
      } else {
        const std::size_t n = utf8_length(text_, i, nullptr);
        if (n == 0) {
          error("invalid-utf8", i, i + 1, "invalid UTF-8 byte " + hex_byte(c) + " in " + what);
          ++i;
        } else {
          i += n;
        }
      }
    }
  }

  std::size_t comment(std::size_t begin) {
    std::size_t end = begin;
    while (end < text_.size() && text_[end] != '\n') ++end;
    check_text(begin, end, "comment");
    std::size_t trimmed = end;
    while (trimmed > begin && (text_[trimmed - 1] == ' ' || text_[trimmed - 1] == '\t' || text_[trimmed - 1] == '\r')) {
      --trimmed;
    }
    result_.comments.push_back(ast::Comment{std::string(text_.substr(begin, trimmed - begin)), range(begin, trimmed)});
    return end;
  }

  std::size_t identifier(std::size_t begin) {
    std::size_t end = begin + 1;
    while (end < text_.size() && is_ident_char(static_cast<unsigned char>(text_[end]))) ++end;
    const std::string_view word = text_.substr(begin, end - begin);
    const auto kw = keyword_kind(word);
    Token& t = push(kw ? *kw : TokenKind::identifier, begin, end);
    t.text = std::string(word);
    return end;
  }

  std::size_t digits(std::size_t i) const {
    while (i < text_.size() && is_digit(static_cast<unsigned char>(text_[i]))) ++i;
    return i;
  }

  // A number: digits ['.' digits] [('e'|'E') ['+'|'-'] digits]. `begin` may point at a '.' (a
  // missing leading digit), which is reported.
  std::size_t number(std::size_t begin) {
    std::size_t i = digits(begin);
    bool malformed = false;
    std::string why;
    if (i < text_.size() && text_[i] == '.' && i + 1 < text_.size() &&
        is_digit(static_cast<unsigned char>(text_[i + 1]))) {
      i = digits(i + 1);
    }
    if (i < text_.size() && (text_[i] == 'e' || text_[i] == 'E')) {
      std::size_t j = i + 1;
      if (j < text_.size() && (text_[j] == '+' || text_[j] == '-')) ++j;
      if (j < text_.size() && is_digit(static_cast<unsigned char>(text_[j]))) {
        i = digits(j);
      } else if (j > i + 1 || j >= text_.size() || !is_ident_char(static_cast<unsigned char>(text_[j]))) {
        // `1e`, `1e+`, `1e-x`: an exponent without digits.
        malformed = true;
        why = "missing digits after the exponent";
        i = j;
      } else {
        // `2em`: a number followed by an identifier starting with 'e' — an exponent without digits.
        malformed = true;
        why = "missing digits after the exponent";
        i = j;
        while (i < text_.size() && is_ident_char(static_cast<unsigned char>(text_[i]))) ++i;
      }
    }
    std::string digits_text(text_.substr(begin, i - begin));
    double value = 0;
    if (!malformed) {
      const auto [ptr, ec] = std::from_chars(digits_text.data(), digits_text.data() + digits_text.size(), value);
      if (ec == std::errc::result_out_of_range || (ec == std::errc() && !std::isfinite(value))) {
        malformed = true;
        why = "out of range";
        value = 0;
      } else if (ec != std::errc() || ptr != digits_text.data() + digits_text.size()) {
        malformed = true;
        why = "not a number";
        value = 0;
      }
    }
    if (malformed) {
      error("malformed-number", begin, i, "malformed number '" + digits_text + "': " + why);
    }
    Token& t = push(TokenKind::number, begin, i);
    t.text = std::move(digits_text);
    t.number = value;
    return i;
  }

  std::size_t string(std::size_t begin) {
    std::string value;
    std::size_t i = begin + 1;
    std::size_t checked_from = i;
    while (true) {
      if (i >= text_.size() || text_[i] == '\n') {
        std::size_t end = i;
        while (end > begin + 1 && text_[end - 1] == '\r') --end;
        check_text(checked_from, end, "string");
        error("unterminated-string", begin, end, "unterminated string: missing '\"' before the end of the line");
        Token& t = push(TokenKind::string, begin, end);
        t.text = std::move(value);
        return i;
      }
      const char c = text_[i];
      if (c == '"') break;
      if (c == '\\') {
        if (i + 1 >= text_.size() || text_[i + 1] == '\n') {
          ++i;  // the line ends: reported as unterminated
          continue;
        }
        const char e = text_[i + 1];
        switch (e) {
          case '"': value += '"'; break;
          case '\\': value += '\\'; break;
          case 'n': value += '\n'; break;
          case 't': value += '\t'; break;
          default: {
            std::uint32_t cp = 0;
            const std::size_t n = utf8_length(text_, i + 1, &cp);
            const std::size_t len = n == 0 ? 1 : n;
            std::string shown = (n == 0 || cp < 0x20 || cp == 0x7F)
                                    ? hex_byte(static_cast<unsigned char>(e))
                                    : std::string("\\").append(text_.substr(i + 1, len));
            error("invalid-escape", i, i + 1 + len,
                  "invalid escape '" + shown + "' in string (valid escapes are \\\", \\\\, \\n and \\t)");
            value.append(text_.substr(i, 1 + len));
            check_text(checked_from, i, "string");
            i += 1 + len;
            checked_from = i;
            continue;
          }
        }
        i += 2;
        continue;
      }
      value += c;
      ++i;
    }
    check_text(checked_from, i, "string");
    Token& t = push(TokenKind::string, begin, i + 1);
    t.text = std::move(value);
    return i + 1;
  }

  std::size_t punctuation(std::size_t i) {
    const char c = text_[i];
    const char n = i + 1 < text_.size() ? text_[i + 1] : '\0';
    auto one = [&](TokenKind k) {
      push(k, i, i + 1);
      return i + 1;
    };
    auto two = [&](TokenKind k) {
      push(k, i, i + 2);
      return i + 2;
    };
    switch (c) {
      case '(': return one(TokenKind::lparen);
      case ')': return one(TokenKind::rparen);
      case '[': return one(TokenKind::lbracket);
      case ']': return one(TokenKind::rbracket);
      case '{': return one(TokenKind::lbrace);
      case '}': return one(TokenKind::rbrace);
      case ',': return one(TokenKind::comma);
      case ':': return one(TokenKind::colon);
      case ';': return one(TokenKind::semicolon);
      case '+': return one(TokenKind::plus);
      case '*': return one(TokenKind::star);
      case '/': return one(TokenKind::slash);
      case '^': return one(TokenKind::caret);
      case '%': return one(TokenKind::percent);
      case '.':
        if (n == '.') return two(TokenKind::dot_dot);
        if (is_digit(static_cast<unsigned char>(n)) &&
            (result_.tokens.empty() || !is_member_object(result_.tokens.back()) || result_.tokens.back().end != i)) {
          // `.5`: numbers need a leading digit.
          const std::size_t end = number_end(i + 1);
          error("malformed-number", i, end,
                "malformed number '" + std::string(text_.substr(i, end - i)) + "': write a digit before the '.' (0" +
                    std::string(text_.substr(i, end - i)) + ")");
          push(TokenKind::error, i, end);
          return end;
        }
        return one(TokenKind::dot);
      case '=': return n == '=' ? two(TokenKind::equal_equal) : one(TokenKind::assign);
      case '-': return n == '>' ? two(TokenKind::arrow) : one(TokenKind::minus);
      case '<': return n == '=' ? two(TokenKind::less_equal) : one(TokenKind::less);
      case '>': return n == '=' ? two(TokenKind::greater_equal) : one(TokenKind::greater);
      case '!':
        if (n == '=') return two(TokenKind::not_equal);
        error("unexpected-character", i, i + 1,
              "unexpected character '!' (write 'not' for negation, '!=' for inequality)");
        push(TokenKind::error, i, i + 1);
        return i + 1;
      case '~':
        if (n == '=') return two(TokenKind::approx);
        error("unexpected-character", i, i + 1, "unexpected character '~' (did you mean '~='?)");
        push(TokenKind::error, i, i + 1);
        return i + 1;
      case '&':
        if (n == '&') {
          error("unexpected-character", i, i + 2, "unexpected '&&' (write 'and')");
          push(TokenKind::error, i, i + 2);
          return i + 2;
        }
        break;
      case '|':
        if (n == '|') {
          error("unexpected-character", i, i + 2, "unexpected '||' (write 'or')");
          push(TokenKind::error, i, i + 2);
          return i + 2;
        }
        break;
      case '\'': {
        // A single-quoted string: say what to write instead, then skip it as one error.
        std::size_t end = i + 1;
        while (end < text_.size() && text_[end] != '\'' && text_[end] != '\n') ++end;
        if (end < text_.size() && text_[end] == '\'') ++end;
        check_text(i + 1, end, "string");
        error("unexpected-character", i, i + 1, "unexpected character ''' (strings are written in double quotes)");
        push(TokenKind::error, i, end);
        return end;
      }
      default: break;
    }
    return stray(i);
  }

  bool is_member_object(const Token& t) const {
    return t.kind == TokenKind::identifier || t.kind == TokenKind::rparen || t.kind == TokenKind::rbracket;
  }

  std::size_t number_end(std::size_t i) const {
    i = digits(i);
    if (i < text_.size() && (text_[i] == 'e' || text_[i] == 'E')) {
      std::size_t j = i + 1;
      if (j < text_.size() && (text_[j] == '+' || text_[j] == '-')) ++j;
      if (j < text_.size() && is_digit(static_cast<unsigned char>(text_[j]))) i = digits(j);
    }
    return i;
  }

  // Bytes that start no token: one diagnostic (and one error token) for a run of them.
  std::size_t stray(std::size_t begin) {
    std::size_t i = begin;
    std::string first;
    bool invalid_utf8 = false;
    std::size_t count = 0;
    while (i < text_.size()) {
      const auto c = static_cast<unsigned char>(text_[i]);
      if (i > begin && (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '#' || c == '"' || is_ident_char(c) ||
                        starts_token(c))) {
        break;
      }
      std::size_t len = 1;
      if (c >= 0x80) {
        std::uint32_t cp = 0;
        const std::size_t n = utf8_length(text_, i, &cp);
        if (n == 0) {
          if (i == begin) {
            invalid_utf8 = true;
            first = "invalid UTF-8 byte " + hex_byte(c);
          }
        } else {
          len = n;
          if (i == begin)
            first = std::string("'").append(text_.substr(i, n)).append("' (").append(code_point_name(cp)).append(")");
        }
      } else if (i == begin) {
        if (c == 0) {
          first = "NUL byte";
        } else if (c < 0x20 || c == 0x7F) {
          first = "control character " + code_point_name(c);
        } else {
          first = std::string("'").append(1, static_cast<char>(c)).append("'");
        }
      }
      i += len;
      ++count;
    }
    const std::string more = count > 1 ? " (and " + std::to_string(count - 1) + " more after it)" : "";
    if (invalid_utf8) {
      error("invalid-utf8", begin, i, first + more + "; source files must be UTF-8");
    } else {
      error("unexpected-character", begin, i, "unexpected character " + first + more);
    }
    push(TokenKind::error, begin, i);
    return i;
  }

  static bool starts_token(unsigned char c) {
    switch (c) {
      case '(':
      case ')':
      case '[':
      case ']':
      case '{':
      case '}':
      case ',':
      case '.':
      case ':':
      case ';':
      case '=':
      case '+':
      case '-':
      case '*':
      case '/':
      case '^':
      case '%':
      case '<':
      case '>':
      case '!':
      case '~':
      case '\'': return true;
      default: return false;
    }
  }

  const SourceFile& file_;
  std::string_view text_;
  DiagnosticEngine& diagnostics_;
  std::size_t max_errors_;
  LexResult result_;
  bool stopped_ = false;
  std::size_t stop_offset_ = 0;
};

}  // namespace

std::optional<TokenKind> keyword_kind(std::string_view word) {
  if (word.empty() || word.size() > longest_keyword()) return std::nullopt;
  for (const Keyword& k : kKeywords) {
    if (k.spelling == word) return k.kind;
  }
  return std::nullopt;
}

// The keywords are the token kinds between `string` and the first punctuation (token.hpp).
bool is_keyword(TokenKind kind) { return kind > TokenKind::string && kind < TokenKind::lparen; }

std::span<const Keyword> keywords() { return kKeywords; }

const Keyword* keyword(TokenKind kind) {
  if (!is_keyword(kind)) return nullptr;
  return &kKeywords[static_cast<std::size_t>(kind) - static_cast<std::size_t>(TokenKind::string) - 1];
}

std::string token_kind_spelling(TokenKind kind) {
  if (const Keyword* k = keyword(kind)) return std::string("'").append(k->spelling).append("'");
  switch (kind) {
    case TokenKind::end_of_file: return "the end of the file";
    case TokenKind::newline: return "the end of the line";
    case TokenKind::error: return "an invalid token";
    case TokenKind::identifier: return "a name";
    case TokenKind::number: return "a number";
    case TokenKind::string: return "a string";
    case TokenKind::lparen: return "'('";
    case TokenKind::rparen: return "')'";
    case TokenKind::lbracket: return "'['";
    case TokenKind::rbracket: return "']'";
    case TokenKind::lbrace: return "'{'";
    case TokenKind::rbrace: return "'}'";
    case TokenKind::comma: return "','";
    case TokenKind::dot: return "'.'";
    case TokenKind::colon: return "':'";
    case TokenKind::semicolon: return "';'";
    case TokenKind::assign: return "'='";
    case TokenKind::plus: return "'+'";
    case TokenKind::minus: return "'-'";
    case TokenKind::star: return "'*'";
    case TokenKind::slash: return "'/'";
    case TokenKind::caret: return "'^'";
    case TokenKind::percent: return "'%'";
    case TokenKind::less: return "'<'";
    case TokenKind::less_equal: return "'<='";
    case TokenKind::greater: return "'>'";
    case TokenKind::greater_equal: return "'>='";
    case TokenKind::equal_equal: return "'=='";
    case TokenKind::not_equal: return "'!='";
    case TokenKind::approx: return "'~='";
    case TokenKind::arrow: return "'->'";
    case TokenKind::dot_dot: return "'..'";
    default: return "a token";
  }
}

LexResult lex(const SourceFile& file, DiagnosticEngine& diagnostics, std::size_t max_errors) {
  return Lexer(file, diagnostics, max_errors).run();
}

}  // namespace marionette::lang
