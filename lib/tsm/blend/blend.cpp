#include "tsm/blend/blend.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/io/errors.hpp"
#include "tsm/io/text.hpp"
#include "tsm/stats.hpp"

namespace tsm {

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

BlendResult blend(const DmpSet& set, const Metric& metric, const Eigen::VectorXd& query, double dt,
                  const BlendOptions& options, const QuerySchedule* schedule,
                  std::shared_ptr<const NormalizedRollouts> rollouts) {
  if (!(dt > 0) || !std::isfinite(dt)) throw UsageError("--dt must be a positive number of seconds");
  Eigen::VectorXd current = query;
  std::size_t next_change = 0;
  if (schedule) {
    for (const auto& q : schedule->queries)
      if (q.size() != query.size()) throw UsageError("the schedule's queries have the wrong length");
    while (next_change < schedule->times.size() && schedule->times[next_change] <= 0)
      current = schedule->queries[next_change++];
  }
  BlendOptions grid = options;
  grid.grid_step = dt;
  Blender blender(set, metric, current, grid, std::move(rollouts));
  const double duration = blender.duration();
  const auto intervals = static_cast<Eigen::Index>(std::max(1.0, std::round(duration / dt)));
  if (intervals > 100000000) throw UsageError("--dt is so small that the blend would have over 1e8 samples");

  BlendResult result;
  result.trajectory.dof_names = set.dof_names;
  result.trajectory.t.resize(intervals + 1);
  result.trajectory.y.resize(intervals + 1, blender.dofs());
  result.weights.resize(intervals + 1, blender.demos());
  Eigen::VectorXd y(blender.dofs());
  for (Eigen::Index k = 0; k <= intervals; ++k) {
    const double t = k == intervals ? duration : duration * static_cast<double>(k) / static_cast<double>(intervals);
    if (schedule)
      while (next_change < schedule->times.size() && schedule->times[next_change] <= t)
        current = schedule->queries[next_change++];
    blender.step(t, current, y);
    if (blender.last_event().kind != TransitionKind::none) result.transitions.push_back(blender.last_event());
    result.trajectory.t(k) = t;
    result.trajectory.y.row(k) = y.transpose();
    result.weights.row(k) = blender.weights().transpose();
  }
  return result;
}

double default_blend_step(const DmpSet& set) {
  std::vector<double> steps;
  for (const Dmp& dmp : set.dmps) steps.push_back(dmp.duration / static_cast<double>(dmp.grid.t.size() - 1));
  return median(steps);
}

}  // namespace tsm
