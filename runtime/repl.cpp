#include "runtime/repl.hpp"
#include "runtime/manikin_joints.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <sstream>

#include "lang/checker.hpp"
#include "lang/commands.hpp"
#include "runtime/error.hpp"
#include "runtime/internal/repl_show.hpp"
#include "runtime/run_command.hpp"

#ifndef MARIONETTE_STDLIB_DIR
#define MARIONETTE_STDLIB_DIR "stdlib"
#endif

namespace marionette::runtime {

namespace ast = lang::ast;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// "word rest": the first word and the trimmed rest.
std::pair<std::string, std::string> split_word(const std::string& s) {
  const auto sp = s.find_first_of(" \t");
  if (sp == std::string::npos) return {s, ""};
  return {s.substr(0, sp), trim(s.substr(sp))};
}

std::string base_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

const char* kHelp =
    "Commands (anything else is language input: an expression is evaluated and "
    "shown; let, assign,\n"
    "print, expect, instructions, for, if and proc calls run at once; '= EXPR' "
    "forces an expression):\n"
    "  step               run to the end of the next instruction (into procs)\n"
    "  step frame         compute one motion frame (starting the next "
    "instruction if none runs)\n"
    "  next               run the next statement of this body to completion "
    "(procs, loops, instructions)\n"
    "  continue           run to the next breakpoint, the end or an error\n"
    "  break [LINE]       set a breakpoint on a line of the loaded file (no "
    "LINE: list them)\n"
    "  delete [LINE]      delete a breakpoint (no LINE: all)\n"
    "  undo               back to the state before the last step, next, "
    "continue or typed line\n"
    "  show pose|torques|loads|forces|contacts|comfort|clip NAME|cable NAME\n"
    "                     values of the last frame ('show loads': the ten "
    "highest; 'show loads all')\n"
    "  where              the current statement with its source and the call "
    "stack\n"
    "  reload             re-read the file and replay to the same instruction "
    "and frame\n"
    "  load FILE          load another script\n"
    "  help, quit\n";

const std::vector<std::string> kCommandWords = {"step",  "next",   "continue", "break", "delete", "undo", "show",
                                                "where", "reload", "load",     "help",  "quit",   "exit"};

}  // namespace

Repl::Repl(ReplOptions options)
    : options_(std::move(options)),
      out_(options_.out ? *options_.out : std::cout),
      err_(options_.err ? *options_.err : std::cerr) {
  frontend_.stdlib_dir =
      options_.stdlib_dir.empty() ? lang::resolve_stdlib_dir(MARIONETTE_STDLIB_DIR) : options_.stdlib_dir;
  frontend_.joint_names = manikin_joint_names(frontend_.stdlib_dir);  // checked before the run
}

Repl::~Repl() {
  // The sequencer refers to the program and the executor; the program's tables
  // to the snippets.
  seq_.reset();
  history_.clear();
  program_.reset();
  snippets_.clear();
}

// ----- loading
// ---------------------------------------------------------------------------------

bool Repl::load(const std::string& path) {
  lang::DiagnosticEngine diagnostics(sources_);
  auto program = std::make_unique<lang::CheckedProgram>(lang::check_file(sources_, diagnostics, path, frontend_));
  if (!diagnostics.diagnostics().empty()) (diagnostics.has_errors() ? error() : err_) << diagnostics.render_all_text();
  if (!program->loaded) return false;
  if (diagnostics.has_errors()) {
    error() << path << ": "
            << lang::diagnostic_summary(diagnostics.error_count(),
                                        diagnostics.diagnostics().size() - diagnostics.error_count())
            << (!file_.empty() ? "; the previous program stays loaded\n" : "\n");
    return false;
  }
  file_ = path;
  install(std::move(program));
  out_ << "loaded " << path << " (" << program_->tasks.size() << (program_->tasks.size() == 1 ? " task" : " tasks")
       << ")\n";
  report_stop(settle());
  return true;
}

void Repl::install(std::unique_ptr<lang::CheckedProgram> program) {
  // The old run first: the sequencer and the snapshots refer to the old
  // program, whose tables point into the old snippets.
  seq_.reset();
  history_.clear();
  session_.clear();
  program_ = std::move(program);
  snippets_.clear();
  main_file_ = program_->main() ? program_->main()->file : 0;
  start_run();
}

void Repl::start_run() {
  if (options_.executor) {
    // A given executor is reused: each new run starts it from its state at the
    // first load.
    executor_ = options_.executor;
    if (!executor_start_)
      executor_start_ = executor_->snapshot();
    else
      executor_->restore(*executor_start_);
  } else {
    owned_executor_.reset();
    owned_executor_ = make_default_executor(frontend_.stdlib_dir);
    executor_ = owned_executor_.get();
  }
  SequencerOptions so;
  so.on_print = [this](const OutputLine& line) { out_ << line.text << "\n"; };
  so.on_expectation = [this](const ExpectationRecord& e) {
    if (!e.passed) error() << render_expect_failure(sources_, e.range, e.message, e.stack);
  };
  so.on_operation_done = [this](const OperationRecord& r) { print_operation_done(r); };
  seq_ = std::make_unique<Sequencer>(*program_, sources_, *executor_, so);
}

// ----- the input line
// ----------------------------------------------------------------------------

bool Repl::handle(const std::string& raw) {
  const std::string line = trim(raw);
  if (line.empty() || line[0] == '#') return true;
  auto [word, arg] = split_word(line);
  try {
    if (word == "quit" || word == "exit") return false;
    const bool command = word == "step" || word == "break" || word == "delete" || word == "show" ||
                         (arg.empty() && (word == "next" || word == "continue" || word == "undo" || word == "where" ||
                                          word == "reload"));
    if (word == "help") {
      cmd_help();
    } else if (word == "load") {
      if (arg.empty())
        error() << "usage: load FILE\n";
      else
        load(arg);
    } else if (command && file_.empty()) {
      error() << "no program is loaded: 'load FILE' first ('" << word
              << "' needs one; expressions and lets work without)\n";
    } else if (word == "step") {
      cmd_step(arg);
    } else if (word == "next") {
      cmd_next();
    } else if (word == "continue") {
      cmd_continue();
    } else if (word == "break") {
      cmd_break(arg);
    } else if (word == "delete") {
      cmd_delete(arg);
    } else if (word == "undo") {
      cmd_undo();
    } else if (word == "show") {
      cmd_show(arg);
    } else if (word == "where") {
      cmd_where();
    } else if (word == "reload") {
      cmd_reload();
    } else {
      // Language input; without a file it is checked and run against an empty
      // program (the standard modules only).
      if (!program_) install_empty_program();
      if (line[0] == '=') {
        // `= EXPR`: the '=' becomes a blank, so columns stay those of the typed
        // line.
        std::string text = raw;
        text[text.find('=')] = ' ';
        cmd_input(text, "");
      } else {
        cmd_input(raw, word);
      }
    }
  } catch (const std::exception& e) {
    error() << "internal error: " << e.what() << "\n";
  }
  return true;
}

void Repl::install_empty_program() {
  lang::DiagnosticEngine diagnostics(sources_);
  auto program =
      std::make_unique<lang::CheckedProgram>(lang::check_source(sources_, diagnostics, "<session>", "", frontend_));
  if (diagnostics.has_errors()) error() << diagnostics.render_all_text();
  install(std::move(program));
  settle();  // through the standard modules' top levels, to the (empty) end
}

void Repl::cmd_help() { out_ << kHelp; }

std::ostream& Repl::error() {
  ++errors_;
  return err_;
}

bool Repl::require_run() {
  if (seq_->failed()) {
    error() << "the run stopped with an error; 'undo' goes back to before it, "
               "'reload' starts again\n";
    return false;
  }
  if (seq_->finished() && !seq_->operation_running()) {
    out_ << "the run has finished ('undo' to go back, 'reload' to start "
            "again)\n";
    return false;
  }
  return true;
}

// ----- stepping
// ----------------------------------------------------------------------------------

void Repl::push_undo(std::string what) { history_.push_back({seq_->snapshot(), session_, std::move(what)}); }

Repl::Stop Repl::advance_checked() {
  if (options_.interrupt && options_.interrupt->exchange(false)) return Stop::interrupted;
  last_event_ = seq_->advance();
  if (last_event_.kind == StepEvent::Kind::failed) return Stop::failed;
  if (last_event_.kind == StepEvent::Kind::finished) return Stop::finished;
  return Stop::done;
}

template <class Done>
Repl::Stop Repl::drive(Done done, bool breakpoints) {
  for (;;) {
    const Stop s = advance_checked();
    if (s != Stop::done) return s;
    if (done(last_event_)) return Stop::done;
    if (breakpoints && at_breakpoint()) return Stop::breakpoint;
  }
}

Repl::Stop Repl::settle() {
  for (;;) {
    if (seq_->finished() && !seq_->operation_running()) return seq_->failed() ? Stop::failed : Stop::finished;
    if (seq_->operation_running()) return Stop::done;
    const RunState& st = seq_->state();
    const bool in_stdlib = !st.activations.empty() && st.activations.back().module < program_->modules.size() &&
                           program_->modules[st.activations.back().module].stdlib;
    const ast::Stmt* next = seq_->next_statement();
    // Imports, procs and tasks at a top level do nothing when they are reached:
    // not a stop.
    const bool inert = next && (next->kind == ast::StmtKind::import_ || next->kind == ast::StmtKind::proc ||
                                next->kind == ast::StmtKind::task);
    if (next != nullptr && !in_stdlib && !inert) return Stop::done;
    const Stop s = advance_checked();
    if (s != Stop::done) return s;
  }
}

bool Repl::at_breakpoint() const {
  if (breakpoints_.empty() || seq_->operation_running()) return false;
  const ast::Stmt* next = seq_->next_statement();
  if (next == nullptr || next->range.file != main_file_) return false;
  return breakpoints_.count(sources_.file(main_file_).line_column(next->range.begin).line) > 0;
}

void Repl::report_stop(Stop stop) {
  switch (stop) {
    case Stop::done: break;
    case Stop::breakpoint: out_ << "breakpoint at " << position_text() << "\n"; break;
    case Stop::finished:
      out_ << "the run has finished: " << seq_->state().operations.size() << " operations, "
           << seq_->state().frames.size() << " frames\n";
      break;
    case Stop::failed:
      if (seq_->error()) error() << render_runtime_error(sources_, *seq_->error());
      error() << "the run stopped; 'undo' goes back to before the command, "
                 "'show' and 'where' inspect the failed state\n";
      break;
    case Stop::interrupted:
      // Between two frames or statements: everything computed so far stays (a
      // running instruction goes on with `step`; `undo` goes back to before the
      // command).
      out_ << "interrupted at " << position_text() << "\n";
      break;
  }
}

void Repl::cmd_step(const std::string& arg) {
  if (arg != "" && arg != "frame") {
    error() << "usage: step | step frame\n";
    return;
  }
  if (!require_run()) return;
  push_undo(arg.empty() ? "step" : "step frame");
  Stop s;
  if (arg == "frame") {
    s = drive([](const StepEvent& ev) { return ev.kind == StepEvent::Kind::frame; }, false);
    if (s == Stop::done) {
      if (!seq_->state().frames.empty()) out_ << frame_line(seq_->state().frames.size() - 1) << "\n";
      if (!seq_->operation_running()) s = settle();
    }
  } else {
    s = drive(
        [](const StepEvent& ev) {
          return ev.kind == StepEvent::Kind::operation_done ||
                 (ev.kind == StepEvent::Kind::frame && ev.completes_operation);
        },
        false);
    if (s == Stop::done) s = settle();
  }
  report_stop(s);
}

void Repl::cmd_next() {
  if (!require_run()) return;
  push_undo("next");
  const std::size_t depth = seq_->depth();
  Stop s = drive([&](const StepEvent&) { return seq_->depth() <= depth && !seq_->operation_running(); }, true);
  if (s == Stop::done) s = settle();
  report_stop(s);
}

void Repl::cmd_continue() {
  if (!require_run()) return;
  push_undo("continue");
  Stop s = drive([](const StepEvent&) { return false; }, true);
  if (s == Stop::breakpoint) s = at_breakpoint() ? Stop::breakpoint : settle();
  report_stop(s);
}

std::vector<std::uint32_t> Repl::statement_lines() const {
  std::vector<std::uint32_t> lines;
  const lang::Module* main = program_->main();
  if (!main || !main->script) return lines;
  const lang::SourceFile& f = sources_.file(main->file);
  std::function<void(const std::vector<ast::StmtPtr>&)> walk = [&](const std::vector<ast::StmtPtr>& statements) {
    for (const auto& st : statements) {
      if (st->kind != ast::StmtKind::task && st->kind != ast::StmtKind::proc && st->kind != ast::StmtKind::import_)
        lines.push_back(f.line_column(st->range.begin).line);
      if (const auto* t = st->as<ast::Task>()) walk(t->body.statements);
      if (const auto* p = st->as<ast::Proc>()) walk(p->body.statements);
      if (const auto* l = st->as<ast::For>()) walk(l->body.statements);
      if (const auto* i = st->as<ast::If>()) {
        for (const auto& b : i->branches) walk(b.body.statements);
        if (i->else_block) walk(i->else_block->statements);
      }
    }
  };
  walk(main->script->statements);
  std::sort(lines.begin(), lines.end());
  lines.erase(std::unique(lines.begin(), lines.end()), lines.end());
  return lines;
}

void Repl::cmd_break(const std::string& arg) {
  if (arg.empty()) {
    if (breakpoints_.empty()) out_ << "no breakpoints\n";
    for (std::uint32_t l : breakpoints_)
      out_ << "breakpoint " << base_name(file_) << ":" << l << "  "
           << trim(std::string(sources_.file(main_file_).line_text(l))) << "\n";
    return;
  }
  char* end = nullptr;
  const long line = std::strtol(arg.c_str(), &end, 10);
  if (end == arg.c_str() || *end != '\0' || line < 1) {
    error() << "break: expected a line number of " << file_ << ", found '" << arg << "'\n";
    return;
  }
  const auto lines = statement_lines();
  if (!std::binary_search(lines.begin(), lines.end(), static_cast<std::uint32_t>(line))) {
    // The next line that has a statement.
    auto it = std::lower_bound(lines.begin(), lines.end(), static_cast<std::uint32_t>(line));
    error() << "break: no statement starts on line " << line << " of " << file_;
    if (it != lines.end()) err_ << " (the next one is on line " << *it << ")";
    err_ << "\n";
    return;
  }
  breakpoints_.insert(static_cast<std::uint32_t>(line));
  out_ << "breakpoint " << base_name(file_) << ":" << line << "  "
       << trim(std::string(sources_.file(main_file_).line_text(static_cast<std::uint32_t>(line)))) << "\n";
}

void Repl::cmd_delete(const std::string& arg) {
  if (arg.empty()) {
    out_ << "deleted " << breakpoints_.size() << (breakpoints_.size() == 1 ? " breakpoint\n" : " breakpoints\n");
    breakpoints_.clear();
    return;
  }
  char* end = nullptr;
  const long line = std::strtol(arg.c_str(), &end, 10);
  if (end == arg.c_str() || *end != '\0' || line < 1 || !breakpoints_.erase(static_cast<std::uint32_t>(line))) {
    error() << "delete: no breakpoint on line '" << arg << "'\n";
    return;
  }
  out_ << "deleted breakpoint " << base_name(file_) << ":" << line << "\n";
}

void Repl::cmd_undo() {
  if (history_.empty()) {
    error() << "undo: nothing to undo\n";
    return;
  }
  UndoEntry e = std::move(history_.back());
  history_.pop_back();
  seq_->restore(e.snapshot);
  session_ = std::move(e.session);
  out_ << "undone: " << e.what << "; at " << position_text() << "\n";
}

// ----- display
// -----------------------------------------------------------------------------------

Repl::Position Repl::position() const {
  Position p;
  const RunState& st = seq_->state();
  for (const OperationRecord& r : st.operations)
    if (r.status == OperationStatus::done) ++p.operations_done;
  if (st.current_operation) p.frames_in_operation = st.operations[*st.current_operation].frame_count;
  if (const ast::Stmt* next = seq_->next_statement(); next && next->range.file == main_file_)
    p.line = sources_.file(main_file_).line_column(next->range.begin).line;
  return p;
}

std::string Repl::position_text() const {
  if (!seq_) return "(nothing loaded)";
  const RunState& st = seq_->state();
  if (st.current_operation) {
    const OperationRecord& r = st.operations[*st.current_operation];
    return location_text(sources_, r.operation.range) + " (in " + operation_name(r.operation.kind) + ", " +
           std::to_string(r.frame_count) + (r.frame_count == 1 ? " frame" : " frames") + " done)";
  }
  if (const ast::Stmt* next = seq_->next_statement()) return location_text(sources_, next->range);
  if (st.error) return "the failed run's end";
  if (st.finished) return "the end";
  return "the start";
}

std::string Repl::prompt() const {
  if (!seq_ || file_.empty()) return "marionette> ";
  const RunState& st = seq_->state();
  const std::string name = base_name(file_);
  auto line_of = [&](lang::SourceRange r) { return std::to_string(sources_.file(r.file).line_column(r.begin).line); };
  if (st.current_operation) {
    const OperationRecord& r = st.operations[*st.current_operation];
    return name + ":" + line_of(r.operation.range) + " [" + operation_name(r.operation.kind) + " frame " +
           std::to_string(r.frame_count) + "]> ";
  }
  if (const ast::Stmt* next = seq_->next_statement()) {
    if (next->range.file == main_file_) return name + ":" + line_of(next->range) + "> ";
    return base_name(sources_.file(next->range.file).path()) + ":" + line_of(next->range) + "> ";
  }
  if (st.error) return name + ": failed> ";
  if (st.finished) return name + ": end> ";
  return name + "> ";
}

std::string Repl::frame_line(std::size_t index) const {
  const RunState& st = seq_->state();
  const Frame& f = *st.frames.at(index);
  const OperationRecord& r = st.operations.at(f.operation);
  std::string s = "frame " + std::to_string(f.index) + " of [" + std::to_string(r.operation.index) + "] " +
                  operation_name(r.operation.kind) + "  parameter " + format_real(f.parameter) +
                  "  t = " + format_number({f.time, lang::Dimension::of_time()});
  if (const ManikinFrame* m = f.manikins.empty() ? nullptr : &f.manikins[0]; m && m->comfort)
    s += "  comfort " + format_real(*m->comfort);
  return s;
}

void Repl::print_operation_done(const OperationRecord& r) {
  std::string s = "done [" + std::to_string(r.operation.index) + "] " + r.operation.text + "  (" +
                  location_text(sources_, r.operation.range) + ", " + std::to_string(r.frame_count) +
                  (r.frame_count == 1 ? " frame" : " frames");
  if (r.frame_count > 0) {
    const Frame& last = *seq_->state().frames[r.first_frame + r.frame_count - 1];
    s += ", t = " + format_number({last.time, lang::Dimension::of_time()});
  }
  out_ << s << ")\n";
}

void Repl::show_source(lang::SourceRange range, int context_lines) {
  if (!sources_.valid(range.file)) return;
  const lang::SourceFile& f = sources_.file(range.file);
  const auto lc = f.line_column(range.begin);
  const long first = std::max<long>(1, static_cast<long>(lc.line) - context_lines);
  const long last = std::min<long>(f.line_count(), static_cast<long>(lc.line) + context_lines);
  for (long l = first; l <= last; ++l) {
    std::string number = std::to_string(l);
    out_ << (l == static_cast<long>(lc.line) ? "-> " : "   ")
         << std::string(number.size() < 4 ? 4 - number.size() : 0, ' ') << number << " | "
         << f.line_text(static_cast<std::uint32_t>(l)) << "\n";
  }
}

void Repl::cmd_where() {
  const RunState& st = seq_->state();
  lang::SourceRange range{};
  if (st.current_operation)
    range = st.operations[*st.current_operation].operation.range;
  else if (const ast::Stmt* next = seq_->next_statement())
    range = next->range;
  else if (st.error)
    range = st.error->range;
  out_ << "at " << position_text() << "\n";
  if (range.file != 0) show_source(range, 2);
  for (const CallSite& c : seq_->call_stack()) {
    out_ << "  in " << c.what;
    if (c.call.file != 0) out_ << " called at " << location_text(sources_, c.call);
    out_ << "\n";
  }
  out_ << "  " << st.operations.size() << " operations, " << st.frames.size() << " frames so far\n";
}

const Frame* Repl::last_frame_or_say() {
  const Frame* f = seq_->state().last_frame();
  if (f == nullptr) out_ << "no frame yet (no instruction has produced one)\n";
  return f;
}

void Repl::cmd_show(const std::string& arg) {
  auto [what, name] = split_word(arg);
  static const std::set<std::string> kinds = {"pose",     "torques", "loads", "forces",
                                              "contacts", "comfort", "clip",  "cable"};
  if (!kinds.count(what)) {
    error() << "usage: show pose|torques|loads|forces|contacts|comfort|clip "
               "NAME|cable NAME";
    const std::string s =
        what.empty() ? std::string() : lang::closest_match(what, std::vector<std::string>(kinds.begin(), kinds.end()));
    if (!s.empty()) err_ << " (did you mean 'show " << s << "'?)";
    err_ << "\n";
    return;
  }
  const bool all = what == "loads" && name == "all";
  if (!all && (what == "clip" || what == "cable") == name.empty()) {
    error() << "usage: show " << what << (name.empty() ? " NAME\n" : " (takes no name)\n");
    return;
  }
  const RunState& st = seq_->state();
  // Resolve names first, so that a typo is reported also before the first
  // frame.
  std::optional<ClipRef> clip;
  std::optional<std::uint32_t> cable;
  if (what == "clip") {
    Result<ClipRef> found = show::find_clip(st.scene, name);
    if (!found) {
      error() << "show clip: " << found.error().message << "\n";
      return;
    }
    clip = found.value();
  }
  if (what == "cable") {
    Result<std::uint32_t> found = show::find_cable(st.scene, name);
    if (!found) {
      error() << "show cable: " << found.error().message << "\n";
      return;
    }
    cable = found.value();
  }
  const Frame* f = last_frame_or_say();
  if (f == nullptr) return;
  out_ << "frame " << f->index << " (t = " << format_number({f->time, lang::Dimension::of_time()}) << ")\n";
  show::frame(out_, st, *f, what, all, clip, cable);
}

// ----- reload
// ------------------------------------------------------------------------------------

void Repl::replay(const Position& target) {
  auto done_ops = [&] {
    std::size_t n = 0;
    for (const OperationRecord& r : seq_->state().operations)
      if (r.status == OperationStatus::done) ++n;
    return n;
  };
  Stop s = settle();
  // The same number of completed instructions.
  while (s == Stop::done && done_ops() < target.operations_done) s = advance_checked();
  if (s == Stop::done) s = settle();
  // Frames into the running one.
  while (s == Stop::done && target.frames_in_operation > 0) {
    if (seq_->operation_running() &&
        seq_->state().operations[*seq_->state().current_operation].frame_count >= target.frames_in_operation)
      break;
    s = advance_checked();
    if (s == Stop::done && !seq_->operation_running() && done_ops() > target.operations_done) break;  // it ended sooner
  }
  // Statements up to the same line, without starting another instruction.
  if (s == Stop::done && target.frames_in_operation == 0 && target.line) {
    for (;;) {
      s = settle();
      if (s != Stop::done) break;
      const ast::Stmt* next = seq_->next_statement();
      if (next == nullptr || ast::is_instruction(*next)) break;
      if (next->range.file == main_file_ &&
          sources_.file(main_file_).line_column(next->range.begin).line == *target.line)
        break;
      s = advance_checked();
      if (s != Stop::done) break;
    }
  }
  if (s == Stop::interrupted) {
    out_ << "interrupted; the replay stopped at " << position_text() << "\n";
    return;
  }
  if (s != Stop::done) report_stop(s);
  const Position now = position();
  const bool same = now.operations_done == target.operations_done &&
                    now.frames_in_operation == target.frames_in_operation &&
                    (target.frames_in_operation > 0 || now.line == target.line);
  out_ << (same ? "replayed to " : "replayed as far as possible, to ") << position_text() << " (" << now.operations_done
       << (now.operations_done == 1 ? " instruction" : " instructions") << " done";
  if (now.frames_in_operation > 0)
    out_ << ", " << now.frames_in_operation << (now.frames_in_operation == 1 ? " frame" : " frames")
         << " into the next";
  out_ << ")\n";
}

void Repl::cmd_reload() {
  const Position target = position();
  lang::DiagnosticEngine diagnostics(sources_);
  auto program = std::make_unique<lang::CheckedProgram>(lang::check_file(sources_, diagnostics, file_, frontend_));
  if (!diagnostics.diagnostics().empty()) (diagnostics.has_errors() ? error() : err_) << diagnostics.render_all_text();
  if (!program->loaded || diagnostics.has_errors()) {
    error() << "reload: " << file_ << " has errors; the previous version stays loaded\n";
    return;
  }
  install(std::move(program));
  // Breakpoints on lines that no longer start a statement are dropped.
  const auto lines = statement_lines();
  for (auto it = breakpoints_.begin(); it != breakpoints_.end();) {
    if (std::binary_search(lines.begin(), lines.end(), *it)) {
      ++it;
    } else {
      out_ << "breakpoint on line " << *it << " deleted (no statement starts there now)\n";
      it = breakpoints_.erase(it);
    }
  }
  out_ << "reloaded " << file_ << "\n";
  replay(target);
}

// ----- language input
// ----------------------------------------------------------------------------

void Repl::cmd_input(const std::string& text, const std::string& first_word) {
  const RunState& st = seq_->state();
  lang::SnippetContext context;
  context.module = static_cast<std::uint32_t>(program_->main_module);
  if (!st.activations.empty()) {
    context.module = st.activations.back().module;
    for (const Binding& b : st.activations.back().locals) context.locals.push_back(b.symbol);
  }
  context.session = session_;
  lang::DiagnosticEngine diagnostics(sources_);
  ++input_count_;
  lang::Snippet snippet = lang::check_snippet_source(
      *program_, sources_, diagnostics, "<input " + std::to_string(input_count_) + ">", text, context, frontend_);
  if (!diagnostics.diagnostics().empty()) (diagnostics.has_errors() ? error() : err_) << diagnostics.render_all_text();
  // A mistyped command reads as an unknown name: say which command it
  // resembles.
  if (!first_word.empty())
    for (const lang::Diagnostic& d : diagnostics.diagnostics())
      if (d.severity == lang::Severity::error && d.message.rfind("unknown name '" + first_word + "'", 0) == 0) {
        const std::string s = lang::closest_match(first_word, kCommandWords);
        if (!s.empty()) err_ << "did you mean the command '" << s << "'? ('help' lists the commands)\n";
        break;
      }
  snippets_.push_back(std::move(snippet));
  const lang::Snippet& sn = snippets_.back();
  if (!sn.ok) return;
  if (sn.expression) {
    try {
      const Value v = seq_->evaluate(*sn.expression);
      out_ << format_value(v, &seq_->state().scene, true) << "\n";
    } catch (const RuntimeException& e) {
      error() << render_runtime_error(sources_, e.error());
    }
    return;
  }
  if (!sn.script || sn.script->statements.empty()) return;
  if (seq_->failed()) {
    error() << "the run stopped with an error: 'undo' or 'reload' before "
               "running statements\n";
    return;
  }
  for (const auto& s : sn.script->statements) {
    const bool simple = s->kind == ast::StmtKind::let || s->kind == ast::StmtKind::assign ||
                        s->kind == ast::StmtKind::print || s->kind == ast::StmtKind::expect;
    if (!simple && seq_->operation_running()) {
      error() << "an instruction is running: 'step' finishes it (or 'undo')\n";
      return;
    }
    if (!simple && !st.prepared) {
      error() << "the scene is not complete yet: instructions, loops and calls "
                 "at the prompt run once a task has "
                 "started ('step')\n";
      return;
    }
  }
  UndoEntry entry{seq_->snapshot(), session_, "the input '" + trim(text) + "'"};
  const std::size_t expectations = st.expectations.size();
  for (const auto& s : sn.script->statements) {
    const std::size_t depth = seq_->depth();
    const StepEvent ev = seq_->execute_extra(*s);
    Stop stop = ev.kind == StepEvent::Kind::failed ? Stop::failed : Stop::done;
    if (stop == Stop::done && (seq_->operation_running() || seq_->depth() > depth))
      stop = drive([&](const StepEvent&) { return seq_->depth() <= depth && !seq_->operation_running(); }, false);
    if (stop == Stop::finished) stop = Stop::done;  // a line run after the end
    if (stop != Stop::done) {
      if (stop == Stop::failed && seq_->error()) error() << render_runtime_error(sources_, *seq_->error());
      if (stop == Stop::interrupted) out_ << "interrupted; ";
      seq_->restore(entry.snapshot);
      session_ = entry.session;
      out_ << "the input was not run; the state is that before it\n";
      return;
    }
  }
  for (std::size_t i = expectations; i < seq_->state().expectations.size(); ++i)
    if (seq_->state().expectations[i].passed)
      out_ << "expectation passed: " << seq_->state().expectations[i].message << "\n";
  for (const lang::Symbol* l : sn.lets) {
    session_[l->name] = l;
    const auto it = seq_->state().globals.find(l);
    if (it != seq_->state().globals.end())
      out_ << l->name << " = " << format_value(it->second, &seq_->state().scene, true) << "\n";
  }
  history_.push_back(std::move(entry));
}

}  // namespace marionette::runtime
