// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The command cost: an external program scores each blend (a real robot, another
// simulator). An adapter of refine/costs.hpp's MetricCost, above the core because it
// writes files and runs a process.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/refine/costs.hpp"

namespace tsm {

// For each query: the blend goes to a temporary CSV, `/bin/sh -c 'COMMAND "$@"'` runs
// with that path and the query (comma-separated) as arguments, and the last number it
// prints on stdout is the cost; the mean over queries is returned. A command that
// exits non-zero, outlives `timeout` seconds or prints no number is a RunError that
// names the command and says which.
class CommandCost : public MetricCost {
 public:
  CommandCost(const DmpSet& set, std::string command, std::vector<Eigen::VectorXd> queries, double timeout);
  std::string name() const override { return "command"; }
  double evaluate(const Metric& metric) const override;

 private:
  BlendContext context_;
  std::string command_;
  double timeout_;
};

// Runs `/bin/sh -c 'COMMAND "$@"' sh ARGS...` and returns the last number on its
// stdout (the machinery of CommandCost, exposed for tests).
double run_cost_command(const std::string& command, const std::vector<std::string>& args, double timeout);

// The CostSpec::external that makes a CommandCost for the set it is given.
std::function<std::unique_ptr<MetricCost>(const DmpSet&, const Metric&)> command_cost_factory(
    std::string command, std::vector<Eigen::VectorXd> queries, double timeout);

}  // namespace tsm
