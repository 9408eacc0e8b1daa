// The sequencer: runs a checked program — each module's top level, then the tasks — with an
// explicit continuation stack, so that it can stop after any statement, instruction or frame and
// resume later, and so that its whole state is a value that snapshot() copies (docs/runtime.md §6).
//
//   Sequencer seq(program, sources, executor);
//   while (!seq.finished()) seq.step(StepKind::frame);    // or seq.run()
//   Snapshot s = seq.snapshot(); ...; seq.restore(s);      // undo
#pragma once

#include <functional>
#include <memory>
#include <optional>

#include "runtime/executor.hpp"
#include "runtime/interpreter.hpp"
#include "runtime/state.hpp"

namespace marionette::runtime {

enum class StepKind {
  frame,        // until the next frame has been computed
  statement,    // until the next statement has completed (step into procs, loops, ifs)
  instruction,  // until the next instruction (operation) has completed
};

struct StepEvent {
  enum class Kind {
    internal,         // entered or left a block, loop iteration, task start: nothing to show
    statement,        // a let / assign / print / expect / declaration completed
    operation_begun,  // an instruction was evaluated and handed to the executor
    frame,            // the executor produced a frame
    operation_done,   // the running operation completed (after its last frame)
    task_done,        // a task's body completed
    finished,         // the whole run completed
    failed,           // a runtime error stopped the run (see Sequencer::error())
  };
  Kind kind = Kind::internal;
  lang::SourceRange range{};             // the statement concerned
  std::optional<std::size_t> operation;  // operation index, when one is concerned
  std::optional<std::size_t> frame;      // frame index, for `frame`
  bool completes_operation = false;      // a frame that was its operation's last

  StepEvent() = default;
  StepEvent(Kind k, lang::SourceRange r = {}, std::optional<std::size_t> op = std::nullopt,
            std::optional<std::size_t> fr = std::nullopt)
      : kind(k), range(r), operation(op), frame(fr) {}
};

// A complete copy of a run's state, executor included. Copyable.
class Snapshot {
 public:
  Snapshot() = default;
  Snapshot(const Snapshot& other);
  Snapshot& operator=(const Snapshot& other);
  Snapshot(Snapshot&&) = default;
  Snapshot& operator=(Snapshot&&) = default;

  const RunState& state() const { return state_; }

 private:
  friend class Sequencer;
  RunState state_;
  std::unique_ptr<ExecutorSnapshot> executor_;
};

struct SequencerOptions {
  // Called as the run produces them (a CLI streams prints; a REPL shows them).
  std::function<void(const OutputLine&)> on_print;
  std::function<void(const ExpectationRecord&)> on_expectation;
  std::function<void(const OperationRecord&)> on_operation_done;
};

class Sequencer {
 public:
  Sequencer(const lang::CheckedProgram& program, const lang::SourceManager& sources, OperationExecutor& executor,
            SequencerOptions options = {});

  StepEvent step(StepKind kind);
  StepEvent step_frame() { return step(StepKind::frame); }
  StepEvent step_statement() { return step(StepKind::statement); }
  StepEvent step_instruction() { return step(StepKind::instruction); }
  // To the end (or the first runtime error).
  StepEvent run();
  // One micro-step (what step() repeats).
  StepEvent advance();

  // A statement that is not part of the program (a REPL line, checked with
  // lang::check_snippet_source against this run's program) executed at the current point: a let,
  // assign, print or expect completes at once (a `let` binds a global of the session); an
  // instruction begins its operation, whose frames the following advance()/step() calls compute;
  // `for`, `if` and a proc call push their body, which the following advances run before the
  // program continues (their statements are not counted as the program's). Errors are recorded like
  // the program's own (failed(), error()); a REPL restores a snapshot afterwards. Refused (returns
  // `failed` with nothing changed and error() unset) after a runtime error, and while an operation
  // runs unless the statement is a let, assign, print or expect.
  StepEvent execute_extra(const lang::ast::Stmt& statement);
  // Evaluates an expression (of a REPL line) against the current state. Throws RuntimeException.
  Value evaluate(const lang::ast::Expr& expression);
  // Depth of the continuation stack (a REPL runs until it returns to a depth).
  std::size_t depth() const { return state_.cursors.size(); }
  bool operation_running() const { return state_.current_operation.has_value(); }

  bool finished() const { return state_.finished; }
  bool failed() const { return state_.error.has_value(); }
  const std::optional<RuntimeError>& error() const { return state_.error; }

  Snapshot snapshot() const;
  void restore(const Snapshot& snapshot);

  const RunState& state() const { return state_; }
  const Interpreter& interpreter() const { return interpreter_; }
  OperationExecutor& executor() { return executor_; }
  // The statement that runs next, or null (finished, or between units).
  const lang::ast::Stmt* next_statement() const;
  std::vector<CallSite> call_stack() const { return interpreter_.call_stack(state_); }

 private:
  StepEvent execute(const lang::ast::Stmt& statement, bool module_level);
  StepEvent record_failure(const RuntimeError& error);
  // Runs `body` (one micro-step), turning a RuntimeException into a recorded failure and any other
  // exception into an "internal error" at the statement or operation concerned; then reports what
  // the step printed and expected to the options' callbacks.
  template <class Body>
  StepEvent execute_guarded(Body&& body);
  // An exception that is not a RuntimeException (a bug of the runtime or the executor), recorded
  // through record_failure at the running operation, else at last_range_.
  StepEvent record_internal_failure(const std::exception& error);
  StepEvent begin_operation(const lang::ast::Stmt& instruction);
  StepEvent continue_operation();
  void complete_operation();
  void ensure_prepared(lang::SourceRange where);
  void validate_frame(const Frame& frame, const Operation& op);
  void push_statements(const std::vector<lang::ast::StmtPtr>& statements, bool module_level, bool pops_activation);
  void notify(std::size_t outputs_before, std::size_t expectations_before);

  Interpreter interpreter_;
  OperationExecutor& executor_;
  SequencerOptions options_;
  RunState state_;
  lang::SourceRange last_range_{};  // the statement being executed (for internal errors)
};

}  // namespace marionette::runtime
