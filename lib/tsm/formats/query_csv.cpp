// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/query_csv.hpp"

#include <algorithm>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/text_file.hpp"
#include "tsm/formats/trajectory_csv.hpp"

namespace tsm {

namespace {
// The column of each query name in `table` (any order), its rows as queries; `first`
// columns before them (the schedule's `t`) are the caller's. InputError naming `path`
// for a missing name, another column, or no rows.
std::vector<Eigen::VectorXd> query_rows(const CsvTable& table, const std::vector<std::string>& query_names,
                                        std::size_t first, const std::string& path, const char* expected,
                                        const char* no_rows) {
  std::vector<std::size_t> column(query_names.size());
  for (std::size_t k = 0; k < query_names.size(); ++k) {
    const auto it = std::find(table.names.begin() + static_cast<std::ptrdiff_t>(std::min(first, table.names.size())),
                              table.names.end(), query_names[k]);
    if (it == table.names.end()) throw InputError(path, 0, "no column for the query variable `" + query_names[k] + "`");
    column[k] = static_cast<std::size_t>(it - table.names.begin());
  }
  if (table.names.size() != query_names.size() + first) throw InputError(path, 0, expected);
  if (table.rows.empty()) throw InputError(path, 0, no_rows);
  std::vector<Eigen::VectorXd> out;
  for (const auto& row : table.rows) {
    Eigen::VectorXd q(static_cast<Eigen::Index>(column.size()));
    for (std::size_t k = 0; k < column.size(); ++k) q(static_cast<Eigen::Index>(k)) = row[column[k]];
    out.push_back(q);
  }
  return out;
}
}  // namespace

QuerySchedule read_query_schedule(const std::string& path, const std::vector<std::string>& query_names) {
  const CsvTable table = parse_csv_table(read_text_file(path), path);
  if (table.names.empty() || table.names[0] != "t")
    throw InputError(path, 0, "the first column must be `t`, then the query names");
  QuerySchedule schedule;
  schedule.queries = query_rows(table, query_names, 1, path, "expected exactly the columns t and the query names",
                                "no rows: expected at least one query change");
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const double t = table.rows[r][0];
    if (!schedule.times.empty() && !(t > schedule.times.back()))
      throw InputError(path, table.lines[r], "expected strictly increasing `t`");
    schedule.times.push_back(t);
  }
  return schedule;
}

std::vector<Eigen::VectorXd> read_queries(const std::string& path, const std::vector<std::string>& query_names) {
  return query_rows(parse_csv_table(read_text_file(path), path), query_names, 0, path,
                    "expected exactly the query names as columns", "no queries: expected at least one row");
}

}  // namespace tsm
