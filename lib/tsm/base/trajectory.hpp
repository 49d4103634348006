// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A trajectory: sample times and one column per degree of freedom. The CSV form is
// formats/trajectory_csv.hpp's; this type knows no file.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tsm {

struct Trajectory {
  std::vector<std::string> dof_names;
  Eigen::VectorXd t;   // samples
  Eigen::MatrixXd y;   // samples x degrees of freedom
  std::vector<int> lines;  // each sample's line in the file it was read from (empty: not read from a file)

  Eigen::Index samples() const { return t.size(); }
  Eigen::Index dofs() const { return y.cols(); }
};

}  // namespace tsm
