// SPDX-License-Identifier: BSD-3-Clause
// The segmented pipeline a user runs on a task with sub-tasks, step by step and whole:
// metric-init --pieces 12, metric-refine (with its nested check), segment, on the
// three-sub-task task of scripts/generalize.py (30 demonstrations at random queries in
// [0, 1]^3, 6 s at 100 Hz, white noise 0.01; generated here with the C++ library's
// generators, so the same task, not the same draws), on every core as the tools run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>

#include "tsm/dmp/fit.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/segment/segment.hpp"

namespace {

// generalize.py's three_phase: lift (0-2 s), wave (2-4 s), place (4-6 s), each
// depending on one query variable.
double three_phase(double t, double a, double b, double c) {
  auto bump = [&](double m) { return std::exp(-(t - m) * (t - m) / (2 * 0.35 * 0.35)); };
  const double pi = 3.14159265358979323846;
  const double window = t >= 2 && t <= 4 ? std::pow(std::sin(pi * (t - 2) / 2), 2) : 0.0;
  return (0.5 + a) * bump(1) + (0.3 + b) * std::sin(pi * (1 + b) * (t - 2)) * window - (0.2 + c * c) * bump(5);
}

struct Pipeline {
  tsm::DmpSet set;
  tsm::RecordedMetric init, refined;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
};

tsm::MetricInitOptions init_options(const Pipeline& p) {
  tsm::MetricInitOptions o;
  o.pieces = 12;
  o.threads = p.threads;
  return o;
}

tsm::RefineOptions refine_options(const Pipeline& p) {
  tsm::RefineOptions o;
  o.search.iterations = tsm::default_iterations(o.algorithm);
  o.search.threads = p.threads;
  return o;
}

const Pipeline& pipeline() {
  static const Pipeline p = [] {
    Pipeline out;
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> unit(0, 1);
    std::normal_distribution<double> noise(0, 0.01);
    tsm::Dataset d;
    d.query_names = {"a", "b", "c"};
    d.dof_names = {"y"};
    for (int i = 0; i < 30; ++i) {
      tsm::Demonstration demo;
      demo.id = "d" + std::to_string(i);
      demo.query = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      demo.trajectory.dof_names = d.dof_names;
      demo.trajectory.t = Eigen::VectorXd::LinSpaced(601, 0, 6);
      demo.trajectory.y.resize(601, 1);
      for (Eigen::Index k = 0; k < 601; ++k)
        demo.trajectory.y(k, 0) =
            three_phase(demo.trajectory.t(k), demo.query(0), demo.query(1), demo.query(2)) + noise(rng);
      d.demos.push_back(demo);
    }
    out.set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, d);
    out.init = tsm::init_metric(out.set, init_options(out));
    const tsm::LooCost cost(out.set, out.init);
    out.refined = tsm::refine_checked(out.set, out.init, cost, refine_options(out), true).metric;
    return out;
  }();
  return p;
}

void BM_PipelineMetricInit(benchmark::State& state) {
  const Pipeline& p = pipeline();
  for (auto _ : state) benchmark::DoNotOptimize(tsm::init_metric(p.set, init_options(p)));
  state.counters["threads"] = p.threads;
}
BENCHMARK(BM_PipelineMetricInit)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_PipelineRefine(benchmark::State& state) {
  const Pipeline& p = pipeline();
  const tsm::LooCost cost(p.set, p.init);
  const bool nested = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(tsm::refine_checked(p.set, p.init, cost, refine_options(p), nested));
  state.counters["threads"] = p.threads;
}
// 0: the refinement alone (--no-nested); 1: with the nested check.
BENCHMARK(BM_PipelineRefine)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_PipelineSegment(benchmark::State& state) {
  const Pipeline& p = pipeline();
  tsm::SegmentOptions o;
  tsm::relearn_as_made(p.refined, o.init);
  o.init.threads = p.threads;
  o.refine = refine_options(p);
  for (auto _ : state) benchmark::DoNotOptimize(tsm::segment(p.set, p.refined, o));
  state.counters["threads"] = p.threads;
}
BENCHMARK(BM_PipelineSegment)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_PipelineWhole(benchmark::State& state) {
  const Pipeline& p = pipeline();
  std::size_t segments = 0;
  for (auto _ : state) {
    const tsm::RecordedMetric init = tsm::init_metric(p.set, init_options(p));
    const tsm::LooCost cost(p.set, init);
    const tsm::RecordedMetric refined = tsm::refine_checked(p.set, init, cost, refine_options(p), true).metric;
    tsm::SegmentOptions o;
    tsm::relearn_as_made(refined, o.init);
    o.init.threads = p.threads;
    o.refine = refine_options(p);
    segments = tsm::segment(p.set, refined, o).metric.pieces.size();
  }
  state.counters["segments"] = static_cast<double>(segments);
  state.counters["threads"] = p.threads;
}
BENCHMARK(BM_PipelineWhole)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
