// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/reach.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "tsm/base/errors.hpp"
#include "tsm/sim/robot.hpp"

namespace tsm {

Trajectory ReachTask::truth(const Eigen::VectorXd& query) const {
  if (query.size() != 3) throw UsageError("the reach query is (x, y, z): expected 3 values, got " + std::to_string(query.size()));
  const Eigen::Vector3d start = lwr::forward(lwr::home()).position;
  Trajectory out;
  out.dof_names = dof_names();
  out.t = sample_times(duration, sampling_step);
  out.y.resize(out.t.size(), 3);
  for (Eigen::Index k = 0; k < out.t.size(); ++k) {
    const double s = out.t(k) / duration;
    for (int d = 0; d < 3; ++d) out.y(k, d) = minimum_jerk(start(d), query(d), s);
  }
  return out;
}

TaskReport ReachTask::run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                          Trajectory* joints, const QuerySchedule* schedule) const {
  if (schedule) throw UsageError("the reach task takes no query schedule: its situation does not change during execution");
  if (query.size() != 3) throw UsageError("the reach query is (x, y, z): expected 3 values, got " + std::to_string(query.size()));
  const Execution e = execute_flange(trajectory, file, lwr::home());
  const double error = (e.final_position - query.head<3>()).norm();
  const bool success = e.ik_failures == 0 && e.velocity_violations == 0 && error <= tolerance;
  TaskReport report(type(), query);
  report.cost = error + (success ? 0.0 : 1.0);
  report.success = success;
  report.add("final_error", error);
  add_execution_measures(e, report);
  if (joints) *joints = e.joints;
  return report;
}

}  // namespace tsm
