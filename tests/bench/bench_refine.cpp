// Metric refinement on the paper-synthetic set (15 demonstrations, 501 samples):
// one leave-one-out cost evaluation (target at most 50 us), PoWER with 50 updates of
// 16 rollouts (at most 0.2 s), and L-BFGS to convergence (at most 20 ms), all on
// one piece and on the three pieces at t = 1, 2.5, 4, on one thread.
#include <benchmark/benchmark.h>

#include "support/paper_fixture.hpp"
#include "tsm/learn/costs.hpp"
#include "tsm/learn/refine.hpp"
#include "tsm/metric/mds.hpp"

namespace {

void BM_LooCostEvaluation(benchmark::State& state) {
  const tsm::Metric& m = tsm::test::paper_metric(static_cast<int>(state.range(0)));
  const tsm::LooCost cost(tsm::test::paper_dmps(), m);
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(m));
}
BENCHMARK(BM_LooCostEvaluation)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

void BM_LooCostWithGradient(benchmark::State& state) {
  const tsm::Metric& m = tsm::test::paper_metric(static_cast<int>(state.range(0)));
  const tsm::LooCost cost(tsm::test::paper_dmps(), m);
  std::vector<Eigen::MatrixXd> a, g;
  for (const auto& p : m.pieces) a.push_back(p.alpha * p.M);
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(a, &g));
}
BENCHMARK(BM_LooCostWithGradient)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

void refine(benchmark::State& state, tsm::RefineAlgorithm algorithm) {
  const tsm::Metric& m = tsm::test::paper_metric(static_cast<int>(state.range(0)));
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

}  // namespace
