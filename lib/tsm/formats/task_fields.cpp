// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/task_fields.hpp"

#include <set>

#include "tsm/base/text.hpp"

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

void read_timing(const Node& root, SimulatedTask& task, double shortest, const std::string& why) {
  double& duration = task.duration;
  double& sampling_step = task.sampling_step;
  if (root.has("duration")) {
    duration = positive_number(root.at("duration"));
    if (duration <= shortest) root.at("duration").fail("expected more than " + format_number(shortest) + " s" + why);
  }
  if (root.has("sampling_step")) sampling_step = positive_number(root.at("sampling_step"));
  if (duration / sampling_step > 1e7)
    root.at(root.has("sampling_step") ? "sampling_step" : "duration").fail("expected at most 1e7 steps");
}

void read_grid(const Node& root, SimulatedTask& task, bool positive_only) {
  if (!root.has("grid")) return;
  const Node grid = root.at("grid");
  const std::vector<std::string>& names = task.query_names();
  require_known_fields(grid, names, "task " + task.type() + "'s grid");
  task.grid.clear();
  for (const std::string& name : names) task.grid.push_back(grid_values(grid.at(name), positive_only));
}

}  // namespace tsm
