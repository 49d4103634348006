// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Trajectory CSV: a header line whose first column is `t` (seconds, strictly
// increasing) and one named column per degree of freedom. Accepts CRLF line ends,
// quoted header fields, `#` comment lines, blank lines and a missing final newline;
// rejects ragged rows, non-numbers, NaN and infinities with the file and line.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/trajectory.hpp"

namespace tsm {

Trajectory read_trajectory_csv(const std::string& path);  // "-" reads stdin
Trajectory parse_trajectory_csv(const std::string& text, const std::string& file);
std::string format_trajectory_csv(const Trajectory& trajectory);

// A table of named numeric columns (schedules, weights over time): the same syntax
// without the trajectory's rules on `t`.
struct CsvTable {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;  // the line of each row, for messages
};
CsvTable parse_csv_table(const std::string& text, const std::string& file);
std::string format_csv_table(const std::vector<std::string>& names, const Eigen::MatrixXd& rows);

}  // namespace tsm
