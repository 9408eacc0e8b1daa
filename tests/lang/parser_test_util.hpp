// Helpers of the parser tests (test_parser_*.cpp): parse a script held in memory, its tree as
// S-expressions, its errors as "line:column code: message".
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "lang/ast.hpp"
#include "lang/ast_printer.hpp"
#include "lang/diagnostics.hpp"
#include "lang/parser.hpp"
#include "lang/source.hpp"

namespace marionette::lang::parser_testing {

struct Parsed {
  SourceManager sources;
  std::uint32_t id = 0;
  std::unique_ptr<DiagnosticEngine> diagnostics;
  std::unique_ptr<ast::Script> script;

  const SourceFile& file() const { return sources.file(id); }
  std::vector<std::string> errors() const {
    std::vector<std::string> out;
    for (const auto& d : diagnostics->diagnostics()) {
      const auto lc = file().line_column(d.range.begin);
      out.push_back(std::to_string(lc.line) + ":" + std::to_string(lc.column) + " " + d.code + ": " + d.message);
    }
    return out;
  }
  // The text a range covers.
  std::string text(SourceRange r) const { return file().text().substr(r.begin, r.end - r.begin); }
};

inline std::unique_ptr<Parsed> parse_text(const std::string& text, ParseOptions options = {}) {
  auto p = std::make_unique<Parsed>();
  p->id = p->sources.add("t.task", text);
  p->diagnostics = std::make_unique<DiagnosticEngine>(p->sources);
  p->script = parse(p->file(), *p->diagnostics, options);
  return p;
}

// The tree of a script that must parse without errors, one statement per line (no final newline).
inline std::string sx(const std::string& text) {
  auto p = parse_text(text);
  EXPECT_TRUE(p->errors().empty()) << text << "\n" << p->diagnostics->render_all_text();
  std::string s = to_sexpr(*p->script);
  if (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

// A task body statement's tree.
inline std::string in_task(const std::string& statement) {
  auto p = parse_text("task t {\n" + statement + "\n}\n");
  EXPECT_TRUE(p->errors().empty()) << statement << "\n" << p->diagnostics->render_all_text();
  if (p->script->statements.empty()) return "<none>";
  const auto* task = p->script->statements[0]->as<ast::Task>();
  if (!task || task->body.statements.size() != 1) return "<not one statement>";
  return to_sexpr(*task->body.statements[0]);
}

// An expression's tree.
inline std::string ex(const std::string& text) {
  SourceManager sources;
  const auto id = sources.add("e.task", text);
  DiagnosticEngine diagnostics(sources);
  auto e = parse_expression(sources.file(id), diagnostics);
  EXPECT_FALSE(diagnostics.has_errors()) << text << "\n" << diagnostics.render_all_text();
  return e ? to_sexpr(*e) : "<null>";
}

inline std::vector<std::string> errs(const std::string& text) { return parse_text(text)->errors(); }

}  // namespace marionette::lang::parser_testing
