// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Small summary statistics and one-dimensional search used across the library.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

namespace tsm {

// The median (mean of the two middle values for an even count).
inline double median(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("median of no values");
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(values.begin(), mid));
}

// The mean (0 for no values).
inline double mean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

// The standard error of the mean: the sample standard deviation (n - 1) over sqrt(n);
// 0 for fewer than two values.
inline double standard_error(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  const double m = mean(values);
  double var = 0;
  for (double v : values) var += (v - m) * (v - m);
  return std::sqrt(var / static_cast<double>(values.size() - 1) / static_cast<double>(values.size()));
}

// Golden-section search for the minimum of a unimodal f on [a, b], until the bracket
// is narrower than `tolerance` or after `iterations` steps. Returns (x, f(x)).
template <class F>
std::pair<double, double> golden_section(F&& f, double a, double b, double tolerance, int iterations = 200) {
  constexpr double ratio = 0.6180339887498949;
  double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < iterations && b - a > tolerance; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - ratio * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + ratio * (b - a);
      f2 = f(x2);
    }
  }
  return f1 < f2 ? std::make_pair(x1, f1) : std::make_pair(x2, f2);
}

}  // namespace tsm
