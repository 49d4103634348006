// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// pour: the robot holds a cup of contents and pours them into a target cup on the
// table; the query is the target cup's position (x, y), which may change during the
// pour (`run --schedule`, as `blend --schedule` adapts to it). The trajectory carries
// the flange position (x, y, z; the held cup's centre) and the held cup's tilt (rad,
// about y, towards +x); the position is executed by IK, the tilt is taken as given.
//
// The model, per sample step dt:
//  - held cup: a cylinder of radius R and height H with contents of volume V, i.e. of
//    height h = V / (pi R^2) at rest. Tilted by theta the surface stays level, so at the
//    lip it stands at h + R tan(theta): the contents reach the rim at
//    theta_rim = atan((H - h) / R), and the head over the lip is e = h + R tan(theta) - H,
//    at most h (what is left runs out under at most its own height);
//  - outflow: a weir, Q = c_d R sqrt(2 g) e^(3/2) (c_d = 0.6), at most V per step;
//  - stream: it leaves the lip, lip = centre + (R cos theta + H/2 sin theta, 0,
//    -R sin theta + H/2 cos theta), with the horizontal speed sqrt(2 g e) towards +x plus
//    the lip's own velocity, and falls as a parabola to the target cup's rim height;
//  - what lands within the target cup's radius of its centre is poured, the rest is
//    spilled.
// cost = spilled fraction + |poured - amount| / V0 (+ 1 for a failed robot run);
// success: no IK failure or velocity violation, spilled and poured errors below 10 %.
#include "tsm/sim/task.hpp"

namespace tsm {

class PourTask : public SimulatedTask {
 public:
  PourTask() : SimulatedTask({"pour", {"x", "y"}, {"x", "y", "z", "tilt"}}, 6.0, {{0.45, 0.55, 0.65}, {-0.15, 0.0, 0.15}}) {}
  double cup_radius = 0.04, cup_height = 0.10, fill = 0.05;  // the held cup, m
  double target_radius = 0.05, target_height = 0.08;         // the target cup, m
  double amount = 1.0;                                        // fraction of the contents to pour
  double pour_height = 0.08;                                  // lip above the target rim while pouring, m
  double max_tilt = 2.0;                                      // rad

  Trajectory truth(const Eigen::VectorXd& query) const override;
  TaskReport run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                 Trajectory* joints = nullptr, const QuerySchedule* schedule = nullptr) const override;

  struct PourState {
    double volume = 0, poured = 0, spilled = 0;
  };
  // One step of the model: the flow over dt at tilt theta, the lip at `lip` moving at
  // `lip_velocity`, into a target cup centred at `cup`. Updates the state.
  void pour_step(double theta, const Eigen::Vector3d& lip, const Eigen::Vector3d& lip_velocity,
                 const Eigen::Vector2d& cup, double dt, PourState& state) const;
  Eigen::Vector3d lip_offset(double theta) const;
  double head_over_lip(double theta, double volume) const;
  double initial_volume() const;
};

}  // namespace tsm
