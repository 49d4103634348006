// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/robot.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"

namespace tsm {

Execution execute_flange(const Trajectory& trajectory, const std::string& file, const lwr::Joints& start) {
  Eigen::Index cols[3];
  const char* names[3] = {"x", "y", "z"};
  for (int c = 0; c < 3; ++c) {
    const auto it = std::find(trajectory.dof_names.begin(), trajectory.dof_names.end(), names[c]);
    if (it == trajectory.dof_names.end())
      throw InputError(file, 1, std::string("no column `") + names[c] + "`: a robot task's trajectory has the flange "
                                "position in columns x, y, z (metres)");
    cols[c] = static_cast<Eigen::Index>(it - trajectory.dof_names.begin());
  }
  Execution out;
  out.joints.dof_names = {"q1", "q2", "q3", "q4", "q5", "q6", "q7"};
  out.joints.t = trajectory.t;
  out.joints.y.resize(trajectory.samples(), lwr::kJoints);
  const lwr::Joints limits = lwr::velocity_limits();
  lwr::Joints q = start, previous = start;
  for (Eigen::Index k = 0; k < trajectory.samples(); ++k) {
    const Eigen::Vector3d target(trajectory.y(k, cols[0]), trajectory.y(k, cols[1]), trajectory.y(k, cols[2]));
    const lwr::IkResult r = lwr::inverse(target, q);
    q = r.q;
    if (!r.success) ++out.ik_failures;
    out.max_ik_residual = std::max(out.max_ik_residual, r.residual);
    out.joints.y.row(k) = q.transpose();
    if (k > 0) {
      const double dt = trajectory.t(k) - trajectory.t(k - 1);
      const double ratio = ((q - previous).cwiseAbs().array() / (limits.array() * dt)).maxCoeff();
      out.max_speed_ratio = std::max(out.max_speed_ratio, ratio);
      if (ratio > 1.0) ++out.velocity_violations;
    }
    previous = q;
  }
  out.final_position = lwr::forward(q).position;
  return out;
}

void add_execution_measures(const Execution& e, TaskReport& report) {
  report.add("ik_failures", e.ik_failures);
  report.add("max_ik_residual", e.max_ik_residual);
  report.add("velocity_violations", e.velocity_violations);
  report.add("max_joint_speed_ratio", e.max_speed_ratio);
}

double minimum_jerk(double a, double b, double s) {
  const double u = std::clamp(s, 0.0, 1.0);
  return a + (b - a) * u * u * u * (10 - 15 * u + 6 * u * u);
}

}  // namespace tsm
