// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The reach task: the query is a target position (x, y, z) on a table; the
// demonstrations are minimum-jerk Cartesian reaches of the flange from the home
// pose's position; the score is the flange's final position error after the robot
// executes the trajectory (IK per sample, limits).
//
// cost = final error (m) + 1 for a failed run; success = no IK failure, no joint
// velocity beyond its limit, final error below `tolerance`.
#include "tsm/sim/task.hpp"

namespace tsm {

class ReachTask : public SimulatedTask {
 public:
  ReachTask() : SimulatedTask({"reach", {"x", "y", "z"}, {"x", "y", "z"}}, 3.0, {{0.45, 0.55, 0.65}, {-0.2, 0.0, 0.2}, {0.1, 0.25}}) {}
  double tolerance = 0.01;  // m

  Trajectory truth(const Eigen::VectorXd& query) const override;
  TaskReport run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                 Trajectory* joints = nullptr, const QuerySchedule* schedule = nullptr) const override;
};

}  // namespace tsm
