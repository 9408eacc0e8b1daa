// Cable solver benchmarks: cold solve, warm re-solve after a 1 cm clip move, stiffness, and a
// frame of a network of five independent hoses.
#include <benchmark/benchmark.h>

#include <string>

#include "solver/cable/builders.hpp"
#include "solver/cable/solver.hpp"

using namespace marionette::cable;
using Eigen::Vector3d;

namespace {

// A 1.6 m rubber hose (E = 8 MPa, nu = 0.48, hollow circle 24/16 mm) between two fixed clips,
// as in the design brief's example, hanging under gravity.
CableSolver make_hose(int elements) {
  NetworkSpec net;
  auto k = effective_stiffness(Material{8e6, 0.48, 1150.0}, HollowCircle{0.012, 0.008}, "hose");
  net.cables.push_back(uniform_cable("hose", 1.6, k.value(), elements));
  net.clips.push_back(make_clip("base", 0, 0.0, ClipType::Fixed, pose_with_direction(Vector3d(0.45, 0.10, 0.95), -Vector3d::UnitX())));
  net.clips.push_back(make_clip("handle", 0, 1.6, ClipType::Fixed, pose_with_direction(Vector3d(0.0, 0.20, 1.10), Vector3d::UnitY())));
  auto model = CableModel::create(std::move(net));
  auto solver = CableSolver::create(std::move(model.value()));
  return std::move(solver.value());
}

void BM_ColdSolve(benchmark::State& state) {
  CableSolver s = make_hose(static_cast<int>(state.range(0)));
  int iterations = 0;
  for (auto _ : state) {
    s.reset_state();
    const SolveReport r = s.solve();
    iterations = r.iterations;
    if (!r.ok()) state.SkipWithError(r.message.c_str());
  }
  state.counters["newton_iterations"] = iterations;
}

// Moves clip 1 by 1 cm and back, solving every time (and asking for the stiffness of `handles`).
void move_clip_1cm(benchmark::State& state, CableSolver& s, const std::vector<Handle>& handles) {
  s.solve();
  Pose p = s.pose(Handle::clip(1));
  const Vector3d p0 = p.position;
  int k = 0;
  long total_iterations = 0;
  for (auto _ : state) {
    p.position = p0 + ((k++ % 2) ? 0.0 : 0.01) * Vector3d(0.6, 0.8, 0.0);
    s.set_clip_pose(1, p);
    const SolveReport r = s.solve();
    total_iterations += r.iterations;
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    if (!handles.empty()) {
      auto K = s.stiffness(handles);
      benchmark::DoNotOptimize(K);
    }
  }
  state.counters["newton_iterations"] = static_cast<double>(total_iterations) / std::max(1, k);
}

void BM_WarmResolve1cm(benchmark::State& state) {
  CableSolver s = make_hose(static_cast<int>(state.range(0)));
  move_clip_1cm(state, s, {});
}

// The same equilibrium asked again: since the stiffness cache this is a copy of the kept blocks; the
// cost of computing it is in BM_FiveHosesMoveOne (minus BM_WarmResolve1cm).
void BM_Stiffness(benchmark::State& state) {
  CableSolver s = make_hose(static_cast<int>(state.range(0)));
  s.solve();
  const std::vector<Handle> hs{Handle::clip(0), Handle::clip(1)};
  for (auto _ : state) {
    auto K = s.stiffness(hs);
    benchmark::DoNotOptimize(K);
  }
}

// Five such hoses side by side in one network (as hose_sweep's, or family_loads' cable per
// manikin): one frame moves one hose's handle by 1 cm, solves and asks for that hose's stiffness.
// The other four hoses are independent parts of the network whose clips did not move.
CableSolver make_five_hoses(int elements) {
  NetworkSpec net;
  auto k = effective_stiffness(Material{8e6, 0.48, 1150.0}, HollowCircle{0.012, 0.008}, "hose");
  for (int h = 0; h < 5; ++h) {
    const Vector3d shift(0.0, 1.0 * h, 0.0);
    net.cables.push_back(uniform_cable("hose" + std::to_string(h), 1.6, k.value(), elements));
    net.clips.push_back(make_clip("base" + std::to_string(h), h, 0.0, ClipType::Fixed,
                                  pose_with_direction(Vector3d(0.45, 0.10, 0.95) + shift, -Vector3d::UnitX())));
    net.clips.push_back(make_clip("handle" + std::to_string(h), h, 1.6, ClipType::Fixed,
                                  pose_with_direction(Vector3d(0.0, 0.20, 1.10) + shift, Vector3d::UnitY())));
  }
  auto model = CableModel::create(std::move(net));
  auto solver = CableSolver::create(std::move(model.value()));
  return std::move(solver.value());
}

void BM_FiveHosesMoveOne(benchmark::State& state) {
  CableSolver s = make_five_hoses(static_cast<int>(state.range(0)));
  move_clip_1cm(state, s, {Handle::clip(0), Handle::clip(1)});
}

}  // namespace

BENCHMARK(BM_FiveHosesMoveOne)->Arg(50)->Arg(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ColdSolve)->Arg(50)->Arg(100)->Arg(200)->Arg(400)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WarmResolve1cm)->Arg(50)->Arg(100)->Arg(200)->Arg(400)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Stiffness)->Arg(50)->Arg(100)->Arg(200)->Arg(400)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
