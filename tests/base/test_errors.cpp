// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include "tsm/base/errors.hpp"

TEST_CASE("Eigen's products are blocked for the fixed cache sizes, not the processor's", "[base]") {
  // The blocking sets a long product's order of summation, so the processor's own
  // sizes would make the results machine-dependent (errors.hpp).
  REQUIRE(tsm::eigen_blocking_is_fixed());
  CHECK(Eigen::l1CacheSize() == tsm::eigen_cache_sizes[0]);
  CHECK(Eigen::l2CacheSize() == tsm::eigen_cache_sizes[1]);
  CHECK(Eigen::l3CacheSize() == tsm::eigen_cache_sizes[2]);
  // A product long enough to be blocked still equals the plain sum to rounding.
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(300, 700), b = Eigen::MatrixXd::Random(700, 40);
  Eigen::MatrixXd plain = Eigen::MatrixXd::Zero(300, 40);
  for (Eigen::Index j = 0; j < 40; ++j)
    for (Eigen::Index k = 0; k < 700; ++k) plain.col(j) += a.col(k) * b(k, j);
  CHECK((a * b - plain).cwiseAbs().maxCoeff() <= 1e-12 * plain.cwiseAbs().maxCoeff() * 700);
}
