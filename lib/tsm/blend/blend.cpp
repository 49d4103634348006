// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/blend/blend.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

BlendResult blend(const DmpSet& set, const Metric& metric, const Eigen::VectorXd& query, double dt,
                  const BlendOptions& options, const QuerySchedule* schedule,
                  std::shared_ptr<const NormalizedRollouts> rollouts) {
  if (!(dt > 0) || !std::isfinite(dt)) throw UsageError("the blend's time step must be a positive number of seconds");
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
  if (!rollouts && grid.participants.empty() && !set.dmps.empty()) {
    // Only the demonstrations that take a weight at one of the run's queries in some
    // piece are rolled out (the transitions of eq. 3 mix those weights, never others).
    Eigen::MatrixXd queries(static_cast<Eigen::Index>(set.query_names.size()), static_cast<Eigen::Index>(set.dmps.size()));
    for (Eigen::Index i = 0; i < queries.cols(); ++i) queries.col(i) = set.dmps[static_cast<std::size_t>(i)].query;
    if (metric.query_names == set.query_names && current.size() == queries.rows()) {
      KernelWeights kernel(queries);
      Eigen::VectorXd w(queries.cols());
      grid.participants.assign(set.dmps.size(), false);
      auto mark = [&](const Eigen::VectorXd& q) {
        for (const MetricPiece& piece : metric.pieces) {
          kernel.compute(piece, q, w);
          for (Eigen::Index i = 0; i < w.size(); ++i)
            if (w(i) != 0) grid.participants[static_cast<std::size_t>(i)] = true;
        }
      };
      mark(current);
      if (schedule)
        for (const Eigen::VectorXd& q : schedule->queries) mark(q);
    }
  }
  Blender blender(set, metric, current, grid, std::move(rollouts));
  const double duration = blender.duration();
  const auto intervals = static_cast<Eigen::Index>(std::max(1.0, std::round(duration / dt)));
  if (intervals > 100000000) throw UsageError("the blend's time step is so small that it would have over 1e8 samples");

  BlendResult result;
  result.sub_task_times = blender.sub_task_times();
  result.timing_choices = blender.timing_choices();
  result.trajectory.dof_names = set.output_names();
  result.trajectory.t.resize(intervals + 1);
  result.trajectory.y.resize(intervals + 1, blender.dofs());
  if (options.keep_weights) result.weights.resize(intervals + 1, blender.demos());
  if (options.uncertainty) {
    result.band_names = blender.band_names();
    result.band.resize(intervals + 1, static_cast<Eigen::Index>(result.band_names.size()));
  }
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
    if (options.keep_weights) result.weights.row(k) = blender.weights().transpose();
    if (options.uncertainty) result.band.row(k) = blender.band().transpose();
  }
  result.weight_fallbacks = blender.weight_fallbacks();
  return result;
}

double default_blend_step(const DmpSet& set) {
  std::vector<double> steps;
  for (const Dmp& dmp : set.dmps) steps.push_back(dmp.duration / static_cast<double>(dmp.grid.t.size() - 1));
  return median(steps);
}

}  // namespace tsm
