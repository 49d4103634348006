// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// place: a pose task. The robot carries a tool from the home pose and sets it down on
// a target on the table, turned to the target's yaw: the query is (x, y, yaw), the
// target's position (m) and its angle about the vertical (rad). The trajectory is the
// flange pose: x, y, z (m) and the unit quaternion qw, qx, qy, qz, an orientation
// group "tool" (base/orientation.hpp). With p0, R0 the home pose, s = t / duration,
// u = min(s / 0.7, 1) the transfer's phase and m(u) = 10 u^3 - 15 u^4 + 6 u^5:
//
//   transfer (s <= 0.7): p = p0 + m(u) ((x, y, z_high) - p0),
//                        R = Rz(m(u) yaw) Rx(tilt sin(pi u)) R0
//                        (the tool tilts about x on the way and comes back level);
//   descent  (s > 0.7):  p = (x, y, z_high + m((s - 0.7) / 0.3) (z_place - z_high)),
//                        R = Rz(yaw) R0.
//
// Executed on the LWR with 6-D inverse kinematics (position and orientation, every
// sample seeded with the previous one) and scored on the executed flange pose (forward
// kinematics of the joints) against the oracle's, at the final sample against the
// target's, p* = (x, y, z_place) and R* = Rz(yaw) R0, and along the way at every
// sample's time (clamped to [0, duration]):
//
//   final position error |p(T) - p*| (m), final orientation error angle(R(T) R*^T) (rad),
//   path position RMSE and path orientation RMSE (the geodesic angle's), over the samples,
//   cost = final position error + path position RMSE
//          + orientation_scale (final orientation error + path orientation RMSE) + 1 for a failed run
//
// (orientation_scale = 0.05 m/rad: a turn of the tool costs what the displacement of
// a point 5 cm off its axis would). Success: no IK failure or joint velocity beyond its
// limit, final position error below position_tolerance and final orientation error below
// orientation_tolerance. The trajectory's quaternions are normalized before the IK (a
// peer that blends them by components writes them off unit); how far off is reported.
#include "tsm/sim/lwr.hpp"
#include "tsm/sim/task.hpp"

namespace tsm {

class PlaceTask : public SimulatedTask {
 public:
  PlaceTask()
      : SimulatedTask({"place", {"x", "y", "yaw"}, {"x", "y", "z", "qw", "qx", "qy", "qz"}}, 3.0,
                      {{0.45, 0.55, 0.65}, {-0.15, 0.0, 0.15}, {-1.0, 0.0, 1.0}}) {}
  double z_high = 0.25, z_place = 0.12;  // m: the transfer's height and the placing height
  double tilt = 0.35;                    // rad: the largest tilt about x on the way
  double position_tolerance = 0.01;      // m
  double orientation_tolerance = 0.035;  // rad (2 degrees)
  double orientation_scale = 0.05;       // m/rad, in the cost

  std::vector<OrientationGroup> orientations() const override { return {{"tool", {"qw", "qx", "qy", "qz"}}}; }
  Trajectory truth(const Eigen::VectorXd& query) const override;
  TaskReport run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                 Trajectory* joints = nullptr, const QuerySchedule* schedule = nullptr) const override;
  // The target's orientation Rz(yaw) R0.
  Eigen::Matrix3d target_rotation(double yaw) const;
  // The oracle's flange pose at time t (clamped to [0, duration]).
  lwr::Pose pose_at(const Eigen::VectorXd& query, double t) const;
};

}  // namespace tsm
