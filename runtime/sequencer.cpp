#include "runtime/sequencer.hpp"

#include "runtime/holdable_clips.hpp"

#include <cmath>

namespace marionette::runtime {

namespace ast = lang::ast;

Snapshot::Snapshot(const Snapshot& other)
    : state_(other.state_), executor_(other.executor_ ? other.executor_->clone() : nullptr) {}

Snapshot& Snapshot::operator=(const Snapshot& other) {
  if (this != &other) {
    state_ = other.state_;
    executor_ = other.executor_ ? other.executor_->clone() : nullptr;
  }
  return *this;
}

Sequencer::Sequencer(const lang::CheckedProgram& program, const lang::SourceManager& sources,
                     OperationExecutor& executor, SequencerOptions options)
    : interpreter_(program, sources), executor_(executor), options_(std::move(options)) {
  for (std::size_t m = 0; m < program.modules.size(); ++m) state_.units.push_back({false, m, nullptr});
  for (const lang::Symbol* t : program.tasks) state_.units.push_back({true, t->module, t});
}

Snapshot Sequencer::snapshot() const {
  Snapshot s;
  s.state_ = state_;
  s.executor_ = executor_.snapshot();
  return s;
}

void Sequencer::restore(const Snapshot& snapshot) {
  state_ = snapshot.state_;
  if (snapshot.executor_) executor_.restore(*snapshot.executor_);
}

const ast::Stmt* Sequencer::next_statement() const {
  if (state_.finished || state_.current_operation) return nullptr;
  for (auto it = state_.cursors.rbegin(); it != state_.cursors.rend(); ++it) {
    if (it->kind != Cursor::Kind::statements) return nullptr;
    if (it->next < it->statements->size()) return (*it->statements)[it->next].get();
    return nullptr;
  }
  return nullptr;
}

StepEvent Sequencer::step(StepKind kind) {
  for (;;) {
    StepEvent ev = advance();
    using K = StepEvent::Kind;
    if (ev.kind == K::finished || ev.kind == K::failed) return ev;
    const bool op_done = ev.kind == K::operation_done || (ev.kind == K::frame && ev.completes_operation);
    switch (kind) {
      case StepKind::frame:
        if (ev.kind == K::frame) return ev;
        break;
      case StepKind::statement:
        if (ev.kind == K::statement || op_done) return ev;
        break;
      case StepKind::instruction:
        if (op_done) return ev;
        break;
    }
  }
}

StepEvent Sequencer::run() {
  for (;;) {
    StepEvent ev = advance();
    if (ev.kind == StepEvent::Kind::finished || ev.kind == StepEvent::Kind::failed) return ev;
  }
}

void Sequencer::push_statements(const std::vector<ast::StmtPtr>& statements, bool module_level, bool pops_activation) {
  Cursor c;
  c.kind = Cursor::Kind::statements;
  c.statements = &statements;
  c.module_level = module_level;
  c.pops_activation = pops_activation;
  c.locals_mark = state_.activations.empty() ? 0 : state_.activations.back().locals.size();
  state_.cursors.push_back(std::move(c));
}

void Sequencer::notify(std::size_t outputs_before, std::size_t expectations_before) {
  if (options_.on_print)
    for (std::size_t i = outputs_before; i < state_.output.size(); ++i) options_.on_print(state_.output[i]);
  if (options_.on_expectation)
    for (std::size_t i = expectations_before; i < state_.expectations.size(); ++i)
      options_.on_expectation(state_.expectations[i]);
}

template <class Body>
StepEvent Sequencer::execute_guarded(Body&& body) {
  const std::size_t outputs = state_.output.size(), expectations = state_.expectations.size();
  StepEvent ev;
  try {
    ev = body();
  } catch (const RuntimeException& e) {
    ev = record_failure(e.error());
  } catch (const std::exception& e) {
    // A bug (of the runtime or the executor), not a script error: still a runtime error with a
    // location, never a crash of the whole program.
    ev = record_internal_failure(e);
  }
  // What the statement printed and expected before it completed or failed.
  notify(outputs, expectations);
  return ev;
}

StepEvent Sequencer::advance() {
  using K = StepEvent::Kind;
  // (A finished run still runs what a REPL line added after it: an operation or a pushed body.)
  if (state_.finished && (state_.error || (!state_.current_operation && state_.cursors.empty())))
    return {state_.error ? K::failed : K::finished};
  return execute_guarded([&]() -> StepEvent {
    state_.started = true;
    if (state_.current_operation) return continue_operation();
    if (state_.cursors.empty()) {
      if (state_.next_unit >= state_.units.size()) {
        state_.finished = true;
        return {K::finished};
      }
      const Unit unit = state_.units[state_.next_unit++];
      const auto& module = interpreter_.program().modules.at(unit.module);
      Activation act;
      act.module = static_cast<std::uint32_t>(unit.module);
      if (unit.is_task) {
        const auto& task = static_cast<const ast::Task&>(*unit.task->stmt);
        ensure_prepared(task.name.range);
        act.task = unit.task;
        state_.activations.push_back(std::move(act));
        push_statements(task.body.statements, false, true);
        return {K::internal, task.range};
      }
      state_.activations.push_back(std::move(act));
      if (module.script)
        push_statements(module.script->statements, true, true);
      else
        state_.activations.pop_back();
      return {K::internal};
    }
    Cursor& top = state_.cursors.back();
    if (top.kind == Cursor::Kind::loop) {
      auto& locals = state_.activations.back().locals;
      locals.resize(top.locals_mark);
      if (top.iteration >= top.count) {
        state_.cursors.pop_back();
        return {K::internal};
      }
      const ast::For& loop = *top.loop;
      Value element;
      if (const auto* r = top.source.get_if<Range>())
        element = Value::number(r->at(top.iteration), r->dimension);
      else
        element = (*top.source.as<List>())[top.iteration];
      ++top.iteration;
      interpreter_.bind_local(state_, interpreter_.program().symbol_of(&loop), std::move(element));
      push_statements(loop.body.statements, false, false);
      return {K::internal, loop.range};
    }
    if (top.next >= top.statements->size()) {
      const Cursor done = top;
      state_.cursors.pop_back();
      if (!state_.activations.empty()) {
        auto& locals = state_.activations.back().locals;
        if (locals.size() > done.locals_mark) locals.resize(done.locals_mark);
      }
      if (done.pops_activation && !state_.activations.empty()) {
        const bool task = state_.activations.back().task != nullptr && state_.activations.back().proc == nullptr;
        state_.activations.pop_back();
        if (task) return {K::task_done};
      }
      return {K::internal};
    }
    const ast::Stmt& s = *(*top.statements)[top.next++];
    const bool module_level = top.module_level;
    last_range_ = s.range;
    return execute(s, module_level);
  });
}

StepEvent Sequencer::record_failure(const RuntimeError& error) {
  state_.error = error;
  state_.finished = true;
  if (state_.current_operation) {
    OperationRecord& rec = state_.operations[*state_.current_operation];
    if (rec.status == OperationStatus::running) {
      rec.status = OperationStatus::failed;
      if (rec.message.empty()) rec.message = error.message;
    }
    state_.current_operation.reset();
  }
  return {StepEvent::Kind::failed, error.range};
}

StepEvent Sequencer::record_internal_failure(const std::exception& e) {
  RuntimeError err;
  err.message = std::string("internal error: ") + e.what();
  err.range = state_.current_operation ? state_.operations[*state_.current_operation].operation.range : last_range_;
  err.stack = interpreter_.call_stack(state_);
  return record_failure(err);
}

StepEvent Sequencer::execute_extra(const ast::Stmt& statement) {
  using K = StepEvent::Kind;
  const bool simple = statement.kind == ast::StmtKind::let || statement.kind == ast::StmtKind::assign ||
                      statement.kind == ast::StmtKind::print || statement.kind == ast::StmtKind::expect;
  // Refused, with nothing changed and no error recorded: a run that stopped with an error, or
  // (except simple statements) an operation still running.
  if (state_.error || (state_.current_operation && !simple)) return {K::failed, statement.range};
  last_range_ = statement.range;
  // A let at the prompt binds a global: it outlives the block that happens to be running.
  return execute_guarded([&] { return execute(statement, statement.kind == ast::StmtKind::let); });
}

Value Sequencer::evaluate(const ast::Expr& expression) { return interpreter_.evaluate(expression, state_); }

StepEvent Sequencer::execute(const ast::Stmt& s, bool module_level) {
  using K = StepEvent::Kind;
  switch (s.kind) {
    case ast::StmtKind::import_:
    case ast::StmtKind::task:
    case ast::StmtKind::proc: return {K::internal, s.range};
    case ast::StmtKind::declaration:
      interpreter_.execute_declaration(static_cast<const ast::Declaration&>(s), state_);
      return {K::statement, s.range};
    case ast::StmtKind::let:
      interpreter_.execute_let(static_cast<const ast::Let&>(s), state_, module_level);
      return {K::statement, s.range};
    case ast::StmtKind::assign:
      interpreter_.execute_assign(static_cast<const ast::Assign&>(s), state_);
      return {K::statement, s.range};
    case ast::StmtKind::print:
      interpreter_.execute_print(static_cast<const ast::Print&>(s), state_);
      return {K::statement, s.range};
    case ast::StmtKind::expect:
      interpreter_.execute_expect(static_cast<const ast::Expect&>(s), state_);
      return {K::statement, s.range};
    case ast::StmtKind::for_: {
      const auto& f = static_cast<const ast::For&>(s);
      std::size_t count = 0;
      Value source = interpreter_.evaluate_loop_source(f, state_, count);
      Cursor c;
      c.kind = Cursor::Kind::loop;
      c.loop = &f;
      c.source = std::move(source);
      c.count = count;
      c.locals_mark = state_.activations.empty() ? 0 : state_.activations.back().locals.size();
      state_.cursors.push_back(std::move(c));
      return {K::internal, s.range};
    }
    case ast::StmtKind::if_: {
      const auto& i = static_cast<const ast::If&>(s);
      for (const auto& b : i.branches) {
        if (interpreter_.evaluate_condition(*b.condition, state_, "the condition of 'if'")) {
          push_statements(b.body.statements, false, false);
          return {K::internal, s.range};
        }
      }
      if (i.else_block) push_statements(i.else_block->statements, false, false);
      return {K::internal, s.range};
    }
    case ast::StmtKind::call: {
      const auto& c = static_cast<const ast::CallStmt&>(s);
      const ast::Block& body = interpreter_.enter_proc(*c.call, state_);
      push_statements(body.statements, false, true);
      return {K::internal, s.range};
    }
    default:
      if (ast::is_instruction(s)) return begin_operation(s);
      break;
  }
  return {K::internal, s.range};
}

void Sequencer::ensure_prepared(lang::SourceRange where) {
  if (state_.prepared) return;
  mark_holdable_clips(interpreter_.program(), state_.scene);
  PrepareResult r = executor_.prepare(state_.scene);
  if (!r.ok)
    interpreter_.fail(state_, where, "the executor (" + executor_.name() + ") cannot simulate the scene: " + r.message);
  state_.layout = std::move(r.layout);
  state_.prepared = true;
}

StepEvent Sequencer::begin_operation(const ast::Stmt& instruction) {
  ensure_prepared(instruction.range);
  Operation op = interpreter_.make_operation(instruction, state_);
  op.index = state_.operations.size();
  OperationRecord rec;
  rec.operation = op;
  rec.first_frame = state_.frames.size();
  state_.operations.push_back(std::move(rec));
  state_.current_operation = op.index;
  const ExecutionContext ctx{state_.scene, state_.scene_state, state_.last_frame()};
  BeginResult r = executor_.begin(state_.operations.back().operation, ctx);
  if (!r.ok) {
    state_.operations.back().message = r.message;
    interpreter_.fail(state_, instruction.range, "the operation cannot start: " + r.message);
  }
  return {StepEvent::Kind::operation_begun, instruction.range, op.index};
}

void Sequencer::validate_frame(const Frame& f, const Operation& op) {
  auto bad = [&](const std::string& what) {
    interpreter_.fail(
        state_, op.range,
        "the executor (" + executor_.name() + ") produced an invalid frame " + std::to_string(f.index) + ": " + what);
  };
  if (auto field = first_non_finite(f); !field.empty()) bad("a value that is not a finite number in " + field);
  if (f.parameter < 0 || f.parameter > 1) bad("parameter " + format_real(f.parameter) + " outside [0, 1]");
  if (const Frame* last = state_.last_frame(); last && f.time < last->time)
    bad("its time " + format_real(f.time) + " s is before the previous frame's " + format_real(last->time) + " s");
  for (const ManikinFrame& m : f.manikins) {
    if (m.manikin >= state_.scene.manikins.size()) bad("manikin index " + std::to_string(m.manikin) + " out of range");
    const std::size_t joints =
        m.manikin < state_.layout.manikins.size() ? state_.layout.manikins[m.manikin].joint_names.size() : 0;
    for (const auto* v : {&m.joint_values, &m.joint_torques, &m.joint_loads})
      if (!v->empty() && v->size() != joints)
        bad(std::to_string(v->size()) + " joint values for " + std::to_string(joints) + " joints of manikin " +
            state_.scene.manikins[m.manikin].name);
  }
  for (const CableFrame& c : f.cables)
    if (c.cable >= state_.scene.cables.size()) bad("cable index " + std::to_string(c.cable) + " out of range");
  for (const ClipFrame& c : f.clips)
    if (c.clip.cable >= state_.scene.cables.size() || c.clip.clip >= state_.scene.cables[c.clip.cable].clips.size())
      bad("clip reference out of range");
}

StepEvent Sequencer::continue_operation() {
  using K = StepEvent::Kind;
  OperationRecord& rec = state_.operations[*state_.current_operation];
  const ExecutionContext ctx{state_.scene, state_.scene_state, state_.last_frame()};
  auto frame = std::make_shared<Frame>();
  frame->index = state_.frames.size();
  frame->operation = rec.operation.index;
  NextResult r = executor_.next(*frame, ctx);
  switch (r.kind) {
    case NextKind::frame:
    case NextKind::last_frame: {
      frame->index = state_.frames.size();
      frame->operation = rec.operation.index;
      validate_frame(*frame, rec.operation);
      Interpreter::update_peaks(state_, *frame);
      state_.frames.push_back(frame);
      ++rec.frame_count;
      const std::size_t op = rec.operation.index;
      const lang::SourceRange range = rec.operation.range;
      const bool last = r.kind == NextKind::last_frame;
      if (last) complete_operation();
      StepEvent ev{K::frame, range, op, frame->index};
      ev.completes_operation = last;
      return ev;
    }
    case NextKind::done: {
      const std::size_t op = rec.operation.index;
      const lang::SourceRange range = rec.operation.range;
      complete_operation();
      return {K::operation_done, range, op};
    }
    case NextKind::failed: break;
  }
  rec.status = OperationStatus::failed;
  rec.message = r.message;
  interpreter_.fail(state_, rec.operation.range, "the operation could not be completed: " + r.message);
}

void Sequencer::complete_operation() {
  OperationRecord& rec = state_.operations[*state_.current_operation];
  rec.status = OperationStatus::done;
  Interpreter::apply_operation(rec.operation, state_.scene, state_.scene_state);
  state_.current_operation.reset();
  if (options_.on_operation_done) options_.on_operation_done(rec);
}

}  // namespace marionette::runtime
