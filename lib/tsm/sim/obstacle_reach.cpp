// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/obstacle_reach.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "tsm/base/errors.hpp"
#include "tsm/sim/robot.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

namespace {
double point_box_distance(const Eigen::Vector3d& p, const Box& box) {
  return (p.cwiseMax(box.low).cwiseMin(box.high) - p).norm();
}
}  // namespace

double segment_box_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Box& box) {
  auto f = [&](double s) { return point_box_distance(a + s * (b - a), box); };
  return std::min({f(0), f(1), golden_section(f, 0, 1, 1e-10).second});
}

Box ObstacleReachTask::box(double h) const {
  return {Eigen::Vector3d(box_x - box_depth / 2, -box_width / 2, -1.0), Eigen::Vector3d(box_x + box_depth / 2, box_width / 2, h)};
}

Trajectory ObstacleReachTask::truth(const Eigen::VectorXd& query) const {
  if (query.size() != 2)
    throw UsageError("the obstacle-reach query is (h, v): expected 2 values, got " + std::to_string(query.size()));
  const double h = query(0), v = query(1);
  Trajectory out;
  out.dof_names = dof_names();
  out.t = sample_times(duration, sampling_step);
  out.y.resize(out.t.size(), 3);
  for (Eigen::Index k = 0; k < out.t.size(); ++k) {
    const double t = out.t(k);
    out.y(k, 0) = minimum_jerk(x_start, x_end, t / 3.0);
    out.y(k, 1) = t > 3 ? v * (t - 3) : 0.0;
    out.y(k, 2) = z0 + std::max(0.0, h + lift - z0) * std::exp(-(t - 1.5) * (t - 1.5) / 0.6);
  }
  return out;
}

std::vector<GeneratedDemo> ObstacleReachTask::demonstrations(std::uint64_t seed) const {
  std::vector<GeneratedDemo> out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double pi = std::acos(-1.0);
  for (const Eigen::VectorXd& query : grid_queries()) {
    GeneratedDemo demo = demonstration_at(query);
    if (noise > 0) {
      // Kinesthetic teaching: a smooth perturbation of a few sine modes, zero at both ends.
      for (int d = 0; d < 3; ++d) {
        const double a1 = noise * normal(rng), a2 = noise * normal(rng) / 2, a3 = noise * normal(rng) / 3;
        for (Eigen::Index k = 0; k < demo.trajectory.samples(); ++k) {
          const double s = demo.trajectory.t(k) / duration;
          demo.trajectory.y(k, d) += a1 * std::sin(pi * s) + a2 * std::sin(2 * pi * s) + a3 * std::sin(3 * pi * s);
        }
      }
    }
    out.push_back(std::move(demo));
  }
  return out;
}

TaskReport ObstacleReachTask::run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                                  Trajectory* joints, const QuerySchedule* schedule) const {
  if (schedule) throw UsageError("the obstacle-reach task takes no query schedule: its situation does not change during execution");
  if (query.size() != 2)
    throw UsageError("the obstacle-reach query is (h, v): expected 2 values, got " + std::to_string(query.size()));
  const Execution e = execute_flange(trajectory, file, lwr::home());
  const Box obstacle = box(query(0));
  double clearance = 1e300;
  std::array<Eigen::Vector3d, lwr::kJoints + 1> origins;
  for (Eigen::Index k = 0; k < e.joints.samples(); ++k) {
    lwr::forward(lwr::Joints(e.joints.y.row(k).transpose()), &origins);
    for (int link = 0; link < lwr::kJoints; ++link) {
      const double radius = link == lwr::kJoints - 1 ? 0.08 : 0.07;
      clearance = std::min(clearance, segment_box_distance(origins[static_cast<std::size_t>(link)],
                                                           origins[static_cast<std::size_t>(link) + 1], obstacle) -
                                          radius);
    }
  }
  const Trajectory oracle = truth(query);
  const Eigen::Vector3d goal = oracle.y.row(oracle.samples() - 1).transpose();
  const double reach_error = (e.final_position - goal).norm();
  // The executed flange's mean y speed over t in [3.5, end].
  double y_begin = 0, t_begin = 0;
  bool found = false;
  for (Eigen::Index k = 0; k < e.joints.samples(); ++k)
    if (e.joints.t(k) >= 3.5) {
      y_begin = lwr::forward(lwr::Joints(e.joints.y.row(k).transpose())).position.y();
      t_begin = e.joints.t(k);
      found = true;
      break;
    }
  const double t_end = e.joints.t(e.joints.samples() - 1);
  const double speed = found && t_end > t_begin ? (e.final_position.y() - y_begin) / (t_end - t_begin) : 0.0;
  const double speed_error = std::fabs(speed - query(1));
  const bool collision = clearance <= 0;
  const bool success = !collision && e.ik_failures == 0 && e.velocity_violations == 0;
  TaskReport report(type(), query);
  report.cost = reach_error + speed_error + (success ? 0.0 : 1.0);
  report.success = success;
  report.add("min_clearance", clearance);
  report.add("collision", collision);
  report.add("reach_error", reach_error);
  report.add("speed", speed);
  report.add("speed_error", speed_error);
  add_execution_measures(e, report);
  if (joints) *joints = e.joints;
  return report;
}

}  // namespace tsm
