// SPDX-License-Identifier: BSD-3-Clause
// dmp/normalized_rollouts: every demonstration on one grid of normalized time,
// against the plain rollout at the same times and against differences of itself.
#include <catch2/catch.hpp>
#include <cmath>

#include "support/paper_fixture.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/base/errors.hpp"

TEST_CASE("node j of demonstration i is its rollout at t0 + tau j / (nodes - 1)", "[dmp][normalized]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const std::size_t nodes = 101;
  const tsm::NormalizedRollouts r = tsm::normalized_rollouts(set, nodes);
  REQUIRE(r.nodes == nodes);
  REQUIRE(r.demos == static_cast<Eigen::Index>(set.dmps.size()));
  REQUIRE(r.positions.cols() == r.demos * static_cast<Eigen::Index>(nodes));
  for (std::size_t i = 0; i < set.dmps.size(); ++i) {
    const tsm::Dmp& dmp = set.dmps[i];
    const Eigen::VectorXd times =
        Eigen::VectorXd::LinSpaced(static_cast<Eigen::Index>(nodes), dmp.t0, dmp.t0 + dmp.duration);
    const Eigen::MatrixXd plain = tsm::rollout_positions(set.formulation, dmp, {}, times);
    const double scale = plain.cwiseAbs().maxCoeff();
    for (std::size_t j = 0; j < nodes; ++j) {
      INFO(dmp.id << ", node " << j);
      // Both RK4 with the same sub-step bound over the same intervals.
      CHECK(std::fabs(r.node_positions(j)(0, static_cast<Eigen::Index>(i)) - plain(static_cast<Eigen::Index>(j), 0)) <=
            1e-9 * scale);
    }
    // The slopes dy/ds against fourth-order central differences of the positions on a
    // finer grid (error h^4 y^(5) / 30 with h = 1/2000).
    const std::size_t fine = 2001;
    const tsm::NormalizedRollouts f = tsm::normalized_rollouts(set, fine);
    const double h = 1.0 / static_cast<double>(fine - 1);
    const auto c = static_cast<Eigen::Index>(i);
    for (std::size_t j = 100; j + 100 < fine; j += 100) {
      const double numeric = (-f.node_positions(j + 2)(0, c) + 8 * f.node_positions(j + 1)(0, c) -
                              8 * f.node_positions(j - 1)(0, c) + f.node_positions(j - 2)(0, c)) / (12 * h);
      INFO(dmp.id << ", fine node " << j);
      CHECK(f.node_slopes(j)(0, c) == Approx(numeric).margin(1e-6 * scale));
    }
  }
}

TEST_CASE("only the flagged demonstrations are rolled out; the others stay zero", "[dmp][normalized]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  std::vector<bool> only(set.dmps.size(), false);
  only[2] = only[7] = true;
  const tsm::NormalizedRollouts all = tsm::normalized_rollouts(set, 51), some = tsm::normalized_rollouts(set, 51, only);
  for (std::size_t j = 0; j < 51; ++j)
    for (std::size_t i = 0; i < set.dmps.size(); ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      if (only[i]) {
        CHECK(some.node_positions(j)(0, c) == all.node_positions(j)(0, c));
        CHECK(some.node_slopes(j)(0, c) == all.node_slopes(j)(0, c));
      } else {
        CHECK(some.node_positions(j)(0, c) == 0);
        CHECK(some.node_slopes(j)(0, c) == 0);
      }
    }
  CHECK(all.error_weights.size() == 0);  // no transport: every error counts as it is
}

TEST_CASE("without_demo: the set's rollouts less one demonstration are the rollouts of the set without it", "[dmp][normalized]") {
  // What the nested check's folds share (refine.cpp): bit for bit, for the first,
  // a middle and the last demonstration.
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::NormalizedRollouts all = tsm::normalized_rollouts(set, 51);
  for (const std::size_t j : {std::size_t{0}, std::size_t{7}, set.dmps.size() - 1}) {
    tsm::DmpSet others = set;
    others.dmps.erase(others.dmps.begin() + static_cast<std::ptrdiff_t>(j));
    const tsm::NormalizedRollouts expected = tsm::normalized_rollouts(others, 51);
    const tsm::NormalizedRollouts got = tsm::without_demo(all, static_cast<Eigen::Index>(j));
    INFO("without demonstration " << j);
    CHECK(got.demos == expected.demos);
    CHECK(got.nodes == expected.nodes);
    CHECK(got.positions == expected.positions);
    CHECK(got.slopes == expected.slopes);
  }
  CHECK_THROWS_AS(tsm::without_demo(all, all.demos), tsm::UsageError);
  tsm::NormalizedRollouts weighted = all;
  weighted.error_weights = Eigen::VectorXd::Ones(all.demos);
  CHECK_THROWS_AS(tsm::without_demo(weighted, 0), tsm::UsageError);
}

TEST_CASE("on several threads the rollouts are the same to the bit, and a failure names the first failing demonstration",
          "[dmp][normalized]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::NormalizedRollouts one = tsm::normalized_rollouts(set, 201);
  for (int threads : {2, 3, 64}) {
    const tsm::NormalizedRollouts many = tsm::normalized_rollouts(set, 201, {}, threads);
    INFO(threads << " threads");
    CHECK(many.positions == one.positions);
    CHECK(many.slopes == one.slopes);
  }
  // Weights of 1e308 overflow the rollout of demonstrations 3 and 5: demonstration 3's
  // error, as one thread would throw it, whichever thread got there first.
  tsm::DmpSet bad = set;
  for (std::size_t i : {std::size_t{3}, std::size_t{5}}) bad.dmps[i].weights.setConstant(1e308);
  for (int threads : {1, 2, 8}) {
    INFO(threads << " threads");
    CHECK_THROWS_WITH(tsm::normalized_rollouts(bad, 51, {}, threads),
                      Catch::Matchers::StartsWith("demonstration " + set.dmps[3].id + ": its rollout overflows a double"));
  }
}

TEST_CASE("streamed rollouts: each node, once waited for, is normalized_rollouts' to the bit, its speed the max over "
          "the demonstrations", "[dmp][normalized][streamed]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const std::size_t nodes = 301;
  const tsm::NormalizedRollouts whole = tsm::normalized_rollouts(set, nodes);
  const auto demos = static_cast<Eigen::Index>(set.dmps.size());
  for (int threads : {1, 2, 5}) {
    INFO(threads << " threads");
    const tsm::StreamedRollouts streamed(set, nodes, threads);
    Eigen::VectorXd speed(whole.positions.rows());
    bool all_same = true;
    for (std::size_t j = 0; j < nodes; ++j) {
      streamed.wait(j);  // node j only: later ones may still be being written
      all_same = all_same && streamed.rollouts().node_positions(j) == whole.node_positions(j) &&
                 streamed.rollouts().node_slopes(j) == whole.node_slopes(j);
      streamed.speed(j, speed);
      Eigen::VectorXd expected = Eigen::VectorXd::Zero(speed.size());
      for (Eigen::Index i = 0; i < demos; ++i)
        expected = expected.cwiseMax(whole.node_slopes(j).col(i).cwiseAbs() / set.dmps[static_cast<std::size_t>(i)].duration);
      all_same = all_same && speed == expected;
    }
    CHECK(all_same);
    CHECK(streamed.finished());
  }
}

TEST_CASE("streamed rollouts: a rollout that overflows is waiting's error; destroyed early, the workers stop",
          "[dmp][normalized][streamed]") {
  tsm::DmpSet bad = tsm::test::paper_dmps();
  bad.dmps[3].weights.setConstant(1e308);
  const tsm::StreamedRollouts streamed(bad, 51, 2);
  CHECK_THROWS_WITH(streamed.wait(50),
                    Catch::Matchers::StartsWith("demonstration " + bad.dmps[3].id + ": its rollout overflows a double"));
  // Destroyed at once, long before its last node: the destructor stops the workers
  // and joins them (under the sanitizers: nothing written after the result is freed).
  { const tsm::StreamedRollouts big(tsm::test::paper_dmps(), 100001, 2); }
  CHECK_THROWS_AS(tsm::StreamedRollouts(tsm::test::paper_dmps(), 1, 1), tsm::UsageError);
}
