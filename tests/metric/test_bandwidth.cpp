// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>

#include "tsm/metric/bandwidth.hpp"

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

TEST_CASE("the rules a metric was made with are read through refined and segmented records", "[metric][bandwidth]") {
  tsm::Metric m;
  m.record = tsm::Json{{"made_by", "segment"},
                       {"input", {{"made_by", "metric-refine"},
                                  {"initial", {{"made_by", "metric-init"}, {"bandwidth", "fixed"}, {"alpha", 0.25},
                                               {"kernel", "local-linear"}}}}}};
  const auto rule = tsm::bandwidth_rule_of(m);
  REQUIRE(rule);
  CHECK(rule->first == tsm::BandwidthRule::fixed);
  CHECK(rule->second == 0.25);
  CHECK(tsm::kernel_rule_of(m) == tsm::Kernel::local_linear);
  m.record["input"]["initial"]["kernel"] = "loo";
  CHECK_FALSE(tsm::kernel_rule_of(m));
  m.record["input"]["initial"].erase("alpha");
  CHECK_FALSE(tsm::bandwidth_rule_of(m));
  m.record = tsm::Json::object();
  CHECK_FALSE(tsm::bandwidth_rule_of(m));
}
