// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A query schedule: step changes of the query during execution (the target cup is
// moved while pouring). From times[k] on, the query is queries[k]; times strictly
// increasing. The CSV has the columns `t` and the query names (in any order).
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tsm {

struct QuerySchedule {
  std::vector<double> times;
  std::vector<Eigen::VectorXd> queries;

  // The query in force at time t: the last row at or before t, else `initial`.
  const Eigen::VectorXd& at(double t, const Eigen::VectorXd& initial) const;
};

QuerySchedule read_query_schedule(const std::string& path, const std::vector<std::string>& query_names);

// A list of situations (metric-refine's queries): a CSV whose columns are exactly the
// query names, in any order, one query per row (no `t`: these are situations, not a
// schedule).
std::vector<Eigen::VectorXd> read_queries(const std::string& path, const std::vector<std::string>& query_names);

}  // namespace tsm
