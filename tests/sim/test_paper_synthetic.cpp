// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/formats/task_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/sim/paper_synthetic.hpp"
#include "tsm/sim/task.hpp"

TEST_CASE("the shipped paper-synthetic task has the paper's 15 demonstrations", "[sim][paper]") {
  const auto task = tsm::load_task(TSM_SOURCE_DIR "/data/tasks/paper-synthetic.yaml");
  REQUIRE(task->type() == "paper-synthetic");
  CHECK(task->query_names() == std::vector<std::string>{"h", "v"});
  const auto demos = task->demonstrations(1);
  REQUIRE(demos.size() == 15);
  CHECK(demos.front().entry.id == "h3-v1");
  CHECK(demos[1].entry.id == "h3-v2");  // the grid's first variable outermost
  CHECK(demos[3].entry.id == "h5-v1");
  CHECK(task->query_range() == std::vector<std::pair<double, double>>{{3, 11}, {1, 3}});
  CHECK(demos.back().entry.id == "h11-v3");
  for (const auto& d : demos) {
    const double h = d.entry.query(0), v = d.entry.query(1);
    REQUIRE(d.trajectory.samples() == 501);
    CHECK(d.trajectory.t(500) == 5.0);
    // The formula of the paper, section IV, written out.
    CHECK(d.trajectory.y(100, 0) == Approx(h));                                 // t = 1: the bump's peak
    CHECK(d.trajectory.y(300, 0) == Approx(h * std::exp(-4 / 1.2)));            // t = 3: no reach yet
    CHECK(d.trajectory.y(500, 0) == Approx(h * std::exp(-16 / 1.2) + 0.2 * h * v));
  }
}

TEST_CASE("ground truth for any query, and its errors", "[sim][paper]") {
  tsm::PaperSyntheticTask task;
  const tsm::Trajectory truth = task.truth(Eigen::Vector2d(6, 2.5));
  CHECK(truth.y(400, 0) == Approx(6 * std::exp(-9 / 1.2) + 0.1 * 6 * 2.5 * 1.0));
  CHECK_THROWS_AS(task.truth(Eigen::Vector3d(1, 2, 3)), tsm::UsageError);
  task.sampling_step = 0.3;  // 5 / 0.3 is not whole: the last sample is still t = 5
  const Eigen::VectorXd t = task.times();
  CHECK(t(t.size() - 1) == 5.0);
  CHECK(t(t.size() - 2) == Approx(4.8));
}

