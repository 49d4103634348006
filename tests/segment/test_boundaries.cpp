// SPDX-License-Identifier: BSD-3-Clause
// segment/boundaries: boundary proposals from the geometry of the motion.
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/segment/boundaries.hpp"

TEST_CASE("boundary candidates: the extrema of a sine and the pauses of a stop-and-go path, at their closed-form times",
          "[segment][boundaries]") {
  // y(t) = sin(2 pi t / 4) on [0, 10]: maxima at 1, 5, 9 and minima at 3, 7.
  const std::size_t nodes = 1001;
  const double duration = 10;
  Eigen::MatrixXd y(1, static_cast<Eigen::Index>(nodes));
  for (std::size_t j = 0; j < nodes; ++j) y(0, static_cast<Eigen::Index>(j)) = std::sin(2 * M_PI * 0.01 * j / 4);
  const tsm::BoundaryCandidates sine = tsm::boundary_candidates(y, duration);
  REQUIRE(sine.extrema.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) CHECK(sine.extrema[k] == Approx(1.0 + 2.0 * static_cast<double>(k)).margin(0.011));
  // Its speed |y'| vanishes at the same times.
  REQUIRE(sine.speed_minima.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) CHECK(sine.speed_minima[k] == Approx(sine.extrema[k]).margin(0.011));
  // Two minimum-jerk strokes in the plane, (0,0) -> (1,0) on [0, 4] and (1,0) -> (1,1) on
  // [4, 10]: the speed 30 s^2 (1 - s)^2 / T is 0 only at t = 4 inside, and no coordinate
  // turns back (each is monotone), so no extremum.
  Eigen::MatrixXd path(2, static_cast<Eigen::Index>(nodes));
  auto min_jerk = [](double s) { return s * s * s * (10 - 15 * s + 6 * s * s); };
  for (std::size_t j = 0; j < nodes; ++j) {
    const double t = 0.01 * static_cast<double>(j);
    path.col(static_cast<Eigen::Index>(j)) = t < 4 ? Eigen::Vector2d(min_jerk(t / 4), 0)
                                                  : Eigen::Vector2d(1, min_jerk((t - 4) / 6));
  }
  const tsm::BoundaryCandidates strokes = tsm::boundary_candidates(path, duration);
  CHECK(strokes.extrema.empty());
  REQUIRE(strokes.speed_minima.size() == 1);
  CHECK(strokes.speed_minima[0] == Approx(4.0).margin(0.011));
  // Thinning keeps one of two candidates closer than 2 % of the duration, and none near the ends.
  CHECK(tsm::thin_boundaries({5.0, 0.1, 5.1, 9.95, 3.0}, duration) == std::vector<double>{0, 3.0, 5.0, 10});
}
