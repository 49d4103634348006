// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What the task readers and reports share: checked fields of a task file and the
// report's header.
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tsm/io/document.hpp"

namespace tsm {

// A grid of query values: non-empty and distinct (and positive with `positive_only`).
std::vector<double> grid_values(const Node& node, bool positive_only = false);
double positive_number(const Node& node);
std::pair<double, double> span(const std::vector<double>& values);

// The sample times of a task: 0, step, 2 step, ... and always `duration` last (a
// shorter final step when duration is not a whole number of steps).
Eigen::VectorXd sample_times(double duration, double step);

// The report's format, version, task and query; the task adds cost, success, measures.
Json report_header(const std::string& task, const Eigen::VectorXd& query);

}  // namespace tsm
