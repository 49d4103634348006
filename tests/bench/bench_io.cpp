// SPDX-License-Identifier: BSD-3-Clause
// Reading a large trajectory CSV: time, and the peak memory of the read relative to the
// numbers' own size (8 bytes x rows x columns; target: at most 3), measured in a forked
// child (peak_memory.hpp).
#include <benchmark/benchmark.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "bench/peak_memory.hpp"
#include "tsm/formats/trajectory_csv.hpp"

namespace {

// A CSV of `rows` samples of t, x, y, written once per size.
std::string csv_of(long rows) {
  const std::string path = "/tmp/tsm-bench-" + std::to_string(::getuid()) + "-" + std::to_string(rows) + ".csv";
  if (std::FILE* f = std::fopen(path.c_str(), "r")) {
    std::fclose(f);
    return path;
  }
  const std::string partial = path + ".part";
  std::FILE* f = std::fopen(partial.c_str(), "w");
  std::fputs("t,x,y\n", f);
  for (long k = 0; k < rows; ++k) std::fprintf(f, "%.3f,%.6g,%.6g\n", k * 0.001, 0.5 + 1e-7 * k, 1.25 - 3e-8 * k);
  std::fclose(f);
  std::rename(partial.c_str(), path.c_str());
  return path;
}

// Peak resident memory of one read, in KiB; -1 on failure.
long peak_kib_of_read(const std::string& path) {
  return tsm::bench::peak_kib_of([&] {
    const tsm::Trajectory t = tsm::read_trajectory_csv(path);
    benchmark::DoNotOptimize(t.y.data());
  });
}

void BM_ReadTrajectoryCsv(benchmark::State& state) {
  const long rows = state.range(0);
  const std::string path = csv_of(rows);
  for (auto _ : state) {
    const tsm::Trajectory t = tsm::read_trajectory_csv(path);
    benchmark::DoNotOptimize(t.y.data());
  }
  const double numbers = 8.0 * static_cast<double>(rows) * 3;
  const long peak = peak_kib_of_read(path);
  state.counters["peak_over_numbers"] = peak < 0 ? -1 : 1024.0 * static_cast<double>(peak) / numbers;
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsIterationInvariantRate);
}
// 10^7 rows (about 250 MB of text) is the case; scripts/bench runs it, the
// smoke run only the small one.
BENCHMARK(BM_ReadTrajectoryCsv)->Arg(100000)->Arg(10000000)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
