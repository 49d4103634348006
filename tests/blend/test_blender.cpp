// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <random>

#include "support/alloc_counter.hpp"
#include "support/metrics.hpp"
#include "support/paper_fixture.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/metric/metric_init.hpp"

namespace {
tsm::DmpSet random_set(std::mt19937_64& rng, int demos, int dofs, int queries, bool same_duration) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0.8, 1.6);
  tsm::DmpSet set;
  set.formulation.basis_count = 12;
  for (int d = 0; d < dofs; ++d) set.dof_names.push_back("y" + std::to_string(d));
  for (int q = 0; q < queries; ++q) set.query_names.push_back("q" + std::to_string(q));
  for (int i = 0; i < demos; ++i) {
    tsm::Dmp dmp;
    dmp.id = "d" + std::to_string(i);
    dmp.query = Eigen::VectorXd::NullaryExpr(queries, [&] { return n(rng); });
    dmp.duration = same_duration ? 1.2 : u(rng);
    dmp.start = Eigen::VectorXd::NullaryExpr(dofs, [&] { return n(rng); });
    dmp.goal = Eigen::VectorXd::NullaryExpr(dofs, [&] { return n(rng); });
    dmp.start_velocity = Eigen::VectorXd::NullaryExpr(dofs, [&] { return n(rng); });
    dmp.weights = Eigen::MatrixXd::NullaryExpr(dofs, 12, [&] { return 20 * n(rng); });
    dmp.grid.t = Eigen::VectorXd::LinSpaced(50, 0, dmp.duration);
    set.dmps.push_back(dmp);
  }
  return set;
}

tsm::Metric one_piece(std::mt19937_64& rng, int queries, double duration) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::MatrixXd z = Eigen::MatrixXd::NullaryExpr(queries, queries, [&] { return n(rng); });
  std::vector<std::string> names;
  for (int q = 0; q < queries; ++q) names.push_back("q" + std::to_string(q));
  return tsm::test::one_piece_metric(names, duration, z * z.transpose(), 0.7);
}

// one_piece's metric over 1 s split at 0.5 s, the second piece's matrix I / 2.
tsm::Metric two_pieces(std::mt19937_64& rng) {
  tsm::Metric metric = one_piece(rng, 2, 1.0);
  metric.pieces[0].t_end = 0.5;
  metric.pieces.push_back(metric.pieces[0]);
  metric.pieces[1].t_begin = 0.5;
  metric.pieces[1].t_end = 1.0;
  metric.pieces[1].M = Eigen::Matrix2d::Identity() / 2;
  return metric;
}

// The largest step-to-step change of column `c` of rows with t in [a, b].
double max_step(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, double a, double b) {
  double out = 0;
  for (Eigen::Index k = 1; k < t.size(); ++k)
    if (t(k - 1) >= a && t(k) <= b) out = std::max(out, (y.row(k) - y.row(k - 1)).cwiseAbs().maxCoeff());
  return out;
}
}  // namespace

TEST_CASE("the blend equals eq. 1 and 2 written out", "[blend]") {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 12; ++trial) {
    const int demos = 2 + trial, dofs = 1 + trial % 3, queries = 1 + trial % 3;
    const tsm::DmpSet set = random_set(rng, demos, dofs, queries, trial % 2 == 0);
    const tsm::Metric metric = one_piece(rng, queries, 1.0);
    std::normal_distribution<double> n(0, 1);
    const Eigen::VectorXd query = Eigen::VectorXd::NullaryExpr(queries, [&] { return n(rng); });
    const tsm::BlendResult result = tsm::blend(set, metric, query, 0.01);

    // Plain: weights by the formula, duration as their weighted mean, every
    // demonstration rolled out at its own time t0 + (t / T) tau_i.
    std::vector<double> s(static_cast<std::size_t>(demos));
    double total = 0, duration = 0;
    for (int i = 0; i < demos; ++i) {
      double d2 = 0;
      for (int a = 0; a < queries; ++a)
        for (int b = 0; b < queries; ++b)
          d2 += (query(a) - set.dmps[i].query(a)) * metric.pieces[0].alpha * metric.pieces[0].M(a, b) *
                (query(b) - set.dmps[i].query(b));
      s[static_cast<std::size_t>(i)] = std::exp(-d2);
      total += s[static_cast<std::size_t>(i)];
    }
    for (int i = 0; i < demos; ++i) duration += s[static_cast<std::size_t>(i)] / total * set.dmps[i].duration;
    const Eigen::VectorXd& t = result.trajectory.t;
    REQUIRE(t(t.size() - 1) == Approx(duration).epsilon(1e-12));
    Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(t.size(), dofs);
    for (int i = 0; i < demos; ++i) {
      const Eigen::VectorXd own = (set.dmps[i].t0 + t.array() / t(t.size() - 1) * set.dmps[i].duration).matrix();
      expected += s[static_cast<std::size_t>(i)] / total * tsm::rollout_positions(set.formulation, set.dmps[i], {}, own);
    }
    INFO("trial " << trial);
    CHECK((result.trajectory.y - expected).cwiseAbs().maxCoeff() < 1e-12 * std::max(1.0, expected.cwiseAbs().maxCoeff()));
    CHECK((result.weights.rowwise().sum().array() - 1).abs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("the offline blend rolls out only the demonstrations it weighs, and blends the same", "[blend]") {
  // A sharp metric: at each of the schedule's two queries only the nearest few
  // demonstrations have a weight that is not exactly 0 (exp underflows). With a fixed
  // transition rate nothing else depends on the others, so the blend must be the same
  // bits as with every demonstration rolled out (participants all true).
  std::mt19937_64 rng(11);
  const tsm::DmpSet set = random_set(rng, 40, 2, 2, false);
  tsm::Metric metric = one_piece(rng, 2, 1.2);
  metric.pieces[0].alpha = 1e5;
  tsm::QuerySchedule schedule;
  schedule.times = {0.0, 0.5};
  schedule.queries = {set.dmps[3].query, set.dmps[17].query};
  tsm::BlendOptions fixed;
  fixed.alpha_s = 9;
  tsm::BlendOptions all = fixed;
  all.participants.assign(set.dmps.size(), true);
  const tsm::BlendResult some = tsm::blend(set, metric, schedule.queries[0], 0.01, fixed, &schedule);
  const tsm::BlendResult every = tsm::blend(set, metric, schedule.queries[0], 0.01, all, &schedule);
  CHECK(some.trajectory.y == every.trajectory.y);
  CHECK(some.weights == every.weights);
  Eigen::Index weighed = 0;
  for (Eigen::Index i = 0; i < some.weights.cols(); ++i) weighed += (some.weights.col(i).array() != 0).any() ? 1 : 0;
  CHECK(weighed >= 2);
  CHECK(weighed < 20);
  // The rollouts themselves: zero for the demonstrations left out, the same for the others.
  std::vector<bool> only(set.dmps.size(), false);
  only[3] = true;
  const tsm::NormalizedRollouts part = tsm::normalized_rollouts(set, 11, only), whole = tsm::normalized_rollouts(set, 11);
  for (std::size_t j = 0; j < 11; ++j) {
    CHECK(part.node_positions(j).col(3) == whole.node_positions(j).col(3));
    CHECK(part.node_slopes(j).col(4).isZero(0));
  }
  CHECK_THROWS_AS(tsm::normalized_rollouts(set, 11, std::vector<bool>(3, true)), tsm::UsageError);
}

TEST_CASE("a query change follows eq. 3 at every step", "[blend][transition]") {
  std::mt19937_64 rng(4);
  const tsm::DmpSet set = random_set(rng, 6, 2, 2, true);
  const tsm::Metric metric = one_piece(rng, 2, 1.2);
  tsm::QuerySchedule schedule;
  schedule.times = {0.0, 0.4};
  schedule.queries = {Eigen::Vector2d(0.1, -0.3), Eigen::Vector2d(1.0, 0.8)};
  tsm::BlendOptions options;
  options.alpha_s = 7.5;
  const tsm::BlendResult r = tsm::blend(set, metric, schedule.queries[0], 0.01, options, &schedule);
  REQUIRE(r.transitions.size() == 1);
  CHECK(r.transitions[0].kind == tsm::TransitionKind::query);
  CHECK(r.transitions[0].time == Approx(0.4));
  // The weights at the new query, by the formula.
  Eigen::VectorXd next(6);
  double total = 0;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector2d d = schedule.queries[1] - set.dmps[i].query;
    next(i) = std::exp(-metric.pieces[0].alpha * d.dot(metric.pieces[0].M * d));
    total += next(i);
  }
  next /= total;
  const Eigen::VectorXd& t = r.trajectory.t;
  int checked = 0;
  for (Eigen::Index k = 1; k < t.size(); ++k) {
    if (t(k - 1) < r.transitions[0].time) continue;  // the change registers at the first step at or after 0.4
    const double e = std::exp(-7.5 * (t(k) - t(k - 1)));
    const Eigen::VectorXd expected = next * (1 - e) + r.weights.row(k - 1).transpose() * e;
    REQUIRE((r.weights.row(k).transpose() - expected).cwiseAbs().maxCoeff() < 1e-12);
    ++checked;
  }
  CHECK(checked > 50);
  CHECK((r.weights.row(t.size() - 1).transpose() - next).norm() < 0.01);  // after 0.8 s = 6 time constants
}

TEST_CASE("piece boundaries on the paper task: never faster than the demonstrations", "[blend][transition][paper]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitOptions options;
  options.times = {1.0, 2.5, 4.0};
  const tsm::RecordedMetric metric = tsm::init_metric(set, options);
  const tsm::Dataset demos = tsm::test::paper_dataset();
  for (const Eigen::Vector2d& query : {Eigen::Vector2d(6, 2.5), Eigen::Vector2d(4.2, 1.3), Eigen::Vector2d(10, 2.9)}) {
    const tsm::BlendResult smooth = tsm::blend(set, metric, query, 0.01);
    tsm::BlendOptions sharp_options;
    sharp_options.alpha_s = 1e9;
    const tsm::BlendResult sharp = tsm::blend(set, metric, query, 0.01, sharp_options);
    REQUIRE(smooth.transitions.size() == 2);
    for (const tsm::TransitionEvent& e : smooth.transitions) {
      double demo_step = 0;
      for (const auto& d : demos.demos)
        demo_step = std::max(demo_step, max_step(d.trajectory.t, d.trajectory.y, e.time - 0.1, e.time + 0.1));
      const double out = max_step(smooth.trajectory.t, smooth.trajectory.y, e.time - 0.1, e.time + 0.1);
      const double instant = max_step(sharp.trajectory.t, sharp.trajectory.y, e.time - 0.1, e.time + 0.1);
      std::cout << "query (" << query.transpose() << "), boundary t = " << e.time << ": alpha_s = " << e.rate
                << " /s, settles (95 %) in " << tsm::settle_time(e.rate) << " s; step ratio " << out / demo_step
                << " (instant switch: " << instant / demo_step << ")\n";
      CHECK(out <= 1.5 * demo_step);
    }
  }
}

TEST_CASE("a sharp switch uses exactly each piece's weights", "[blend][transition]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  tsm::MetricInitOptions options;
  options.pieces = 2;
  const tsm::RecordedMetric metric = tsm::init_metric(set, options);
  tsm::BlendOptions sharp;
  sharp.alpha_s = 1e12;
  const Eigen::Vector2d query(7.3, 1.8);
  const tsm::BlendResult r = tsm::blend(set, metric, query, 0.01, sharp);
  Eigen::MatrixXd queries(2, static_cast<Eigen::Index>(set.dmps.size()));
  for (std::size_t i = 0; i < set.dmps.size(); ++i) queries.col(static_cast<Eigen::Index>(i)) = set.dmps[i].query;
  tsm::KernelWeights kernel(queries);
  Eigen::VectorXd w0(queries.cols()), w1(queries.cols());
  kernel.compute(metric.pieces[0], query, w0);
  kernel.compute(metric.pieces[1], query, w1);
  for (Eigen::Index k = 0; k < r.trajectory.t.size(); ++k) {
    const double t = r.trajectory.t(k);
    if (t <= 2.5) REQUIRE((r.weights.row(k).transpose() - w0).cwiseAbs().maxCoeff() == 0.0);
    if (t >= 2.51) REQUIRE((r.weights.row(k).transpose() - w1).cwiseAbs().maxCoeff() < 1e-15);
  }
}

TEST_CASE("Blender::step allocates nothing, also when the query changes every step", "[blend][alloc]") {
  TSM_REQUIRE_ALLOCATION_COUNTING();
  std::mt19937_64 rng(12);
  const tsm::DmpSet set = random_set(rng, 15, 7, 2, false);
  const tsm::Metric metric = two_pieces(rng);
  tsm::Blender blender(set, metric, Eigen::Vector2d(0, 0), {});
  Eigen::VectorXd y(7);
  Eigen::Vector2d q(0, 0);
  const std::size_t allocations = tsm::test::allocations_during([&] {
    for (int k = 0; k <= 1500; ++k) {
      q(0) = 0.001 * k;
      blender.step(k * 1e-3, q, y);
    }
  });
  CHECK(allocations == 0);
  CHECK(y.allFinite());
}

TEST_CASE("under the similarity transport too, step and reset allocate nothing, and the blend starts at the query",
          "[blend][bindings][alloc]") {
  TSM_REQUIRE_ALLOCATION_COUNTING();
  std::mt19937_64 rng(13);
  tsm::DmpSet set = random_set(rng, 9, 3, 3, false);
  // Starts on one side of the goals, each query its start: every DOF's start bound.
  for (tsm::Dmp& dmp : set.dmps) {
    dmp.start = dmp.goal + Eigen::Vector3d(3, 1.5, -1) + 0.4 * dmp.query;
    dmp.query = dmp.start;
  }
  tsm::Metric metric = one_piece(rng, 3, 1.0);
  for (int d = 0; d < 3; ++d)
    metric.bindings.push_back({"q" + std::to_string(d), "y" + std::to_string(d), tsm::QueryBinding::To::start,
                               tsm::QueryBinding::Transport::similarity});
  const Eigen::Vector3d start = set.dmps[0].start + Eigen::Vector3d(0.5, -0.3, 0.2);
  tsm::Blender blender(set, metric, start, {});
  Eigen::VectorXd y(3);
  Eigen::Vector3d q = start;
  const std::size_t allocations = tsm::test::allocations_during([&] {
    blender.reset(start);
    for (int k = 0; k <= 1500; ++k) {
      q(0) = start(0) + 0.001 * k;
      blender.step(k * 1e-3, q, y);
      if (k == 0) CHECK((y - start).norm() < 1e-9);  // (CHECK allocates nothing when it passes)
    }
  });
  CHECK(allocations == 0);
  CHECK(y.allFinite());
}

TEST_CASE("a query far from every demonstration blends to the nearest one", "[blend]") {
  std::mt19937_64 rng(5);
  const tsm::DmpSet set = random_set(rng, 5, 2, 2, true);
  const tsm::Metric metric = one_piece(rng, 2, 1.2);
  const Eigen::Vector2d far = set.dmps[3].query + Eigen::Vector2d(1000, -1000);
  const tsm::BlendResult r = tsm::blend(set, metric, far, 0.01);
  CHECK(r.trajectory.y.allFinite());
  CHECK(r.weights.allFinite());
  CHECK(r.weights.row(0).maxCoeff() == Approx(1.0));
}

TEST_CASE("query bindings roll the blend out from the bound start and to the bound goal", "[blend][bindings]") {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 6; ++trial) {
    const int demos = 3 + trial, dofs = 2, queries = 2;
    const tsm::DmpSet set = random_set(rng, demos, dofs, queries, trial % 2 == 0);
    tsm::Metric metric = one_piece(rng, queries, 1.0);
    metric.bindings = {{"q0", "y0", tsm::QueryBinding::To::start}, {"q1", "y1", tsm::QueryBinding::To::goal}};
    const Eigen::Vector2d query(0.3, -0.8);
    const tsm::BlendResult bound = tsm::blend(set, metric, query, 0.01);
    tsm::Metric plain_metric = metric;
    plain_metric.bindings.clear();
    const tsm::BlendResult plain = tsm::blend(set, plain_metric, query, 0.01);
    const Eigen::VectorXd w = plain.weights.row(0).tail(demos).transpose();
    double start = 0, goal = 0;
    for (int i = 0; i < demos; ++i) {
      start += w(i) * set.dmps[i].start(0);
      goal += w(i) * set.dmps[i].goal(1);
    }
    CHECK(bound.trajectory.y(0, 0) == Approx(0.3).margin(1e-12));
    // The change is the response of a DMP's own rollout to moving its start and goal
    // (the same in every demonstration's normalized time): demonstration 0 moved by
    // the same amounts, rolled out by the integrator, minus its own rollout.
    tsm::Dmp moved = set.dmps[0];
    moved.start(0) += 0.3 - start;
    moved.goal(1) += -0.8 - goal;
    const Eigen::VectorXd& t = plain.trajectory.t;
    const Eigen::VectorXd own = (set.dmps[0].t0 + t.array() / t(t.size() - 1) * set.dmps[0].duration).matrix();
    const Eigen::MatrixXd response = tsm::rollout_positions(set.formulation, moved, {}, own) -
                                     tsm::rollout_positions(set.formulation, set.dmps[0], {}, own);
    INFO("trial " << trial);
    // (the closed form is exact; the RK4 integrator is good to about 1e-6 here)
    CHECK((bound.trajectory.y - plain.trajectory.y - response).cwiseAbs().maxCoeff() < 1e-5);
  }
}

TEST_CASE("a binding to a degree of freedom the set lacks is a usage error", "[blend][bindings]") {
  std::mt19937_64 rng(2);
  const tsm::DmpSet set = random_set(rng, 3, 1, 1, true);
  tsm::Metric metric = one_piece(rng, 1, 1.0);
  metric.bindings = {{"q0", "elbow", tsm::QueryBinding::To::start}};
  CHECK_THROWS_WITH(tsm::blend(set, metric, Eigen::VectorXd::Zero(1), 0.01),
                    Catch::Contains("binds \"q0\" to \"elbow\", which is not a degree of freedom of the DMP set"));
}

TEST_CASE("a Blender made from temporaries owns what it needs (no dangling reference)", "[blend]") {
  // The metric (and the DMP set) as temporaries: the Blender keeps its own copy of the
  // metric, so stepping reads nothing freed (the ASan pass of scripts/test would report
  // it), and it gives the offline blend (eq. 1 at each time; blend.hpp) of the same set.
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::Metric& metric = tsm::test::paper_metric(3);
  const Eigen::Vector2d q(6, 2.5);
  const tsm::BlendResult offline = tsm::blend(set, metric, q, 0.01);
  tsm::Blender temporary(tsm::DmpSet(set), tsm::Metric(metric), q);
  Eigen::VectorXd b(1);
  REQUIRE(offline.trajectory.samples() == 501);
  for (Eigen::Index k = 0; k < offline.trajectory.samples(); ++k) {
    const double t = offline.trajectory.t(k);
    temporary.step(t, q, b);
    INFO("t = " << t);
    REQUIRE(b(0) == Approx(offline.trajectory.y(k, 0)).epsilon(1e-12).margin(1e-12));
  }
}

TEST_CASE("a DmpIntegrator made from temporaries owns what it needs", "[dmp][rollout]") {
  // Stepped from temporaries, it gives the offline rollout (rollout_positions) of the
  // same demonstration at the same times.
  const tsm::Dmp& dmp = tsm::test::paper_dmps().dmps[4];
  const tsm::Formulation& formulation = tsm::test::paper_dmps().formulation;
  tsm::DmpIntegrator temporary{tsm::Formulation(formulation), tsm::Dmp(dmp)};
  temporary.reset();
  Eigen::VectorXd times(501);
  for (Eigen::Index k = 0; k < times.size(); ++k) times(k) = dmp.t0 + 0.01 * static_cast<double>(k);
  const Eigen::MatrixXd offline = tsm::rollout_positions(formulation, dmp, {}, times);
  for (Eigen::Index k = 1; k < times.size(); ++k) {
    temporary.step(0.01);
    INFO("step " << k);
    REQUIRE(temporary.position()(0) == Approx(offline(k, 0)).epsilon(1e-9).margin(1e-12));
  }
}

TEST_CASE("a control step finer than the finest node step interpolates between nodes no closer than it",
          "[blend]") {
  // Memory and start-up do not grow below 0.01 s: at dt = 0.001 the nodes are 0.01 s
  // apart, and the Hermite interpolation between them stays within 1e-5 of the
  // range of the blend with a node at every millisecond (finest_node_step 0).
  std::mt19937_64 rng(7);
  const tsm::DmpSet set = random_set(rng, 6, 3, 2, false);
  const tsm::Metric metric = one_piece(rng, 2, 1.0);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(2);
  tsm::BlendOptions fine, floored;
  fine.grid_step = floored.grid_step = 0.001;
  fine.finest_node_step = 0;
  tsm::Blender a(set, metric, q, floored), b(set, metric, q, fine);
  CHECK(a.grid_nodes() == static_cast<std::size_t>(std::round(a.duration() / 0.01)) + 1);
  CHECK(b.grid_nodes() == static_cast<std::size_t>(std::round(b.duration() / 0.001)) + 1);
  Eigen::VectorXd ya(3), yb(3);
  double worst = 0, range = 0;
  for (int k = 0; k * 0.001 <= a.duration(); ++k) {
    a.step(k * 0.001, q, ya);
    b.step(k * 0.001, q, yb);
    worst = std::max(worst, (ya - yb).cwiseAbs().maxCoeff());
    range = std::max(range, yb.cwiseAbs().maxCoeff());
  }
  CHECK(worst < 1e-5 * range);
}

namespace {
// A Blender with streamed rollouts on `threads` threads against one without, stepped
// together at 1 kHz over two pieces with a query change every 0.1 s: whether every
// setpoint, weight and transition rate is the same to the bit, and the allocations
// during the streamed Blender's steps (the reference's steps allocate nothing either).
bool streamed_matches(int threads, std::size_t& allocations) {
  std::mt19937_64 rng(21);
  const tsm::DmpSet set = random_set(rng, 40, 3, 2, false);
  const tsm::Metric metric = two_pieces(rng);
  tsm::BlendOptions plain;
  plain.grid_step = 0.001;
  plain.finest_node_step = 0.001;  // many nodes, so that the steps can overtake the workers
  tsm::Blender reference(set, metric, Eigen::Vector2d(0, 0), plain);
  tsm::BlendOptions options = plain;
  options.streamed_rollouts = true;
  options.threads = threads;
  tsm::Blender streamed(set, metric, Eigen::Vector2d(0, 0), options);
  Eigen::VectorXd y(3), expected(3);
  Eigen::Vector2d q(0, 0);
  bool same = true;
  allocations = tsm::test::allocations_during([&] {
    for (int k = 0; k <= 1700; ++k) {
      if (k % 100 == 0) q << 0.3 * std::sin(k), 0.3 * std::cos(k);
      streamed.step(k * 1e-3, q, y);
      reference.step(k * 1e-3, q, expected);
      same = same && y == expected && streamed.last_event().rate == reference.last_event().rate &&
             streamed.weights() == reference.weights();
    }
  });
  return same;
}
}  // namespace

TEST_CASE("streamed rollouts: the same setpoints, weights and transitions to the bit, on 1 to 3 threads",
          "[blend][streamed]") {
  for (int threads : {1, 2, 3}) {
    INFO(threads << " threads");
    std::size_t allocations = 0;
    CHECK(streamed_matches(threads, allocations));
  }
}

TEST_CASE("streamed rollouts: steps allocate nothing while the workers run", "[blend][alloc][streamed]") {
  TSM_REQUIRE_ALLOCATION_COUNTING();
  std::size_t allocations = 0;
  REQUIRE(streamed_matches(2, allocations));
  CHECK(allocations == 0);
}
