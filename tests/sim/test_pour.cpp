// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/formats/task_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/sim/pour.hpp"
#include "tsm/formats/report_io.hpp"
#include "tsm/sim/task.hpp"

TEST_CASE("the pour model: rim angle, weir outflow, parabolic stream", "[sim][pour]") {
  tsm::PourTask task;
  const double v0 = task.initial_volume();
  CHECK(v0 == Approx(3.14159265358979 * 0.04 * 0.04 * 0.05));
  // The contents reach the rim at atan((H - h) / R) = atan(0.05 / 0.04).
  const double rim = std::atan(0.05 / 0.04);
  CHECK(task.head_over_lip(rim - 1e-6, v0) < 0);
  CHECK(task.head_over_lip(rim + 1e-3, v0) > 0);
  CHECK(task.head_over_lip(3.0, v0) == Approx(0.05));  // at most the contents' own height
  // Stream: from a lip 0.1 m over the rim with head e it lands sqrt(2 g e) sqrt(2 * 0.1 / g) ahead.
  tsm::PourTask::PourState state;
  state.volume = v0;
  const double theta = rim + 0.2, e = task.head_over_lip(theta, v0);
  const double ahead = std::sqrt(2 * 9.81 * e) * std::sqrt(2 * 0.1 / 9.81);
  const Eigen::Vector3d lip(0.5, 0, task.target_height + 0.1);
  task.pour_step(theta, lip, Eigen::Vector3d::Zero(), Eigen::Vector2d(0.5 + ahead, 0), 0.001, state);
  CHECK(state.poured > 0);
  CHECK(state.spilled == 0);
  CHECK(state.poured == Approx(0.6 * 0.04 * std::sqrt(2 * 9.81) * std::pow(e, 1.5) * 0.001));
  task.pour_step(theta, lip, Eigen::Vector3d::Zero(), Eigen::Vector2d(0.5 + ahead + 0.06, 0), 0.001, state);
  CHECK(state.spilled > 0);  // the cup is 6 cm further than the stream lands
}

TEST_CASE("the oracle pours everything it can without spilling, anywhere on the grid", "[sim][pour]") {
  const auto task = tsm::load_task(TSM_SOURCE_DIR "/data/tasks/pour.yaml");
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(0.45, -0.15), Eigen::Vector2d(0.6, 0.1), Eigen::Vector2d(0.65, 0.15)}) {
    const tsm::TaskReport r = task->run(task->truth(q), q, "truth");
    INFO(tsm::report_to_json(r).dump());
    CHECK(r.success);
    CHECK(r.number("spilled_fraction") < 1e-9);
    CHECK(r.number("poured_fraction") > 0.95);
  }
}

TEST_CASE("a cup moved mid-pour: the trajectory that does not follow it spills", "[sim][pour]") {
  tsm::PourTask task;
  const Eigen::Vector2d before(0.52, -0.05), after(0.6, 0.07);
  tsm::QuerySchedule moved;
  moved.times = {3.2};
  moved.queries = {after};
  const tsm::TaskReport still = task.run(task.truth(before), before, "t", nullptr, &moved);
  CHECK(still.number("spilled_fraction") > 0.5);
  // Stitched oracle: the original pour until 3.2 s, the new cup's afterwards, shows
  // the schedule is applied where the cup is at each time.
  tsm::Trajectory follow = task.truth(before);
  const tsm::Trajectory other = task.truth(after);
  for (Eigen::Index k = 0; k < follow.samples(); ++k)
    if (follow.t(k) >= 3.2) follow.y.row(k) = other.y.row(k);
  const tsm::TaskReport followed = task.run(follow, before, "f", nullptr, &moved);
  CHECK(followed.number("spilled_fraction") < still.number("spilled_fraction"));
}

TEST_CASE("pour input errors", "[sim][pour]") {
  tsm::PourTask task;
  tsm::Trajectory no_tilt = task.truth(Eigen::Vector2d(0.5, 0));
  no_tilt.dof_names = {"x", "y", "z", "angle"};
  CHECK_THROWS_AS(task.run(no_tilt, Eigen::Vector2d(0.5, 0), "n.csv"), tsm::InputError);
  CHECK_THROWS_AS(task.truth(Eigen::Vector3d(1, 2, 3)), tsm::UsageError);
}
