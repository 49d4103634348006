// SPDX-License-Identifier: BSD-3-Clause
// segment/dtw: against every monotone path, enumerated, and a warp known by construction.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "tsm/base/errors.hpp"
#include "tsm/segment/dtw.hpp"

namespace {
// The least total cost over every monotone path from (i, j) to (n - 1, m - 1), by
// enumeration (a second, plain route).
double least(std::size_t i, std::size_t j, std::size_t n, std::size_t m, const std::function<double(std::size_t, std::size_t)>& c) {
  const double here = c(i, j);
  if (i + 1 == n && j + 1 == m) return here;
  double best = std::numeric_limits<double>::infinity();
  if (i + 1 < n) best = std::min(best, least(i + 1, j, n, m, c));
  if (j + 1 < m) best = std::min(best, least(i, j + 1, n, m, c));
  if (i + 1 < n && j + 1 < m) best = std::min(best, least(i + 1, j + 1, n, m, c));
  return here + best;
}
}  // namespace

TEST_CASE("dynamic time warping: the least-cost monotone path", "[segment][dtw]") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t n : {1u, 2u, 4u, 6u})
    for (std::size_t m : {1u, 3u, 5u}) {
      std::vector<double> table(n * m);
      for (double& v : table) v = u(rng);
      auto cost = [&](std::size_t i, std::size_t j) { return table[i * m + j]; };
      const tsm::Warp w = tsm::dynamic_time_warp(n, m, cost);
      CHECK(w.cost == Approx(least(0, 0, n, m, cost)).epsilon(1e-12));
      // The path: from the first pair to the last, in unit monotone steps, its costs summing to the total.
      REQUIRE(!w.path.empty());
      CHECK(w.path.front() == std::pair<std::size_t, std::size_t>{0, 0});
      CHECK(w.path.back() == std::pair<std::size_t, std::size_t>{n - 1, m - 1});
      double total = 0;
      for (std::size_t k = 0; k < w.path.size(); ++k) {
        total += cost(w.path[k].first, w.path[k].second);
        if (k == 0) continue;
        const std::size_t di = w.path[k].first - w.path[k - 1].first, dj = w.path[k].second - w.path[k - 1].second;
        CHECK((di <= 1 && dj <= 1 && di + dj >= 1));
      }
      CHECK(total == Approx(w.cost).epsilon(1e-12));
    }
  // b is a with its third element held twice: the warp pairs both with it at no cost.
  const std::vector<double> a{0, 1, 2, 3}, b{0, 1, 2, 2, 3};
  const tsm::Warp w = tsm::dynamic_time_warp(4, 5, [&](std::size_t i, std::size_t j) { return std::fabs(a[i] - b[j]); });
  CHECK(w.cost == 0);
  CHECK(w.path == std::vector<std::pair<std::size_t, std::size_t>>{{0, 0}, {1, 1}, {2, 2}, {2, 3}, {3, 4}});
  CHECK_THROWS_AS(tsm::dynamic_time_warp(0, 3, [](std::size_t, std::size_t) { return 0.0; }), tsm::UsageError);
}
