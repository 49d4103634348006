// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/place.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/sim/robot.hpp"

namespace tsm {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTransfer = 0.7;  // the share of the movement before the descent

void require_query(const Eigen::VectorXd& query) {
  if (query.size() != 3)
    throw UsageError("the place query is (x, y, yaw): expected 3 values, got " + std::to_string(query.size()));
}
}  // namespace

Eigen::Matrix3d PlaceTask::target_rotation(double yaw) const {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * lwr::forward(lwr::home()).rotation;
}

lwr::Pose PlaceTask::pose_at(const Eigen::VectorXd& query, double t) const {
  require_query(query);
  const lwr::Pose home = lwr::forward(lwr::home());
  const double s = std::clamp(t / duration, 0.0, 1.0);
  const double u = std::min(s / kTransfer, 1.0), m = minimum_jerk(0, 1, u);
  lwr::Pose out;
  out.position = home.position + m * (Eigen::Vector3d(query(0), query(1), z_high) - home.position);
  if (s > kTransfer) out.position(2) = minimum_jerk(z_high, z_place, (s - kTransfer) / (1 - kTransfer));
  out.rotation = Eigen::AngleAxisd(m * query(2), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                 Eigen::AngleAxisd(tilt * std::sin(kPi * u), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                 home.rotation;
  return out;
}

Trajectory PlaceTask::truth(const Eigen::VectorXd& query) const {
  require_query(query);
  Trajectory out;
  out.dof_names = dof_names();
  out.t = sample_times(duration, sampling_step);
  out.y.resize(out.t.size(), 7);
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  for (Eigen::Index k = 0; k < out.t.size(); ++k) {
    const lwr::Pose pose = pose_at(query, out.t(k));
    Eigen::Quaterniond q(pose.rotation);
    if (k > 0 && q.dot(previous) < 0) q.coeffs() = -q.coeffs();  // signs continuous along the movement
    previous = q;
    out.y.row(k) << pose.position.x(), pose.position.y(), pose.position.z(), q.w(), q.x(), q.y(), q.z();
  }
  return out;
}

TaskReport PlaceTask::run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                          Trajectory* joints, const QuerySchedule* schedule) const {
  if (schedule) throw UsageError("the place task takes no query schedule: its target does not move during execution");
  require_query(query);
  const Execution e = execute_pose(trajectory, file, lwr::home(), orientations()[0].columns);
  const double position_error = (e.final_position - Eigen::Vector3d(query(0), query(1), z_place)).norm();
  const double orientation_error = Eigen::AngleAxisd(e.final_rotation * target_rotation(query(2)).transpose()).angle();
  double path_position = 0, path_orientation = 0;  // sums of squares
  for (Eigen::Index k = 0; k < e.joints.samples(); ++k) {
    const lwr::Pose done = lwr::forward(lwr::Joints(e.joints.y.row(k).transpose()));
    const lwr::Pose want = pose_at(query, trajectory.t(k));
    path_position += (done.position - want.position).squaredNorm();
    path_orientation += std::pow(Eigen::AngleAxisd(done.rotation * want.rotation.transpose()).angle(), 2);
  }
  const double samples = static_cast<double>(std::max<Eigen::Index>(1, e.joints.samples()));
  const double path_position_rmse = std::sqrt(path_position / samples);
  const double path_orientation_rmse = std::sqrt(path_orientation / samples);
  const bool success = e.ik_failures == 0 && e.velocity_violations == 0 && position_error <= position_tolerance &&
                       orientation_error <= orientation_tolerance;
  TaskReport report(type(), query);
  report.cost = position_error + path_position_rmse + orientation_scale * (orientation_error + path_orientation_rmse) +
                (success ? 0.0 : 1.0);
  report.success = success;
  report.add("final_error", position_error);
  report.add("final_orientation_error", orientation_error);
  report.add("path_position_rmse", path_position_rmse);
  report.add("path_orientation_rmse", path_orientation_rmse);
  report.add("max_quaternion_norm_error", e.max_quaternion_norm_error);
  add_execution_measures(e, report);
  if (joints) *joints = e.joints;
  return report;
}

}  // namespace tsm
