// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>

#include "support/paper_fixture.hpp"
#include "tsm/learn/refine.hpp"
#include "tsm/segment/segment.hpp"

namespace {
// Gaussian pieces (paper.mk's setting b): with the default kernel choice some pieces
// are local-linear, and comparing their M alone says little (the segmentation issue).
tsm::Metric refined_uniform(int pieces) {
  tsm::MetricInitOptions o;
  o.pieces = pieces;
  o.kernel = tsm::Kernel::gaussian;
  o.shape = tsm::MetricShape::mds;  // the paper's scaled matrices, compared by eq. 5
  const tsm::Metric init = tsm::init_metric(tsm::test::paper_dmps(), o);
  const tsm::LooCost cost(tsm::test::paper_dmps(), init);
  tsm::RefineOptions r;
  r.search.iterations = 500;
  return tsm::refine_metric(init, cost, r).metric;
}
}  // namespace

TEST_CASE("the automatic threshold splits the distances at their widest gap", "[segment]") {
  auto [t, rule] = tsm::automatic_threshold({0.01, 0.02, 1.0, 0.015});
  CHECK(rule == "widest gap");
  CHECK(t == Approx(std::sqrt(0.02 * 1.0)));
  std::tie(t, rule) = tsm::automatic_threshold({0.5, 0.6, 0.7});
  CHECK(t == 0.1);
  CHECK(rule.find("no gap") != std::string::npos);
  std::tie(t, rule) = tsm::automatic_threshold({0.05});
  CHECK(t == 0.1);
}

TEST_CASE("on the paper task, ten uniform pieces segment at t = 3", "[segment][paper]") {
  const tsm::Metric metric = refined_uniform(10);
  tsm::SegmentOptions o;
  o.init.kernel = tsm::Kernel::gaussian;  // relearn as the pieces were made (segment reads it from the record)
  o.init.shape = tsm::MetricShape::mds;
  const tsm::SegmentResult r = tsm::segment(tsm::test::paper_dmps(), metric, o);
  INFO("adjacent distances " << ::Catch::Detail::stringify(r.input_distances) << ", threshold " << r.threshold << ", final " << ::Catch::Detail::stringify(r.final_distances));
  REQUIRE(r.metric.pieces.size() == 2);
  std::cout << "paper task, 10 uniform pieces refined by lbfgs on loo, segment --auto: threshold " << r.threshold
            << ", boundary at t = " << r.metric.pieces[0].t_end << "\n";
  CHECK(r.metric.pieces[0].t_end == Approx(3.0));
  CHECK(r.groups[0] == std::vector<std::size_t>{0, 1, 2, 3, 4, 5});
  CHECK(r.groups[1] == std::vector<std::size_t>{6, 7, 8, 9});
  CHECK(r.merges.size() == 8);
  CHECK(r.metric.record["boundaries"] == tsm::Json::array({3.0}));
  CHECK(r.metric.pieces.back().t_end == 5.0);
}

TEST_CASE("thresholds: 0 merges nothing, a large one merges everything; merging without relearning",
          "[segment]") {
  tsm::MetricInitOptions init;
  init.times = {1.0, 2.5, 4.0};
  const tsm::Metric metric = tsm::init_metric(tsm::test::paper_dmps(), init);
  tsm::SegmentOptions o;
  o.threshold = 0;
  CHECK(tsm::segment(tsm::test::paper_dmps(), metric, o).metric.pieces.size() == 3);
  o.threshold = 10;
  o.relearn = false;
  const tsm::SegmentResult all = tsm::segment(tsm::test::paper_dmps(), metric, o);
  REQUIRE(all.metric.pieces.size() == 1);
  CHECK(all.metric.pieces[0].t_begin == 0);
  CHECK(all.metric.pieces[0].t_end == 5.0);
  CHECK(all.metric.pieces[0].M.trace() == Approx(1.0));
  // The first merge is the closest pair (M_1.0 and M_2.5); the duration-weighted mean
  // of their effective metrics is what remains of them.
  CHECK(all.merges[0].left == 0);
  CHECK(all.merges[0].t_boundary == Approx(1.75));
}
