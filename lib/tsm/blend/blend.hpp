// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The offline blend (what the `blend` tool writes): the Blender stepped over a
// uniform grid of the blended duration, optionally under a query schedule, with the
// weights over time and every transition it made.
#include <string>
#include <vector>

#include "tsm/blend/blender.hpp"
#include "tsm/base/query_schedule.hpp"
#include "tsm/base/trajectory.hpp"

namespace tsm {


struct BlendResult {
  Trajectory trajectory;
  Eigen::MatrixXd weights;                     // samples x demonstrations
  std::vector<TransitionEvent> transitions;
  long weight_fallbacks = 0;  // Blender::weight_fallbacks() at the end
  Eigen::VectorXd sub_task_times;  // Blender::sub_task_times() at the start
  std::vector<std::string> timing_choices;  // Blender::timing_choices()
  // BlendOptions::uncertainty: Blender::band() at every sample (samples x band_names).
  Eigen::MatrixXd band;
  std::vector<std::string> band_names;
};

// Blends at `query` on the grid t_k = k T / K, K = max(1, round(T / dt)), which ends
// exactly at the blended duration T; the schedule, if any, changes the query at its
// times (the query in force at t = 0 is its row at or before 0, else `query`).
BlendResult blend(const DmpSet& set, const Metric& metric, const Eigen::VectorXd& query, double dt,
                  const BlendOptions& options = {}, const QuerySchedule* schedule = nullptr,
                  std::shared_ptr<const NormalizedRollouts> rollouts = nullptr);

// The default output step: the median of the demonstrations' mean sample steps.
double default_blend_step(const DmpSet& set);

// How long a transition at rate alpha takes to close 95 % of its gap: ln(20) / alpha.
inline double settle_time(double rate) { return 2.995732273553991 / rate; }

}  // namespace tsm
