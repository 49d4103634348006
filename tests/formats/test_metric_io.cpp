// SPDX-License-Identifier: BSD-3-Clause
// formats/metric_io: a metric's provenance as the file's record, and back.
#include <catch2/catch.hpp>

#include "tsm/formats/metric_io.hpp"
#include "tsm/base/errors.hpp"

namespace {
// `m` as a metric file with the record `rec` reads.
tsm::RecordedMetric as_read(tsm::RecordedMetric m, const tsm::Json& rec) {
  m.provenance = tsm::provenance_of_record(rec);
  return m;
}
}  // namespace

TEST_CASE("the rules a metric was made with are read through refined and segmented records", "[formats][metric_io]") {
  tsm::RecordedMetric m;
  tsm::Json rec;
  auto read = [&] { return as_read(m, rec); };
  rec = tsm::Json{{"made_by", "segment"},
                       {"input", {{"made_by", "metric-refine"},
                                  {"initial", {{"made_by", "metric-init"}, {"bandwidth", "fixed"}, {"alpha", 0.25},
                                               {"kernel", "local-linear"}}}}}};
  const auto rule = tsm::bandwidth_rule_of(read());
  REQUIRE(rule);
  CHECK(rule->first == tsm::BandwidthRule::fixed);
  CHECK(rule->second == 0.25);
  CHECK(tsm::kernel_rule_of(read()) == tsm::Kernel::local_linear);
  rec["input"]["initial"]["kernel"] = "loo";
  CHECK_FALSE(tsm::kernel_rule_of(read()));
  rec["input"]["initial"].erase("alpha");
  CHECK_FALSE(tsm::bandwidth_rule_of(read()));
  rec = tsm::Json::object();
  CHECK_FALSE(tsm::bandwidth_rule_of(read()));
}

TEST_CASE("the matrix rule and the pieces whose standardized matrix was chosen, from the record", "[formats][metric_io]") {
  tsm::RecordedMetric m;
  tsm::Json rec;
  auto read = [&] { return as_read(m, rec); };
  m.pieces.resize(2);
  const tsm::Json init{{"made_by", "metric-init"},
                       {"matrix", {"standardized", "mds"}},
                       {"matrix_choice", "nested leave-one-out"}};
  rec = tsm::Json{{"made_by", "metric-refine"}, {"initial", init}};
  CHECK_FALSE(tsm::matrix_rule_of(read()));  // chosen: relearning chooses again
  CHECK(tsm::standardized_by_choice(read()) == std::vector<bool>{true, false});
  // Given, not chosen: the rule is the matrix given, and nothing was chosen.
  rec["initial"].erase("matrix_choice");
  CHECK(tsm::standardized_by_choice(read()).empty());
  rec["initial"]["matrix"] = {"standardized", "standardized"};
  CHECK(tsm::matrix_rule_of(read()) == tsm::MetricShape::standardized);
  rec["initial"]["matrix"] = {"mds", "mds"};
  CHECK(tsm::matrix_rule_of(read()) == tsm::MetricShape::mds);
  rec["initial"].erase("matrix");  // a record from before the choice: mds
  CHECK(tsm::matrix_rule_of(read()) == tsm::MetricShape::mds);
  // A record whose pieces are not these (a segmentation merged some): nothing to say.
  rec = tsm::Json{{"made_by", "segment"}, {"input", init}};
  m.pieces.resize(1);
  CHECK(tsm::standardized_by_choice(read()).empty());
  rec = tsm::Json::object();
  CHECK_FALSE(tsm::matrix_rule_of(read()));
}

TEST_CASE("a record read from a file is written back as it was, and metric-init's rules survive the trip", "[formats][metric_io]") {
  // A record no version of tsm writes (by hand, or by a later version) loses nothing.
  const tsm::Json foreign{{"made_by", "my-lab-script"}, {"z", 1}, {"a", {{"nested", true}}}};
  CHECK(tsm::record_json(tsm::provenance_of_record(foreign)) == foreign);
  CHECK(tsm::record_json(tsm::provenance_of_record(tsm::Json::object())).empty());
  CHECK(tsm::record_json(tsm::MetricProvenance{}).empty());

  // metric-init's own step: written, read back, the rules are the ones it made it with.
  tsm::InitStep step;
  step.rules.bandwidth = tsm::BandwidthRule::fixed;
  step.rules.alpha = 0.5;
  step.rules.kernel = tsm::Kernel::local_linear;
  step.rules.matrix = {tsm::MetricShape::standardized, tsm::MetricShape::mds};
  step.rules.matrix_chosen = true;
  step.nested = true;
  step.fit_residual = {0.25, 0.125};
  tsm::MetricProvenance made;
  made.init = step.rules;
  made.made = std::make_shared<tsm::InitStep>(step);
  const tsm::Json record = tsm::record_json(made);
  CHECK(record.dump() ==
        R"({"made_by":"metric-init","method":"classical multidimensional scaling of mean squared trajectory distances",)"
        R"("bandwidth":"fixed","alpha":0.5,"matrix":["standardized","mds"],"choice":"nested leave-one-out",)"
        R"("matrix_choice":"nested leave-one-out","kernel":"local-linear","fit_residual":[0.25,0.125]})");
  const tsm::MetricProvenance back = tsm::provenance_of_record(record);
  REQUIRE(back.init);
  CHECK(back.init->bandwidth == tsm::BandwidthRule::fixed);
  CHECK(back.init->alpha == 0.5);
  CHECK(back.init->kernel == tsm::Kernel::local_linear);
  CHECK_FALSE(back.init->kernels_chosen);
  CHECK(back.init->matrix == step.rules.matrix);
  CHECK(back.init->matrix_chosen);
  CHECK(tsm::record_json(back) == record);
}

TEST_CASE("a provenance step the file has no form for is refused, not dropped", "[formats][metric_io]") {
  struct Unknown : tsm::ProvenanceStep {};
  tsm::MetricProvenance p;
  p.made = std::make_shared<Unknown>();
  CHECK_THROWS_AS(tsm::record_json(p), tsm::RunError);
}
