// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/io/query_schedule.hpp"

#include <algorithm>

#include "tsm/base/errors.hpp"
#include "tsm/io/text.hpp"
#include "tsm/io/trajectory_csv.hpp"

namespace tsm {

const Eigen::VectorXd& QuerySchedule::at(double t, const Eigen::VectorXd& initial) const {
  const Eigen::VectorXd* current = &initial;
  for (std::size_t k = 0; k < times.size() && times[k] <= t; ++k) current = &queries[k];
  return *current;
}

QuerySchedule read_query_schedule(const std::string& path, const std::vector<std::string>& query_names) {
  const CsvTable table = parse_csv_table(read_text_file(path), path);
  if (table.names.empty() || table.names[0] != "t")
    throw InputError(path, 0, "the first column must be `t`, then the query names");
  std::vector<std::size_t> column(query_names.size());
  for (std::size_t k = 0; k < query_names.size(); ++k) {
    const auto it = std::find(table.names.begin(), table.names.end(), query_names[k]);
    if (it == table.names.end()) throw InputError(path, 0, "no column for the query variable `" + query_names[k] + "`");
    column[k] = static_cast<std::size_t>(it - table.names.begin());
  }
  if (table.names.size() != query_names.size() + 1)
    throw InputError(path, 0, "expected exactly the columns t and the query names");
  if (table.rows.empty()) throw InputError(path, 0, "no rows: expected at least one query change");
  QuerySchedule schedule;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const double t = table.rows[r][0];
    if (!schedule.times.empty() && !(t > schedule.times.back()))
      throw InputError(path, table.lines[r], "expected strictly increasing `t`");
    Eigen::VectorXd q(static_cast<Eigen::Index>(query_names.size()));
    for (std::size_t k = 0; k < column.size(); ++k) q(static_cast<Eigen::Index>(k)) = table.rows[r][column[k]];
    schedule.times.push_back(t);
    schedule.queries.push_back(q);
  }
  return schedule;
}

}  // namespace tsm
