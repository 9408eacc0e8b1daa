// The parser of the task language: recursive descent for statements and declarations, Pratt
// (binding powers of docs/language.md §6) for expressions.
//
// Diagnostics it reports (codes): "syntax" (expected X, found Y), "unclosed-delimiter" (with a note
// at the opener), "unknown-property" (with did-you-mean), "unknown-unit" (after `in`),
// "misplaced-statement" (an instruction outside task/proc, a declaration or import inside a block,
// a segment/clip outside a cable), "nesting-too-deep", "too-many-errors"; and the lexer's
// ("unexpected-character", "invalid-utf8", "unterminated-string", "invalid-escape",
// "malformed-number"). Placement errors are reported by the parser; the checker need not repeat
// them. Repeated / missing properties and named arguments are the checker's.
#pragma once

#include <cstddef>
#include <memory>

#include "lang/ast.hpp"
#include "lang/diagnostics.hpp"
#include "lang/source.hpp"

namespace marionette::lang {

// Blocks and expressions nested deeper than this are an error ("nesting-too-deep"), not a crash.
// The limit bounds the height of every tree the parser returns, so recursive walks are safe.
inline constexpr int kMaxNestingDepth = 256;
// After this many errors in one file the parser stops ("too-many-errors").
inline constexpr std::size_t kMaxSyntaxErrors = 100;

struct ParseOptions {
  // Accept instructions (grasp, move, ...) outside task/proc bodies, e.g. for a REPL line.
  bool instructions_at_top_level = false;
};

// Parses one file. Never throws; syntax errors go to `diagnostics` (recovering at statement
// boundaries so that many are reported). Always returns a Script (possibly partial: a statement
// that could not be built is left out, except a `let` that failed after its name, which is kept
// with a null value; one with only trailing junk is kept, a `let` then also with a null value). Ranges of the tree
// are in `file` (SourceRange::file == file.id()); its tree height is at most kMaxNestingDepth.
std::unique_ptr<ast::Script> parse(const SourceFile& file, DiagnosticEngine& diagnostics,
                                   const ParseOptions& options = {});

// For the REPL: a snippet (one line or several) parsed as statements, instructions allowed.
std::unique_ptr<ast::Script> parse_snippet(const SourceFile& file, DiagnosticEngine& diagnostics);

// The whole file as one expression (tests, REPL `= expr`). Returns null after a syntax error.
ast::ExprPtr parse_expression(const SourceFile& file, DiagnosticEngine& diagnostics);

}  // namespace marionette::lang
