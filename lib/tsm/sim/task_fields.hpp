// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What the task readers share: checked fields of a task file.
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


}  // namespace tsm
