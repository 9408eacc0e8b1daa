// The checker's entry points (lang/checker.hpp). The passes are in lang/checker/ (internal/checker.hpp
// lists them); this file runs them over a program or a REPL line.
#include "lang/checker.hpp"

#include "lang/checker/internal/checker.hpp"

namespace marionette::lang {

// ---------------------------------------------------------------------------------------------
// CheckedProgram / Scope accessors

const Symbol* Scope::find_local(std::string_view name) const {
  auto it = symbols.find(name);
  return it == symbols.end() ? nullptr : it->second;
}

const Symbol* Scope::find(std::string_view name) const {
  for (const Scope* s = this; s != nullptr; s = s->parent)
    if (const Symbol* sym = s->find_local(name)) return sym;
  return nullptr;
}

const ExprInfo* CheckedProgram::info(const ast::Expr& e) const {
  auto it = expressions.find(&e);
  return it == expressions.end() ? nullptr : &it->second;
}

const Symbol* CheckedProgram::symbol_of(const void* node) const {
  auto it = bindings.find(node);
  return it == bindings.end() ? nullptr : it->second;
}

const Symbol* CheckedProgram::global(std::string_view name) const {
  const Module* m = main();
  if (m == nullptr || m->scope == nullptr) return nullptr;
  return m->scope->find(name);
}

namespace {

using namespace check;

// The scopes of a REPL line (docs/repl.md): line (its own lets) -> session (earlier lines' lets)
// -> locals of the running body -> module; the built-ins are the module's outermost scope.
void open_snippet_scopes(CheckContext& ctx, std::uint32_t file, const SnippetContext& context) {
  CheckedProgram& p = ctx.program;
  ctx.snippet = true;
  ctx.module = context.module < p.modules.size() ? context.module : p.main_module;
  ctx.current_file = file;
  ctx.module_scopes.assign(p.modules.size(), nullptr);
  for (std::size_t i = 0; i < p.modules.size(); ++i) ctx.module_scopes[i] = p.modules[i].scope;
  const Scope* module_scope = ctx.module < p.modules.size() ? p.modules[ctx.module].scope : nullptr;
  ctx.builtins = nullptr;
  for (const Scope* s = module_scope; s != nullptr; s = s->parent)
    if (s->parent == nullptr) ctx.builtins = const_cast<Scope*>(s);
  if (ctx.builtins == nullptr) make_builtins(ctx);  // a program without modules: only the built-ins
  Scope& locals = make_scope(ctx, module_scope ? module_scope : ctx.builtins);
  for (const Symbol* l : context.locals)
    if (l != nullptr) locals.symbols[l->name] = l;  // later (inner) bindings shadow earlier ones
  Scope& session = make_scope(ctx, &locals);
  for (const auto& [name, sym] : context.session) session.symbols[name] = sym;
  ctx.top = &make_scope(ctx, &session);
  ctx.scope = ctx.top;
  ctx.in_body = true;  // everything of the module is visible (no "used before its declaration")
  ctx.proc = nullptr;
  ctx.grasps.unknown = true;  // who holds what is the run's business, not a static question here
  collect_visible_manikins(ctx, module_scope);
}

void check_snippet_statements(CheckContext& ctx, const ast::Script& script) {
  for (const auto& st : script.statements) {
    switch (st->kind) {
      case ast::StmtKind::import_:
      case ast::StmtKind::task:
      case ast::StmtKind::proc:
      case ast::StmtKind::declaration:
        ctx.diags.error(
            "misplaced-statement", st->range,
            std::string("a ") + statement_word(*st) +
                " cannot be added at the prompt (the running program's scene and procs are fixed); add it to the "
                "file and 'reload'");
        continue;
      default: check_statement(ctx, *st);
    }
  }
}

}  // namespace

void check_program(CheckedProgram& program, DiagnosticEngine& diagnostics, const SourceManager& sources,
                   const FrontendOptions& options) {
  CheckContext ctx(program, diagnostics, sources, options);
  make_builtins(ctx);
  ctx.module_scopes.assign(program.modules.size(), nullptr);
  for (std::size_t i = 0; i < program.modules.size(); ++i) check_module(ctx, i);
  check_recursion(ctx);
  check_releases_in_procs(ctx);
  check_hand_flow(ctx);
}

std::vector<const Symbol*> check_snippet(CheckedProgram& program, DiagnosticEngine& diagnostics,
                                         const SourceManager& sources, const FrontendOptions& options,
                                         const ast::Script* script, const ast::Expr* expression, std::uint32_t file,
                                         const SnippetContext& context) {
  CheckContext ctx(program, diagnostics, sources, options);
  open_snippet_scopes(ctx, file, context);
  if (expression != nullptr) {
    ExprInfo info = check_expr(ctx, *expression);
    if (info.type.kind == TypeKind::none)
      diagnostics.error("no-value", expression->range, "this call has no value to show");
  }
  if (script != nullptr) check_snippet_statements(ctx, *script);
  std::vector<const Symbol*> lets;
  if (script != nullptr)
    for (const auto& st : script->statements)
      if (st->kind == ast::StmtKind::let)
        if (const Symbol* s = program.symbol_of(st.get())) lets.push_back(s);
  return lets;
}

}  // namespace marionette::lang
