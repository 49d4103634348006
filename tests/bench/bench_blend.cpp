// SPDX-License-Identifier: BSD-3-Clause
// Blending: one Blender::step for 15 demonstrations of 7 DOF (target at most 0.5 us)
// and for 1000 (at most 20 us), with no heap allocation (`allocs/step` must read
// 0); and `blend` on the paper task end to end (at most 5 ms): the Blender's
// rollouts of the 15 DMPs, then 501 steps with a 3-piece metric. BM_BlenderStep_Pose:
// three positions and one orientation group (7 output columns, as the 7-DOF set has),
// at most 2x BM_BlenderStep_7dof at 1000 demonstrations, allocation-free.
// BM_BlenderStep_7dof_Band: the step with the predictive band, at most 1.5x the step
// without it, allocation-free. BM_BlenderFirstStep: a stream's start, the Blender made
// and stepped once, for 400 demonstrations of 7 DOFs over 12 s with 100 basis
// functions (1,201 nodes): with the rollouts streamed (Arg 1, one worker) at most 1/4
// of the time with every node rolled out first (Arg 0).
#include <benchmark/benchmark.h>

#include <memory>
#include <random>

#include "support/alloc_counter.hpp"
#include "support/paper_fixture.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/metric/metric_init.hpp"

namespace {

tsm::DmpSet random_set(int demos, int dofs) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0, 1);
  tsm::DmpSet set;
  set.formulation.basis_count = 25;
  for (int d = 0; d < dofs; ++d) set.dof_names.push_back("j" + std::to_string(d));
  set.query_names = {"x", "y", "z"};
  for (int i = 0; i < demos; ++i) {
    tsm::Dmp dmp;
    dmp.id = "d" + std::to_string(i);
    dmp.query = Eigen::Vector3d(n(rng), n(rng), n(rng));
    dmp.duration = 2.0;
    dmp.start = Eigen::VectorXd::NullaryExpr(dofs, [&] { return n(rng); });
    dmp.goal = Eigen::VectorXd::NullaryExpr(dofs, [&] { return n(rng); });
    dmp.start_velocity = Eigen::VectorXd::Zero(dofs);
    dmp.weights = Eigen::MatrixXd::NullaryExpr(dofs, 25, [&] { return 10 * n(rng); });
    dmp.grid.t = Eigen::VectorXd::LinSpaced(201, 0, 2);
    set.dmps.push_back(dmp);
  }
  return set;
}

tsm::Metric two_pieces(tsm::Kernel kernel = tsm::Kernel::gaussian) {
  tsm::Metric m;
  m.query_names = {"x", "y", "z"};
  m.duration = 2.0;
  tsm::MetricPiece a;
  a.t_begin = 0;
  a.t_end = 1;
  tsm::normalize_piece(Eigen::Matrix3d::Identity(), 1.0, a);
  tsm::MetricPiece b = a;
  b.t_begin = 1;
  b.t_end = 2;
  b.M = Eigen::Vector3d(0.6, 0.3, 0.1).asDiagonal();
  m.pieces = {a, b};
  for (tsm::MetricPiece& p : m.pieces) {
    p.kernel = kernel;
    p.ridge = kernel == tsm::Kernel::local_linear ? 0.01 : 0.0;
  }
  return m;
}

void step_loop(benchmark::State& state, const tsm::DmpSet& set, const tsm::Metric& metric,
               const tsm::BlendOptions& options = {}) {
  tsm::Blender blender(set, metric, Eigen::Vector3d(0.1, 0.2, 0.3), options);
  Eigen::VectorXd y(blender.dofs());
  Eigen::Vector3d q(0.1, 0.2, 0.3);
  double t = 0;
  std::int64_t steps = 0;
  const std::size_t before = tsm::test::allocation_count();
  for (auto _ : state) {
    t += 1e-3;  // a 1 kHz controller
    if (t > 2.5) {
      t = 0;
      blender.reset(q);
    }
    blender.step(t, q, y);
    benchmark::DoNotOptimize(y.data());
    ++steps;
  }
  state.counters["allocs/step"] = static_cast<double>(tsm::test::allocation_count() - before) /
                                  static_cast<double>(std::max<std::int64_t>(steps, 1));
}
void BM_BlenderFirstStep(benchmark::State& state) {
  tsm::DmpSet set = random_set(400, 7);
  set.formulation.basis_count = 100;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0, 1);
  for (tsm::Dmp& dmp : set.dmps) {
    dmp.duration = 12.0;
    dmp.weights = Eigen::MatrixXd::NullaryExpr(7, 100, [&] { return 10 * n(rng); });
    dmp.grid.t = Eigen::VectorXd::LinSpaced(1201, 0, 12);
  }
  tsm::Metric metric = two_pieces();
  metric.duration = 12.0;
  metric.pieces[0].t_end = metric.pieces[1].t_begin = 6.0;
  metric.pieces[1].t_end = 12.0;
  tsm::BlendOptions options;
  options.grid_step = 1e-3;
  options.streamed_rollouts = state.range(0) == 1;
  Eigen::VectorXd y(7);
  const Eigen::Vector3d q(0.1, 0.2, 0.3);
  for (auto _ : state) {
    auto blender = std::make_unique<tsm::Blender>(set, metric, q, options);
    blender->step(0, q, y);
    benchmark::DoNotOptimize(y.data());
    state.PauseTiming();  // the streamed Blender's destructor stops its worker: not the start-up
    blender.reset();
    state.ResumeTiming();
  }
}
BENCHMARK(BM_BlenderFirstStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void blender_step(benchmark::State& state, tsm::Kernel kernel) {
  step_loop(state, random_set(static_cast<int>(state.range(0)), 7), two_pieces(kernel));
}
void BM_BlenderStep_7dof(benchmark::State& state) { blender_step(state, tsm::Kernel::gaussian); }
BENCHMARK(BM_BlenderStep_7dof)->Arg(15)->Arg(1000)->Unit(benchmark::kMicrosecond);
// The same with the predictive band (metric/band.hpp) after every step: at most 1.5x
// BM_BlenderStep_7dof at the same size, allocation-free.
void BM_BlenderStep_7dof_Band(benchmark::State& state) {
  tsm::Metric metric = two_pieces();
  for (tsm::MetricPiece& p : metric.pieces) p.band = tsm::PieceBand{1.2, 0.25};
  tsm::BlendOptions options;
  options.uncertainty = true;
  step_loop(state, random_set(static_cast<int>(state.range(0)), 7), metric, options);
}
BENCHMARK(BM_BlenderStep_7dof_Band)->Arg(15)->Arg(1000)->Unit(benchmark::kMicrosecond);
// The same with local-linear weights (ridge 0.01) in both pieces.
void BM_BlenderStep_7dof_LocalLinear(benchmark::State& state) { blender_step(state, tsm::Kernel::local_linear); }
BENCHMARK(BM_BlenderStep_7dof_LocalLinear)->Arg(15)->Arg(1000)->Unit(benchmark::kMicrosecond);

// Three positions and a tool orientation (rows j0, j1, j2, tool.rx, tool.ry, tool.rz):
// the random set's rotation-vector rows kept small, each demonstration's goal turned.
void BM_BlenderStep_Pose(benchmark::State& state) {
  tsm::DmpSet set = random_set(static_cast<int>(state.range(0)), 6);
  set.dof_names = {"j0", "j1", "j2", "tool.rx", "tool.ry", "tool.rz"};
  set.orientations = {{"tool", {"qw", "qx", "qy", "qz"}}};
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0, 0.3);
  for (tsm::Dmp& dmp : set.dmps) {
    dmp.start.tail(3) *= 0.3;
    dmp.goal.tail(3).setZero();
    dmp.weights.bottomRows(3) *= 0.1;
    dmp.orientation_goals = tsm::quaternion::exp_map(Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  step_loop(state, set, two_pieces(tsm::Kernel::gaussian));
}
BENCHMARK(BM_BlenderStep_Pose)->Arg(15)->Arg(1000)->Unit(benchmark::kMicrosecond);

void BM_BlendPaperTaskEndToEnd(benchmark::State& state) {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitOptions options;
  options.times = {1.0, 2.5, 4.0};
  const tsm::RecordedMetric metric = tsm::init_metric(set, options);
  for (auto _ : state) {
    const tsm::BlendResult r = tsm::blend(set, metric, Eigen::Vector2d(6, 2.5), 0.01);
    benchmark::DoNotOptimize(r.trajectory.y.data());
  }
}
BENCHMARK(BM_BlendPaperTaskEndToEnd)->Unit(benchmark::kMillisecond);

}  // namespace
