// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What the task readers share: checked fields of a task file.
#include <string>
#include <vector>

#include "tsm/formats/document.hpp"

namespace tsm {

// A grid of query values: non-empty and distinct (and positive with `positive_only`).
std::vector<double> grid_values(const Node& node, bool positive_only = false);
double positive_number(const Node& node);

}  // namespace tsm
