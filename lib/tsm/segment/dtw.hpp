// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Dynamic time warping: the least-cost alignment of two sequences.
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

namespace tsm {

struct Warp {
  double cost = 0;                                       // the path's total pair cost
  std::vector<std::pair<std::size_t, std::size_t>> path;  // (i, j) from (0, 0) to (n - 1, m - 1)
};

// Of all monotone paths from (0, 0) to (n - 1, m - 1) in steps (1, 1), (1, 0) and (0, 1),
// the one of least total `cost(i, j)` (D(i, j) = cost(i, j) + min(D(i-1, j-1), D(i-1, j),
// D(i, j-1)), traced back preferring the diagonal, then a step in i). O(n m) time and
// memory. UsageError for an empty sequence.
Warp dynamic_time_warp(std::size_t n, std::size_t m, const std::function<double(std::size_t, std::size_t)>& cost);

}  // namespace tsm
