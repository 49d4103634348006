// SPDX-License-Identifier: BSD-3-Clause
// Metric refinement on the paper-synthetic set (15 demonstrations, 501 samples):
// one leave-one-out cost evaluation (target at most 50 us), PoWER with 50 updates of
// 16 rollouts (at most 0.2 s), and L-BFGS to convergence (at most 20 ms), all on
// one piece and on the three pieces at t = 1, 2.5, 4, on one thread.
//
// metric-init (multidimensional scaling and the leave-one-out bandwidth) on the paper
// task over a square grid of about N demonstrations (N = 1,000 and 10,000; target for
// 10,000: under 30 s), with its peak memory in MiB (peak_memory.hpp).
//
// Growth with the number of demonstrations (scripts/bench fits the exponent), on the
// paper task over grids of about 15, 100, 1,000 and 5,000 demonstrations (one piece,
// the scaling's matrix, the leave-one-out bandwidth): one leave-one-out evaluation
// with gradient, L-BFGS refinement to convergence, loading the DMP set file, and the
// offline blend at one query (rollouts included, the set in memory), and the
// predictive band's calibration.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>

#include "bench/peak_memory.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/sim/paper_synthetic.hpp"

#include "support/paper_fixture.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/metric/band.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/metric/metric_init.hpp"

namespace {

void BM_LooCostEvaluation(benchmark::State& state) {
  const tsm::RecordedMetric& m = tsm::test::paper_metric(static_cast<int>(state.range(0)));
  const tsm::LooCost cost(tsm::test::paper_dmps(), m);
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(m));
}
BENCHMARK(BM_LooCostEvaluation)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

void BM_LooCostWithGradient(benchmark::State& state) {
  const tsm::RecordedMetric& m = tsm::test::paper_metric(static_cast<int>(state.range(0)));
  const tsm::LooCost cost(tsm::test::paper_dmps(), m);
  std::vector<Eigen::MatrixXd> a, g;
  for (const auto& p : m.pieces) a.push_back(p.alpha * p.M);
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(a, &g));
}
BENCHMARK(BM_LooCostWithGradient)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

void refine(benchmark::State& state, tsm::RefineAlgorithm algorithm) {
  const tsm::RecordedMetric& m = tsm::test::paper_metric(static_cast<int>(state.range(0)));
  const tsm::LooCost cost(tsm::test::paper_dmps(), m);
  tsm::RefineOptions o;
  o.algorithm = algorithm;
  o.search.iterations = algorithm == tsm::RefineAlgorithm::lbfgs ? 500 : 50;
  o.search.rollouts = 16;
  o.search.threads = 1;
  double final_cost = 0, evaluations = 0;
  for (auto _ : state) {
    const tsm::RefineResult r = tsm::refine_metric(m, cost, o);
    final_cost = r.final_cost;
    evaluations = static_cast<double>(r.search.evaluations);
  }
  state.counters["final_cost"] = final_cost;
  state.counters["evaluations"] = evaluations;
}

void BM_RefinePower50x16(benchmark::State& state) { refine(state, tsm::RefineAlgorithm::power); }
BENCHMARK(BM_RefinePower50x16)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);
void BM_RefineLbfgsToConvergence(benchmark::State& state) { refine(state, tsm::RefineAlgorithm::lbfgs); }
BENCHMARK(BM_RefineLbfgsToConvergence)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

// The paper task's demonstrations on a side x side grid of (h, v), fitted.
tsm::DmpSet paper_grid_dmps(int side) {
  tsm::PaperSyntheticTask task;
  task.grid = {{}, {}};
  for (int k = 0; k < side; ++k) {
    task.grid[0].push_back(3 + 8.0 * k / (side - 1));
    task.grid[1].push_back(1 + 2.0 * k / (side - 1));
  }
  tsm::Dataset dataset;
  dataset.query_names = task.query_names();
  dataset.dof_names = task.dof_names();
  for (const tsm::GeneratedDemo& g : task.demonstrations(1)) {
    tsm::Demonstration d;
    d.id = g.entry.id;
    d.query = g.entry.query;
    d.trajectory = g.trajectory;
    dataset.demos.push_back(d);
  }
  return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, dataset);
}

void BM_MetricInitPaperGrid(benchmark::State& state) {
  const auto side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(state.range(0)))));
  const tsm::DmpSet set = paper_grid_dmps(side);
  double alpha = 0;
  for (auto _ : state) alpha = tsm::init_metric(set, {}).pieces[0].alpha;
  state.counters["demos"] = static_cast<double>(set.dmps.size());
  state.counters["alpha"] = alpha;
  state.counters["peak_MiB"] =
      static_cast<double>(tsm::bench::peak_kib_of([&] { benchmark::DoNotOptimize(tsm::init_metric(set, {})); })) / 1024;
}
BENCHMARK(BM_MetricInitPaperGrid)->Arg(1000)->Arg(10000)->Iterations(1)->Unit(benchmark::kSecond);

// The grid case for about n demonstrations, made once: the set, and its one-piece
// metric with the bandwidth tuned by leave-one-out.
struct GridCase {
  tsm::DmpSet set;
  tsm::RecordedMetric metric;
};
const GridCase& grid_case(long n) {
  static std::map<long, std::unique_ptr<GridCase>> cache;
  std::unique_ptr<GridCase>& c = cache[n];
  if (!c) {
    c = std::make_unique<GridCase>();
    const auto side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(n))));
    c->set = paper_grid_dmps(side);
    tsm::MetricInitOptions o;
    o.shape = tsm::MetricShape::mds;
    o.kernel = tsm::Kernel::gaussian;
    o.bandwidth = tsm::BandwidthRule::fixed;
    c->metric = tsm::init_metric(c->set, o);
    const tsm::LeaveOneOut loo(c->set, tsm::loo_rollouts(c->set, tsm::loo_nodes(c->metric.duration), {}),
                               c->metric.duration);
    tsm::tune_bandwidth(loo, c->metric.pieces[0]);
  }
  return *c;
}

void BM_LooGradientScale(benchmark::State& state) {
  const GridCase& c = grid_case(state.range(0));
  const tsm::LooCost cost(c.set, c.metric);
  const std::vector<Eigen::MatrixXd> a{c.metric.pieces[0].alpha * c.metric.pieces[0].M};
  std::vector<Eigen::MatrixXd> g;
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(a, &g));
  state.counters["demos"] = static_cast<double>(c.set.dmps.size());
}
BENCHMARK(BM_LooGradientScale)->Arg(15)->Arg(100)->Arg(1000)->Arg(5000)->Unit(benchmark::kMillisecond);

void BM_RefineScale(benchmark::State& state) {
  // From a start away from the optimum: a thousandth of the tuned bandwidth, the
  // matrix tilted. (From the tuned one, or a quarter of it, the search stops at once
  // above 1,000 demonstrations: on the dense grid each held-out demonstration's weight
  // is all on its nearest neighbour, and the gradient is exactly 0.)
  const GridCase& c = grid_case(state.range(0));
  tsm::RecordedMetric start = c.metric;
  Eigen::Matrix2d tilt;
  tilt << 0.7, 0.2, 0.2, 0.3;
  tsm::normalize_piece(1e-3 * c.metric.pieces[0].alpha * tilt, 1.0, start.pieces[0]);
  const tsm::LooCost cost(c.set, start);
  tsm::RefineOptions o;
  o.search.iterations = 500;
  double evaluations = 0;
  for (auto _ : state) evaluations = static_cast<double>(tsm::refine_metric(start, cost, o).search.evaluations);
  state.counters["demos"] = static_cast<double>(c.set.dmps.size());
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_RefineScale)->Arg(15)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RefineScale)->Arg(5000)->Iterations(1)->Unit(benchmark::kMillisecond);

// The predictive band's calibration (metric/band.hpp), as metric-init, metric-refine
// and segment run it on the metric they write: the held-out residuals (of at most
// 1,000 demonstrations) and 16 candidates scored on at most 200 of them.
void BM_CalibrateBandsScale(benchmark::State& state) {
  const GridCase& c = grid_case(state.range(0));
  for (auto _ : state) {
    tsm::Metric metric = c.metric;
    benchmark::DoNotOptimize(tsm::calibrate_bands(c.set, metric).size());
  }
  state.counters["demos"] = static_cast<double>(c.set.dmps.size());
}
BENCHMARK(BM_CalibrateBandsScale)->Arg(15)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CalibrateBandsScale)->Arg(5000)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_LoadDmpSetScale(benchmark::State& state) {
  const GridCase& c = grid_case(state.range(0));
  const std::string path = "/tmp/tsm-bench-dmps-" + std::to_string(state.range(0)) + ".json";
  {
    std::ofstream out(path);
    out << tsm::to_json_text(tsm::dmp_set_to_json(c.set));
  }
  for (auto _ : state) benchmark::DoNotOptimize(tsm::load_dmp_set(path).dmps.size());
  std::remove(path.c_str());
  state.counters["demos"] = static_cast<double>(c.set.dmps.size());
}
BENCHMARK(BM_LoadDmpSetScale)->Arg(15)->Arg(100)->Arg(1000)->Arg(5000)->Unit(benchmark::kMillisecond);

void BM_BlendScale(benchmark::State& state) {
  const GridCase& c = grid_case(state.range(0));
  for (auto _ : state)
    benchmark::DoNotOptimize(tsm::blend(c.set, c.metric, Eigen::Vector2d(6, 2.5), 0.01).trajectory.y.sum());
  state.counters["demos"] = static_cast<double>(c.set.dmps.size());
}
BENCHMARK(BM_BlendScale)->Arg(15)->Arg(100)->Arg(1000)->Arg(5000)->Unit(benchmark::kMillisecond);

}  // namespace
