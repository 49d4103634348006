// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/robot.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

namespace {
Eigen::Index column(const Trajectory& trajectory, const std::string& name, const std::string& file, const char* what) {
  const auto it = std::find(trajectory.dof_names.begin(), trajectory.dof_names.end(), name);
  if (it == trajectory.dof_names.end()) throw InputError(file, 1, "no column `" + name + "`: " + what);
  return static_cast<Eigen::Index>(it - trajectory.dof_names.begin());
}

// Both executions: with orientation when `q_cols` (the quaternion's w, x, y, z columns) is given.
Execution execute(const Trajectory& trajectory, const std::string& file, const lwr::Joints& start,
                  const std::array<Eigen::Index, 4>* q_cols) {
  Eigen::Index cols[3];
  const char* names[3] = {"x", "y", "z"};
  for (int c = 0; c < 3; ++c)
    cols[c] = column(trajectory, names[c], file, "a robot task's trajectory has the flange position in columns x, y, z (metres)");
  Execution out;
  out.joints.dof_names = {"q1", "q2", "q3", "q4", "q5", "q6", "q7"};
  out.joints.t = trajectory.t;
  out.joints.y.resize(trajectory.samples(), lwr::kJoints);
  const lwr::Joints limits = lwr::velocity_limits();
  lwr::Joints q = start, previous = start;
  Eigen::Matrix3d rotation;
  for (Eigen::Index k = 0; k < trajectory.samples(); ++k) {
    const Eigen::Vector3d target(trajectory.y(k, cols[0]), trajectory.y(k, cols[1]), trajectory.y(k, cols[2]));
    if (q_cols) {
      const Eigen::Vector4d wxyz(trajectory.y(k, (*q_cols)[0]), trajectory.y(k, (*q_cols)[1]),
                                 trajectory.y(k, (*q_cols)[2]), trajectory.y(k, (*q_cols)[3]));
      const double norm = wxyz.norm();
      if (!std::isfinite(norm) || norm < 0.5)
        throw InputError(file, trajectory.lines.empty() ? 0 : trajectory.lines[static_cast<std::size_t>(k)],
                         "the flange quaternion at t = " + format_number(trajectory.t(k)) + " has |q| = " +
                             format_number(norm) + ", expected a unit quaternion (w, x, y, z)");
      out.max_quaternion_norm_error = std::max(out.max_quaternion_norm_error, std::fabs(norm - 1));
      rotation = Eigen::Quaterniond(wxyz(0) / norm, wxyz(1) / norm, wxyz(2) / norm, wxyz(3) / norm).toRotationMatrix();
    }
    const lwr::IkResult r = lwr::inverse(target, q, {}, q_cols ? &rotation : nullptr);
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
  const lwr::Pose final_pose = lwr::forward(q);
  out.final_position = final_pose.position;
  out.final_rotation = final_pose.rotation;
  return out;
}
}  // namespace

Execution execute_flange(const Trajectory& trajectory, const std::string& file, const lwr::Joints& start) {
  return execute(trajectory, file, start, nullptr);
}

Execution execute_pose(const Trajectory& trajectory, const std::string& file, const lwr::Joints& start,
                       const std::array<std::string, 4>& quaternion) {
  std::array<Eigen::Index, 4> cols{};
  for (std::size_t k = 0; k < 4; ++k)
    cols[k] = column(trajectory, quaternion[k], file,
                     "a pose task's trajectory has the flange orientation as a unit quaternion in four columns (w, x, y, z)");
  return execute(trajectory, file, start, &cols);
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
