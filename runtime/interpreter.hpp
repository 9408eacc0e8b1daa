// The interpreter: evaluates expressions and executes simple statements of a checked program
// against a RunState (docs/runtime.md §2-§4). Control flow (blocks, loops, calls, pausing at
// frames) is the Sequencer's; this class does everything that completes within one step:
//   - expressions (arithmetic with dimensions, vectors, comparisons, logic, `in`, built-ins,
//     constructors, overrides, queries of the last frame);
//   - let / assign / print / expect;
//   - declarations -> Scene entries;
//   - instructions -> Operation (validated against the SceneState), and their effect on it.
// Every failure throws RuntimeException with the source range and the call stack. The parts are
// in runtime/interpreter/ (eval.hpp, the private header, lists them).
#pragma once

#include <unordered_map>
#include <vector>

#include "lang/frontend.hpp"
#include "runtime/operation.hpp"
#include "runtime/state.hpp"

namespace marionette::runtime {

class Interpreter {
 public:
  Interpreter(const lang::CheckedProgram& program, const lang::SourceManager& sources);

  const lang::CheckedProgram& program() const { return program_; }
  const lang::SourceManager& sources() const { return sources_; }

  // Expressions.
  Value evaluate(const lang::ast::Expr& expr, RunState& state) const;
  bool evaluate_condition(const lang::ast::Expr& expr, RunState& state, const char* what) const;

  // Simple statements. `module_level`: the statement stands at the top level of a module (a let
  // there binds a global).
  void execute_let(const lang::ast::Let& let, RunState& state, bool module_level) const;
  void execute_assign(const lang::ast::Assign& assign, RunState& state) const;
  void execute_print(const lang::ast::Print& print, RunState& state) const;
  void execute_expect(const lang::ast::Expect& expect, RunState& state) const;
  // Evaluates a top-level declaration into the scene (no-op when it was already evaluated on
  // demand, through a forward reference).
  void execute_declaration(const lang::ast::Declaration& decl, RunState& state) const;

  // A proc call statement: evaluates the arguments (and defaults) and pushes the activation.
  // Returns the proc's body.
  const lang::ast::Block& enter_proc(const lang::ast::Call& call, RunState& state) const;

  // Instructions.
  Operation make_operation(const lang::ast::Stmt& instruction, RunState& state) const;
  // The state change of a completed operation (grasp -> the hand holds the clip, ...).
  static void apply_operation(const Operation& operation, const Scene& scene, SceneState& state);

  // Values for a `for` loop source: a List or a Range (with its element count).
  Value evaluate_loop_source(const lang::ast::For& loop, RunState& state, std::size_t& count) const;
  void bind_local(RunState& state, const lang::Symbol* symbol, Value value) const;

  // Throws RuntimeException at `range` with the state's call stack.
  [[noreturn]] void fail(const RunState& state, lang::SourceRange range, std::string message,
                         std::vector<std::string> notes = {}) const;
  std::vector<CallSite> call_stack(const RunState& state) const;

  // The SceneState that matches a freshly built scene (feet from the manikin declarations).
  static SceneState initial_scene_state(const Scene& scene);
  // Peak |load| bookkeeping for a new frame.
  static void update_peaks(RunState& state, const Frame& frame);

  // The built-ins this interpreter implements (the dispatch table of
  // runtime/interpreter/builtins.cpp), in table order.
  static std::vector<lang::BuiltinId> implemented_builtins();

  // One evaluation against one RunState: defined in the private runtime/interpreter/internal/eval.hpp (its
  // parts, free functions among them, name it; nothing outside runtime/interpreter* does).
  class Eval;

 private:
  friend class Eval;

  const lang::CheckedProgram& program_;
  const lang::SourceManager& sources_;
  std::unordered_map<const lang::ast::Param*, const lang::Symbol*> params_;
};

}  // namespace marionette::runtime
