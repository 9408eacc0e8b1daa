// Symbols, scopes and modules: the built-in scope, imports, hoisting of declarations, procs
// and tasks, name lookup with its did-you-mean.
#include "lang/checker/internal/checker.hpp"

#include <algorithm>

#include "lang/limits.hpp"
#include "lang/units.hpp"

namespace marionette::lang::check {

namespace {

void collect_transitive(CheckContext& ctx, std::size_t m, std::vector<bool>& seen, std::vector<std::size_t>& out);
const ast::Import* find_import_stmt(CheckContext& ctx, const Module& module, std::size_t target);
void collect_assigned(CheckContext& ctx, const ast::Stmt& st);
void collect_assigned(CheckContext& ctx, const ast::Block& b);
void hoist(CheckContext& ctx, const ast::Stmt& st);
Symbol& hoist_declaration(CheckContext& ctx, const ast::Declaration& decl, Symbol* owner);
void declare_scene(CheckContext& ctx, const Symbol& s);
void collect_names(CheckContext& ctx, std::vector<std::string>& out);

}  // namespace

const char* statement_word(const ast::Stmt& st) {
  switch (st.kind) {
    case ast::StmtKind::import_: return "import";
    case ast::StmtKind::task: return "task";
    case ast::StmtKind::proc: return "proc";
    default: return "declaration";
  }
}

Symbol& make_symbol(CheckContext& ctx, std::string name, SymbolKind kind, Type type, SourceRange range) {
  Symbol& s = ctx.program.symbols.emplace_back();
  s.name = std::move(name);
  s.kind = kind;
  s.type = std::move(type);
  s.range = range;
  s.module = static_cast<std::uint32_t>(ctx.module);
  return s;
}

Scope& make_scope(CheckContext& ctx, const Scope* parent) {
  Scope& s = ctx.program.scopes.emplace_back();
  s.parent = parent;
  return s;
}

void make_builtins(CheckContext& ctx) {
  ctx.builtins = &make_scope(ctx, nullptr);
  for (const BuiltinInfo& b : builtins()) {
    Symbol& s = make_symbol(ctx, std::string(b.name), SymbolKind::builtin, Type::of(TypeKind::function), {});
    s.builtin = b.id;
    ctx.builtins->symbols[s.name] = &s;
  }
  for (const char* h : kHands) {
    Symbol& s = make_symbol(ctx, h, SymbolKind::hand, Type::of(TypeKind::hand), {});
    ctx.builtins->symbols[s.name] = &s;
  }
  for (const char* f : kFeet) {
    Symbol& s = make_symbol(ctx, f, SymbolKind::foot, Type::of(TypeKind::foot), {});
    ctx.builtins->symbols[s.name] = &s;
  }
}

std::string where(CheckContext& ctx, SourceRange range) {
  if (!ctx.sources.valid(range.file)) return "";
  const SourceFile& f = ctx.sources.file(range.file);
  const auto lc = f.line_column(range.begin);
  if (range.file == ctx.current_file) return "line " + std::to_string(lc.line);
  return f.path() + ":" + std::to_string(lc.line);
}

// Declares `sym` in `scope`; on a clash reports a duplicate (note at the first) and returns false.
bool declare(CheckContext& ctx, Scope& scope, Symbol& sym, bool check_parent_imports) {
  const Symbol* first = scope.find_local(sym.name);
  if (first == nullptr && check_parent_imports && scope.parent != nullptr && scope.parent != ctx.builtins)
    first = scope.parent->find_local(sym.name);
  if (first != nullptr && first != &sym) {
    auto& diag = ctx.diags.error(
        "duplicate-declaration", sym.range,
        "duplicate declaration of " + quote_name(sym.name) + "; first declared at " + where(ctx, first->range));
    if (ctx.sources.valid(first->range.file))
      diag.notes.push_back({"first declaration of " + quote_name(sym.name), first->range});
    return false;
  }
  scope.symbols[sym.name] = &sym;
  return true;
}

namespace {
void collect_transitive(CheckContext& ctx, std::size_t m, std::vector<bool>& seen, std::vector<std::size_t>& out) {
  for (std::size_t i : ctx.program.modules[m].imports) {
    if (seen[i]) continue;
    seen[i] = true;
    out.push_back(i);
    collect_transitive(ctx, i, seen, out);
  }
}
}  // namespace

void check_module(CheckContext& ctx, std::size_t index) {
  ctx.module = index;
  Module& module = ctx.program.modules[index];
  ctx.current_file = module.file;
  // The scope of everything imported (transitively), then the module's own top level.
  Scope& imported = make_scope(ctx, ctx.builtins);
  for (std::size_t direct : module.imports) {
    std::vector<bool> seen(ctx.program.modules.size(), false);
    std::vector<std::size_t> reach{direct};
    seen[direct] = true;
    collect_transitive(ctx, direct, seen, reach);
    const ast::Import* import_stmt = find_import_stmt(ctx, module, direct);
    for (std::size_t r : reach) {
      const Scope* s = ctx.module_scopes[r];
      if (s == nullptr) continue;
      for (const auto& [name, sym] : s->symbols) {
        if (sym->module != r) continue;  // only the module's own declarations
        const Symbol* existing = imported.find_local(name);
        if (existing != nullptr && existing != sym) {
          if (import_stmt != nullptr) {
            auto& diag = ctx.diags.error("import-conflict", import_stmt->path_range,
                                         quote_name(name) + " is declared both in " +
                                             ctx.program.modules[existing->module].path + " and in " +
                                             ctx.program.modules[sym->module].path);
            diag.notes.push_back({"the other declaration of " + quote_name(name), existing->range});
          }
          continue;
        }
        imported.symbols[name] = sym;
      }
    }
  }
  ctx.top = &make_scope(ctx, &imported);
  ctx.module_scopes[index] = ctx.top;
  module.scope = ctx.top;
  ctx.scope = ctx.top;
  ctx.in_body = false;
  if (!module.script) return;
  const auto& statements = module.script->statements;

  ctx.assigned.clear();
  for (const auto& st : statements) collect_assigned(ctx, *st);

  // Hoist declarations, procs and tasks.
  for (const auto& st : statements) hoist(ctx, *st);
  // Manikins visible here (for unqualified hands).
  collect_visible_manikins(ctx, ctx.top);

  // Lets not reached yet, for "used before its declaration".
  ctx.pending_lets.clear();
  for (const auto& st : statements)
    if (const auto* let = st->as<ast::Let>()) ctx.pending_lets.emplace(let->name.name, let);

  // Top-level statements in order; task and proc bodies afterwards (they see every top-level let).
  std::vector<const ast::Stmt*> bodies;
  for (const auto& st : statements) {
    if (st->kind == ast::StmtKind::task || st->kind == ast::StmtKind::proc) {
      bodies.push_back(st.get());
      continue;
    }
    check_statement(ctx, *st);
  }
  ctx.pending_lets.clear();
  for (const ast::Stmt* st : bodies) {
    if (const auto* proc = st->as<ast::Proc>()) check_proc(ctx, *proc);
    if (const auto* task = st->as<ast::Task>()) check_task(ctx, *task);
  }
}

// The manikins declared in `from` and its parents (for unqualified hands), in declaration order
// (imported modules first).
void collect_visible_manikins(CheckContext& ctx, const Scope* from) {
  ctx.visible_manikins.clear();
  for (const Scope* s = from; s != nullptr && s != ctx.builtins; s = s->parent)
    for (const auto& [name, sym] : s->symbols)
      if (sym->type.kind == TypeKind::manikin && sym->kind == SymbolKind::declaration)
        if (std::find(ctx.visible_manikins.begin(), ctx.visible_manikins.end(), sym) == ctx.visible_manikins.end())
          ctx.visible_manikins.push_back(sym);
  std::sort(ctx.visible_manikins.begin(), ctx.visible_manikins.end(), [](const Symbol* a, const Symbol* b) {
    if (a->module != b->module) return a->module < b->module;
    return a->range.begin < b->range.begin;
  });
}

namespace {
const ast::Import* find_import_stmt(CheckContext& ctx, const Module& module, std::size_t target) {
  const std::string& key = ctx.program.modules[target].key;
  (void)key;
  for (const auto& st : module.script->statements) {
    if (const auto* imp = st->as<ast::Import>()) {
      const Module& t = ctx.program.modules[target];
      if (t.name == imp->path) return imp;
    }
  }
  return nullptr;
}

void collect_assigned(CheckContext& ctx, const ast::Stmt& st) {
  ast::visit(st, ast::overloaded{
                     [&](const ast::Assign& a) { ctx.assigned.insert(a.target.name); },
                     [&](const ast::Task& t) { collect_assigned(ctx, t.body); },
                     [&](const ast::Proc& p) { collect_assigned(ctx, p.body); },
                     [&](const ast::For& f) { collect_assigned(ctx, f.body); },
                     [&](const ast::If& i) {
                       for (const auto& b : i.branches) collect_assigned(ctx, b.body);
                       if (i.else_block) collect_assigned(ctx, *i.else_block);
                     },
                     [&](const auto&) {},
                 });
}

void collect_assigned(CheckContext& ctx, const ast::Block& b) {
  for (const auto& s : b.statements) collect_assigned(ctx, *s);
}

void hoist(CheckContext& ctx, const ast::Stmt& st) {
  if (const auto* decl = st.as<ast::Declaration>()) {
    hoist_declaration(ctx, *decl, nullptr);
  } else if (const auto* proc = st.as<ast::Proc>()) {
    Symbol& s = make_symbol(ctx, proc->name.name, SymbolKind::proc, Type::of(TypeKind::proc), proc->name.range);
    s.stmt = proc;
    ctx.program.bindings[proc] = &s;
    declare(ctx, *ctx.top, s, true);
  } else if (const auto* task = st.as<ast::Task>()) {
    Symbol& s = make_symbol(ctx, task->name.name, SymbolKind::task, Type::of(TypeKind::task), task->name.range);
    s.stmt = task;
    ctx.program.bindings[task] = &s;
    if (declare(ctx, *ctx.top, s, true)) ctx.program.tasks.push_back(&s);
  }
}

// One scene per program, imports included (modules are hoisted in dependency order, so the first
// is the one an imported module declares).
void declare_scene(CheckContext& ctx, const Symbol& s) {
  if (ctx.scene == nullptr) {
    ctx.scene = &s;
    return;
  }
  auto& diag = ctx.diags.error("duplicate-scene", s.range,
                               "second scene declaration; the first is at " + where(ctx, ctx.scene->range));
  diag.notes.push_back({"the first scene declaration, " + quote_name(ctx.scene->name), ctx.scene->range});
}

Symbol& hoist_declaration(CheckContext& ctx, const ast::Declaration& decl, Symbol* owner) {
  const bool is_floor = decl.decl_kind == DeclKind::floor;
  Symbol& s =
      make_symbol(ctx, is_floor ? "floor" : decl.name.name, is_floor ? SymbolKind::floor : SymbolKind::declaration,
                  Type::of(decl_type_kind(decl.decl_kind)), decl.name.range);
  s.decl = &decl;
  s.stmt = &decl;
  s.owner = owner;
  ctx.program.bindings[&decl] = &s;
  if (owner != nullptr) {
    auto it = owner->members.find(s.name);
    if (it != owner->members.end()) {
      auto& diag =
          ctx.diags.error("duplicate-declaration", s.range,
                          "duplicate declaration of " + quote_name(s.name) + " in cable " + quote_name(owner->name) +
                              "; first declared at " + where(ctx, it->second->range));
      diag.notes.push_back({"first declaration of " + quote_name(s.name), it->second->range});
    } else {
      owner->members[s.name] = &s;
    }
  } else if (declare(ctx, *ctx.top, s, true)) {
    if (decl.decl_kind == DeclKind::manikin) ctx.program.manikins.push_back(&s);
    if (decl.decl_kind == DeclKind::scene) declare_scene(ctx, s);
  }
  if (decl.decl_kind == DeclKind::cable) {
    for (const auto& nested : decl.nested) hoist_declaration(ctx, *nested, &s);
  }
  if (decl.decl_kind == DeclKind::manikin) {
    for (const char* h : kHands) {
      Symbol& hs = make_symbol(ctx, h, SymbolKind::hand, Type::of(TypeKind::hand), decl.name.range);
      hs.owner = &s;
      s.members[h] = &hs;
    }
    for (const char* f : kFeet) {
      Symbol& fs = make_symbol(ctx, f, SymbolKind::foot, Type::of(TypeKind::foot), decl.name.range);
      fs.owner = &s;
      s.members[f] = &fs;
    }
  }
  return s;
}

void collect_names(CheckContext& ctx, std::vector<std::string>& out) {
  for (const Scope* s = ctx.scope; s != nullptr; s = s->parent)
    for (const auto& [name, sym] : s->symbols)
      if (sym != ctx.current_decl) out.push_back(name);  // not the declaration being checked
}
}  // namespace

const Symbol* lookup(CheckContext& ctx, const std::string& name, SourceRange range, bool report) {
  if (const Symbol* s = ctx.scope->find(name)) return s;
  if (!report) return nullptr;
  if (auto it = ctx.pending_lets.find(name); it != ctx.pending_lets.end() && !ctx.in_body) {
    auto& diag =
        ctx.diags.error("use-before-declaration", range,
                        quote_name(name) + " is used before its declaration at " + where(ctx, it->second->name.range));
    diag.notes.push_back({quote_name(name) + " is declared here", it->second->name.range});
    return nullptr;
  }
  std::string message = "unknown name " + quote_name(name);
  std::vector<std::string> candidates;
  collect_names(ctx, candidates);
  std::string suggestion = closest_match(name, candidates);
  if (suggestion.empty()) {
    // A clip or segment named without its cable?
    for (const Scope* s = ctx.scope; s != nullptr && suggestion.empty(); s = s->parent)
      for (const auto& [cname, sym] : s->symbols)
        if (sym->type.kind == TypeKind::cable && sym->members.count(name)) {
          suggestion = cname + "." + name;
          break;
        }
  }
  if (!suggestion.empty()) message += "; did you mean " + quote_name(suggestion) + "?";
  ctx.diags.error("unknown-name", range, message);
  return nullptr;
}

}  // namespace marionette::lang::check
