// SPDX-License-Identifier: BSD-3-Clause
#pragma once
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

namespace tsm {

// What executing a trajectory in a situation scored (SimulatedTask::run): a scalar
// cost (lower is better), success, and the task's own measures, in the order the
// report lists them. Its JSON form (`format: tsm-report`) is formats/report_io.hpp's.
struct TaskReport {
  // A measure's value: a count, a flag, a number, or none (monostate: nothing to
  // measure, such as an error over samples the trajectory does not have).
  using Value = std::variant<std::monostate, bool, int, double>;
  std::string task;
  Eigen::VectorXd query;
  double cost = 0;
  bool success = false;
  std::vector<std::pair<std::string, Value>> measures;

  TaskReport(std::string task_name, Eigen::VectorXd situation)
      : task(std::move(task_name)), query(std::move(situation)) {}
  void add(const std::string& name, Value value) { measures.emplace_back(name, value); }
  // The measure `name` (UsageError when the report has none of that name).
  const Value& measure(const std::string& name) const;
  // A numeric measure as a double (a flag as 0 or 1; UsageError for none or no such measure).
  double number(const std::string& name) const;
};

}  // namespace tsm
