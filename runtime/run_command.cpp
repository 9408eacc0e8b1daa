#include "runtime/run_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <filesystem>
#include <functional>
#include <iostream>

#include "lang/ast.hpp"
#include "lang/commands.hpp"
#include "lang/diagnostics.hpp"
#include "lang/frontend.hpp"
#include "runtime/assembly_executor.hpp"
#include "runtime/ergonomic_summary.hpp"
#include "runtime/gltf.hpp"
#include "runtime/manikin_joints.hpp"
#include "runtime/output_file.hpp"
#include "runtime/recorder.hpp"
#include "runtime/report.hpp"
#include "runtime/sequencer.hpp"

#ifndef MARIONETTE_STDLIB_DIR
#define MARIONETTE_STDLIB_DIR "stdlib"
#endif

namespace marionette::runtime {

std::unique_ptr<OperationExecutor> make_default_executor(const std::string& stdlib_dir) {
  AssemblyExecutorOptions options;
  options.stdlib_dir = stdlib_dir;
  return std::make_unique<AssemblyExecutor>(options);
}

namespace {

std::string three_digits(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// The most loaded joint (|torque| / strength) and the largest clip force over
// frames [first, end).
struct FramePeaks {
  double load = -1.0;
  std::string joint;
  double clip_force = -1.0;
  std::string clip;
  std::optional<double> margin;  // the smallest balance margin (m)
  std::string margin_manikin;
  // The ergonomic verdicts' worst (docs/ergonomics.md), when the frames have them.
  ErgonomicPeaks ergonomics;
  // The largest load the cables lying on a body part put on it (docs/coupling.md, "Body contact").
  double body_force = -1.0;
  std::string body_part;  // "op.left_forearm"
};

std::string joint_label(const RunState& st, std::uint32_t manikin, std::size_t joint) {
  const std::string& name = st.layout.manikins.at(manikin).joint_names.at(joint);
  return st.scene.manikins.size() > 1 ? st.scene.manikins.at(manikin).name + "." + name : name;
}

FramePeaks peaks_over(const RunState& st, std::size_t first, std::size_t end) {
  FramePeaks p;
  for (std::size_t f = first; f < end && f < st.frames.size(); ++f) {
    const Frame& fr = *st.frames[f];
    for (const ManikinFrame& m : fr.manikins)
      if (m.balance_margin && (!p.margin || *m.balance_margin < *p.margin)) {
        p.margin = m.balance_margin;
        p.margin_manikin = st.scene.manikins.size() > 1 ? st.scene.manikins.at(m.manikin).name + " " : "";
      }
    for (const ManikinFrame& m : fr.manikins)
      for (std::size_t j = 0; j < m.joint_loads.size(); ++j)
        if (std::abs(m.joint_loads[j]) > p.load && m.manikin < st.layout.manikins.size() &&
            j < st.layout.manikins[m.manikin].joint_names.size()) {
          p.load = std::abs(m.joint_loads[j]);
          p.joint = joint_label(st, m.manikin, j);
        }
    for (const ManikinFrame& m : fr.manikins)
      for (const ExternalLoadRecord& l : m.external_loads) {
        if (l.kind != "cable_contact") continue;
        Vec3 sum{0.0, 0.0, 0.0};  // every cable on that part
        for (const ExternalLoadRecord& o : m.external_loads)
          if (o.kind == l.kind && o.link == l.link)
            for (std::size_t i = 0; i < 3; ++i) sum[i] += o.wrench.force[i];
        if (norm(sum) > p.body_force) {
          p.body_force = norm(sum);
          p.body_part = (m.manikin < st.scene.manikins.size() ? st.scene.manikins[m.manikin].name : "?") + "." + l.link;
        }
      }
    for (const ClipFrame& c : fr.clips)
      if (c.wrench && norm(c.wrench->force) > p.clip_force) {
        p.clip_force = norm(c.wrench->force);
        p.clip = st.scene.clip_name(c.clip);
      }
  }
  p.ergonomics = ergonomic_peaks(st, first, end);
  return p;
}

// The five most loaded joints over the run (each joint's peak |load|, where it
// was), or "".
std::string most_loaded_joints(const RunState& st) {
  struct JointPeak {
    double load = -1.0;
    std::size_t frame = 0;
  };
  std::map<std::string, JointPeak> peak;
  for (std::size_t f = 0; f < st.frames.size(); ++f)
    for (const ManikinFrame& m : st.frames[f]->manikins)
      for (std::size_t j = 0; j < m.joint_loads.size(); ++j) {
        if (m.manikin >= st.layout.manikins.size() || j >= st.layout.manikins[m.manikin].joint_names.size()) continue;
        JointPeak& p = peak[joint_label(st, m.manikin, j)];
        if (std::abs(m.joint_loads[j]) > p.load) p = {std::abs(m.joint_loads[j]), f};
      }
  std::vector<std::pair<std::string, JointPeak>> sorted(peak.begin(), peak.end());
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const auto& a, const auto& b) { return a.second.load > b.second.load; });
  if (sorted.empty() || !(sorted.front().second.load > 0)) return "";
  std::string text = "most loaded joints (|torque| / strength, peak over the run):\n";
  for (std::size_t i = 0; i < sorted.size() && i < 5; ++i) {
    std::ostringstream row;
    row << "  " << three_digits(sorted[i].second.load) << "  " << sorted[i].first << "  ("
        << frame_label(st, sorted[i].second.frame) << ")\n";
    text += row.str();
  }
  return text;
}

// The executor's warnings in an operation's frames (notes that start with
// "warning: "), each once, as "FILE:LINE:COL: warning: ..." at the instruction.
// `seen` holds what was said at which instruction (location and the note up to
// its first " ("), so an instruction in a loop says the same thing once.
std::string operation_warnings(const RunState& st, const lang::SourceManager& sources, const OperationRecord& r,
                               std::vector<std::string>& seen) {
  std::string text;
  const std::string at = location_text(sources, r.operation.range);
  for (std::size_t f = r.first_frame; f < r.first_frame + r.frame_count && f < st.frames.size(); ++f)
    for (const std::string& note : st.frames[f]->notes) {
      if (note.rfind("warning: ", 0) != 0) continue;
      const std::string key = at + ": " + note.substr(0, note.find(" ("));
      if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
      seen.push_back(key);
      text += at + ": " + note + "\n";
    }
  return text;
}

std::string operation_summary(const RunState& st, const lang::SourceManager& sources, const OperationRecord& r) {
  std::string line = "  [" + std::to_string(r.operation.index) + "] " + operation_name(r.operation.kind);
  line += "  " + location_text(sources, r.operation.range);
  line += "  " + std::to_string(r.frame_count) + (r.frame_count == 1 ? " frame" : " frames");
  if (r.frame_count > 0) {
    const Frame& last = *st.frames[r.first_frame + r.frame_count - 1];
    line += "  t = " + format_number({last.time, lang::Dimension::of_time()});
    // The force on the clip the operation concerns, when the frame has it.
    std::optional<ClipRef> clip;
    std::visit(
        [&](const auto& k) {
          using T = std::decay_t<decltype(k)>;
          if constexpr (std::is_same_v<T, GraspOp> || std::is_same_v<T, MoveAlongOp> || std::is_same_v<T, MoveToOp> ||
                        std::is_same_v<T, SnapOp>)
            clip = k.clip;
        },
        r.operation.kind);
    if (clip)
      if (const ClipFrame* cf = last.clip(*clip); cf && cf->wrench)
        line += "  |F| = " + format_number({norm(cf->wrench->force), lang::Dimension::of_force()});
    // How hard the operation was: its most loaded joint and its largest clip
    // force.
    const FramePeaks p = peaks_over(st, r.first_frame, r.first_frame + r.frame_count);
    std::ostringstream peaks;
    if (p.load >= 0) peaks << "  peak load " << three_digits(p.load) << " " << p.joint;
    if (p.clip_force >= 0)
      peaks << "  peak clip " << format_number({p.clip_force, lang::Dimension::of_force()}) << " " << p.clip;
    if (p.body_force >= 0)
      peaks << "  cable on body " << format_number({p.body_force, lang::Dimension::of_force()}) << " " << p.body_part;
    if (p.margin)
      peaks << "  balance margin " << p.margin_manikin << format_number({*p.margin, lang::Dimension::of_length()});
    if (const ErgonomicPeaks& e = p.ergonomics; e.rula > 0) {
      // "op " before a name where the scene has several manikins.
      auto who = [&](const ErgonomicPeaks::Where& at) {
        return st.scene.manikins.size() > 1 ? st.scene.manikins.at(at.manikin).name + " " : std::string();
      };
      auto joint = [&](const ErgonomicPeaks::Where& at, const std::string& name) {
        return name.empty() ? std::string() : " " + who(at) + name;
      };
      peaks << "  RULA " << e.rula << " (" << who(e.rula_at) << e.rula_side << ", action level " << e.rula_action
            << ")  REBA " << e.reba << " (" << who(e.reba_at) << e.reba_risk << ")  capable " << who(e.capable.at)
            << e.population << " " << three_digits(e.capable.percent) << " %" << joint(e.capable.at, e.capable.joint);
      if (const ErgonomicPeaks::Capable& w = e.capable_men_as_women; w.percent <= 100.0)
        peaks << ", women " << three_digits(w.percent) << " %" << joint(w.at, w.joint);
      peaks << "  L4/L5 " << format_number({e.l4l5, lang::Dimension::of_force()});
    }
    line += peaks.str();
  }
  if (r.status == OperationStatus::failed) line += "  FAILED";
  line += "  " + r.operation.text;
  return line;
}

// The files the run reads that an output must not replace: the script, every
// imported module (the standard modules are not the user's files) and each mesh
// file whose name is a constant (resolved as the interpreter does, relative to
// the declaring script).
std::vector<InputFile> run_inputs(const lang::CheckedProgram& program, const std::string& script) {
  std::vector<InputFile> inputs{{"the script", script}};
  for (std::size_t m = 0; m < program.modules.size(); ++m) {
    const lang::Module& module = program.modules[m];
    if (module.stdlib || !module.script) continue;
    if (m != program.main_module) inputs.push_back({"the module", module.path});
    std::function<void(const std::vector<lang::ast::StmtPtr>&)> walk =
        [&](const std::vector<lang::ast::StmtPtr>& statements) {
          for (const auto& st : statements) {
            if (const auto* d = st->as<lang::ast::Declaration>(); d && d->decl_kind == lang::ast::DeclKind::mesh) {
              const lang::ast::Property* file = d->property("file");
              if (file == nullptr || file->values.empty()) continue;
              const auto info = program.expressions.find(file->values.front().get());
              if (info == program.expressions.end() || !info->second.constant || !info->second.constant->is_string())
                continue;
              std::filesystem::path path(std::get<std::string>(info->second.constant->value));
              if (path.is_relative()) path = std::filesystem::path(module.path).parent_path() / path;
              inputs.push_back({"the mesh file", path.lexically_normal().generic_string()});
            }
            if (const auto* t = st->as<lang::ast::Task>()) walk(t->body.statements);
            if (const auto* l = st->as<lang::ast::For>()) walk(l->body.statements);
            if (const auto* i = st->as<lang::ast::If>()) {
              for (const auto& b : i->branches) walk(b.body.statements);
              if (i->else_block) walk(i->else_block->statements);
            }
          }
        };
    walk(module.script->statements);
  }
  return inputs;
}

// Every output can be written and replaces no input, before the first frame is
// computed.
bool resolve_outputs(std::vector<OutputFile>& outputs, const lang::CheckedProgram& program, const RunOptions& options,
                     std::ostream& err) {
  const std::vector<InputFile> inputs = run_inputs(program, options.file);
  std::vector<OutputFile> earlier;
  for (OutputFile& o : outputs) {
    if (auto e = resolve_output(o, inputs, earlier)) {
      err << "marionette: " << e->message << "\n";
      return false;
    }
    earlier.push_back(o);
  }
  return true;
}

// The motion file, the loads CSV, the report and the glTF file of the run: false when one
// could not be written.
bool write_outputs(const std::vector<OutputFile>& outputs, const RunState& st, const lang::SourceManager& sources,
                   const RecordOptions& ro, std::ostream& standard_output, std::ostream& err) {
  bool written = true;
  // A mesh file named by a computed string was not known before the run:
  // checked now, before anything is written over it.
  std::vector<InputFile> meshes;
  for (const GeometrySpec& g : st.scene.geometry)
    if (g.kind == GeometryKind::mesh) meshes.push_back({"the mesh file", g.resolved_file});
  for (const OutputFile& o : outputs) {
    const std::optional<Error> refused = replaces_input(o, meshes);
    const std::optional<Error> w = refused ? Error{o.option + " " + o.path + ": " + refused->message}
                                           : write_output(
                                                 o,
                                                 [&](std::ostream& os) {
                                                   if (o.option == "--json")
                                                     write_motion(os, st, sources, ro);
                                                   else if (o.option == "--report")
                                                     write_report_html(os, st, sources, ro);
                                                   else if (o.option == "--gltf")
                                                     write_gltf(os, st, sources, ro, gltf_binary_path(o.path));
                                                   else
                                                     os << loads_csv(st);
                                                 },
                                                 standard_output);
    if (w) {
      err << "marionette: " << w->message << "\n";
      written = false;
    }
  }
  return written;
}

// The run's summary line, its most loaded joints and (unless --no-wall-time)
// its computation time.
void print_summary(const RunOptions& options, const RunState& st, int code, std::ostream& out, std::ostream& err) {
  std::string summary = options.file + ": " + std::to_string(st.operations.size()) + " operations, " +
                        std::to_string(st.frames.size()) + " frames, " + std::to_string(st.expectations.size()) +
                        " expectations";
  if (st.failed_expectations() > 0) summary += " (" + std::to_string(st.failed_expectations()) + " failed)";
  summary += st.error ? "; stopped by a runtime error" : "; " + run_status(st);
  (code == lang::kExitOk ? out : err) << summary << "\n";
  (code == lang::kExitOk ? out : err) << most_loaded_joints(st) << ergonomic_verdict(st);
  // Computation time (CPU: the honest measure on a shared machine), with the
  // cable's and the posture's shares; not deterministic, so left out with
  // --no-wall-time.
  if (options.wall_time && !st.frames.empty()) {
    const ComputeTimes t = compute_times(st);
    auto s = [](double v) { return format_number({v, lang::Dimension::of_time()}); };
    std::string line = "computation: CPU " + s(t.cpu);
    if (t.cable_cpu || t.posture_cpu)
      line += " (cable " + s(t.cable_cpu.value_or(0.0)) + ", posture " + s(t.posture_cpu.value_or(0.0)) +
              ", without the cable " + s(t.cpu - t.cable_cpu.value_or(0.0)) + ")";
    line += ", wall " + s(t.wall);
    (code == lang::kExitOk ? out : err) << line << "\n";
  }
}

}  // namespace

int run_command(const RunOptions& options) {
  std::ostream& standard_output = options.out ? *options.out : std::cout;
  std::ostream& err = options.err ? *options.err : std::cerr;
  // With an output on standard output ("-"), standard output holds that
  // document alone: what the run prints goes to the error stream.
  const bool output_to_stdout =
      options.json_path == "-" || options.csv_path == "-" || options.report_path == "-" || options.gltf_path == "-";
  std::ostream& out = output_to_stdout ? err : standard_output;

  lang::SourceManager sources;
  lang::DiagnosticEngine diagnostics(sources);
  lang::FrontendOptions fe;
  fe.stdlib_dir = options.stdlib_dir.empty() ? lang::resolve_stdlib_dir(MARIONETTE_STDLIB_DIR) : options.stdlib_dir;
  fe.joint_names = manikin_joint_names(fe.stdlib_dir);  // checked before the run
  lang::CheckedProgram program = lang::check_file(sources, diagnostics, options.file, fe);
  if (!program.loaded) {
    err << diagnostics.render_all_text();
    return lang::kExitUsage;
  }
  if (!diagnostics.diagnostics().empty()) err << diagnostics.render_all_text();
  if (diagnostics.has_errors()) {
    err << options.file << ": "
        << lang::diagnostic_summary(diagnostics.error_count(),
                                    diagnostics.diagnostics().size() - diagnostics.error_count())
        << "\n";
    return lang::kExitDiagnostics;
  }

  std::vector<OutputFile> outputs;
  if (options.json_path) outputs.push_back({"--json", *options.json_path});
  if (options.csv_path) outputs.push_back({"--csv", *options.csv_path});
  if (options.report_path) outputs.push_back({"--report", *options.report_path});
  if (options.gltf_path) outputs.push_back({"--gltf", *options.gltf_path});
  if (!resolve_outputs(outputs, program, options, err)) return lang::kExitUsage;

  std::unique_ptr<OperationExecutor> owned;
  OperationExecutor* executor = options.executor;
  if (executor == nullptr) {
    owned = make_default_executor(fe.stdlib_dir);
    executor = owned.get();
  }

  SequencerOptions so;
  const RunState* state = nullptr;
  std::vector<std::string> warned;  // operation_warnings: said once per instruction
  so.on_print = [&](const OutputLine& line) { out << line.text << "\n"; };
  so.on_expectation = [&](const ExpectationRecord& e) {
    if (!e.passed) err << render_expect_failure(sources, e.range, e.message, e.stack);
  };
  so.on_operation_done = [&](const OperationRecord& r) {
    if (state && !options.quiet) out << operation_summary(*state, sources, r) << "\n";
    if (state) err << operation_warnings(*state, sources, r, warned);
  };
  Sequencer sequencer(program, sources, *executor, so);
  state = &sequencer.state();
  sequencer.run();
  const RunState& st = sequencer.state();

  if (st.error) {
    // The failed operation's summary line (the others were printed as they
    // completed).
    if (!options.quiet && !st.operations.empty() && st.operations.back().status == OperationStatus::failed)
      out << operation_summary(st, sources, st.operations.back()) << "\n";
    if (!st.operations.empty() && st.operations.back().status == OperationStatus::failed)
      err << operation_warnings(st, sources, st.operations.back(), warned);
    err << render_runtime_error(sources, *st.error);
  }

  int code = st.error || st.failed_expectations() > 0 ? lang::kExitRuntime : lang::kExitOk;
  RecordOptions ro;
  ro.script = options.file;
  ro.executor = executor->name();
  ro.include_wall_time = options.wall_time;
  ro.precision = options.json_precision;
  ro.compact = options.json_compact;
  if (!write_outputs(outputs, st, sources, ro, standard_output, err))
    code = code == lang::kExitOk ? lang::kExitUsage : code;
  if (!options.quiet || code != lang::kExitOk) print_summary(options, st, code, out, err);
  return code;
}

}  // namespace marionette::runtime
