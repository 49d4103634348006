// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The query CSVs: a query schedule (base/query_schedule.hpp) has the columns `t` and
// the query names (in any order); a list of situations has the query names only.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/query_schedule.hpp"

namespace tsm {

QuerySchedule read_query_schedule(const std::string& path, const std::vector<std::string>& query_names);

// A list of situations (metric-refine's queries): a CSV whose columns are exactly the
// query names, in any order, one query per row (no `t`: these are situations, not a
// schedule).
std::vector<Eigen::VectorXd> read_queries(const std::string& path, const std::vector<std::string>& query_names);

}  // namespace tsm
