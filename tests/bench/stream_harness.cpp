// SPDX-License-Identifier: BSD-3-Clause
// The stream loop in process, without pipes (scripts/stream-load's third figure):
//
//   tsm_stream_harness DMPS METRIC [SECONDS] [RATE] [QUERY_PERIOD]
//
// A Blender on the DMP set and metric steps at RATE Hz (default 1000) for SECONDS
// (default 60), woken at each absolute deadline k / RATE (clock_nanosleep, timer
// slack 1 ns), the query
// moving to a new random point of [0, 1]^q every QUERY_PERIOD s (default 0.1); each
// setpoint is formatted as blend --stream writes it, into a reused buffer. Prints one
// JSON object: the latency of each setpoint from its deadline to its formatted line,
// and its compute time alone (from the wake-up), in microseconds (p50, p99, p99.9,
// max), the deadlines missed (over 1 / RATE), and the resident memory at the start
// and the end (kB).
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "tsm/base/text.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/formats/metric_io.hpp"

namespace {
long rss_kb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: tsm_stream_harness DMPS METRIC [SECONDS] [RATE] [QUERY_PERIOD]\n");
    return 2;
  }
  const double seconds = argc > 3 ? std::stod(argv[3]) : 60, rate = argc > 4 ? std::stod(argv[4]) : 1000;
  const double period = argc > 5 ? std::stod(argv[5]) : 0.1;
  // Wake-ups at the deadline, not up to the default 50 us timer slack after it (what
  // SCHED_FIFO gives a real-time thread; docs/tutorial.md, "Hard real time").
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  const tsm::DmpSet set = tsm::load_dmp_set(argv[1]);
  const tsm::Metric metric = tsm::load_metric(argv[2]);
  const auto q = static_cast<Eigen::Index>(set.query_names.size());
  tsm::BlendOptions options;
  options.grid_step = 1.0 / rate;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::VectorXd query = Eigen::VectorXd::Constant(q, 0.5), y(static_cast<Eigen::Index>(set.dof_names.size()));
  tsm::Blender blender(set, metric, query, options);
  const long rss_start = rss_kb();
  const auto count = static_cast<long>(seconds * rate);
  const auto every = std::max(1L, static_cast<long>(period * rate));
  std::vector<double> latency(static_cast<std::size_t>(count)), compute(static_cast<std::size_t>(count));
  std::string line;
  line.reserve(512);
  long missed = 0;
  timespec start{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  const double start_us = static_cast<double>(start.tv_sec) * 1e6 + static_cast<double>(start.tv_nsec) * 1e-3;
  std::size_t bytes = 0;
  for (long k = 0; k < count; ++k) {
    const double deadline_us = start_us + static_cast<double>(k) * 1e6 / rate;
    timespec wake{};
    wake.tv_sec = static_cast<time_t>(deadline_us / 1e6);
    wake.tv_nsec = static_cast<long>((deadline_us - static_cast<double>(wake.tv_sec) * 1e6) * 1e3);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr);
    const double woke_us = now_us();
    if (k % every == 0)
      for (Eigen::Index j = 0; j < q; ++j) query(j) = u(rng);
    const double t = static_cast<double>(k) / rate;
    blender.step(t, query, y);
    line.clear();
    tsm::append_number(line, t);
    for (Eigen::Index d = 0; d < y.size(); ++d) {
      line += ' ';
      tsm::append_number(line, y(d));
    }
    line += '\n';
    bytes += line.size();
    const double done_us = now_us(), l = done_us - deadline_us;
    latency[static_cast<std::size_t>(k)] = l;
    compute[static_cast<std::size_t>(k)] = done_us - woke_us;
    if (l > 1e6 / rate) ++missed;
  }
  auto summary = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    auto pick = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))]; };
    char text[200];
    std::snprintf(text, sizeof text, "{\"p50\": %.2f, \"p99\": %.2f, \"p99.9\": %.2f, \"max\": %.2f}", pick(0.5),
                  pick(0.99), pick(0.999), v.back());
    return std::string(text);
  };
  std::printf("{\"demos\": %zu, \"setpoints\": %ld, \"bytes\": %zu, \"latency_us\": %s, \"compute_us\": %s, "
              "\"missed\": %ld, \"rss_kb\": {\"start\": %ld, \"end\": %ld}}\n",
              set.dmps.size(), count, bytes, summary(latency).c_str(), summary(compute).c_str(), missed, rss_start,
              rss_kb());
  return 0;
}
