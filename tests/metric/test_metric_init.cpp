// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <random>

#include "support/paper_fixture.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/metric/metric_init.hpp"

namespace {
// Demonstrations whose trajectories are linear in the query, y_i(t) = b(t) + sum_a A_da q_ia g_a(t)
// with orthogonal profiles g_a: the mean squared trajectory distance is then exactly a
// Mahalanobis distance (q_i - q_j)^T A^T G A (q_i - q_j), which MDS must recover.
tsm::DmpSet linear_set(const Eigen::MatrixXd& queries, double scale_b) {
  const double pi = std::acos(-1.0);
  tsm::Dataset ds;
  ds.query_names = {"a", "b"};
  ds.dof_names = {"y"};
  for (Eigen::Index i = 0; i < queries.cols(); ++i) {
    tsm::Demonstration d;
    d.id = "d" + std::to_string(i);
    d.query = queries.col(i);
    d.trajectory.dof_names = ds.dof_names;
    d.trajectory.t = Eigen::VectorXd::LinSpaced(401, 0, 2);
    d.trajectory.y.resize(401, 1);
    for (Eigen::Index k = 0; k < 401; ++k) {
      const double s = d.trajectory.t(k) / 2;
      d.trajectory.y(k, 0) = std::sin(pi * s) * d.query(0) + scale_b * std::sin(2 * pi * s) * d.query(1);
    }
    ds.demos.push_back(d);
  }
  return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, ds);
}
}  // namespace

TEST_CASE("MDS recovers the metric of trajectories linear in the query", "[metric][mds]") {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-2, 2);
  const Eigen::MatrixXd queries = Eigen::MatrixXd::NullaryExpr(2, 12, [&] { return u(rng); });
  const tsm::DmpSet set = linear_set(queries, 3.0);
  tsm::MetricInitOptions options;
  options.bandwidth = tsm::BandwidthRule::fixed;
  tsm::MetricInitReport report;
  const tsm::RecordedMetric m = tsm::init_metric(set, options, &report);
  REQUIRE(m.pieces.size() == 1);
  // mean over s of sin^2(pi s) = 1/2, of sin^2(2 pi s) = 1/2, cross terms 0: M ∝ diag(1, 9).
  Eigen::Matrix2d expected;
  expected << 0.1, 0, 0, 0.9;
  CHECK((m.pieces[0].M - expected).cwiseAbs().maxCoeff() < 2e-3);
  CHECK(report.pieces[0].residual < 1e-4);
  CHECK(report.warnings.empty());
  CHECK(report.pieces[0].raw_M(0, 0) == Approx(0.5).epsilon(5e-3));  // in trajectory^2 per query^2
}

TEST_CASE("on the paper task, M_1.0 and M_2.5 are close and M_4.0 is far", "[metric][mds][paper]") {
  tsm::MetricInitOptions options;
  options.times = {1.0, 2.5, 4.0};
  options.shape = tsm::MetricShape::mds;  // the scaling's matrices (the default may choose the standardized one)
  const tsm::RecordedMetric m = tsm::init_metric(tsm::test::paper_dmps(), options);
  REQUIRE(m.pieces.size() == 3);
  CHECK(m.pieces[0].t_end == Approx(1.75));
  CHECK(m.pieces[1].t_end == Approx(3.25));
  const double d01 = (m.pieces[0].M - m.pieces[1].M).norm();
  const double d12 = (m.pieces[1].M - m.pieces[2].M).norm();
  std::cout << "paper task, metric-init --times 1,2.5,4 (unit trace): ||M_1.0 - M_2.5||_F = " << d01
            << ", ||M_2.5 - M_4.0||_F = " << d12 << "\n";
  for (const auto& p : m.pieces) std::cout << "  M/M[0][0] = " << tsm::paper_form(p).format(Eigen::IOFormat(4)) << "\n";
  CHECK(d01 < 0.1 * d12);
  // Before t = 3 the trajectories do not depend on v at all.
  CHECK(m.pieces[0].M(1, 1) < 1e-6);
}

TEST_CASE("piece boundaries: one, uniform, or midpoints between given times", "[metric][mds]") {
  tsm::MetricInitOptions o;
  CHECK(tsm::piece_boundaries(5, o) == std::vector<double>{0, 5});
  o.pieces = 4;
  CHECK(tsm::piece_boundaries(4, o) == std::vector<double>{0, 1, 2, 3, 4});
  o.pieces.reset();
  o.times = {1, 2.5, 4};
  CHECK(tsm::piece_boundaries(5, o) == std::vector<double>{0, 1.75, 3.25, 5});
  o.times = {1, 6};
  CHECK_THROWS_AS(tsm::piece_boundaries(5, o), tsm::UsageError);
  o.times = {2, 1};
  CHECK_THROWS_AS(tsm::piece_boundaries(5, o), tsm::UsageError);
  o.times = {1};
  o.pieces = 2;
  CHECK_THROWS_AS(tsm::piece_boundaries(5, o), tsm::UsageError);
}

TEST_CASE("degenerate inputs: errors or regularized results with warnings, never NaN", "[metric][mds]") {
  tsm::MetricInitReport report;
  tsm::MetricInitOptions options;
  {  // fewer demonstrations than query dimensions + 1
    Eigen::MatrixXd q(2, 2);
    q << 0, 1, 0, 1;
    CHECK_THROWS_AS(tsm::init_metric(linear_set(q, 1), options, &report, "d.json"), tsm::InputError);
  }
  {  // every query the same
    const Eigen::MatrixXd q = Eigen::MatrixXd::Constant(2, 4, 1.5);
    CHECK_THROWS_AS(tsm::init_metric(linear_set(q, 1), options, &report), tsm::InputError);
  }
  {  // collinear queries: b = 2 a
    Eigen::MatrixXd q(2, 5);
    q << 0, 1, 2, 3, 4, 0, 2, 4, 6, 8;
    const tsm::RecordedMetric m = tsm::init_metric(linear_set(q, 1), options, &report);
    CHECK(!report.warnings.empty());
    CHECK(report.warnings[0].find("collinear") != std::string::npos);
    CHECK(m.pieces[0].M.allFinite());
    CHECK(std::isfinite(m.pieces[0].alpha));
  }
  {  // duplicate queries
    Eigen::MatrixXd q(2, 4);
    q << 0, 1, 0, 2, 0, 0, 0, 1;
    tsm::init_metric(linear_set(q, 1), options, &report);
    bool named = false;
    for (const auto& w : report.warnings) named = named || w.find("d0 and d2 have the same query") != std::string::npos;
    CHECK(named);
  }
  {  // every trajectory identical: uniform weights
    Eigen::MatrixXd q(2, 4);
    q << 0, 1, 2, 3, 1, 0, 1, 0;
    tsm::DmpSet same = linear_set(q, 1);
    const tsm::Dmp first = same.dmps[0];
    for (auto& d : same.dmps) {
      const Eigen::VectorXd query = d.query;
      d = first;
      d.query = query;
    }
    const tsm::RecordedMetric u = tsm::init_metric(same, options, &report);
    CHECK(u.pieces[0].alpha == 0);
    CHECK(u.pieces[0].M.isApprox(Eigen::Matrix2d::Identity() / 2));
    CHECK(report.warnings.back().find("identical") != std::string::npos);
  }
}

TEST_CASE("a kernel given is the only one, whether or not the matrix is chosen", "[metric][mds]") {
  // --kernel gaussian with the matrix chosen by the leave-one-out took the
  // local-linear candidates too (every piece came out local-linear).
  for (const tsm::Kernel kernel : {tsm::Kernel::gaussian, tsm::Kernel::local_linear}) {
    tsm::MetricInitOptions o;
    o.times = {1.0, 2.5, 4.0};
    o.kernel = kernel;
    const tsm::RecordedMetric m = tsm::init_metric(tsm::test::paper_dmps(), o);
    for (const tsm::MetricPiece& p : m.pieces) CHECK(p.kernel == kernel);
  }
}


// ---------------------------------------------------------------------------------
// metric-init's stages, each on its own.

TEST_CASE("stage validate: the queries centred, the standardized metric by hand, refusals and warnings",
          "[metric][metric_init][stages]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();  // h in {3, ..., 11} x v in {1, 2, 3}
  tsm::MetricInitReport report;
  const tsm::init_stages::Queries q = tsm::init_stages::validate_queries(set, "dmps.json", report);
  REQUIRE(q.rows.rows() == 15);
  CHECK(q.centred.colwise().sum().cwiseAbs().maxCoeff() < 1e-12);
  // var(h) over the grid = 8 (h - 7 in {-4, -2, 0, 2, 4}), var(v) = 2/3: diag(1/8, 3/2),
  // unit trace.
  const double th = 1.0 / 8, tv = 1.5;
  CHECK(q.standardized(0, 0) == Approx(th / (th + tv)));
  CHECK(q.standardized(1, 1) == Approx(tv / (th + tv)));
  CHECK(q.standardized(0, 1) == 0.0);
  CHECK(report.warnings.empty());
  // Two demonstrations at one query: said once, by name.
  tsm::DmpSet twice = set;
  twice.dmps[1].query = twice.dmps[0].query;
  tsm::MetricInitReport warned;
  tsm::init_stages::validate_queries(twice, "dmps.json", warned);
  REQUIRE(warned.warnings.size() == 1);
  CHECK(warned.warnings[0].find("have the same query") != std::string::npos);
  // Fewer demonstrations than query dimensions + 1; every query the same.
  tsm::DmpSet two = set;
  two.dmps.resize(2);
  CHECK_THROWS_WITH(tsm::init_stages::validate_queries(two, "dmps.json", warned),
                    Catch::Contains("needs at least 3 demonstrations for 2 query variables, found 2"));
  tsm::DmpSet same = set;
  for (tsm::Dmp& d : same.dmps) d.query = set.dmps[0].query;
  CHECK_THROWS_WITH(tsm::init_stages::validate_queries(same, "dmps.json", warned),
                    Catch::Contains("every demonstration has the same query"));
}

TEST_CASE("stage bind and plan: no binding on the paper task, the nested choice over 15 folds",
          "[metric][metric_init][stages]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitOptions options;
  tsm::MetricInitReport report;
  const tsm::init_stages::Bound bound = tsm::init_stages::bind_queries(set, 5.0, options, report);
  CHECK(bound.bindings.empty());  // h and v are neither the start nor the goal
  CHECK(bound.loo.demos() == 15);
  CHECK(bound.loo.rollouts().nodes == tsm::loo_nodes(5.0));
  const tsm::init_stages::Plan nested = tsm::init_stages::plan_choice(set, bound.loo, {}, 5.0, options, report);
  CHECK(nested.choosing);
  CHECK(nested.nested);
  REQUIRE(nested.folds.size() == 15);
  CHECK(nested.folds[0].demos() == 14);
  // Everything given: nothing to choose, no folds.
  options.kernel = tsm::Kernel::gaussian;
  options.shape = tsm::MetricShape::mds;
  const tsm::init_stages::Plan given = tsm::init_stages::plan_choice(set, bound.loo, {}, 5.0, options, report);
  CHECK_FALSE(given.choosing);
  CHECK_FALSE(given.nested);
  CHECK(given.folds.empty());
}

TEST_CASE("stage embed: before t = 3 the trajectories depend on h alone, after it on v too",
          "[metric][metric_init][stages]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitReport report;
  const tsm::init_stages::Queries q = tsm::init_stages::validate_queries(set, "", report);
  const tsm::init_stages::Bound bound = tsm::init_stages::bind_queries(set, 5.0, {}, report);
  const tsm::init_stages::Embedding before = tsm::init_stages::embed_piece(bound.loo, q, 0.0, 2.5);
  const tsm::init_stages::Embedding after = tsm::init_stages::embed_piece(bound.loo, q, 4.0, 5.0);
  // y = h exp(-(t - 1)^2 / 1.2) before 3: linear in h, and v enters only through the
  // DMP fit's error (each fit spans the whole [0, 5] s), so M_vv is below 1e-6 of M_hh.
  CHECK(before.x.cols() >= 1);
  CHECK(before.residual < 1e-6);
  CHECK(std::abs(before.raw(1, 1)) < 1e-6 * before.raw(0, 0));
  // After 3, the term 0.1 h v (t - 3) makes v matter, and is not linear in the query.
  CHECK(after.raw(1, 1) > 0.01 * after.raw(0, 0));
  CHECK(after.residual > 0);
  CHECK(after.residual < 1);
}

TEST_CASE("stage select: the lowest, or nested the simplest not significantly worse", "[metric][metric_init][stages]") {
  auto candidate = [](int simplicity, std::vector<double> errors) {
    tsm::init_stages::Candidate c;
    c.simplicity = simplicity;
    c.errors = std::move(errors);
    double sum = 0;
    for (double e : c.errors) sum += e;
    c.mean = sum / static_cast<double>(c.errors.size());
    return c;
  };
  // Candidate 1 is lowest in every one of 8 folds (p = 1/256 that the simpler 0 is not
  // worse): it stays. Candidate 2, simpler, is lower in half the folds: within.
  const std::vector<double> low{1, 1, 1, 1, 1, 1, 1, 1};
  std::vector<tsm::init_stages::Candidate> scored{candidate(1, {4, 4, 4, 4, 4, 4, 4, 4}), candidate(5, low)};
  tsm::ModelSelector::Choice c = tsm::init_stages::select_candidate(scored, true);
  CHECK(c.lowest == 1);
  CHECK(c.pick == 1);
  REQUIRE(c.p[0]);
  CHECK(*c.p[0] == Approx(1.0 / 256));
  scored.push_back(candidate(0, {0.5, 1.5, 0.5, 1.5, 0.5, 1.5, 0.5, 1.5}));
  c = tsm::init_stages::select_candidate(scored, true);
  CHECK(c.lowest == 1);
  CHECK(c.pick == 2);
  // Without the nested errors: the lowest mean alone.
  for (auto& s : scored) s.errors.clear();
  CHECK(tsm::init_stages::select_candidate(scored, false).pick == 1);
}

TEST_CASE("stage record: the rules metric-init made the metric with", "[metric][metric_init][stages]") {
  tsm::MetricInitOptions options;
  tsm::MetricInitReport report;
  report.pieces.resize(2);
  report.pieces[0].shape = tsm::MetricShape::standardized;
  report.pieces[0].shape_chosen = true;
  report.pieces[1].residual = 0.25;
  const tsm::MetricProvenance p = tsm::init_stages::record_provenance(options, report, true);
  REQUIRE(p.init);
  CHECK(p.init->bandwidth == tsm::BandwidthRule::loo);
  CHECK(p.init->kernels_chosen);
  CHECK_FALSE(p.init->kernel);
  CHECK(p.init->matrix == std::vector<tsm::MetricShape>{tsm::MetricShape::standardized, tsm::MetricShape::mds});
  CHECK(p.init->matrix_chosen);
  const auto* step = dynamic_cast<const tsm::InitStep*>(p.made.get());
  REQUIRE(step);
  CHECK(step->nested);
  CHECK(step->fit_residual == std::vector<double>{0.0, 0.25});
  options.kernel = tsm::Kernel::local_linear;
  options.bandwidth = tsm::BandwidthRule::fixed;
  const tsm::MetricProvenance q = tsm::init_stages::record_provenance(options, report, false);
  CHECK(q.init->kernel == tsm::Kernel::local_linear);
  CHECK_FALSE(q.init->kernels_chosen);
}
