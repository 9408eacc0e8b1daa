// The Interpreter's statements: let, assign, print, expect, proc calls and loop sources; errors
// with the call stack. Expressions, built-ins, queries, declarations and instructions are
// Interpreter::Eval's, in runtime/interpreter/ (eval.hpp lists the parts).
#include "runtime/interpreter.hpp"

#include <algorithm>
#include <cmath>

#include "lang/limits.hpp"
#include "runtime/interpreter/internal/eval.hpp"

namespace marionette::runtime {

using namespace interp;

std::size_t RunState::failed_expectations() const {
  return static_cast<std::size_t>(
      std::count_if(expectations.begin(), expectations.end(), [](const ExpectationRecord& e) { return !e.passed; }));
}

// ---------------------------------------------------------------------------------------------
// Interpreter

Interpreter::Interpreter(const lang::CheckedProgram& program, const lang::SourceManager& sources)
    : program_(program), sources_(sources) {
  for (const Symbol& s : program_.symbols)
    if (s.kind == SymbolKind::parameter && s.param != nullptr) params_.emplace(s.param, &s);
}

void Interpreter::fail(const RunState& state, SourceRange range, std::string message,
                       std::vector<std::string> notes) const {
  RuntimeError e;
  e.message = std::move(message);
  e.range = range;
  e.notes = std::move(notes);
  e.stack = call_stack(state);
  throw RuntimeException(std::move(e));
}

std::vector<CallSite> Interpreter::call_stack(const RunState& state) const {
  std::vector<CallSite> out;
  for (auto it = state.activations.rbegin(); it != state.activations.rend(); ++it) {
    if (it->proc)
      out.push_back({"proc " + it->proc->name, it->call_site});
    else if (it->task)
      out.push_back({"task " + it->task->name, {}});
  }
  return out;
}

Value Interpreter::evaluate(const ast::Expr& expr, RunState& state) const { return Eval(*this, state).eval(expr); }

bool Interpreter::evaluate_condition(const ast::Expr& expr, RunState& state, const char* what) const {
  return Eval(*this, state).eval_bool(expr, what);
}

void Interpreter::bind_local(RunState& state, const Symbol* symbol, Value value) const {
  if (state.activations.empty()) state.activations.emplace_back();
  state.activations.back().locals.push_back({symbol, std::move(value)});
}

void Interpreter::execute_let(const ast::Let& let, RunState& state, bool module_level) const {
  const Symbol* s = program_.symbol_of(&let);
  if (s == nullptr) fail(state, let.range, "internal error: 'let " + let.name.name + "' has no symbol");
  Value v = evaluate(*let.value, state);
  if (v.is_none()) fail(state, let.value->range, "a proc call has no value");
  if (module_level)
    state.globals[s] = std::move(v);
  else
    bind_local(state, s, std::move(v));
}

void Interpreter::execute_assign(const ast::Assign& assign, RunState& state) const {
  Eval ev(*this, state);
  Value v = ev.eval(*assign.value);
  const std::string& name = assign.target.name;
  // The target: the checker's symbol when it records one, else the innermost visible binding of
  // that name (the current body's locals, then the top level of its module).
  Value* slot = nullptr;
  const Symbol* target = program_.symbol_of(&assign);
  if (target != nullptr) {
    slot = ev.find_local_mut(target);
    if (slot == nullptr)
      if (auto it = state.globals.find(target); it != state.globals.end()) slot = &it->second;
  } else {
    if (!state.activations.empty()) {
      auto& locals = state.activations.back().locals;
      for (auto it = locals.rbegin(); it != locals.rend() && slot == nullptr; ++it)
        if (it->symbol && it->symbol->name == name) {
          target = it->symbol;
          slot = &it->value;
        }
    }
    if (slot == nullptr) {
      const std::uint32_t module = state.activations.empty() ? static_cast<std::uint32_t>(program_.main_module)
                                                             : state.activations.back().module;
      const lang::Scope* scope = module < program_.modules.size() ? program_.modules[module].scope : nullptr;
      target = scope ? scope->find(name) : nullptr;
      if (target)
        if (auto it = state.globals.find(target); it != state.globals.end()) slot = &it->second;
    }
  }
  if (slot == nullptr)
    fail(state, assign.target.range, "'" + name + "' has no value to assign to (its 'let' has not run)");
  if (target && target->kind != SymbolKind::let)
    fail(state, assign.target.range, "cannot assign to " + qn(name) + "; only a 'let' binding can be assigned");
  if (!Eval::same_kind(*slot, v))
    fail(state, assign.value->range,
         "cannot assign " + describe(v) + " to " + qn(name) + ", which holds " + describe(*slot));
  *slot = std::move(v);
}

void Interpreter::execute_print(const ast::Print& print, RunState& state) const {
  std::string line;
  for (const auto& e : print.values) line += format_value(evaluate(*e, state), &state.scene);
  state.output.push_back({line, print.range, state.frames.size()});
}

namespace {

const ast::Expr* strip_groups(const ast::Expr* e) {
  while (e && e->kind == ast::ExprKind::group) e = static_cast<const ast::Group*>(e)->inner.get();
  return e;
}

bool written_as_percent(const ast::Expr* e) {
  e = strip_groups(e);
  const auto* n = e ? e->as<ast::NumberLiteral>() : nullptr;
  return n && n->unit && n->unit->factors.size() == 1 && n->unit->factors[0].name == "%";
}

}  // namespace

void Interpreter::execute_expect(const ast::Expect& expect, RunState& state) const {
  Eval ev(*this, state);
  ExpectationRecord rec;
  rec.range = expect.range;
  rec.text = source_text(sources_, expect.range);
  rec.frame_count = state.frames.size();
  if (!expect.is_approx()) {
    const ast::Expr* cond = strip_groups(expect.value.get());
    const auto* bin = cond ? cond->as<ast::Binary>() : nullptr;
    if (bin && ast::is_comparison(bin->op)) {
      Value l = ev.eval(*bin->lhs), r = ev.eval(*bin->rhs);
      Value result = ev.binary(bin->op, l, r, *bin);
      rec.passed = result.as<bool>();
      rec.message = ev.text(*bin->lhs) + " " + ast::binary_op_text(bin->op) + " " + ev.text(*bin->rhs) + ": " +
                    format_value(l, &state.scene, true) + " " + ast::binary_op_text(bin->op) + " " +
                    format_value(r, &state.scene, true) + (rec.passed ? " holds" : " is false");
    } else {
      rec.passed = ev.eval_bool(*expect.value, "'expect'");
      rec.message = ev.text(*expect.value) + (rec.passed ? " holds" : " is false");
    }
  } else {
    Value a = ev.eval(*expect.value), b = ev.eval(*expect.expected), t = ev.eval(*expect.tolerance);
    const auto* an = a.get_if<Number>();
    const auto* bn = b.get_if<Number>();
    const auto* av = a.get_if<Vector>();
    const auto* bv = b.get_if<Vector>();
    if (!(an || av)) fail(state, expect.value->range, "'~=' compares numbers or vectors, found " + describe(a));
    if (!((an && bn) || (av && bv)))
      fail(state, expect.expected->range, "'~=' compares " + describe(a) + " with " + describe(b));
    const Dimension d = an ? an->dimension : av->dimension;
    if (!(d == (bn ? bn->dimension : bv->dimension)))
      fail(state, expect.approx_range, "cannot compare " + lang::dimension_name(d) + " and " + describe(b));
    const auto* tn = t.get_if<Number>();
    if (tn == nullptr)
      fail(state, expect.tolerance->range, "the tolerance of '~=' must be a number, found " + describe(t));
    const bool relative =
        tn->dimension.dimensionless() && (!d.dimensionless() || written_as_percent(expect.tolerance.get()));
    if (!relative && !(tn->dimension == d))
      fail(state, expect.tolerance->range,
           "the tolerance of '~=' must be a percentage or " + lang::dimension_name(d) + ", found " + describe(t));
    if (tn->value < 0) fail(state, expect.tolerance->range, "the tolerance of '~=' must not be negative");
    const double diff = an ? std::abs(an->value - bn->value) : norm(av->value - bv->value);
    const double ref = an ? std::abs(bn->value) : norm(bv->value);
    const double allowed = relative ? tn->value * ref : tn->value;
    rec.passed = diff <= allowed;
    const std::string got = format_value(a, &state.scene), want = format_value(b, &state.scene);
    std::string tol = format_number({allowed, d});
    if (relative) tol += " (" + format_real(tn->value * 100) + "%)";
    std::string off = format_number({diff, d});
    if (ref > 0) off += " (" + format_real(diff / ref * 100) + "%)";
    rec.message = ev.text(*expect.value) + " ~= " + ev.text(*expect.expected) + " within " +
                  ev.text(*expect.tolerance) + ": got " + got + ", expected " + want + " ± " + tol + "; off by " + off;
  }
  if (!rec.passed) rec.stack = call_stack(state);
  state.expectations.push_back(std::move(rec));
}

void Interpreter::execute_declaration(const ast::Declaration& decl, RunState& state) const {
  const Symbol* s = program_.symbol_of(&decl);
  if (s == nullptr) fail(state, decl.range, "internal error: declaration without symbol");
  Eval(*this, state).ensure_declared(s, decl.name.range);
}

const ast::Block& Interpreter::enter_proc(const ast::Call& call, RunState& state) const {
  const lang::ExprInfo* ci = call.callee ? program_.info(*call.callee) : nullptr;
  const Symbol* proc = ci ? ci->symbol : nullptr;
  if (proc == nullptr || proc->kind != SymbolKind::proc || proc->stmt == nullptr)
    fail(state, call.range, "only a proc can be called as a statement");
  const auto& decl = static_cast<const ast::Proc&>(*proc->stmt);
  if (state.activations.size() >= 256) fail(state, call.range, "procs nested too deeply (256 calls)");
  Eval ev(*this, state);
  // Arguments in the caller's scope.
  std::vector<std::optional<Value>> given(decl.params.size());
  for (const auto& arg : call.args) {
    if (!arg.name) fail(state, arg.range, "arguments of proc " + qn(proc->name) + " must be named");
    std::size_t i = 0;
    while (i < decl.params.size() && decl.params[i].name.name != arg.name->name) ++i;
    if (i == decl.params.size())
      fail(state, arg.name->range, "proc " + qn(proc->name) + " has no parameter " + qn(arg.name->name));
    if (given[i]) fail(state, arg.name->range, "argument " + qn(arg.name->name) + " is given twice");
    Value v = ev.eval(*arg.value);
    if (v.is_none()) fail(state, arg.value->range, "a proc call has no value");
    given[i] = std::move(v);
  }
  for (std::size_t i = 0; i < decl.params.size(); ++i)
    if (!given[i] && !decl.params[i].default_value)
      fail(state, call.range,
           "call of proc " + qn(proc->name) + " is missing the argument " + qn(decl.params[i].name.name));
  Activation act;
  act.proc = proc;
  act.call_site = call.range;
  act.module = proc->module;
  for (auto it = state.activations.rbegin(); it != state.activations.rend(); ++it)
    if (it->task) {
      act.task = it->task;
      break;
    }
  state.activations.push_back(std::move(act));
  // Parameters in order; a default sees the parameters before it.
  for (std::size_t i = 0; i < decl.params.size(); ++i) {
    const ast::Param& p = decl.params[i];
    auto ps = params_.find(&p);
    const Symbol* sym = ps == params_.end() ? nullptr : ps->second;
    Value v;
    if (given[i]) {
      v = std::move(*given[i]);
      // A parameter with a default takes values of the default's type.
      if (p.default_value) {
        Value d = ev.eval(*p.default_value);
        if (!Eval::same_kind(d, v)) {
          state.activations.pop_back();
          fail(state, call.range,
               "argument " + qn(p.name.name) + " of proc " + qn(proc->name) + " expects " + describe(d) +
                   " (the type of its default), found " + describe(v));
        }
      }
    } else {
      v = ev.eval(*p.default_value);
    }
    bind_local(state, sym, std::move(v));
  }
  return decl.body;
}

Operation Interpreter::make_operation(const ast::Stmt& instruction, RunState& state) const {
  return Eval(*this, state).operation(instruction);
}

Value Interpreter::evaluate_loop_source(const ast::For& loop, RunState& state, std::size_t& count) const {
  Eval ev(*this, state);
  if (!loop.is_range()) {
    Value v = ev.eval(*loop.source);
    const List* l = v.get_if<List>();
    if (l == nullptr) fail(state, loop.source->range, "'for' expects a list or a range (a .. b), found " + describe(v));
    count = *l ? (*l)->size() : 0;
    return v;
  }
  const Number first = ev.number(ev.eval(*loop.source), loop.source->range, "the start of a range");
  const Number last = ev.number(ev.eval(*loop.range_end), loop.range_end->range, "the end of a range");
  if (!(first.dimension == last.dimension))
    fail(state, loop.range_end->range,
         "the end of the range expects " + lang::dimension_name(first.dimension) + ", found " +
             lang::dimension_name(last.dimension));
  Range r;
  r.first = first.value;
  r.dimension = first.dimension;
  if (loop.step) {
    const Number step = ev.number(ev.eval(*loop.step), loop.step->range, "the step of a range");
    if (!(step.dimension == first.dimension))
      fail(state, loop.step->range,
           "the step of the range expects " + lang::dimension_name(first.dimension) + ", found " +
               lang::dimension_name(step.dimension));
    if (step.value == 0) fail(state, loop.step->range, "the step of a range must not be zero");
    r.step = step.value;
  } else if (!first.dimension.dimensionless()) {
    fail(state, loop.source->range,
         "a range of " + lang::dimension_name(first.dimension) + " needs a step: '" +
             source_text(sources_, loop.source->range) + " .. " + source_text(sources_, loop.range_end->range) +
             " step ...'");
  }
  const double n = lang::range_element_count(first.value, last.value, r.step);
  if (n < 0) fail(state, loop.range, "the range has no finite number of elements");
  if (n > lang::kMaxRangeElements)
    fail(state, loop.range,
         "the range has " + format_real(n) + " elements; the limit is " + format_real(lang::kMaxRangeElements));
  r.count = static_cast<std::size_t>(n);
  count = r.count;
  return Value(r);
}

SceneState Interpreter::initial_scene_state(const Scene& scene) {
  SceneState s;
  for (const auto& m : scene.manikins) {
    ManikinState ms;
    ms.feet_sliding = m.feet_sliding;
    s.manikins.push_back(ms);
  }
  return s;
}

void Interpreter::update_peaks(RunState& state, const Frame& frame) {
  for (const ManikinFrame& mf : frame.manikins) {
    if (mf.manikin >= state.layout.manikins.size() || mf.manikin >= state.scene.manikins.size()) continue;
    const auto& names = state.layout.manikins[mf.manikin].joint_names;
    for (std::size_t j = 0; j < mf.joint_loads.size() && j < names.size(); ++j) {
      const std::string key = state.scene.manikins[mf.manikin].name + "." + names[j];
      const double v = std::abs(mf.joint_loads[j]);
      auto [it, inserted] = state.peak_loads.emplace(key, v);
      if (!inserted) it->second = std::max(it->second, v);
    }
    if (mf.ergonomics) {
      const std::string& name = state.scene.manikins[mf.manikin].name;
      for (const auto& [side, score] : {std::pair<const char*, int>{"right_hand", mf.ergonomics->rula_right},
                                        {"left_hand", mf.ergonomics->rula_left}}) {
        int& peak = state.peak_rula[name + "." + side];
        peak = std::max(peak, score);
      }
    }
  }
}

}  // namespace marionette::runtime
