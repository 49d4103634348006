// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/pour.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "tsm/base/errors.hpp"
#include "tsm/sim/robot.hpp"

namespace tsm {

namespace {
constexpr double kGravity = 9.81;
constexpr double kPi = 3.14159265358979323846;

}  // namespace

double PourTask::initial_volume() const { return kPi * cup_radius * cup_radius * fill; }

Eigen::Vector3d PourTask::lip_offset(double theta) const {
  return {cup_radius * std::cos(theta) + 0.5 * cup_height * std::sin(theta), 0.0,
          -cup_radius * std::sin(theta) + 0.5 * cup_height * std::cos(theta)};
}

double PourTask::head_over_lip(double theta, double volume) const {
  // h + R tan(theta) - H, but never more than the contents' own height h: past the
  // point where the lip is the lowest point of the cup, what is left runs out under
  // at most its own height.
  const double level = volume / (kPi * cup_radius * cup_radius);
  const double tangent = theta >= 0.5 * kPi - 1e-9 ? 1e9 : std::tan(theta);
  return std::min(level + cup_radius * tangent - cup_height, level);
}

void PourTask::pour_step(double theta, const Eigen::Vector3d& lip, const Eigen::Vector3d& lip_velocity,
                         const Eigen::Vector2d& cup, double dt, PourState& state) const {
  if (state.volume <= 0 || theta <= 0) return;
  const double excess = head_over_lip(theta, state.volume);
  if (excess <= 0) return;
  const double flow = 0.6 * cup_radius * std::sqrt(2 * kGravity) * std::pow(excess, 1.5);
  const double out = std::min(state.volume, flow * dt);
  state.volume -= out;
  const double speed = std::sqrt(2 * kGravity * excess);
  const double drop = lip.z() - target_height;
  const double fall = drop > 0 ? std::sqrt(2 * drop / kGravity) : 0.0;
  const Eigen::Vector2d land(lip.x() + (speed + lip_velocity.x()) * fall, lip.y() + lip_velocity.y() * fall);
  if (drop > 0 && (land - cup).norm() <= target_radius) state.poured += out;
  else state.spilled += out;
}

Trajectory PourTask::truth(const Eigen::VectorXd& query) const {
  if (query.size() != 2) throw UsageError("the pour query is (x, y): expected 2 values, got " + std::to_string(query.size()));
  const Eigen::Vector3d home = lwr::forward(lwr::home()).position;
  const Eigen::Vector2d cup = query.head<2>();
  const double z_pour = target_height + pour_height - lip_offset(0).z();  // the lip pour_height over the rim at tilt 0
  Trajectory out;
  out.dof_names = dof_names();
  out.t = sample_times(duration, sampling_step);
  out.y.resize(out.t.size(), 4);
  // The oracle pours while it plans: it aims the stream at the cup's centre, moving
  // the held cup so that lip + stream lands there as the tilt ramps up.
  PourState state;
  state.volume = initial_volume();
  const Eigen::Vector3d approach(cup.x() - lip_offset(0).x(), cup.y(), z_pour);
  double following = approach.x();
  Eigen::Vector3d previous_lip = approach + lip_offset(0);
  for (Eigen::Index k = 0; k < out.t.size(); ++k) {
    const double t = out.t(k);
    Eigen::Vector3d p;
    double theta = 0;
    if (t <= 2.0) {
      for (int d = 0; d < 3; ++d) p(d) = minimum_jerk(home(d), approach(d), t / 2.0);
    } else {
      theta = minimum_jerk(0, max_tilt, (t - 2.0) / std::min(3.0, duration - 2.0));
      const double head = std::max(0.0, head_over_lip(theta, state.volume));
      const Eigen::Vector3d offset = lip_offset(theta);
      // The lip stays pour_height over the target's rim as the cup turns.
      const double z = target_height + pour_height - offset.z();
      const double drop = pour_height;
      const double reach = std::sqrt(2 * kGravity * head) * std::sqrt(2 * drop / kGravity);
      // A person follows the stream smoothly: the held cup moves towards where it
      // should be with a time constant of 0.15 s rather than jumping there.
      const double aim = cup.x() - offset.x() - reach;
      following += (aim - following) * (1 - std::exp(-sampling_step / 0.15));
      p = Eigen::Vector3d(following, cup.y(), z);
      const Eigen::Vector3d lip = p + offset;
      pour_step(theta, lip, (lip - previous_lip) / sampling_step, cup, sampling_step, state);
    }
    out.y.row(k) << p.x(), p.y(), p.z(), theta;
    previous_lip = p + lip_offset(theta);
  }
  return out;
}

TaskReport PourTask::run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                         Trajectory* joints, const QuerySchedule* schedule) const {
  if (query.size() != 2) throw UsageError("the pour query is (x, y): expected 2 values, got " + std::to_string(query.size()));
  const auto tilt_it = std::find(trajectory.dof_names.begin(), trajectory.dof_names.end(), "tilt");
  if (tilt_it == trajectory.dof_names.end())
    throw InputError(file, 1, "no column `tilt`: a pour trajectory has the columns x, y, z, tilt");
  const auto tilt = static_cast<Eigen::Index>(tilt_it - trajectory.dof_names.begin());
  const Execution e = execute_flange(trajectory, file, lwr::home());
  PourState state;
  state.volume = initial_volume();
  const Eigen::VectorXd initial = query;
  for (Eigen::Index k = 1; k < e.joints.samples(); ++k) {
    const double dt = e.joints.t(k) - e.joints.t(k - 1);
    const double theta = trajectory.y(k, tilt);
    const Eigen::Vector3d now = lwr::forward(lwr::Joints(e.joints.y.row(k).transpose())).position;
    const Eigen::Vector3d before = lwr::forward(lwr::Joints(e.joints.y.row(k - 1).transpose())).position;
    const Eigen::Vector3d lip = now + lip_offset(theta);
    const Eigen::Vector3d lip_before = before + lip_offset(trajectory.y(k - 1, tilt));
    const Eigen::VectorXd& cup = schedule ? schedule->at(e.joints.t(k), initial) : initial;
    pour_step(theta, lip, (lip - lip_before) / dt, cup.head<2>(), dt, state);
  }
  const double v0 = initial_volume();
  const double spilled = state.spilled / v0, poured = state.poured / v0;
  const double poured_error = std::fabs(poured - amount);
  const bool robot_ok = e.ik_failures == 0 && e.velocity_violations == 0;
  const bool success = robot_ok && spilled < 0.1 && poured_error < 0.1;
  TaskReport report(type(), query);
  report.cost = spilled + poured_error + (robot_ok ? 0.0 : 1.0);
  report.success = success;
  report.add("spilled_fraction", spilled);
  report.add("poured_fraction", poured);
  report.add("left_in_cup_fraction", state.volume / v0);
  report.add("poured_error", poured_error);
  add_execution_measures(e, report);
  if (joints) *joints = e.joints;
  return report;
}

}  // namespace tsm
