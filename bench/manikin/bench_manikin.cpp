// Benchmarks of the manikin hot path on the default male50 manikin (53 DOF, 8 frames).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "solver/manikin/manikin.hpp"

namespace {

using namespace marionette::manikin;
using marionette::Result;

const ManikinModel& model() {
  static const ManikinModel m = [] {
    Result<ManikinModel> r = load_manikin(MARIONETTE_MANIKIN_SOURCE_DATA_DIR, "male50");
    if (!r) {
      std::fprintf(stderr, "%s\n", r.error().message.c_str());
      std::abort();
    }
    return std::move(r).value();
  }();
  return m;
}

Eigen::VectorXd configuration() {
  const ManikinModel& m = model();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd q = m.neutral_configuration();
  for (int i = kExteriorDof; i < m.dof(); ++i)
    q[i] = m.lower_limit(i) + (m.upper_limit(i) - m.lower_limit(i)) * (0.25 + 0.5 * unit(rng));
  return q;
}

// Hand clip, palm push and two sole contacts.
std::vector<ExternalWrench> wrenches() {
  const ManikinModel& m = model();
  return {{m.frame_index("right_hand_grip").value(), {30, -10, 50}, {1, 0, 0}, Eigen::Vector3d::Zero()},
          {m.frame_index("left_palm").value(), {0, 40, 0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()},
          {m.frame_index("right_sole").value(), {0, 0, 400}, {0, 10, 0}, Eigen::Vector3d::Zero()},
          {m.frame_index("left_sole").value(), {0, 0, 400}, {0, 10, 0}, Eigen::Vector3d::Zero()}};
}

void BM_ForwardKinematics(benchmark::State& state) {
  ManikinData data(model());
  const Eigen::VectorXd q = configuration();
  for (auto _ : state) {
    forward_kinematics(model(), data, q);
    benchmark::DoNotOptimize(data.com);
  }
}
BENCHMARK(BM_ForwardKinematics);

// FK + all frame Jacobians + COM Jacobian, then `torques` (the static pass being measured).
template <class Torques>
void fk_jacobians_com_then(benchmark::State& state, Torques torques) {
  ManikinData data(model());
  const Eigen::VectorXd q = configuration();
  const auto w = wrenches();
  for (auto _ : state) {
    forward_kinematics(model(), data, q);
    compute_frame_jacobians(model(), data);
    compute_com_jacobian(model(), data);
    torques(data, w);
  }
}

// The target: FK + all frame Jacobians + COM Jacobian + joint torques (<= 20 us).
void BM_FkJacobiansComTorques(benchmark::State& state) {
  fk_jacobians_com_then(state, [](ManikinData& data, const auto& w) {
    benchmark::DoNotOptimize(compute_static_torques(model(), data, w).ok());
    benchmark::DoNotOptimize(data.tau.data());
  });
}
BENCHMARK(BM_FkJacobiansComTorques);

// Same plus the analytic d tau / d q (n x n) and d balance / d q.
void BM_FkJacobiansComTorquesAndDerivatives(benchmark::State& state) {
  fk_jacobians_com_then(state, [](ManikinData& data, const auto& w) {
    benchmark::DoNotOptimize(compute_static_torques_and_derivatives(model(), data, w).ok());
    benchmark::DoNotOptimize(data.dtau_dq.data());
  });
}
BENCHMARK(BM_FkJacobiansComTorquesAndDerivatives);

// For comparison: d tau / d q by central differences of the backward pass (what the reference
// paper did numerically), 2n torque evaluations.
void BM_TorqueDerivativesByFiniteDifferences(benchmark::State& state) {
  ManikinData data(model());
  const Eigen::VectorXd q0 = configuration();
  const auto w = wrenches();
  Eigen::MatrixXd J(model().dof(), model().dof());
  Eigen::VectorXd q = q0, plus(model().dof());
  for (auto _ : state) {
    for (int k = 0; k < model().dof(); ++k) {
      q[k] = q0[k] + 1e-6;
      forward_kinematics(model(), data, q);
      benchmark::DoNotOptimize(compute_static_torques(model(), data, w).ok());
      plus = data.tau;
      q[k] = q0[k] - 1e-6;
      forward_kinematics(model(), data, q);
      benchmark::DoNotOptimize(compute_static_torques(model(), data, w).ok());
      J.col(k) = (plus - data.tau) / 2e-6;
      q[k] = q0[k];
    }
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_TorqueDerivativesByFiniteDifferences);

void BM_BuildFamilyMemberFromDescription(benchmark::State& state) {
  const Result<BodyDescription> d = load_body_description(MARIONETTE_MANIKIN_SOURCE_DATA_DIR);
  if (!d) {
    state.SkipWithError(d.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    Result<ManikinModel> m = build_manikin(d.value(), {Sex::Female, 1.62, 60.0});
    benchmark::DoNotOptimize(m.ok());
  }
}
BENCHMARK(BM_BuildFamilyMemberFromDescription)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
