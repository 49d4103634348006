// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Executing a Cartesian flange trajectory on the simulated KUKA LWR 4+: inverse
// kinematics sample by sample, each seeded with the previous solution (the first with
// the home pose) so the arm stays on one branch, then the checks every robot task
// shares: IK failures, joint velocity limits (finite differences between samples).
// Position limits hold by construction (the IK clamps to them).
#include <array>
#include <string>

#include "tsm/base/trajectory.hpp"
#include "tsm/sim/lwr.hpp"
#include "tsm/sim/report.hpp"

namespace tsm {

struct Execution {
  Trajectory joints;            // t, q1..q7
  Eigen::Vector3d final_position = Eigen::Vector3d::Zero();  // FK of the last joint sample
  Eigen::Matrix3d final_rotation = Eigen::Matrix3d::Identity();
  double max_quaternion_norm_error = 0;  // execute_pose: max | |q| - 1 | of the trajectory's quaternions
  int ik_failures = 0;
  double max_ik_residual = 0;   // m (and rad, with orientation)
  int velocity_violations = 0;  // samples with some |dq/dt| above its limit
  double max_speed_ratio = 0;   // max over samples and joints of |dq/dt| / limit
};

// `flange` holds the columns x, y, z (metres; others ignored) of the trajectory.
// InputError naming `file` when a column is missing.
Execution execute_flange(const Trajectory& trajectory, const std::string& file, const lwr::Joints& start);
// The same with the flange's orientation too, from the unit quaternion in `quaternion`
// (w, x, y, z column names), normalized first: 6-D inverse kinematics. InputError
// naming `file` and the line for a quaternion that is not finite or has |q| < 0.5.
Execution execute_pose(const Trajectory& trajectory, const std::string& file, const lwr::Joints& start,
                       const std::array<std::string, 4>& quaternion);

// The measures every robot report carries.
void add_execution_measures(const Execution& execution, TaskReport& report);

// Minimum-jerk interpolation from a to b over s in [0, 1]: a + (b - a)(10 s^3 - 15 s^4 + 6 s^5).
double minimum_jerk(double a, double b, double s);

}  // namespace tsm
