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

// dmp-fit's default on the paper task: the rollout fit of its sharpest demonstration
// (h11-v3, 501 samples) at 400 basis functions, the acceleration fit at the same
// count, and the whole basis-count choice over the 15 demonstrations (100, 200, 400).
tsm::Trajectory paper_demo() {
  tsm::Trajectory tr;
  tr.dof_names = {"y"};
  tr.t = Eigen::VectorXd::LinSpaced(501, 0, 5);
  tr.y.resize(501, 1);
  for (Eigen::Index k = 0; k < 501; ++k) {
    const double t = tr.t(k);
    tr.y(k, 0) = 11 * std::exp(-(t - 1) * (t - 1) / 1.2) + (t > 3 ? 0.1 * 11 * 3 * (t - 3) : 0.0);
  }
  return tr;
}

void BM_FitPaperDemo_400basis(benchmark::State& state) {
  const tsm::Trajectory demo = paper_demo();
  tsm::Formulation f;
  f.basis_count = 400;
  const auto target = state.range(0) ? tsm::FitTarget::rollout : tsm::FitTarget::acceleration;
  tsm::FitWorkspace workspace;
  tsm::Dmp dmp;
  for (auto _ : state) {
    tsm::fit_weights(f, 1e-9, demo, dmp, workspace, target);
    benchmark::DoNotOptimize(dmp.weights.data());
  }
  state.SetLabel(state.range(0) ? "rollout" : "acceleration");
}
BENCHMARK(BM_FitPaperDemo_400basis)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_FitForTolerancePaper(benchmark::State& state) {
  tsm::Dataset dataset;
  dataset.dof_names = {"y"};
  for (double h : {3.0, 5.0, 7.0, 9.0, 11.0})
    for (double v : {1.0, 2.0, 3.0}) {
      tsm::Demonstration d;
      d.trajectory = paper_demo();
      for (Eigen::Index k = 0; k < d.trajectory.samples(); ++k) {
        const double t = d.trajectory.t(k);
        d.trajectory.y(k, 0) = h * std::exp(-(t - 1) * (t - 1) / 1.2) + (t > 3 ? 0.1 * h * v * (t - 3) : 0.0);
      }
      dataset.demos.push_back(d);
    }
  for (auto _ : state)
    benchmark::DoNotOptimize(
        tsm::fit_for_tolerance(tsm::Formulation{}, 1e-9, dataset, tsm::FitTarget::rollout).set.dmps.data());
}
BENCHMARK(BM_FitForTolerancePaper)->Unit(benchmark::kMillisecond);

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

// The step at dmp-fit's largest default basis count (the cost of the forcing term is
// linear in it).
void BM_Rk4Step_2dof_400basis(benchmark::State& state) {
  tsm::Formulation f;
  f.basis_count = 400;
  const tsm::Dmp dmp = tsm::fit_dmp(f, 1e-9, demonstration());
  tsm::DmpIntegrator integrator(f, dmp);
  for (auto _ : state) {
    if (integrator.time() > dmp.t0 + 1.5 * dmp.duration) integrator.reset();
    integrator.step(2e-3);
    benchmark::DoNotOptimize(integrator.position().data());
  }
}
BENCHMARK(BM_Rk4Step_2dof_400basis)->Unit(benchmark::kNanosecond);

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
