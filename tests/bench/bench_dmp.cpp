// SPDX-License-Identifier: BSD-3-Clause
// DMP kernels: fitting a 2-DOF, 1000-sample demonstration with 25 bases (target
// at most 0.5 ms) and one RK4 rollout step of that DMP (target at most 1 us, no
// heap allocation: the `allocs/step` counter must read 0).
#include <benchmark/benchmark.h>

#include "tsm/base/quaternion.hpp"

#include <cmath>

#include "support/alloc_counter.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/rollout.hpp"

namespace {

tsm::Trajectory demonstration() {
  tsm::Trajectory tr;
  tr.dof_names = {"x", "y"};
  tr.t = Eigen::VectorXd::LinSpaced(1000, 0, 2);
  tr.y.resize(1000, 2);
  for (Eigen::Index k = 0; k < 1000; ++k) {
    const double t = tr.t(k);
    tr.y(k, 0) = std::sin(3 * t) * std::exp(-t);
    tr.y(k, 1) = t * t - 0.3 * std::cos(5 * t);
  }
  return tr;
}

tsm::Formulation formulation_25() {
  tsm::Formulation f;
  f.basis_count = 25;
  return f;
}

void BM_FitWeights_2dof_1000samples_25basis(benchmark::State& state) {
  const tsm::Trajectory demo = demonstration();
  const tsm::Formulation f = formulation_25();
  tsm::FitWorkspace workspace;
  tsm::Dmp dmp;
  for (auto _ : state) {
    tsm::fit_weights(f, 1e-9, demo, dmp, workspace);
    benchmark::DoNotOptimize(dmp.weights.data());
  }
}
BENCHMARK(BM_FitWeights_2dof_1000samples_25basis)->Unit(benchmark::kMicrosecond);

void BM_FitWithReproductionRmse_2dof_1000samples_25basis(benchmark::State& state) {
  const tsm::Trajectory demo = demonstration();
  const tsm::Formulation f = formulation_25();
  for (auto _ : state) benchmark::DoNotOptimize(tsm::fit_dmp(f, 1e-9, demo).rmse);
}
BENCHMARK(BM_FitWithReproductionRmse_2dof_1000samples_25basis)->Unit(benchmark::kMicrosecond);

void BM_Rk4Step_2dof_25basis(benchmark::State& state) {
  const tsm::Formulation f = formulation_25();
  const tsm::Dmp dmp = tsm::fit_dmp(f, 1e-9, demonstration());
  tsm::DmpIntegrator integrator(f, dmp);
  const std::size_t before = tsm::test::allocation_count();
  std::int64_t steps = 0;
  for (auto _ : state) {
    if (integrator.time() > dmp.t0 + 1.5 * dmp.duration) integrator.reset();
    integrator.step(2e-3);
    benchmark::DoNotOptimize(integrator.position().data());
    ++steps;
  }
  state.counters["allocs/step"] =
      static_cast<double>(tsm::test::allocation_count() - before) / static_cast<double>(std::max<std::int64_t>(steps, 1));
}
BENCHMARK(BM_Rk4Step_2dof_25basis)->Unit(benchmark::kNanosecond);

// An orientation's rollout step against a position's of the same DOF count (the
// quaternion's four numbers): RK4 on the three rows of the goal-relative rotation
// vector, then q = Exp(e) g. Target: at most 2x BM_Rk4Step_Position4.
tsm::Dmp random_dmp(int rows) {
  tsm::Dmp dmp;
  dmp.duration = 1;
  dmp.start = Eigen::VectorXd::Constant(rows, 0.3);
  dmp.goal = Eigen::VectorXd::Zero(rows);
  dmp.start_velocity = Eigen::VectorXd::Zero(rows);
  dmp.weights = Eigen::MatrixXd::NullaryExpr(rows, 25, [] { return 0.5; });
  dmp.grid.t = Eigen::VectorXd::LinSpaced(101, 0, 1);
  return dmp;
}

void BM_Rk4Step_Position4(benchmark::State& state) {
  const tsm::Dmp dmp = random_dmp(4);
  tsm::DmpIntegrator integrator(formulation_25(), dmp);
  for (auto _ : state) {
    if (integrator.time() > 1.5) integrator.reset();
    integrator.step(1e-3);
    benchmark::DoNotOptimize(integrator.position().data());
  }
}
BENCHMARK(BM_Rk4Step_Position4)->Unit(benchmark::kNanosecond);

void BM_Rk4Step_Orientation(benchmark::State& state) {
  const tsm::Dmp dmp = random_dmp(3);
  tsm::DmpIntegrator integrator(formulation_25(), dmp);
  const tsm::quaternion::Quat goal = tsm::quaternion::exp_map(Eigen::Vector3d(0.1, 0.2, 0.3));
  const std::size_t before = tsm::test::allocation_count();
  std::int64_t steps = 0;
  for (auto _ : state) {
    if (integrator.time() > 1.5) integrator.reset();
    integrator.step(1e-3);
    const tsm::quaternion::Quat q =
        tsm::quaternion::multiply(tsm::quaternion::exp_map(integrator.position()), goal);
    benchmark::DoNotOptimize(q.data());
    ++steps;
  }
  state.counters["allocs/step"] =
      static_cast<double>(tsm::test::allocation_count() - before) / static_cast<double>(std::max<std::int64_t>(steps, 1));
}
BENCHMARK(BM_Rk4Step_Orientation)->Unit(benchmark::kNanosecond);

}  // namespace
