// The HTML report's and the glTF export's cost after a run (runtime/report.hpp, runtime/gltf.hpp)
// for hose_assembly and wiring_harness, each run once: BM_MotionJson is the in-memory motion
// document `run --report` starts from (the motion text written and parsed again), BM_ReportData
// that plus the reduction and the derived cable quantities, BM_WriteReportHtml the page written
// from it, BM_WriteGltf the .glb written from it; BM_ReportFromRun and BM_GltfFromRun what `run
// --report` and `run --gltf` do (the frames streamed from the run, no document tree). The run itself (BM_Example in
// bench_examples.cpp) is the yardstick (docs/performance.md).
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <ostream>
#include <streambuf>
#include <string>

#include "bench/runtime/counting_buffer.hpp"
#include "bench/runtime/example_run.hpp"
#include "runtime/gltf.hpp"
#include "runtime/recorder.hpp"
#include "runtime/report.hpp"
#include "runtime/sequencer.hpp"

namespace {

using namespace marionette;

using bench::CountingBuffer;

// The example's run and the options its motion document is written with.
struct Recorded {
  std::unique_ptr<bench::ExampleRun> run;
  runtime::RecordOptions options;
  const runtime::RunState& state() const { return run->sequencer->state(); }
  const lang::SourceManager& sources() const { return run->sources; }
};

const Recorded& recorded(const std::string& example) {
  static std::map<std::string, Recorded> runs;
  Recorded& r = runs[example];
  if (!r.run) {
    r.run = bench::run_example(example);
    r.options.script = example + ".task";
    r.options.include_wall_time = false;
  }
  return r;
}

nlohmann::ordered_json data_of(const Recorded& r) {
  return runtime::report_data(runtime::motion_json(r.state(), r.sources(), r.options));
}

void BM_MotionJson(benchmark::State& state, const std::string& example) {
  const Recorded& r = recorded(example);
  for (auto _ : state) benchmark::DoNotOptimize(runtime::motion_json(r.state(), r.sources(), r.options));
}

void BM_ReportData(benchmark::State& state, const std::string& example) {
  const Recorded& r = recorded(example);
  for (auto _ : state) benchmark::DoNotOptimize(data_of(r));
}

// Writes with `write` to a counting stream each iteration; the size written in MB.
template <class Write>
void write_loop(benchmark::State& state, Write write) {
  std::size_t bytes = 0;
  for (auto _ : state) {
    CountingBuffer sink;
    std::ostream os(&sink);
    write(os);
    bytes = sink.bytes;
  }
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

void BM_WriteReportHtml(benchmark::State& state, const std::string& example) {
  const nlohmann::ordered_json data = data_of(recorded(example));
  write_loop(state, [&](std::ostream& os) { runtime::write_report_html(os, data); });
}

void BM_WriteGltf(benchmark::State& state, const std::string& example) {
  const nlohmann::ordered_json data = data_of(recorded(example));
  write_loop(state, [&](std::ostream& os) { runtime::write_gltf(os, data, true); });
}

// `run --report` and `run --gltf` as they are written: straight from the run's records.
void BM_ReportFromRun(benchmark::State& state, const std::string& example) {
  const Recorded& r = recorded(example);
  write_loop(state, [&](std::ostream& os) { runtime::write_report_html(os, r.state(), r.sources(), r.options); });
}

void BM_GltfFromRun(benchmark::State& state, const std::string& example) {
  const Recorded& r = recorded(example);
  write_loop(state, [&](std::ostream& os) { runtime::write_gltf(os, r.state(), r.sources(), r.options, true); });
}

#define REPORT_BENCHMARKS(name)                                                                               \
  BENCHMARK_CAPTURE(BM_MotionJson, name, #name)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();      \
  BENCHMARK_CAPTURE(BM_ReportData, name, #name)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();      \
  BENCHMARK_CAPTURE(BM_WriteReportHtml, name, #name)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime(); \
  BENCHMARK_CAPTURE(BM_WriteGltf, name, #name)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();       \
  BENCHMARK_CAPTURE(BM_ReportFromRun, name, #name)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();   \
  BENCHMARK_CAPTURE(BM_GltfFromRun, name, #name)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
REPORT_BENCHMARKS(hose_assembly)
REPORT_BENCHMARKS(wiring_harness)

}  // namespace
