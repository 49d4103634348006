// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "tsm/metric/bandwidth.hpp"
#include "tsm/base/stats.hpp"

TEST_CASE("bandwidth rule names round-trip, and nothing else is a name", "[metric][bandwidth]") {
  for (tsm::BandwidthRule r :
       {tsm::BandwidthRule::loo, tsm::BandwidthRule::nearest, tsm::BandwidthRule::paper, tsm::BandwidthRule::fixed})
    CHECK(tsm::bandwidth_rule_from_name(tsm::bandwidth_rule_name(r)) == r);
  CHECK_FALSE(tsm::bandwidth_rule_from_name("0.5"));
  CHECK_FALSE(tsm::bandwidth_rule_from_name("Loo"));
}

TEST_CASE("the nearest rule is 1 / the median nearest squared distance, by hand", "[metric][bandwidth]") {
  // Points on a line at 0, 1, 3, 7 with M = 1: nearest squared distances 1, 1, 4, 16,
  // median (1 + 4) / 2 = 2.5. A duplicate of 0 is not distinct from it.
  Eigen::MatrixXd q(5, 1);
  q << 0, 1, 3, 7, 0;
  const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(1, 1);
  // With the duplicate: 1, 1, 4, 16, 1 -> median 1.
  CHECK(tsm::nearest_bandwidth(q.topRows(4), M, 1e-9) == Approx(1 / 2.5));
  CHECK(tsm::nearest_bandwidth(q, M, 1e-9) == Approx(1.0));
  CHECK(tsm::nearest_bandwidth(Eigen::MatrixXd::Zero(3, 1), M, 1e-9) == 0.0);
}
