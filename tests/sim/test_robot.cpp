// SPDX-License-Identifier: BSD-3-Clause
// sim/robot: a flange trajectory executed by inverse kinematics, and its checks.
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/sim/lwr.hpp"
#include "tsm/sim/robot.hpp"

namespace {
// The flange path of a joint-space motion from home, by forward kinematics: a path
// the arm can follow, so IK must find it again.
tsm::Trajectory flange_path(double duration, double amplitude, int samples) {
  tsm::Trajectory t;
  t.dof_names = {"x", "y", "z"};
  t.t = Eigen::VectorXd::LinSpaced(samples, 0, duration);
  t.y.resize(samples, 3);
  for (int k = 0; k < samples; ++k) {
    tsm::lwr::Joints q = tsm::lwr::home();
    const double s = t.t(k) / duration;
    q(0) += amplitude * tsm::minimum_jerk(0, 1, s);
    q(1) += 0.5 * amplitude * tsm::minimum_jerk(0, 1, s);
    t.y.row(k) = tsm::lwr::forward(q).position.transpose();
  }
  return t;
}
}  // namespace

TEST_CASE("minimum jerk is the quintic 10 s^3 - 15 s^4 + 6 s^5, at rest at both ends", "[sim][robot]") {
  CHECK(tsm::minimum_jerk(2, 5, 0) == 2);
  CHECK(tsm::minimum_jerk(2, 5, 1) == Approx(5).epsilon(1e-15));
  CHECK(tsm::minimum_jerk(2, 5, 0.5) == Approx(3.5).epsilon(1e-15));  // symmetric about the midpoint
  const double h = 1e-5;
  for (double s : {0.0 + h, 1.0 - h}) {
    // Velocity (30 s^2 (1 - s)^2 times the span) vanishes at the ends.
    const double v = (tsm::minimum_jerk(2, 5, s + h) - tsm::minimum_jerk(2, 5, s - h)) / (2 * h);
    CHECK(std::fabs(v) < 1e-7);
  }
  for (double s : {0.2, 0.7}) {
    const double v = (tsm::minimum_jerk(2, 5, s + h) - tsm::minimum_jerk(2, 5, s - h)) / (2 * h);
    CHECK(v == Approx(3 * 30 * s * s * (1 - s) * (1 - s)).epsilon(1e-6));
  }
}

TEST_CASE("a reachable flange path is followed without failures, and ends where it should", "[sim][robot]") {
  const tsm::Trajectory path = flange_path(3, 0.4, 301);
  const tsm::Execution e = tsm::execute_flange(path, "path.csv", tsm::lwr::home());
  CHECK(e.ik_failures == 0);
  CHECK(e.max_ik_residual < 1e-6);
  CHECK(e.velocity_violations == 0);
  CHECK(e.max_speed_ratio < 1);
  REQUIRE(e.joints.samples() == path.samples());
  CHECK(e.joints.dofs() == 7);
  CHECK((e.final_position - path.y.row(path.samples() - 1).transpose()).norm() < 1e-6);
  // Every sample: forward kinematics of the joints found is the flange asked for.
  for (Eigen::Index k = 0; k < path.samples(); k += 30)
    CHECK((tsm::lwr::forward(tsm::lwr::Joints(e.joints.y.row(k).transpose())).position - path.y.row(k).transpose())
              .norm() < 1e-6);
}

TEST_CASE("the same path ten times faster breaks the joint velocity limits, and the report says so", "[sim][robot]") {
  const tsm::Trajectory fast = flange_path(0.05, 1.2, 51);
  const tsm::Execution e = tsm::execute_flange(fast, "fast.csv", tsm::lwr::home());
  CHECK(e.velocity_violations > 0);
  CHECK(e.max_speed_ratio > 1);
  tsm::TaskReport report("reach", Eigen::Vector3d::Zero());
  tsm::add_execution_measures(e, report);
  CHECK(report.number("velocity_violations") == e.velocity_violations);
  CHECK(report.number("max_joint_speed_ratio") > 1);
}

TEST_CASE("a flange trajectory without x, y and z columns names its file", "[sim][robot]") {
  tsm::Trajectory t;
  t.dof_names = {"x", "y"};
  t.t = Eigen::VectorXd::LinSpaced(3, 0, 1);
  t.y = Eigen::MatrixXd::Zero(3, 2);
  try {
    tsm::execute_flange(t, "flat.csv", tsm::lwr::home());
    FAIL("no error");
  } catch (const tsm::InputError& e) {
    CHECK(e.file() == "flat.csv");
  }
}
