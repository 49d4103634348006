// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/segment/dtw.hpp"

#include <algorithm>
#include <limits>

#include "tsm/base/errors.hpp"

namespace tsm {

Warp dynamic_time_warp(std::size_t n, std::size_t m, const std::function<double(std::size_t, std::size_t)>& cost) {
  if (n == 0 || m == 0) throw UsageError("dynamic time warping needs two non-empty sequences");
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> d((n + 1) * (m + 1), inf);
  auto at = [&](std::size_t i, std::size_t j) -> double& { return d[i * (m + 1) + j]; };
  at(0, 0) = 0;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) at(i, j) = cost(i - 1, j - 1) + std::min({at(i - 1, j), at(i, j - 1), at(i - 1, j - 1)});
  Warp out;
  out.cost = at(n, m);
  std::size_t i = n, j = m;
  while (i > 0 && j > 0) {
    out.path.emplace_back(i - 1, j - 1);
    const double diag = at(i - 1, j - 1), up = at(i - 1, j), left = at(i, j - 1);
    if (diag <= up && diag <= left) {
      --i;
      --j;
    } else if (up <= left) {
      --i;
    } else {
      --j;
    }
  }
  std::reverse(out.path.begin(), out.path.end());
  return out;
}

}  // namespace tsm
