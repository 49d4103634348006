// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "support/paper_fixture.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/formats/logs.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/sim/paper_synthetic.hpp"

namespace {
using tsm::test::paper_metric;

double rmse_after_3(const tsm::Metric& metric) {
  const tsm::Trajectory b = tsm::blend(tsm::test::paper_dmps(), metric, Eigen::Vector2d(6, 2.5), 0.01).trajectory;
  double sum = 0;
  int n = 0;
  for (Eigen::Index k = 0; k < b.samples(); ++k)
    if (b.t(k) > 3) {
      sum += std::pow(b.y(k, 0) - tsm::PaperSyntheticTask::value(b.t(k), 6, 2.5), 2);
      ++n;
    }
  return std::sqrt(sum / n);
}
// Counts the evaluations a search makes of the cost it wraps (from any thread).
class CountingCost : public tsm::MetricCost {
 public:
  explicit CountingCost(const tsm::MetricCost& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  double evaluate(const tsm::Metric& metric) const override {
    ++count;
    return inner_.evaluate(metric);
  }
  mutable std::atomic<long> count{0};

 private:
  const tsm::MetricCost& inner_;
};
}  // namespace

TEST_CASE("the parameters encode a metric and decode it back", "[learn][refine]") {
  for (auto normalization : {tsm::Normalization::trace, tsm::Normalization::m00}) {
    const tsm::RecordedMetric& m = paper_metric(1);
    const tsm::MetricParameters params(m, normalization, false);
    const tsm::Metric back = params.decode(params.initial());
    CHECK((back.pieces[0].M - m.pieces[0].M).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(back.pieces[0].alpha == Approx(m.pieces[0].alpha).epsilon(1e-12));
  }
}

TEST_CASE("the Cholesky parameters encode a metric and decode it back", "[learn][refine]") {
  for (int pieces : {1, 3}) {
    const tsm::RecordedMetric& m = paper_metric(pieces);
    const tsm::MetricParameters params(m, tsm::Normalization::trace, false, tsm::Parameterization::cholesky);
    CHECK(params.size() == 3 * pieces);  // q (q + 1) / 2 per piece, no separate alpha
    const tsm::Metric back = params.decode(params.initial());
    for (std::size_t k = 0; k < m.pieces.size(); ++k) {
      const Eigen::MatrixXd a = m.pieces[k].alpha * m.pieces[k].M, b = back.pieces[k].alpha * back.pieces[k].M;
      CHECK((a - b).cwiseAbs().maxCoeff() <= 1e-10 * a.cwiseAbs().maxCoeff());
    }
  }
  CHECK_THROWS_AS(tsm::MetricParameters(paper_metric(1), tsm::Normalization::m00, false, tsm::Parameterization::cholesky),
                  tsm::UsageError);
}

TEST_CASE("the Cholesky parameters' gradient, penalty included, agrees with central differences",
          "[learn][refine][gradient]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  for (int pieces : {1, 3}) {
    const tsm::RecordedMetric& m = paper_metric(pieces);
    const tsm::LooCost cost(set, m);
    const tsm::MetricParameters params(m, tsm::Normalization::trace, false, tsm::Parameterization::cholesky);
    const std::vector<Eigen::MatrixXd> n0 = params.normalized(params.initial());
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0, 0.05);
    Eigen::VectorXd theta = params.initial();
    for (Eigen::Index i = 0; i < theta.size(); ++i) theta(i) += noise(rng) * std::max(0.1, std::fabs(theta(i)));
    const double weight = 0.3;
    auto objective = [&](const Eigen::VectorXd& t) {
      double p = 0;
      const std::vector<Eigen::MatrixXd> n = params.normalized(t);
      for (std::size_t k = 0; k < n.size(); ++k) p += (n[k] - n0[k]).squaredNorm();
      return cost.evaluate(params.decode(t)) + weight * p;
    };
    std::vector<Eigen::MatrixXd> d_a, d_n;
    cost.evaluate(params.effective(theta), &d_a);
    const std::vector<Eigen::MatrixXd> n = params.normalized(theta);
    for (std::size_t k = 0; k < n.size(); ++k) d_n.push_back(2 * weight * (n[k] - n0[k]));
    const Eigen::VectorXd analytic = params.chain(theta, d_a, d_n);
    for (Eigen::Index i = 0; i < theta.size(); ++i) {
      const double h = 1e-6 * std::max(1.0, std::fabs(theta(i)));
      Eigen::VectorXd plus = theta, minus = theta;
      plus(i) += h;
      minus(i) -= h;
      const double numeric = (objective(plus) - objective(minus)) / (2 * h);
      INFO("pieces " << pieces << ", parameter " << i);
      CHECK(analytic(i) == Approx(numeric).margin(1e-7 * std::max(1.0, std::fabs(numeric))).epsilon(1e-5));
    }
  }
}

TEST_CASE("lbfgs on the paper task's one piece: at most 60 evaluations, a log row per iteration",
          "[learn][refine]") {
  // Before the Cholesky parameterization (Z and log alpha, the anchor on) the Gaussian
  // piece took 800 evaluations (LBFGSpp's gradient test alone), then 204 with a
  // relative-change stop, for the same cost.
  // With each kernel named. The default choice takes local-quadratic here; its search
  // is followed by a kernel rechoice and a second search (local-linear, at the refined
  // matrix), whose rows must continue the first's learning curve one iteration after
  // the other: no bound on its evaluations.
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  for (const std::optional<tsm::Kernel> kernel :
       {std::optional<tsm::Kernel>(tsm::Kernel::gaussian), std::optional<tsm::Kernel>(tsm::Kernel::local_linear),
        std::optional<tsm::Kernel>()}) {
    tsm::MetricInitOptions init;
    init.shape = tsm::MetricShape::mds;
    init.kernel = kernel;
    const tsm::RecordedMetric m = tsm::init_metric(set, init);
    const tsm::LooCost cost(set, m);
    tsm::RefineOptions o;
    o.search.iterations = 500;
    const tsm::RefineResult r = tsm::refine_metric(m, cost, o);
    const std::string name = kernel ? tsm::kernel_name(*kernel) : "the default kernel choice";
    std::cout << name << ", one piece, lbfgs: " << r.initial_cost << " -> " << r.final_cost << " in "
              << r.search.evaluations << " evaluations, " << r.log.size() << " log rows\n";
    INFO(name);
    if (kernel) CHECK(r.search.evaluations <= 60);
    CHECK(r.final_cost < r.initial_cost);
    CHECK(r.log.size() >= 3);
    for (std::size_t i = 1; i < r.log.size(); ++i) {
      CHECK(r.log[i].search.iteration == r.log[i - 1].search.iteration + 1);
      CHECK(r.log[i].search.best_cost <= r.log[i - 1].search.best_cost);
    }
    CHECK(tsm::record_json(r.metric.provenance)["parameters"] == "cholesky");
    CHECK(tsm::record_json(r.metric.provenance)["anchor"] == 0.0);
  }
}

TEST_CASE("the loo cost and its pieces' costs in one evaluation agree with each alone", "[learn][refine]") {
  // The pieces' costs are per sample of each piece; the total is their mean weighted
  // by the pieces' samples (the layout's three pieces over 0..3, 3..3.5, 3.5..end).
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitOptions init;
  init.shape = tsm::MetricShape::mds;
  init.kernel = tsm::Kernel::gaussian;
  const tsm::RecordedMetric m = tsm::init_metric_on(set, std::vector<double>{0.0, 3.0, 3.5, set.dmps.front().duration}, init);
  const tsm::LooCost cost(set, m);
  std::vector<double> pieces;
  const double total = cost.evaluate(m, &pieces);
  CHECK(total == cost.evaluate(m));
  CHECK(pieces == cost.piece_costs(m));
  REQUIRE(pieces.size() == 3);
  const tsm::LeaveOneOut loo(set, tsm::loo_rollouts(set, tsm::loo_nodes(m.duration), m.bindings), m.duration);
  const std::vector<tsm::LeaveOneOut::Piece> data = loo.prepare(m);
  double weighted = 0, samples = 0;
  for (std::size_t p = 0; p < 3; ++p) weighted += pieces[p] * data[p].samples, samples += data[p].samples;
  CHECK(total == Approx(weighted / samples).epsilon(1e-12));
  // The learning curve's per-piece columns only when asked.
  tsm::RefineOptions o;
  o.search.iterations = 5;
  const tsm::RefineResult quiet = tsm::refine_metric(m, cost, o);
  o.log_piece_costs = true;
  const tsm::RefineResult logged = tsm::refine_metric(m, cost, o);
  REQUIRE(!quiet.log.empty());
  CHECK(quiet.log.back().piece_costs.empty());
  CHECK(logged.log.back().piece_costs.size() == 3);
  CHECK(logged.metric.pieces[1].M == quiet.metric.pieces[1].M);
  CHECK(logged.final_piece_costs == quiet.final_piece_costs);
  const std::string csv = tsm::format_refine_log(logged);
  CHECK(csv.substr(0, csv.find('\n')).find("piece_2") != std::string::npos);
}

TEST_CASE("the loo gradient agrees with central finite differences", "[learn][refine][gradient]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  for (int pieces : {1, 3}) {
    const tsm::RecordedMetric& m = paper_metric(pieces);
    const tsm::LooCost cost(set, m);
    for (auto normalization : {tsm::Normalization::trace, tsm::Normalization::m00}) {
      // m00 on three pieces too: it divides by M[0][0], which every piece here has well above 0.
      if (normalization == tsm::Normalization::m00)
        for (const tsm::MetricPiece& p : m.pieces) REQUIRE(p.M(0, 0) > 1e-3);
      const tsm::MetricParameters params(m, normalization, false);
      std::mt19937_64 rng(9);
      std::normal_distribution<double> n(0, 0.05);
      Eigen::VectorXd theta = params.initial();
      for (Eigen::Index i = 0; i < theta.size(); ++i) theta(i) += n(rng);  // away from the optimum
      std::vector<Eigen::MatrixXd> d_a;
      cost.evaluate(params.effective(theta), &d_a);
      const Eigen::VectorXd analytic = params.chain(theta, d_a, {});
      for (Eigen::Index i = 0; i < theta.size(); ++i) {
        const double h = 1e-6;
        Eigen::VectorXd plus = theta, minus = theta;
        plus(i) += h;
        minus(i) -= h;
        const double numeric = (cost.evaluate(params.decode(plus)) - cost.evaluate(params.decode(minus))) / (2 * h);
        INFO("pieces " << pieces << ", parameter " << i);
        CHECK(analytic(i) == Approx(numeric).margin(1e-7 * std::max(1.0, std::fabs(numeric))).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("every algorithm lowers the loo cost; cmaes ends within 1 % of lbfgs", "[learn][refine]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  for (int pieces : {1, 3}) {
    const tsm::RecordedMetric& m = paper_metric(pieces);
    const tsm::LooCost cost(set, m);
    tsm::RefineOptions o;
    o.search.iterations = 500;
    o.algorithm = tsm::RefineAlgorithm::lbfgs;
    const tsm::RefineResult lbfgs = tsm::refine_metric(m, cost, o);
    INFO("gradient norm " << lbfgs.search.gradient_norm << " tolerance " << lbfgs.search.gradient_tolerance << " notes "
                          << (lbfgs.search.notes.empty() ? "" : lbfgs.search.notes[0]) << " evaluations "
                          << lbfgs.search.evaluations);
    // Ended by a stopping test, not by the iteration bound or a failed line search;
    // "converged" only when the gradient test passed.
    INFO("stopped by " << lbfgs.search.stopped_by);
    CHECK((lbfgs.search.stopped_by == "gradient" || lbfgs.search.stopped_by == "relative change"));
    CHECK(lbfgs.search.converged == (lbfgs.search.gradient_norm <= lbfgs.search.gradient_tolerance));
    CHECK(lbfgs.final_cost < lbfgs.initial_cost);
    o.search.iterations = 50;
    o.search.rollouts = 16;
    for (auto a : {tsm::RefineAlgorithm::power, tsm::RefineAlgorithm::pi2, tsm::RefineAlgorithm::pg,
                   tsm::RefineAlgorithm::cmaes}) {
      o.algorithm = a;
      const CountingCost counted(cost);
      const tsm::RefineResult r = tsm::refine_metric(m, counted, o);
      std::cout << pieces << " piece(s), " << tsm::algorithm_name(a) << ": " << r.initial_cost << " -> "
                << r.final_cost << " (lbfgs " << lbfgs.final_cost << "), " << r.search.evaluations << " evaluations\n";
      CHECK(r.final_cost < r.initial_cost);
      // The count the search reports is the evaluations it made: every rollout of every
      // update at least, and with refine_metric's two outside the search (the initial
      // and the final metric's cost) every evaluation of the cost.
      CHECK(r.search.evaluations >= static_cast<long>(o.search.iterations) * o.search.rollouts);
      CHECK(r.search.evaluations + 2 == counted.count);
      if (a == tsm::RefineAlgorithm::cmaes) CHECK(r.final_cost <= 1.01 * lbfgs.final_cost);
    }
  }
}

TEST_CASE("where a variable does not matter, refinement leaves its entries near metric-init's", "[learn][refine]") {
  // Piece 0 of the paper task (t < 1.75): y does not depend on v.
  const tsm::RecordedMetric& m = paper_metric(3);
  const tsm::LooCost cost(tsm::test::paper_dmps(), m);
  tsm::RefineOptions o;
  o.algorithm = tsm::RefineAlgorithm::cmaes;
  o.search.sigma = 0.1;
  const tsm::RefineResult r = tsm::refine_metric(m, cost, o);
  const Eigen::MatrixXd& before = m.pieces[0].M;
  const Eigen::MatrixXd& after = r.metric.pieces[0].M;
  INFO("before\n" << before << "\nafter\n" << after);
  CHECK(std::fabs(after(1, 1) - before(1, 1)) < 0.01);
  CHECK(std::fabs(after(0, 1) - before(0, 1)) < 0.01);
  // Without the anchor the same search lets them drift further.
  o.anchor = 0;
  const tsm::RefineResult free = tsm::refine_metric(m, cost, o);
  const double drift_free = (free.metric.pieces[0].M - before).norm();
  const double drift_anchored = (after - before).norm();
  std::cout << "piece 0 drift from metric-init: anchored " << drift_anchored << ", no anchor " << drift_free << "\n";
  CHECK(drift_anchored <= drift_free);
}

TEST_CASE("the same seed gives the same metric for 1 and 2 threads", "[learn][refine]") {
  const tsm::RecordedMetric& m = paper_metric(3);
  const tsm::LooCost cost(tsm::test::paper_dmps(), m);
  for (auto a : {tsm::RefineAlgorithm::power, tsm::RefineAlgorithm::pi2, tsm::RefineAlgorithm::pg,
                 tsm::RefineAlgorithm::cmaes}) {
    tsm::RefineOptions o;
    o.algorithm = a;
    o.search.iterations = 10;
    o.search.seed = 77;
    o.search.threads = 1;
    const std::string one = tsm::to_json_text(tsm::metric_to_json(tsm::refine_metric(m, cost, o).metric));
    o.search.threads = 2;
    const std::string two = tsm::to_json_text(tsm::metric_to_json(tsm::refine_metric(m, cost, o).metric));
    CHECK(one == two);
  }
}

TEST_CASE("with the truth cost at (6, 2.5) the segmented metric fits the reach after t = 3", "[learn][refine][paper]") {
  const tsm::RecordedMetric& m = paper_metric(3);
  auto task = std::make_shared<const tsm::PaperSyntheticTask>();
  const tsm::TruthCost cost(tsm::test::paper_dmps(), task, {Eigen::Vector2d(6, 2.5)});
  tsm::RefineOptions o;
  o.algorithm = tsm::RefineAlgorithm::cmaes;
  const tsm::RefineResult r = tsm::refine_metric(m, cost, o);
  const double before = rmse_after_3(m), after = rmse_after_3(r.metric);
  std::cout << "truth cost at (6, 2.5), pieces at 1, 2.5, 4: RMSE t > 3 MDS " << before << ", refined " << after << "\n";
  CHECK(after < before);
  // The cost reported is the truth cost of the metric returned: the blend's mean
  // squared error against the closed form, summed here over the whole movement.
  const tsm::Trajectory b = tsm::blend(tsm::test::paper_dmps(), r.metric, Eigen::Vector2d(6, 2.5), 0.01).trajectory;
  double sum = 0;
  for (Eigen::Index k = 0; k < b.samples(); ++k)
    sum += std::pow(b.y(k, 0) - tsm::PaperSyntheticTask::value(b.t(k), 6, 2.5), 2);
  CHECK(r.final_cost == Approx(sum / static_cast<double>(b.samples())).epsilon(1e-6));
}

TEST_CASE("refinement refuses what it cannot do", "[learn][refine]") {
  const tsm::RecordedMetric& m = paper_metric(1);
  auto task = std::make_shared<const tsm::PaperSyntheticTask>();
  const tsm::TruthCost truth(tsm::test::paper_dmps(), task, {Eigen::Vector2d(6, 2.5)});
  tsm::RefineOptions o;
  o.algorithm = tsm::RefineAlgorithm::lbfgs;
  CHECK_THROWS_AS(tsm::refine_metric(m, truth, o), tsm::UsageError);
  CHECK_THROWS_AS(tsm::algorithm_from_name("sgd"), tsm::UsageError);
  CHECK_THROWS_AS(tsm::TruthCost(tsm::test::paper_dmps(), task, {}), tsm::UsageError);
}

TEST_CASE("the nested leave-one-out judges the refinement on held-out demonstrations", "[learn][refine]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitOptions mds;
  mds.shape = tsm::MetricShape::mds;
  const tsm::RecordedMetric m = tsm::init_metric(set, mds);
  tsm::RefineOptions o;
  const tsm::NestedCheck check = tsm::nested_check(set, m, o);
  CHECK(check.folds == 15);
  // The initial metric is the same in every fold, so its error is its own
  // leave-one-out cost (the mean over demonstrations of the squared per-sample RMSE).
  CHECK(check.initial_error == Approx(tsm::LooCost(set, m).evaluate(m)).epsilon(1e-9));
  std::cout << "paper task, nested leave-one-out of lbfgs: initial " << check.initial_error << ", refined "
            << check.refined_error << "\n";
  CHECK(check.refined_better());  // 15 demonstrations of a noise-free task: the refinement generalizes
  tsm::DmpSet two = set;
  two.dmps.resize(2);
  CHECK_THROWS_AS(tsm::nested_check(two, m, o), tsm::UsageError);
}

TEST_CASE("the nested check's Newton folds approximate the folds' own searches", "[learn][refine]") {
  // From the whole set's refinement theta*, a fold's own L-BFGS search (search) and one
  // Newton step with the whole set's Hessian (newton): the held-out error of the Newton
  // folds lies nearer the searched folds' than theta* unmoved does (the whole set's own
  // leave-one-out, which has seen every demonstration), and the decision is the same.
  // On one MDS piece, whose refinement generalizes (the test above). (At three MDS
  // pieces, where the kernel choice takes local-quadratic for some, it does not: 0.0103
  // initial, 0.0156 refined by the searched folds, 0.0142 by Newton's, so that there is
  // nothing for the searches to decide.)
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitOptions mds;
  mds.shape = tsm::MetricShape::mds;
  const tsm::RecordedMetric m = tsm::init_metric(set, mds);
  tsm::RefineOptions o;
  const tsm::RefineResult whole = tsm::refine_metric(m, tsm::LooCost(set, m), o);
  o.nested_folds = tsm::NestedFolds::search;
  const tsm::NestedCheck search = tsm::nested_check(set, m, o, &whole.metric);
  o.nested_folds = tsm::NestedFolds::newton;
  const tsm::NestedCheck newton = tsm::nested_check(set, m, o, &whole.metric);
  const double unmoved = tsm::LooCost(set, whole.metric).evaluate(whole.metric);
  std::cout << "paper task, one MDS piece, nested check: initial " << search.initial_error << ", folds searched "
            << search.refined_error << ", Newton folds " << newton.refined_error << ", theta* unmoved " << unmoved
            << "\n";
  CHECK(newton.folds_by == "newton");
  CHECK(search.folds_by == "search");
  CHECK(newton.initial_error == search.initial_error);
  CHECK(std::fabs(newton.refined_error - search.refined_error) < std::fabs(unmoved - search.refined_error));
  CHECK(newton.refined_better() == search.refined_better());
  // A margin no Newton estimate meets: the searches decide, with their numbers.
  o.nested_newton_margin = 1e9;
  const tsm::NestedCheck escalated = tsm::nested_check(set, m, o, &whole.metric);
  CHECK(escalated.folds_by == "newton, then search");
  CHECK(escalated.refined_error == search.refined_error);
}

TEST_CASE("a piece whose standardized matrix metric-init chose by nested leave-one-out is kept", "[learn][refine]") {
  // The paper task's grid: the nested choice prefers the standardized matrix with
  // local-linear weights (held-out RMSE 0.00066 for t > 3 in scripts/generalize.mk);
  // refining its matrix on the leave-one-out drives that cost to about 6e-7 while the
  // held-out error rises to 0.015, so the refinement keeps it unless told otherwise.
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::RecordedMetric m = tsm::init_metric(set, tsm::MetricInitOptions{});
  REQUIRE(tsm::record_json(m.provenance)["matrix_choice"] == "nested leave-one-out");
  REQUIRE(tsm::record_json(m.provenance)["matrix"][0] == "standardized");
  REQUIRE(tsm::standardized_by_choice(m) == std::vector<bool>{true});
  const tsm::LooCost cost(set, m);
  const tsm::RefineResult kept = tsm::refine_metric(m, cost, tsm::RefineOptions{});
  CHECK(kept.kept == std::vector<bool>{true});
  CHECK(kept.search.evaluations == 0);  // no search (the initial cost is evaluated outside it)
  REQUIRE(kept.log.size() == 1);         // the initial cost as iteration 0
  CHECK(kept.log[0].search.iteration == 0);
  CHECK(kept.log[0].search.best_cost == kept.initial_cost);
  CHECK(kept.metric.pieces[0].M == m.pieces[0].M);
  CHECK(kept.metric.pieces[0].alpha == m.pieces[0].alpha);
  CHECK(tsm::record_json(kept.metric.provenance)["kept_pieces"] == tsm::Json::array({0}));
  tsm::RefineOptions all;
  all.keep_chosen_standardized = false;
  const tsm::RefineResult refined = tsm::refine_metric(m, cost, all);
  CHECK(refined.kept.empty());
  CHECK(refined.final_cost < 0.01 * refined.initial_cost);  // what the leave-one-out alone believes
  // Explicit flags over a metric of three pieces (paper_metric(3): MDS, Gaussian): the kept ones come back unchanged,
  // the others move, and the kept ones do not change the others' optimum (the loo cost
  // is a sum over pieces).
  const tsm::RecordedMetric& three = paper_metric(3);
  const tsm::LooCost cost3(set, three);
  tsm::RefineOptions some;
  some.keep = {true, false, true};
  const tsm::RefineResult part = tsm::refine_metric(three, cost3, some);
  CHECK(part.metric.pieces[0].M == three.pieces[0].M);
  CHECK(part.metric.pieces[2].alpha == three.pieces[2].alpha);
  CHECK((part.metric.pieces[1].M - three.pieces[1].M).norm() > 1e-6);
  const tsm::RefineResult free = tsm::refine_metric(three, cost3, tsm::RefineOptions{});
  CHECK(part.final_piece_costs[1] == Approx(free.final_piece_costs[1]).epsilon(1e-3));
  some.keep = {true, false};
  CHECK_THROWS_AS(tsm::refine_metric(three, cost3, some), tsm::UsageError);
}

namespace {
// A cost as a noisy command on a robot gives it: 0.9 for the initial metric, and for
// any other one 1 plus uniform noise in [-0.5, 0.5] (a fixed seed, drawn call by call).
class NoisyCost : public tsm::MetricCost {
 public:
  explicit NoisyCost(const tsm::Metric& initial) : initial_(initial) {}
  std::string name() const override { return "noisy"; }
  double evaluate(const tsm::Metric& m) const override {
    // (The initial metric comes back from the search's parameters to rounding.)
    if (m.pieces[0].M.isApprox(initial_.pieces[0].M, 1e-9) &&
        std::fabs(m.pieces[0].alpha - initial_.pieces[0].alpha) <= 1e-9 * initial_.pieces[0].alpha)
      return 0.9;
    return 1.0 + std::uniform_real_distribution<double>(-0.5, 0.5)(rng_);
  }

 private:
  tsm::Metric initial_;
  mutable std::mt19937 rng_{7};
};
}  // namespace

TEST_CASE("a refinement whose best scores worse when evaluated again keeps the initial metric", "[learn][refine]") {
  const tsm::RecordedMetric& m = paper_metric(1);
  const NoisyCost cost(m);
  tsm::RefineOptions o;
  o.algorithm = tsm::RefineAlgorithm::cmaes;
  o.search.iterations = 5;
  o.search.rollouts = 6;
  o.search.threads = 1;
  const tsm::RefineResult r = tsm::refine_metric(m, cost, o);
  // The search's best is a lucky draw below 0.9; drawn again it is most likely above.
  REQUIRE(r.search.best_cost < 0.9);
  CHECK(r.ended_worse);
  CHECK(r.final_cost == 0.9);
  CHECK(r.metric.pieces[0].M == m.pieces[0].M);
  CHECK(r.metric.pieces[0].alpha == m.pieces[0].alpha);
  CHECK(tsm::record_json(r.metric.provenance)["kept_initial"] == "the refined metric scored worse when evaluated again");
  REQUIRE_FALSE(r.search.notes.empty());
  CHECK(r.search.notes.back().find("worse than the initial 0.9") != std::string::npos);
}

namespace {
// A differentiable cost that fails: NaN once its alpha leaves the start's.
class NanCost : public tsm::MetricCost {
 public:
  std::string name() const override { return "broken"; }
  double evaluate(const tsm::Metric& m) const override { return m.pieces[0].alpha; }
  bool differentiable() const override { return true; }
  double evaluate(const std::vector<Eigen::MatrixXd>& a, std::vector<Eigen::MatrixXd>* g) const override {
    if (g) g->assign(a.size(), Eigen::MatrixXd::Identity(a[0].rows(), a[0].cols()));
    return calls_++ == 0 ? a[0].trace() : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  mutable int calls_ = 0;
};
}  // namespace

TEST_CASE("a cost that is NaN at a finite metric stops the refinement with an error that says so", "[learn][refine]") {
  const tsm::RecordedMetric& m = paper_metric(1);
  const NanCost cost;
  tsm::RefineOptions o;
  o.search.iterations = 20;
  try {
    tsm::refine_metric(m, cost, o);
    FAIL("no error");
  } catch (const tsm::RunError& e) {
    const std::string what = e.what();
    CHECK(what.find("the broken cost is NaN at a finite metric") != std::string::npos);
    CHECK(what.find("evaluation 2 of the L-BFGS search") != std::string::npos);
  }
}

TEST_CASE("kernels chosen again at the refined matrix: a regression where the data are polynomial in the query",
          "[learn][refine]") {
  // The paper task is linear in h before t = 3 and bilinear in (h, v) after it
  // (0.1 h v (t - 3)): a Gaussian blend, a convex combination, is biased between the
  // grid's columns and at its edges; local-quadratic weights reproduce both terms, so
  // at the refined Gaussian matrix local-quadratic must win, significantly.
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::RecordedMetric& gaussian = paper_metric(1);
  REQUIRE(gaussian.pieces[0].kernel == tsm::Kernel::gaussian);
  const tsm::LooCost cost(set, gaussian);
  tsm::RefineOptions plain;
  const tsm::RefineResult refined = tsm::refine_metric(gaussian, cost, plain);
  CHECK_FALSE(tsm::record_json(refined.metric.provenance).contains("kernel_rechoice"));
  std::vector<tsm::KernelSwitch> switches;
  const tsm::Metric rechosen = cost.rechoose_kernels(refined.metric, {}, tsm::default_ridge_candidates, switches);
  REQUIRE(switches.size() == 1);
  CHECK(switches[0].piece == 0);
  CHECK(switches[0].from == tsm::Kernel::gaussian);
  CHECK(switches[0].to == tsm::Kernel::local_quadratic);
  CHECK(switches[0].to_cost < 0.5 * switches[0].from_cost);
  CHECK(rechosen.pieces[0].kernel == tsm::Kernel::local_quadratic);
  CHECK(rechosen.pieces[0].M == refined.metric.pieces[0].M);  // the matrix stays; alpha is tuned again
  // The candidate's cost is the leave-one-out's own under the new kernel.
  CHECK(switches[0].to_cost == Approx(tsm::LooCost(set, rechosen).evaluate(rechosen)).epsilon(1e-9));
  // At the chosen kernel nothing beats it: a second choice switches nothing.
  const tsm::LooCost again(cost, rechosen);
  std::vector<tsm::KernelSwitch> none;
  again.rechoose_kernels(rechosen, {}, tsm::default_ridge_candidates, none);
  CHECK(none.empty());
  // A kept piece is never switched.
  cost.rechoose_kernels(refined.metric, {true}, tsm::default_ridge_candidates, none);
  CHECK(none.empty());
  // refine_metric with the choice: the switched piece refined again, the record says so.
  tsm::RefineOptions choose;
  choose.rechoose_kernel = true;
  const tsm::RefineResult both = tsm::refine_metric(gaussian, cost, choose);
  REQUIRE(tsm::record_json(both.metric.provenance)["kernel_rechoice"].size() == 1);
  CHECK(tsm::record_json(both.metric.provenance)["kernel_rechoice"][0]["to"] == "local-quadratic");
  CHECK(both.metric.pieces[0].kernel == tsm::Kernel::local_quadratic);
  CHECK(both.final_cost <= switches[0].to_cost * (1 + 1e-9));
  CHECK(both.initial_cost == refined.initial_cost);
  CHECK(both.search.evaluations > refined.search.evaluations);
  CHECK(tsm::record_json(both.metric.provenance)["final_cost"] == both.final_cost);
  std::cout << "paper task, one Gaussian piece refined: loo " << refined.final_cost
            << "; local-quadratic at its matrix " << switches[0].to_cost << ", refined again " << both.final_cost << "\n";
}

TEST_CASE("lbfgs on a plateau of one-hot weights restarts and reaches the policy searches' minimum",
          "[learn][refine]") {
  // The paper task's three Gaussian pieces with alpha 1e4 times metric-init's: each
  // held-out demonstration is its nearest neighbour's copy and the cost's gradient
  // nearly vanishes there. From the plateau alone lbfgs ended at 0.511 (and at 1e6
  // times, at the start's 0.898), where PoWER and CMA-ES reach 0.465; the restart from
  // the leave-one-out's bandwidth must come within 5 % of the better of those two.
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  for (double factor : {1e4, 1e6}) {
    tsm::RecordedMetric m = paper_metric(3);
    for (tsm::MetricPiece& p : m.pieces) p.alpha *= factor;
    const tsm::LooCost cost(set, m);
    tsm::RefineOptions o;
    o.algorithm = tsm::RefineAlgorithm::lbfgs;
    o.search.iterations = tsm::default_iterations(o.algorithm);
    const tsm::RefineResult lbfgs = tsm::refine_metric(m, cost, o);
    double best_policy = std::numeric_limits<double>::infinity();
    for (auto a : {tsm::RefineAlgorithm::power, tsm::RefineAlgorithm::cmaes}) {
      tsm::RefineOptions p;
      p.algorithm = a;
      p.search.iterations = 50;
      best_policy = std::min(best_policy, tsm::refine_metric(m, cost, p).final_cost);
    }
    INFO("factor " << factor << ": lbfgs " << lbfgs.final_cost << ", best policy search " << best_policy);
    CHECK(lbfgs.final_cost <= 1.05 * best_policy);
    const bool restarted = std::any_of(lbfgs.search.notes.begin(), lbfgs.search.notes.end(), [](const std::string& n) {
      return n.find("the search ended on a plateau (") != std::string::npos && n.find(", kept") != std::string::npos;
    });
    CHECK(restarted);
  }
}
