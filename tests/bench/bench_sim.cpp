// SPDX-License-Identifier: BSD-3-Clause
// The simulated KUKA LWR 4+: one IK solve (target at most 20 us) and the execution
// of a reach trajectory (3 s at 100 Hz: IK per sample, velocity checks).
#include <benchmark/benchmark.h>

#include "tsm/sim/lwr.hpp"
#include "tsm/sim/obstacle_reach.hpp"
#include "tsm/sim/reach.hpp"

namespace {

void BM_IkSolvePosition(benchmark::State& state) {
  // A solve from the previous sample's solution, as during execution: 1 cm away.
  const tsm::lwr::Joints seed = tsm::lwr::home();
  const Eigen::Vector3d target = tsm::lwr::forward(seed).position + Eigen::Vector3d(0.01, -0.005, 0.008);
  int iterations = 0;
  for (auto _ : state) {
    const tsm::lwr::IkResult r = tsm::lwr::inverse(target, seed);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.q.data());
  }
  state.counters["lm_iterations"] = iterations;
}
BENCHMARK(BM_IkSolvePosition)->Unit(benchmark::kMicrosecond);

void BM_IkSolveFromHomeFar(benchmark::State& state) {
  const tsm::lwr::Joints seed = tsm::lwr::home();
  const Eigen::Vector3d target(0.45, 0.2, 0.1);
  for (auto _ : state) benchmark::DoNotOptimize(tsm::lwr::inverse(target, seed).q.data());
}
BENCHMARK(BM_IkSolveFromHomeFar)->Unit(benchmark::kMicrosecond);

void BM_ReachRun3s100Hz(benchmark::State& state) {
  tsm::ReachTask task;
  const Eigen::Vector3d target(0.5, 0.1, 0.15);
  const tsm::Trajectory trajectory = task.truth(target);
  for (auto _ : state) benchmark::DoNotOptimize(task.run(trajectory, target, "bench"));
}
BENCHMARK(BM_ReachRun3s100Hz)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {
void BM_ObstacleReachRun5s100Hz(benchmark::State& state) {
  // The target: at most 5 ms (IK per sample, capsule-box clearance per link).
  tsm::ObstacleReachTask task;
  const Eigen::Vector2d query(0.17, 0.11);
  const tsm::Trajectory trajectory = task.truth(query);
  for (auto _ : state) benchmark::DoNotOptimize(task.run(trajectory, query, "bench"));
}
BENCHMARK(BM_ObstacleReachRun5s100Hz)->Unit(benchmark::kMillisecond);
}  // namespace
