// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <iostream>

#include "support/paper_fixture.hpp"
#include "support/two_phase_fixture.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/formats/task_io.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/segment/segment.hpp"
#include "tsm/sim/task.hpp"

namespace {
// Gaussian pieces (paper.mk's setting b): with the default kernel choice some pieces
// are local-linear, and comparing their M alone says little (the segmentation issue).
tsm::RecordedMetric refined_uniform(int pieces) {
  tsm::MetricInitOptions o;
  o.pieces = pieces;
  o.kernel = tsm::Kernel::gaussian;
  o.shape = tsm::MetricShape::mds;  // the paper's scaled matrices, compared by eq. 5
  const tsm::RecordedMetric init = tsm::init_metric(tsm::test::paper_dmps(), o);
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
  const tsm::RecordedMetric metric = refined_uniform(10);
  tsm::SegmentOptions o;
  o.init.kernel = tsm::Kernel::gaussian;  // relearn as the pieces were made (segment reads it from the record)
  o.init.shape = tsm::MetricShape::mds;
  const tsm::SegmentResult r = tsm::segment(tsm::test::paper_dmps(), metric, o);
  INFO("adjacent distances " << ::Catch::Detail::stringify(r.input_distances) << ", threshold " << r.threshold << ", final " << ::Catch::Detail::stringify(r.final_distances));
  REQUIRE(r.metric.pieces.size() == 2);
  std::cout << "paper task, 10 uniform pieces refined by lbfgs on loo, segment (default threshold): threshold " << r.threshold
            << ", boundary at t = " << r.metric.pieces[0].t_end << " (merged at " << r.merged_boundaries.at(0) << ")\n";
  // Merged at the grid's 3.0; the search moves it to where the h-only metric stops
  // explaining the demonstrations: the v term 0.1 h v (t - 3) grows from 0 at t = 3.
  CHECK(r.merged_boundaries == std::vector<double>{3.0});
  CHECK(r.metric.pieces[0].t_end >= 3.0);
  CHECK(r.metric.pieces[0].t_end <= 3.15);
  CHECK(r.groups[0] == std::vector<std::size_t>{0, 1, 2, 3, 4, 5});
  CHECK(r.groups[1] == std::vector<std::size_t>{6, 7, 8, 9});
  CHECK(r.merges.size() == 8);
  CHECK(tsm::record_json(r.metric.provenance)["boundaries"] == tsm::Json::array({r.metric.pieces[0].t_end}));
  CHECK(tsm::record_json(r.metric.provenance)["merged_boundaries"] == tsm::Json::array({3.0}));
  CHECK(r.metric.pieces.back().t_end == 5.0);
  // The boundary's evidence: its distance, and what merging it would do held out.
  REQUIRE(r.boundary_evidence.size() == 1);
  CHECK(r.boundary_evidence[0].boundary == r.metric.pieces[0].t_end);
  CHECK_FALSE(r.boundary_evidence[0].merged);
  const tsm::Json evidence = tsm::record_json(r.metric.provenance)["boundary_evidence"][0];
  CHECK(evidence["distance"].get<double>() == r.final_distances[0]);
  CHECK(evidence["distance"].get<double>() >= o.default_threshold);
  CHECK(evidence["merged_p"].get<double>() == r.boundary_evidence[0].p);
}

TEST_CASE("thresholds: 0 merges nothing, a large one merges everything; merging without relearning",
          "[segment]") {
  tsm::MetricInitOptions init;
  init.times = {1.0, 2.5, 4.0};
  const tsm::RecordedMetric metric = tsm::init_metric(tsm::test::paper_dmps(), init);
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

TEST_CASE("the boundary search moves a boundary off the grid to where the sub-tasks change", "[segment]") {
  // The sub-tasks change at t = 2 (the lift depends on a, the wave on b). Two pieces
  // cut at 1.6, each with the metric of its sub-task (a alone, b alone): the search
  // between the pieces' midpoints (0.8 and 2.8) must find the change, where the lift's
  // bump and the wave's window are both small (below 2 % of their peaks within 0.1 s).
  const tsm::DmpSet& set = tsm::test::two_phase_dmps();
  tsm::RecordedMetric metric;
  metric.query_names = {"a", "b"};
  metric.duration = 4;
  for (int k = 0; k < 2; ++k) {
    tsm::MetricPiece p;
    p.t_begin = k == 0 ? 0.0 : 1.6;
    p.t_end = k == 0 ? 1.6 : 4.0;
    p.M = Eigen::Matrix2d::Zero();
    p.M(k, k) = 1;
    p.alpha = 300;
    p.kernel = tsm::Kernel::local_linear;
    p.ridge = 0.01;
    metric.pieces.push_back(p);
  }
  const tsm::LeaveOneOut loo(set, tsm::loo_rollouts(set, tsm::loo_nodes(metric.duration), metric.bindings), metric.duration);
  const std::vector<double> moved = tsm::searched_boundaries(loo, metric);
  REQUIRE(moved.size() == 1);
  std::cout << "two-sub-task task, boundary 1.6 searched: " << moved[0] << "\n";
  CHECK(moved[0] > 1.9);
  CHECK(moved[0] < 2.1);
}

TEST_CASE("segment searches the boundaries and relearns the pieces, unless told not to", "[segment]") {
  const tsm::DmpSet& set = tsm::test::two_phase_dmps();
  tsm::MetricInitOptions init;
  init.times = {0.3, 2.3, 3.5};  // boundaries at 1.3 (well before the change at 2) and 2.9
  const tsm::RecordedMetric metric = tsm::init_metric(set, init);
  tsm::SegmentOptions o;
  o.threshold = 0.5;  // same-variable pieces are closer than this, different ones far
  const tsm::SegmentResult searched = tsm::segment(set, metric, o);
  INFO("adjacent distances " << ::Catch::Detail::stringify(searched.input_distances));
  REQUIRE(searched.metric.pieces.size() == 2);
  REQUIRE(searched.merged_boundaries.size() == 1);
  CHECK(searched.merged_boundaries[0] == Approx(1.3));
  CHECK(searched.metric.pieces[0].t_end == searched.metric.pieces[1].t_begin);
  // The search finds the change at 2 s (near it both sub-tasks' signals are small: the
  // lift's bump 1 % of its peak at 2.1 s, the wave's window 2.5 %).
  CHECK(std::abs(searched.metric.pieces[0].t_end - 2.0) < 0.15);
  CHECK(tsm::record_json(searched.metric.provenance)["merged_boundaries"].size() == 1);
  // Kept because significantly and materially better (ModelSelector: a signed-rank test
  // on the demonstrations' held-out RMSE, and a gain above 1 % of it).
  REQUIRE(searched.search_gain);
  CHECK(searched.search_kept);
  CHECK(*searched.search_gain > 0.01 * std::sqrt(*searched.search_cost_merged));
  CHECK(tsm::record_json(searched.metric.provenance)["boundary_search"]["kept"].get<std::string>().rfind("searched", 0) == 0);
  o.boundary_search = false;
  const tsm::SegmentResult grid = tsm::segment(set, metric, o);
  REQUIRE(grid.metric.pieces.size() == 2);
  CHECK(grid.metric.pieces[0].t_end == searched.merged_boundaries[0]);
  CHECK(grid.merged_boundaries.empty());
  CHECK_FALSE(tsm::record_json(grid.metric.provenance).contains("merged_boundaries"));
  // Both pieces learned again over their new ranges (the grid's are the merges' own).
  CHECK(searched.metric.pieces[0].alpha != grid.metric.pieces[0].alpha);
  CHECK(searched.metric.pieces[1].alpha != grid.metric.pieces[1].alpha);
}

TEST_CASE("a searched boundary that gains what does not matter is not taken", "[segment]") {
  // The grid's boundary at 1.7, close to the change at 2: the search moves it to about
  // 2, and the held-out RMSE falls, but by about 0.1 % of it, short of the 1 % a change
  // of layout must gain: the merged layout stands.
  const tsm::DmpSet& set = tsm::test::two_phase_dmps();
  tsm::MetricInitOptions init;
  init.times = {0.9, 2.5, 3.5};
  tsm::SegmentOptions o;
  o.threshold = 0.5;
  const tsm::SegmentResult r = tsm::segment(set, tsm::init_metric(set, init), o);
  REQUIRE(r.metric.pieces.size() == 2);
  REQUIRE(r.searched_boundaries.size() == 1);
  CHECK(std::abs(r.searched_boundaries[0] - 2.0) < 0.15);
  REQUIRE(r.search_gain);
  CHECK(*r.search_gain > 0);
  CHECK(*r.search_gain < 0.01 * std::sqrt(*r.search_cost_merged));
  CHECK_FALSE(r.search_kept);
  CHECK(r.metric.pieces[0].t_end == Approx(1.7));
  CHECK(tsm::record_json(r.metric.provenance)["boundary_search"]["kept"].get<std::string>().rfind("merged", 0) == 0);
}

namespace {
// No sub-tasks: every demonstration is one function of time scaled by a nonlinear
// function of its query, y_d(t) = g(a, b) f_d(t), so what the query does is the same at
// every time (a metric on (a, b) that orders g), only its size changes.
const tsm::DmpSet& structure_free_dmps() {
  static const tsm::DmpSet set = [] {
    tsm::Dataset data;
    data.query_names = {"a", "b"};
    data.dof_names = {"x", "y"};
    for (int i = 0; i < 16; ++i) {
      const double a = 0.2 * (i % 4) + 0.013 * i, b = 0.25 * (i / 4) - 0.01 * (i % 3);
      const double g = 1 + a + 0.5 * b + 0.4 * a * b;
      tsm::Demonstration d;
      d.id = "d" + std::to_string(i);
      d.query = Eigen::Vector2d(a, b);
      d.trajectory.dof_names = data.dof_names;
      d.trajectory.t = Eigen::VectorXd::LinSpaced(201, 0, 4);
      d.trajectory.y.resize(201, 2);
      for (int k = 0; k < 201; ++k) {
        const double s = d.trajectory.t(k) / 4;
        d.trajectory.y(k, 0) = g * std::sin(M_PI * s) * (1 + s);
        d.trajectory.y(k, 1) = g * (1 - std::cos(2 * M_PI * s));
      }
      data.demos.push_back(d);
    }
    return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
  }();
  return set;
}
}  // namespace

TEST_CASE("held-out merges: one segment where nothing changes, the sub-tasks' boundary where it does",
          "[segment][pipeline]") {
  tsm::SegmentOptions o;
  o.threshold = 0;  // no merges by distance: the held-out test alone decides
  o.heldout_merge = true;
  tsm::MetricInitOptions init;
  init.pieces = 4;
  // Local-linear pieces. With local-quadratic among the kernels, the wave's two
  // halves (its frequency grows with b, so that the blend's error under one metric
  // changes along it) are better apart by 3.5e-4 RMSE, significantly (p 0.025), and the
  // merge at 3 s is refused: the structure this test is about is the lift's and the
  // wave's, which either kernel sees.
  init.kernel = tsm::Kernel::local_linear;
  {
    const tsm::DmpSet& set = structure_free_dmps();
    const tsm::SegmentResult r = tsm::segment(set, tsm::init_metric(set, init), o);
    INFO("rounds " << tsm::record_json(r.metric.provenance)["heldout_merges"].dump());
    CHECK(r.metric.pieces.size() == 1);
    REQUIRE(r.heldout_rounds.size() == 3);  // three merges made, one a round, then none left to try
    for (const auto& round : r.heldout_rounds)
      CHECK(std::count_if(round.begin(), round.end(), [](const tsm::HeldoutTrial& t) { return t.merged; }) == 1);
  }
  {
    // The two sub-tasks change at t = 2 (lift on a, wave on b): the merge across it
    // is refused in every round; the pieces within each sub-task merge (at 1 s and at
    // 3 s), so the two sub-tasks are what is left.
    const tsm::DmpSet& set = tsm::test::two_phase_dmps();
    const tsm::SegmentResult r = tsm::segment(set, tsm::init_metric(set, init), o);
    INFO("rounds " << tsm::record_json(r.metric.provenance)["heldout_merges"].dump());
    REQUIRE(r.metric.pieces.size() == 2);
    CHECK(r.metric.pieces[0].t_end == 2.0);
    std::vector<double> merged;
    for (const auto& round : r.heldout_rounds)
      for (const tsm::HeldoutTrial& t : round)
        if (t.merged) merged.push_back(t.boundary);
    std::sort(merged.begin(), merged.end());
    CHECK(merged == std::vector<double>{1.0, 3.0});
    // Never merged; significantly worse once it is the last pair left to try (in the
    // first round a merge across it was not worse, but the merge at 3 s came first).
    for (const auto& round : r.heldout_rounds)
      for (const tsm::HeldoutTrial& t : round)
        if (t.boundary == 2.0) CHECK_FALSE(t.merged);
    REQUIRE(r.heldout_rounds.back().size() == 1);
    CHECK(r.heldout_rounds.back()[0].boundary == 2.0);
    CHECK(r.heldout_rounds.back()[0].p < 0.05);
  }
  // Off (the default), the same threshold keeps every piece.
  o.heldout_merge = false;
  CHECK(tsm::segment(structure_free_dmps(), tsm::init_metric(structure_free_dmps(), init), o).metric.pieces.size() == 4);
}

TEST_CASE("a piece whose metric means nothing states no preference: it merges first, and the record says so",
          "[segment]") {
  tsm::MetricInitOptions init;
  init.pieces = 4;
  init.kernel = tsm::Kernel::gaussian;
  init.shape = tsm::MetricShape::mds;
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::RecordedMetric metric = tsm::init_metric(set, init);
  // The median squared distance written out (every pair of the 15 queries), under v only.
  const Eigen::Matrix2d v_only = (Eigen::Matrix2d() << 0, 0, 0, 1).finished();
  std::vector<double> d2;
  for (std::size_t i = 0; i < set.dmps.size(); ++i)
    for (std::size_t j = i + 1; j < set.dmps.size(); ++j) {
      const Eigen::VectorXd e = set.dmps[i].query - set.dmps[j].query;
      if (e.dot(v_only * e) > 0) d2.push_back(e.dot(v_only * e));
    }
  std::nth_element(d2.begin(), d2.begin() + static_cast<std::ptrdiff_t>(d2.size() / 2), d2.end());
  const double median = d2[d2.size() / 2];  // an odd count of positive pairs: 75 (pairs in v over 15 queries)
  REQUIRE(d2.size() % 2 == 1);
  // Piece 0 depends on v alone, where the others depend on h: eq. 5 puts it far away.
  metric.pieces[0].M = v_only;
  metric.pieces[0].alpha = 0.02 / median;  // the kernel's exponent at the median pair: 0.02
  CHECK_FALSE(tsm::meaningless_pieces(set, metric)[0]);
  tsm::SegmentOptions o;
  o.relearn = false;
  o.boundary_search = false;
  {
    const tsm::SegmentResult r = tsm::segment(set, metric, o);
    REQUIRE(r.input_distances[0] > o.default_threshold);
    CHECK(r.meaningless.empty());
    CHECK(r.metric.pieces.size() >= 2);
    CHECK(r.metric.pieces[0].t_end == metric.pieces[0].t_end);  // its boundary stays
  }
  metric.pieces[0].alpha = 0.005 / median;  // 0.005: every kernel value within 0.5 % of every other
  REQUIRE(tsm::meaningless_pieces(set, metric) == std::vector<bool>{true, false, false, false});
  const tsm::SegmentResult r = tsm::segment(set, metric, o);
  CHECK(r.input_distances[0] > o.default_threshold);  // eq. 5 as it is, in the record
  CHECK(r.meaningless == std::vector<std::size_t>{0});
  REQUIRE_FALSE(r.merges.empty());
  CHECK(r.merges[0].left == 0);
  CHECK(r.merges[0].meaningless);
  CHECK(tsm::record_json(r.metric.provenance)["meaningless_pieces"] == tsm::Json::array({0}));
  CHECK(tsm::record_json(r.metric.provenance)["merges"][0]["why"].get<std::string>().find("meaningless") != std::string::npos);
}

TEST_CASE("no sub-tasks in a 7-joint reach: one segment by default", "[segment][pipeline]") {
  // simulate-lwr's reach executed by the robot: its 7 joint angles, the target as the
  // query, through the pipeline a new user runs (metric-init --pieces 10, metric-refine).
  const auto task = tsm::load_task(TSM_SOURCE_DIR "/data/tasks/reach.yaml");
  tsm::Dataset data;
  data.query_names = task->query_names();
  for (const tsm::GeneratedDemo& g : task->demonstrations(1)) {
    tsm::Demonstration d;
    d.id = g.entry.id;
    d.query = g.entry.query;
    task->run(g.trajectory, d.query, "demo.csv", &d.trajectory);
    data.dof_names = d.trajectory.dof_names;
    data.demos.push_back(d);
  }
  REQUIRE(data.dof_names.size() == 7);
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
  tsm::MetricInitOptions init;
  init.pieces = 10;
  const tsm::RecordedMetric m0 = tsm::init_metric(set, init);
  const tsm::RecordedMetric m1 = tsm::refine_metric(m0, tsm::LooCost(set, m0), tsm::RefineOptions{}).metric;
  tsm::SegmentOptions o;
  const tsm::SegmentResult r = tsm::segment(set, m1, o);
  INFO("adjacent distances " << ::Catch::Detail::stringify(r.input_distances));
  CHECK(r.metric.pieces.size() == 1);
  // Below the threshold from the start (the widest gap, the rule before, cut where the
  // joints' metric turns as the arm starts: scripts/segment_eval.py --segment-args=--widest-gap).
  CHECK(*std::max_element(r.input_distances.begin(), r.input_distances.end()) < o.default_threshold);
}

TEST_CASE("segment's relearning chooses the kernels again as the input metric's record says metric-init chose them",
          "[segment]") {
  // metric-init's defaults choose each piece's kernel (record: kernel loo), so the
  // refinements after each merge choose again at the refined matrix, as metric-refine
  // does; the relearning takes that from the input metric's record.
  // Every piece is then given the Gaussian kernel (its record still says chosen), and
  // no pair merges by distance, so that the choice again has something to change:
  // with local-quadratic among the kernels, metric-init's own choices were not
  // switched on these data after any merge.
  const tsm::DmpSet& set = tsm::test::two_phase_dmps();
  tsm::MetricInitOptions o;
  o.pieces = 6;
  tsm::RecordedMetric init = tsm::init_metric(set, o);
  for (tsm::MetricPiece& p : init.pieces) {
    p.kernel = tsm::Kernel::gaussian;
    p.ridge = 0;
  }
  REQUIRE(tsm::kernels_chosen(init));
  tsm::SegmentOptions s;
  s.threshold = 0;  // no merge by distance: the Gaussian pieces are refined as they are
  tsm::relearn_as_made(init, s.init);
  s.refine.search.iterations = tsm::default_iterations(tsm::RefineAlgorithm::lbfgs);
  auto segmented = [&](std::optional<bool> rechoose) {
    tsm::SegmentOptions with = s;
    with.refine.rechoose_kernel = rechoose;
    return tsm::to_json_text(tsm::metric_to_json(tsm::segment(set, init, with).metric));
  };
  const std::string as_made = segmented(std::nullopt), told = segmented(true), never = segmented(false);
  CHECK(as_made == told);
  CHECK(told != never);  // the choice matters here, so the first check can fail
}

TEST_CASE("Segmenter: distances, a merge without relearning by the closed form, the threshold's loop",
          "[segment][segmenter]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::RecordedMetric input(tsm::test::paper_metric(3));
  tsm::SegmentOptions o;
  o.relearn = false;
  o.threshold = 0.0;
  tsm::Segmenter s(set, input, o);
  CHECK(s.distances(false) == tsm::adjacent_distances(input));
  CHECK(s.result().input_distances == tsm::adjacent_distances(input));
  // Merging pieces 0 and 1: the duration-weighted mean of alpha M, normalized.
  const tsm::MetricPiece& a = input.pieces[0];
  const tsm::MetricPiece& b = input.pieces[1];
  const double wa = a.t_end - a.t_begin, wb = b.t_end - b.t_begin;
  const Eigen::MatrixXd raw = (wa * a.alpha * a.M + wb * b.alpha * b.M) / (wa + wb);
  s.merge_at(0, 0.5);
  REQUIRE(s.current().pieces.size() == 2);
  CHECK(s.current().pieces[0].t_end == b.t_end);
  CHECK((s.current().pieces[0].M - raw / raw.trace()).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(s.current().pieces[0].alpha == Approx(raw.trace()).epsilon(1e-14));
  CHECK(s.result().groups == std::vector<std::vector<std::size_t>>{{0, 1}, {2}});
  REQUIRE(s.result().merges.size() == 1);
  CHECK(s.result().merges[0].t_boundary == a.t_end);
  CHECK(s.result().merges[0].distance == 0.5);
  // Threshold 0: the loop merges nothing more; without relearning, the leave-one-out
  // operations do nothing.
  s.merge_below_threshold();
  CHECK(s.current().pieces.size() == 2);
  s.heldout_merges();
  s.boundary_search();
  s.boundary_evidence();
  CHECK(s.result().heldout_rounds.empty());
  CHECK(s.result().merged_boundaries.empty());
  CHECK(s.result().boundary_evidence.empty());
  CHECK(s.result().final_distances == tsm::adjacent_distances(s.current()));
  const tsm::SegmentResult r = s.finish();
  CHECK(r.metric.pieces.size() == 2);
  // A threshold above every distance (unit-trace matrices are at most sqrt 2 apart):
  // one piece.
  o.threshold = 2.0;
  tsm::Segmenter all(set, input, o);
  all.merge_below_threshold();
  CHECK(all.current().pieces.size() == 1);
  CHECK(all.result().merges.size() == 2);
}

TEST_CASE("Segmenter: a held-out trial merges and scores, and the state goes back with the trials",
          "[segment][segmenter]") {
  const tsm::DmpSet& set = tsm::test::two_phase_dmps();
  const tsm::RecordedMetric input = tsm::init_metric(set, [] {
    tsm::MetricInitOptions init;
    init.pieces = 4;
    return init;
  }());
  tsm::SegmentOptions o;
  o.threshold = 0.0;  // the held-out trials alone decide
  tsm::Segmenter s(set, input, o);
  // Held-out merges try each of the 3 boundaries, and take one per round.
  s.heldout_merges();
  REQUIRE_FALSE(s.result().heldout_rounds.empty());
  CHECK(s.result().heldout_rounds.front().size() == 3);
  for (const tsm::HeldoutTrial& t : s.result().heldout_rounds.front()) {
    CHECK(t.p >= 0.0);
    CHECK(t.p <= 1.0);
  }
  // Every merge it made is in the result; the pieces left are one per segment.
  const std::size_t made = s.result().merges.size();
  CHECK(s.current().pieces.size() == 4 - made);
  CHECK(s.result().groups.size() == s.current().pieces.size());
}
