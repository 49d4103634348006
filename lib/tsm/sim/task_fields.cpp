// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/task_fields.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace tsm {

std::vector<double> grid_values(const Node& node, bool positive_only) {
  std::vector<double> values = node.numbers();
  if (values.empty()) node.fail("expected at least one value");
  if (std::set<double>(values.begin(), values.end()).size() != values.size()) node.fail("expected distinct values");
  if (positive_only)
    for (double v : values)
      if (!(v > 0)) node.fail("expected positive values");
  return values;
}

double positive_number(const Node& node) {
  const double v = node.number();
  if (!(v > 0)) node.fail("expected a positive number");
  return v;
}

std::pair<double, double> span(const std::vector<double>& values) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return {*lo, *hi};
}

Eigen::VectorXd sample_times(double duration, double step) {
  const auto steps = static_cast<Eigen::Index>(std::floor(duration / step + 1e-9));
  const bool exact = std::fabs(duration / step - static_cast<double>(steps)) < 1e-9;
  Eigen::VectorXd t(steps + (exact ? 1 : 2));
  for (Eigen::Index k = 0; k <= steps; ++k) t(k) = static_cast<double>(k) * step;
  t(t.size() - 1) = duration;
  return t;
}

}  // namespace tsm
