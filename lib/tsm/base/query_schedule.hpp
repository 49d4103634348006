// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A query schedule: step changes of the query during execution (the target cup is
// moved while pouring). From times[k] on, the query is queries[k]; times strictly
// increasing. Its CSV form is formats/query_csv.hpp's; this type knows no file.
#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace tsm {

struct QuerySchedule {
  std::vector<double> times;
  std::vector<Eigen::VectorXd> queries;

  // The query in force at time t: the last row at or before t, else `initial`.
  const Eigen::VectorXd& at(double t, const Eigen::VectorXd& initial) const {
    const Eigen::VectorXd* current = &initial;
    for (std::size_t k = 0; k < times.size() && times[k] <= t; ++k) current = &queries[k];
    return *current;
  }
};

}  // namespace tsm
