// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/paper_synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "tsm/base/errors.hpp"

namespace tsm {

double PaperSyntheticTask::value(double t, double h, double v) {
  const double bump = h * std::exp(-(t - 1.0) * (t - 1.0) / 1.2);
  return t > 3.0 ? bump + 0.1 * h * v * (t - 3.0) : bump;
}

Eigen::VectorXd PaperSyntheticTask::times() const { return sample_times(duration, sampling_step); }

Trajectory PaperSyntheticTask::truth(const Eigen::VectorXd& query) const {
  if (query.size() != 2)
    throw UsageError("the paper-synthetic query is (h, v): expected 2 values, got " + std::to_string(query.size()));
  Trajectory out;
  out.dof_names = dof_names();
  out.t = times();
  out.y.resize(out.t.size(), 1);
  for (Eigen::Index k = 0; k < out.t.size(); ++k) out.y(k, 0) = value(out.t(k), query(0), query(1));
  return out;
}

TaskReport PaperSyntheticTask::run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                                   Trajectory* joints, const QuerySchedule* schedule) const {
  if (schedule) throw UsageError("the paper-synthetic task takes no query schedule: its situation does not change during execution");
  if (joints) throw UsageError("the paper-synthetic task has no robot: it has no joint trajectory");
  if (query.size() != 2)
    throw UsageError("the paper-synthetic query is (h, v): expected 2 values, got " + std::to_string(query.size()));
  if (trajectory.dof_names != dof_names())
    throw InputError(file, 1, "expected the columns t,y of the paper-synthetic task");
  double all = 0, early = 0, late = 0;
  Eigen::Index n_early = 0, n_late = 0;
  for (Eigen::Index k = 0; k < trajectory.samples(); ++k) {
    const double t = trajectory.t(k);
    const double e = trajectory.y(k, 0) - value(t, query(0), query(1));
    all += e * e;
    if (t <= 3.0) {
      early += e * e;
      ++n_early;
    } else {
      late += e * e;
      ++n_late;
    }
  }
  auto rms = [](double sum, Eigen::Index n) {
    return n > 0 ? TaskReport::Value(std::sqrt(sum / static_cast<double>(n))) : TaskReport::Value();
  };
  TaskReport report(type(), query);
  report.cost = std::sqrt(all / static_cast<double>(trajectory.samples()));
  report.success = true;
  report.add("rmse", report.cost);
  report.add("rmse_t_le_3", rms(early, n_early));
  report.add("rmse_t_gt_3", rms(late, n_late));
  return report;
}

}  // namespace tsm
