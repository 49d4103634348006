// SPDX-License-Identifier: BSD-3-Clause
// A task without sub-tasks on real data: one LASA handwriting shape (seven strokes of
// one letter, the start point the query) through the pipeline a new user runs
// (dmp-fit's defaults, metric-init --pieces 10, metric-refine, segment) is one
// segment. Skipped (exit 77) without the data.
#include <catch2/catch.hpp>

#include "support/lasa.hpp"

#include <algorithm>

#include "tsm/dmp/fit.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/segment/segment.hpp"

TEST_CASE("one LASA shape, no sub-tasks: one segment by default", "[lasa][segment]") {
  // CShape: no piece of it has a meaningless metric, so the threshold alone decides.
  const tsm::Dataset data = tsm::load_dataset(tsm::test::lasa_dir() + "/CShape/dataset.json");
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
  tsm::MetricInitOptions init;
  init.pieces = 10;
  const tsm::RecordedMetric m0 = tsm::init_metric(set, init);
  const tsm::RecordedMetric m1 = tsm::refine_metric(m0, tsm::LooCost(set, m0), tsm::RefineOptions{}).metric;
  const tsm::SegmentResult r = tsm::segment(set, m1, tsm::SegmentOptions{});
  INFO("adjacent distances " << ::Catch::Detail::stringify(r.input_distances));
  CHECK(r.meaningless.empty());
  CHECK(r.metric.pieces.size() == 1);
  CHECK(*std::max_element(r.input_distances.begin(), r.input_distances.end()) < tsm::SegmentOptions::default_threshold);
}

int main(int argc, char** argv) {
  return tsm::test::lasa_main(argc, argv, "the LASA segmentation test");
}
