// The motion file's writer (runtime/recorder.cpp, runtime/json_writer.hpp) against the run it
// records: family_loads (the largest motion file of the examples, 113 MB) is run once, then
// BM_WriteMotion* stream its document to a discarding stream. BM_RunFamilyLoads is the run itself
// (no output), the yardstick: the writer must stay within 10 % of it (docs/performance.md).
#include <benchmark/benchmark.h>

#include <memory>
#include <ostream>
#include <streambuf>
#include <string>

#include "bench/runtime/counting_buffer.hpp"
#include "bench/runtime/example_run.hpp"
#include "runtime/recorder.hpp"

namespace {

using namespace marionette;

using bench::CountingBuffer;

using Run = bench::ExampleRun;

std::unique_ptr<Run> run_family_loads() { return bench::run_example("family_loads"); }

const Run& recorded() {
  static const std::unique_ptr<Run> run = run_family_loads();
  return *run;
}

void write(benchmark::State& state, bool compact, int precision) {
  const Run& r = recorded();
  runtime::RecordOptions options;
  options.script = "family_loads.task";
  options.include_wall_time = false;
  options.compact = compact;
  options.precision = precision;
  std::size_t bytes = 0;
  for (auto _ : state) {
    CountingBuffer sink;
    std::ostream os(&sink);
    runtime::write_motion(os, r.sequencer->state(), r.sources, options);
    bytes = sink.bytes;
  }
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["frames"] = static_cast<double>(r.sequencer->state().frames.size());
}

void BM_WriteMotion(benchmark::State& state) { write(state, false, 0); }
void BM_WriteMotionCompact6(benchmark::State& state) { write(state, true, 6); }

void BM_RunFamilyLoads(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(run_family_loads());
}

BENCHMARK(BM_WriteMotion)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK(BM_WriteMotionCompact6)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK(BM_RunFamilyLoads)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->Iterations(1);

}  // namespace
