// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/formats/task_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/sim/reach.hpp"
#include "tsm/sim/robot.hpp"
#include "tsm/sim/task.hpp"

TEST_CASE("reach demonstrations are minimum-jerk reaches from the home pose", "[sim][reach]") {
  const auto task = tsm::load_task(TSM_SOURCE_DIR "/data/tasks/reach.yaml");
  const auto demos = task->demonstrations(1);
  REQUIRE(demos.size() == 18);
  const Eigen::Vector3d home = tsm::lwr::forward(tsm::lwr::home()).position;
  for (const auto& d : demos) {
    const tsm::Trajectory& tr = d.trajectory;
    REQUIRE(tr.samples() == 301);
    CHECK((tr.y.row(0).transpose() - home).norm() < 1e-12);
    CHECK((tr.y.row(300).transpose() - d.entry.query).norm() < 1e-12);
    // Minimum jerk: half way at half time, at rest at both ends.
    CHECK((tr.y.row(150).transpose() - 0.5 * (home + d.entry.query)).norm() < 1e-12);
    CHECK((tr.y.row(1) - tr.y.row(0)).norm() < 1e-5);
  }
}

TEST_CASE("executing the truth reaches the target; a wrong trajectory is scored as such", "[sim][reach]") {
  tsm::ReachTask task;
  const Eigen::Vector3d target(0.5, 0.1, 0.15);
  tsm::Trajectory joints;
  const tsm::TaskReport ok = task.run(task.truth(target), target, "truth.csv", &joints);
  CHECK(ok.success);
  CHECK(ok.number("final_error") < 1e-5);
  CHECK(ok.number("ik_failures") == 0);
  CHECK(ok.cost < 1e-5);
  REQUIRE(joints.samples() == 301);
  CHECK((tsm::lwr::forward(tsm::lwr::Joints(joints.y.row(300).transpose())).position - target).norm() < 1e-5);
  const tsm::TaskReport off = task.run(task.truth(Eigen::Vector3d(0.5, 0.1, 0.2)), target, "off.csv");
  CHECK(!off.success);
  CHECK(off.number("final_error") == Approx(0.05).epsilon(1e-3));
  CHECK(off.cost == Approx(1.05).epsilon(1e-3));
  // Out of reach: IK failures, reported, not thrown.
  tsm::Trajectory far = task.truth(Eigen::Vector3d(1.6, 0, 0.2));
  const tsm::TaskReport unreachable = task.run(far, Eigen::Vector3d(1.6, 0, 0.2), "far.csv");
  CHECK(unreachable.number("ik_failures") > 0);
  CHECK(!unreachable.success);
}

TEST_CASE("reach input errors", "[sim][reach]") {
  tsm::ReachTask task;
  tsm::Trajectory wrong;
  wrong.dof_names = {"a", "b"};
  wrong.t = Eigen::Vector2d(0, 1);
  wrong.y = Eigen::Matrix2d::Zero();
  CHECK_THROWS_AS(task.run(wrong, Eigen::Vector3d(0.5, 0, 0.1), "w.csv"), tsm::InputError);
  CHECK_THROWS_AS(task.run(task.truth(Eigen::Vector3d(0.5, 0, 0.1)), Eigen::Vector2d(1, 2), "w.csv"), tsm::UsageError);
}

TEST_CASE("minimum jerk", "[sim]") {
  CHECK(tsm::minimum_jerk(1, 3, 0) == 1);
  CHECK(tsm::minimum_jerk(1, 3, 1) == 3);
  CHECK(tsm::minimum_jerk(1, 3, 0.5) == 2);
  CHECK(tsm::minimum_jerk(1, 3, 2) == 3);
}
