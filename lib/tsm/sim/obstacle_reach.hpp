// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// obstacle-reach: the robot's version of the paper's simulated experiment. The flange
// passes over a box of height h on the table (query h) and then reaches sideways at
// speed v (query v), over 5 s:
//
//   x(t) = minimum jerk from x_start to x_end over [0, 3]   (over the box at t = 1.5)
//   z(t) = z0 + (h + lift - z0) exp(-(t - 1.5)^2 / 0.6)      (lift: clearance over the box)
//   y(t) = 0 for t <= 3, v (t - 3) after                       (the reach at speed v)
//
// Demonstrations come from this oracle on the grid, with optional seeded noise that
// imitates kinesthetic teaching (a smooth perturbation that vanishes at both ends).
//
// Score, after executing the trajectory on the LWR (IK per sample): the minimum
// clearance between the links, as capsules (radius 0.07 m, the wrist link 0.08 m),
// and the box; the reaching error (final flange position against the oracle's);
// the speed error (mean y speed over t in [3.5, 5] against v); joint velocity limit
// violations and IK failures. cost = reaching error + speed error + 1 for a failed
// run; a collision (clearance <= 0), a violated limit or an IK failure fails it.
#include "tsm/sim/task.hpp"

namespace tsm {

struct Box {
  Eigen::Vector3d low, high;  // axis-aligned corners
};

// Distance from the segment [a, b] to the box (0 inside), exact up to 1e-9 m: the
// distance from a convex set along a line is convex, so golden-section search finds it.
double segment_box_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Box& box);

class ObstacleReachTask : public SimulatedTask {
 public:
  ObstacleReachTask() : SimulatedTask({"obstacle-reach", {"h", "v"}, {"x", "y", "z"}}, 5.0, {{0.05, 0.10, 0.15, 0.20, 0.25}, {0.05, 0.10, 0.15}}) {}
  double noise = 0.0;          // m: standard deviation of the demonstrations' perturbation
  double x_start = 0.35, x_end = 0.70, z0 = 0.35, lift = 0.25;
  double box_x = 0.55, box_depth = 0.06, box_width = 0.30;

  Box box(double h) const;

  std::vector<GeneratedDemo> demonstrations(std::uint64_t seed) const override;
  Trajectory truth(const Eigen::VectorXd& query) const override;
  TaskReport run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                 Trajectory* joints = nullptr, const QuerySchedule* schedule = nullptr) const override;
};

}  // namespace tsm
