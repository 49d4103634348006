// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What the task readers share: checked fields of a task file.
#include <string>
#include <vector>

#include "tsm/formats/document.hpp"
#include "tsm/sim/task.hpp"

namespace tsm {

// A grid of query values: non-empty and distinct (and positive with `positive_only`).
std::vector<double> grid_values(const Node& node, bool positive_only = false);
double positive_number(const Node& node);
// A task's `duration` and `sampling_step` (seconds, each kept as it is when absent):
// positive, the duration above `shortest` (`why` says why), at most 1e7 steps.
void read_timing(const Node& root, SimulatedTask& task, double shortest = 0, const std::string& why = "");
// A task's optional `grid`: a mapping whose keys are the task's query names, each a
// grid_values list, read into task.grid.
void read_grid(const Node& root, SimulatedTask& task, bool positive_only = false);

}  // namespace tsm
