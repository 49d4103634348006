// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/task_fields.hpp"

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

}  // namespace tsm
