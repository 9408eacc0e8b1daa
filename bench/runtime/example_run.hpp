// An example script checked and run to its end, kept for the benchmarks that measure what comes
// after a run (the motion file's writer, the report and the glTF export): bench_motion_writer.cpp,
// bench_report.cpp.
#pragma once

#include <memory>
#include <string>

#include "lang/commands.hpp"
#include "lang/diagnostics.hpp"
#include "lang/frontend.hpp"
#include "runtime/assembly_executor.hpp"
#include "runtime/sequencer.hpp"

namespace marionette::bench {

struct ExampleRun {
  lang::SourceManager sources;
  lang::DiagnosticEngine diagnostics{sources};
  lang::CheckedProgram program;
  runtime::AssemblyExecutor executor;
  std::unique_ptr<runtime::Sequencer> sequencer;
};

// examples/EXAMPLE.task checked with the standard library and run through the coupled executor.
inline std::unique_ptr<ExampleRun> run_example(const std::string& example) {
  auto r = std::make_unique<ExampleRun>();
  const std::string file = std::string(MARIONETTE_EXAMPLES_DIR) + "/" + example + ".task";
  lang::FrontendOptions fe;
  fe.stdlib_dir = lang::resolve_stdlib_dir(MARIONETTE_STDLIB_DIR);
  r->program = lang::check_file(r->sources, r->diagnostics, file, fe);
  r->sequencer = std::make_unique<runtime::Sequencer>(r->program, r->sources, r->executor);
  r->sequencer->run();
  return r;
}

}  // namespace marionette::bench
