// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The paper's simulated experiment (Hangl, Ugur, Piater, section IV): a 1-D
// trajectory on t in [0, T] for the query q = (h, v),
//
//   y(t) = h exp(-(t - 1)^2 / 1.2)                      for t <= 3
//   y(t) = h exp(-(t - 1)^2 / 1.2) + 0.1 h v (t - 3)    for t > 3,
//
// an obstacle of height h passed first, then a reach at speed v. Demonstrations on
// the grid h in {3, 5, 7, 9, 11} x v in {1, 2, 3} by default.
#include "tsm/sim/task.hpp"

namespace tsm {

class PaperSyntheticTask : public SimulatedTask {
 public:
  PaperSyntheticTask() : SimulatedTask({"paper-synthetic", {"h", "v"}, {"y"}}, 5.0, {{3, 5, 7, 9, 11}, {1, 2, 3}}) {}

  Trajectory truth(const Eigen::VectorXd& query) const override;
  // Scores a trajectory against the formula at its own sample times: cost = RMSE,
  // with the RMSE before and after the reach starts (t <= 3 and t > 3). There is
  // nothing to collide with here, so success is always true.
  TaskReport run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                 Trajectory* joints = nullptr, const QuerySchedule* schedule = nullptr) const override;

  static double value(double t, double h, double v);
  Eigen::VectorXd times() const;  // 0, dt, 2 dt, ..., duration
};

}  // namespace tsm
