// Calls of procs and of overrides (`material(E: ...)`), named and positional arguments, the
// recursion check over the call graph.
#include "lang/checker/internal/checker.hpp"

#include <functional>

#include "lang/limits.hpp"
#include "lang/units.hpp"

namespace marionette::lang::check {

namespace {

ExprInfo check_override(CheckContext& ctx, const ast::Call& call, const Symbol& base);
ExprInfo check_proc_call(CheckContext& ctx, const ast::Call& call, const Symbol& proc);

}  // namespace

// Named arguments against a parameter list; returns the argument infos by parameter name.
BoundArgs bind_named(CheckContext& ctx, const ast::Call& call, const std::string& callee,
                     const std::vector<ParamSpec>& params) {
  BoundArgs bound;
  std::vector<std::string> names;
  for (const auto& p : params) names.push_back(p.name);
  std::set<std::string> suggested;  // parameters an unknown argument was probably meant as
  bool positional = false;
  for (const auto& arg : call.args) {
    if (!arg.name) {
      positional = true;
      std::string example;
      for (std::size_t i = 0; i < params.size() && i < 2; ++i)
        example += std::string(i ? ", " : "") + params[i].name + ": ...";
      ctx.diags.error("unnamed-argument", arg.range,
                      "the arguments of " + quote_name(callee) + " are named: " + callee + "(" + example + ")");
      if (arg.value) check_expr(ctx, *arg.value);
      continue;
    }
    const ParamSpec* spec = nullptr;
    for (const auto& p : params)
      if (arg.name->name == p.name) spec = &p;
    if (spec == nullptr) {
      std::string message = quote_name(callee) + " has no parameter " + quote_name(arg.name->name);
      const std::string s = closest_match(arg.name->name, names);
      if (!s.empty()) message += "; did you mean " + quote_name(s) + "?";
      ctx.diags.error("unknown-argument", arg.name->range, message);
      suggested.insert(s);
      // A misspelt direction parameter (`upp: +z`): its axis literal was read as `+ z`; leave it.
      bool direction = false;
      for (const auto& p : params)
        if (s == p.name) direction = p.expected().direction;
      if (arg.value && !direction) check_expr(ctx, *arg.value);
      continue;
    }
    if (auto it = bound.find(spec->name); it != bound.end()) {
      auto& diag = ctx.diags.error("duplicate-argument", arg.name->range,
                                   "argument " + quote_name(spec->name) + " is given twice");
      diag.notes.push_back({"first given here", it->second.second->range});
      if (arg.value) check_expr(ctx, *arg.value);
      continue;
    }
    const std::string what = "argument " + quote_name(spec->name) + " of " + quote_name(callee);
    const Expected expected = spec->expected();
    ExprInfo info = expected.direction ? check_direction(ctx, arg.value.get(), what)
                                       : expect_info(ctx, arg.value ? check_expr(ctx, *arg.value) : ExprInfo{},
                                                     arg.value.get(), expected, what);
    check_range(ctx, info, arg.value.get(), spec->check, what);
    bound.emplace(spec->name, std::make_pair(info, &arg));
  }
  for (const auto& p : params)
    if (p.required && !bound.count(p.name) && !positional && !suggested.count(p.name))
      ctx.diags.error("missing-argument", call.range,
                      quote_name(callee) + " is missing the argument " + quote_name(p.name));
  return bound;
}

// Positional arguments: checks the count; returns their infos.
std::optional<std::vector<ExprInfo>> bind_positional(CheckContext& ctx, const ast::Call& call,
                                                     const std::string& callee, std::size_t min, std::size_t max) {
  std::vector<ExprInfo> infos;
  bool ok = true;
  for (const auto& arg : call.args) {
    if (arg.name) {
      ctx.diags.error(
          "unknown-argument", arg.name->range,
          quote_name(callee) + " takes its arguments by position; remove " + quote_name(arg.name->name + ":"));
      ok = false;
    }
    infos.push_back(arg.value ? check_expr(ctx, *arg.value) : of(Type::error()));
  }
  const std::size_t n = call.args.size();
  if (n < min || n > max) {
    std::string count = min == max        ? std::to_string(min)
                        : max == SIZE_MAX ? "at least " + std::to_string(min)
                                          : std::to_string(min) + " to " + std::to_string(max);
    ctx.diags.error("argument-count", call.range,
                    quote_name(callee) + " takes " + count + " argument" + (min == 1 && max == 1 ? "" : "s") +
                        ", found " + std::to_string(n));
    return std::nullopt;
  }
  if (!ok) return std::nullopt;
  return infos;
}

ExprInfo check_call(CheckContext& ctx, const ast::Call& call, bool statement) {
  const ast::Name* callee = call.callee ? call.callee->as<ast::Name>() : nullptr;
  if (callee == nullptr) {
    ExprInfo c = call.callee ? check_expr(ctx, *call.callee) : of(Type::error());
    for (const auto& arg : call.args)
      if (arg.value) check_expr(ctx, *arg.value);
    if (!c.type.unknown()) ctx.diags.error("not-callable", call.callee->range, describe(c.type) + " cannot be called");
    return of(Type::error());
  }
  const Symbol* s = lookup(ctx, callee->id.name, callee->id.range, true);
  if (s == nullptr) {
    for (const auto& arg : call.args)
      if (arg.value) check_expr(ctx, *arg.value);
    return of(Type::error());
  }
  record(ctx, *call.callee, ExprInfo{s->type, std::nullopt, s});
  ExprInfo result;
  if (s->kind == SymbolKind::builtin) {
    result = check_builtin(ctx, call, builtin_info(*s->builtin));
  } else if (s->kind == SymbolKind::proc) {
    result = check_proc_call(ctx, call, *s);
    if (!statement) {
      ctx.diags.error("no-value", call.range, "proc " + quote_name(s->name) + " does not return a value");
      result = of(Type::error());
    }
  } else if (s->kind == SymbolKind::declaration && s->decl &&
             (s->decl->decl_kind == DeclKind::manikin_model || s->decl->decl_kind == DeclKind::material)) {
    result = check_override(ctx, call, *s);
  } else if (s->kind == SymbolKind::parameter && s->type.unknown()) {
    for (const auto& arg : call.args)
      if (arg.value) check_expr(ctx, *arg.value);
    result = of(Type::any());
  } else {
    for (const auto& arg : call.args)
      if (arg.value) check_expr(ctx, *arg.value);
    ctx.diags.error("not-callable", callee->id.range,
                    found_text(ExprInfo{s->type, std::nullopt, s}) + " cannot be called");
    result = of(Type::error());
  }
  result.symbol = result.symbol ? result.symbol : nullptr;
  return result;
}

namespace {
ExprInfo check_override(CheckContext& ctx, const ast::Call& call, const Symbol& base) {
  const bool model = base.decl->decl_kind == DeclKind::manikin_model;
  std::vector<ParamSpec> params;
  if (model) {
    params = {{"sex", Expected::string, false, Check::none},
              {"stature", e_length, false, Check::positive},
              {"mass", e_mass, false, Check::positive}};
  } else {
    for (const auto& spec : prop_specs(DeclKind::material))
      params.push_back({spec.name, spec.expected, false, spec.check});
  }
  auto bound = bind_named(ctx, call, base.name, params);
  ExprInfo out = of(Type::of(model ? TypeKind::manikin_model : TypeKind::material));
  out.symbol = &base;
  if (!model) {
    const MaterialForm form = material_form_of(ctx, &base);
    const ast::Argument* iso = nullptr;
    const ast::Argument* eff = nullptr;
    for (const auto& [name, b] : bound) {
      if (is_isotropic_property(name) && !iso) iso = b.second;
      if (is_effective_property(name) && !eff) eff = b.second;
    }
    const ast::Argument* wrong = form == MaterialForm::isotropic   ? eff
                                 : form == MaterialForm::effective ? iso
                                                                   : nullptr;
    if (iso && eff && form == MaterialForm::unknown) wrong = eff;
    if (wrong != nullptr) {
      ctx.diags.error("conflicting-properties", wrong->name->range,
                      "material " + quote_name(base.name) + " is of the " +
                          std::string(form == MaterialForm::effective ? "effective" : "isotropic") +
                          " form; it cannot be given " + quote_name(wrong->name->name));
    }
    ctx.call_forms[&call] = form;
  } else if (auto it = bound.find("sex");
             it != bound.end() && it->second.first.constant && it->second.first.constant->is_string()) {
    const std::string& v = std::get<std::string>(it->second.first.constant->value);
    if (v != "male" && v != "female")
      ctx.diags.error("out-of-range", it->second.second->value->range,
                      "'sex' must be \"male\" or \"female\"; found \"" + v + "\"");
  }
  return out;
}

ExprInfo check_proc_call(CheckContext& ctx, const ast::Call& call, const Symbol& proc) {
  const auto* decl = static_cast<const ast::Proc*>(proc.stmt);
  if (ctx.proc != nullptr)
    ctx.calls[ctx.proc].push_back({&proc, call.range});
  else
    ctx.top_calls.push_back(&proc);
  if (ctx.proc == nullptr) {
    // The grasps inside the proc happen now (for the release check of tasks).
    std::set<const Symbol*> visited;
    apply_proc_grasps(ctx, &proc, visited);
  }
  std::map<std::string, const ast::Argument*, std::less<>> given;
  std::vector<std::string> names;
  for (const auto& p : decl->params) names.push_back(p.name.name);
  std::set<std::string> suggested;
  bool positional = false;
  for (const auto& arg : call.args) {
    ExprInfo info = arg.value ? check_expr(ctx, *arg.value) : of(Type::error());
    if (!arg.name) {
      positional = true;
      std::string example;
      for (std::size_t i = 0; i < decl->params.size() && i < 2; ++i)
        example += std::string(i ? ", " : "") + decl->params[i].name.name + ": ...";
      ctx.diags.error(
          "unnamed-argument", arg.range,
          "arguments of proc " + quote_name(proc.name) + " must be named: " + proc.name + "(" + example + ")");
      continue;
    }
    const ast::Param* param = nullptr;
    for (const auto& p : decl->params)
      if (p.name.name == arg.name->name) param = &p;
    if (param == nullptr) {
      std::string message = "proc " + quote_name(proc.name) + " has no parameter " + quote_name(arg.name->name);
      const std::string s = closest_match(arg.name->name, names);
      if (!s.empty()) message += "; did you mean " + quote_name(s) + "?";
      suggested.insert(s);
      auto& diag = ctx.diags.error("unknown-argument", arg.name->range, message);
      diag.notes.push_back({"proc " + quote_name(proc.name) + " is declared here", proc.range});
      continue;
    }
    if (auto it = given.find(param->name.name); it != given.end()) {
      auto& diag = ctx.diags.error("duplicate-argument", arg.name->range,
                                   "argument " + quote_name(param->name.name) + " is given twice");
      diag.notes.push_back({"first given here", it->second->range});
      continue;
    }
    given.emplace(param->name.name, &arg);
    if (info.type.kind == TypeKind::none) {
      ctx.diags.error("no-value", arg.value->range, "a proc call has no value");
      continue;
    }
    // A parameter with a default takes values of the default's type.
    if (param->default_value) {
      const ExprInfo* def = ctx.program.info(*param->default_value);
      if (def && !def->type.unknown() && !info.type.unknown() && !(def->type == info.type)) {
        const bool dims = def->type.kind == info.type.kind;
        ctx.diags.error(dims ? "dimension-mismatch" : "type-mismatch", arg.value->range,
                        "argument " + quote_name(param->name.name) + " of proc " + quote_name(proc.name) + " expects " +
                            describe(def->type) + " (the type of its default), found " + found_text(info));
      }
    }
  }
  for (const auto& p : decl->params) {
    if (p.default_value || given.count(p.name.name) || positional || suggested.count(p.name.name)) continue;
    auto& diag = ctx.diags.error(
        "missing-argument", call.range,
        "call of proc " + quote_name(proc.name) + " is missing the argument " + quote_name(p.name.name));
    diag.notes.push_back({"parameter " + quote_name(p.name.name) + " is declared here", p.name.range});
  }
  ExprInfo out = of(Type::none());
  out.symbol = &proc;
  return out;
}
}  // namespace

void check_recursion(CheckContext& ctx) {
  std::set<const Symbol*> done;
  std::vector<const Symbol*> stack;
  std::set<std::pair<std::uint32_t, std::uint32_t>> reported;
  std::function<void(const Symbol*)> dfs = [&](const Symbol* p) {
    if (done.count(p)) return;
    stack.push_back(p);
    for (const auto& [callee, range] : ctx.calls[p]) {
      auto it = std::find(stack.begin(), stack.end(), callee);
      if (it != stack.end()) {
        if (!reported.insert({range.file, range.begin}).second) continue;
        std::string chain;
        for (auto j = it; j != stack.end(); ++j) chain += (*j)->name + " -> ";
        chain += callee->name;
        ctx.diags.error(
            "recursion", range,
            "recursive call of proc " + quote_name(callee->name) + " (" + chain + "); procs may not call themselves");
        continue;
      }
      if (stack.size() < 10000) dfs(callee);
    }
    stack.pop_back();
    done.insert(p);
  };
  for (const Symbol& s : ctx.program.symbols)
    if (s.kind == SymbolKind::proc) dfs(&s);
}

}  // namespace marionette::lang::check
