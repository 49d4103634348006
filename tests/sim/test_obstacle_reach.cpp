// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "tsm/formats/task_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/sim/obstacle_reach.hpp"
#include "tsm/formats/report_io.hpp"
#include "tsm/sim/task.hpp"

TEST_CASE("segment to box distance equals a dense search", "[sim][obstacle]") {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  const tsm::Box box{Eigen::Vector3d(-0.2, -0.1, -0.3), Eigen::Vector3d(0.3, 0.1, 0.2)};
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    double dense = 1e9;
    for (int i = 0; i <= 20000; ++i) {
      const Eigen::Vector3d p = a + (b - a) * (i / 20000.0);
      dense = std::min(dense, (p.cwiseMax(box.low).cwiseMin(box.high) - p).norm());
    }
    const double exact = tsm::segment_box_distance(a, b, box);
    REQUIRE(exact <= dense + 1e-12);
    REQUIRE(exact >= dense - 1e-4 * (b - a).norm());
  }
}

TEST_CASE("the oracle clears the box and reaches at speed v on the whole query range", "[sim][obstacle]") {
  const auto task = tsm::load_task(TSM_SOURCE_DIR "/data/tasks/obstacle-reach.yaml");
  for (double h : {0.05, 0.12, 0.25})
    for (double v : {0.05, 0.09, 0.15}) {
      const Eigen::Vector2d q(h, v);
      const tsm::TaskReport r = task->run(task->truth(q), q, "truth");
      INFO("h " << h << " v " << v << ": " << tsm::report_to_json(r).dump());
      CHECK(r.success);
      CHECK(r.number("min_clearance") > 0.02);
      CHECK(r.number("speed_error") < 1e-6);
      CHECK(r.number("reach_error") < 1e-5);
    }
  const auto demos = task->demonstrations(7);
  CHECK(demos.size() == 15);
  // Teaching noise: the demonstrations differ from the oracle, but not at their ends.
  const tsm::Trajectory oracle = task->truth(demos[4].entry.query);
  CHECK((demos[4].trajectory.y - oracle.y).cwiseAbs().maxCoeff() > 1e-4);
  CHECK((demos[4].trajectory.y.row(0) - oracle.y.row(0)).norm() < 1e-12);
  CHECK(task->demonstrations(7)[4].trajectory.y == demos[4].trajectory.y);  // seeded
}

TEST_CASE("a path through the box is a collision and a failure", "[sim][obstacle]") {
  tsm::ObstacleReachTask task;
  const Eigen::Vector2d high(0.25, 0.1);
  const tsm::Trajectory low_path = task.truth(Eigen::Vector2d(0.0001, 0.1));  // skims the table, not the box top
  tsm::Trajectory through = task.truth(high);
  for (Eigen::Index k = 0; k < through.samples(); ++k) through.y(k, 2) = low_path.y(k, 2) - 0.25;
  const tsm::TaskReport r = task.run(through, high, "through.csv");
  CHECK(std::get<bool>(r.measure("collision")));
  CHECK(!r.success);
  CHECK(r.cost >= 1.0);
  CHECK_THROWS_AS(task.run(through, Eigen::Vector3d(1, 2, 3), "x"), tsm::UsageError);
}
