// SPDX-License-Identifier: BSD-3-Clause
// The predictive band (metric/band.hpp): its closed form for equal weights, its
// calibration on a noisy set whose noise is known, its growth outside the
// demonstrations, the Blender's band without allocation, and the metric file's field.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <random>

#include "support/alloc_counter.hpp"
#include "support/metrics.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/metric/band.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"

namespace {
const double pi = 3.14159265358979323846;

// The noisy task: y(t) = (0.5 + q) sin(pi t / 2) + 0.3 q^2 t on [0, 2] s (50 Hz), plus
// per demonstration an offset N(0, offset_sd) and per sample N(0, sample_sd).
struct NoisyTask {
  double offset_sd = 0.05, sample_sd = 0.01;
  static double truth(double t, double q) { return (0.5 + q) * std::sin(pi * t / 2) + 0.3 * q * q * t; }
  tsm::Trajectory draw(double q, std::mt19937& rng) const {
    std::normal_distribution<double> offset(0, offset_sd), sample(0, sample_sd);
    const double b = offset(rng);
    tsm::Trajectory tr;
    tr.dof_names = {"y"};
    tr.t.resize(101);
    tr.y.resize(101, 1);
    for (int k = 0; k < 101; ++k) {
      tr.t(k) = 0.02 * k;
      tr.y(k, 0) = truth(tr.t(k), q) + b + sample(rng);
    }
    return tr;
  }
  tsm::Dataset dataset(int count, std::mt19937& rng) const {
    tsm::Dataset data;
    data.query_names = {"q"};
    data.dof_names = {"y"};
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < count; ++i) {
      tsm::Demonstration d;
      d.id = "d" + std::to_string(i);
      d.query = Eigen::VectorXd::Constant(1, u(rng));
      d.trajectory = draw(d.query(0), rng);
      data.demos.push_back(d);
    }
    return data;
  }
};

// k demonstrations at rest at values v_i (queries 0, 1, ...).
tsm::DmpSet resting_set(const std::vector<double>& values) {
  tsm::Dataset data;
  data.query_names = {"q"};
  data.dof_names = {"y"};
  for (std::size_t i = 0; i < values.size(); ++i) {
    tsm::Demonstration d;
    d.id = "d" + std::to_string(i);
    d.query = Eigen::VectorXd::Constant(1, static_cast<double>(i));
    d.trajectory.dof_names = {"y"};
    d.trajectory.t = Eigen::VectorXd::LinSpaced(201, 0, 1);
    d.trajectory.y = Eigen::MatrixXd::Constant(201, 1, values[i]);
    data.demos.push_back(d);
  }
  return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
}
// A Blender with the band, at query 0.5 of a one-query set.
tsm::Blender band_blender(const tsm::DmpSet& set, const tsm::Metric& metric) {
  tsm::BlendOptions options;
  options.uncertainty = true;
  return tsm::Blender(set, metric, Eigen::VectorXd::Constant(1, 0.5), options);
}

// The band one second into a blend at query q.
double band_at_one_second(tsm::Blender& blender, double q) {
  Eigen::VectorXd y(1);
  blender.reset(Eigen::VectorXd::Constant(1, q));
  blender.step(1.0, Eigen::VectorXd::Constant(1, q), y);
  return blender.band()(0);
}
}  // namespace

TEST_CASE("equal weights over k demonstrations: the band is sqrt(1 + 1/k) times their sample deviation",
          "[band]") {
  const std::vector<double> v{0.3, -0.1, 0.7, 0.2, 0.5};
  const double k = static_cast<double>(v.size());
  double mean = 0, s2 = 0;
  for (double x : v) mean += x / k;
  for (double x : v) s2 += (x - mean) * (x - mean) / (k - 1);
  const tsm::DmpSet set = resting_set(v);
  tsm::Metric metric = tsm::test::one_piece_metric({"q"}, 1.0, Eigen::MatrixXd::Identity(1, 1), 0.0);
  metric.pieces[0].band = tsm::PieceBand{1, 0};

  // The residuals: e_i = v_i - mean of the others, r_i^2 = e_i^2 / (1 + 1 / (k - 1)).
  Eigen::MatrixXd queries(1, set.dmps.size());
  for (std::size_t i = 0; i < set.dmps.size(); ++i) queries(0, static_cast<Eigen::Index>(i)) = set.dmps[i].query(0);
  const tsm::BandResiduals r =
      tsm::band_residuals(tsm::loo_rollouts(set, 11, metric.bindings), metric, queries);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double e = v[i] - (k * mean - v[i]) / (k - 1);
    CHECK(r.squared(0, 5 * static_cast<Eigen::Index>(v.size()) + static_cast<Eigen::Index>(i)) ==
          Approx(e * e).margin(1e-12));
    CHECK(r.leverage(0, static_cast<Eigen::Index>(i)) == Approx(1 + 1 / (k - 1)));
  }

  tsm::BlendOptions options;
  options.uncertainty = true;
  tsm::Blender blender(set, metric, Eigen::VectorXd::Constant(1, 2.5), options);
  REQUIRE(blender.band_names() == std::vector<std::string>{"y_sd"});
  Eigen::VectorXd y(1);
  for (double t : {0.0, 0.37, 1.0}) {
    blender.step(t, Eigen::VectorXd::Constant(1, 2.5), y);
    CHECK(y(0) == Approx(mean).margin(1e-9));
    CHECK(blender.band()(0) == Approx(std::sqrt((1 + 1 / k) * s2)).epsilon(1e-6));
  }
  CHECK(blender.effective_demos() == Approx(k));
}

TEST_CASE("above 1,000 demonstrations every k-th one's residuals are made, and the band stays the closed form's",
          "[band]") {
  // 1,500 demonstrations at rest (k = 2: 750 held out), equal weights: the band is
  // sqrt(1 + 1/k) times the deviation of the held-out residuals' normalized values,
  // the sample deviation of all the values to within sampling error (1500 draws: 4 %).
  std::mt19937 rng(9);
  std::normal_distribution<double> draw(0, 0.2);
  std::vector<double> v(1500);
  for (double& x : v) x = draw(rng);
  const tsm::DmpSet set = resting_set(v);
  tsm::Metric metric = tsm::test::one_piece_metric({"q"}, 1.0, Eigen::MatrixXd::Identity(1, 1), 0.0);
  metric.pieces[0].band = tsm::PieceBand{1, 0};
  Eigen::MatrixXd queries(1, set.dmps.size());
  for (std::size_t i = 0; i < set.dmps.size(); ++i) queries(0, static_cast<Eigen::Index>(i)) = set.dmps[i].query(0);
  const tsm::BandResiduals r = tsm::band_residuals(tsm::loo_rollouts(set, 11, metric.bindings), metric, queries);
  CHECK(r.held.size() == 750);
  CHECK(r.mask.sum() == 750);
  CHECK(r.held[1] == 2);
  double mean = 0, s2 = 0;
  for (double x : v) mean += x / 1500;
  for (double x : v) s2 += (x - mean) * (x - mean) / 1499;
  tsm::Blender blender = band_blender(set, metric);
  CHECK(band_at_one_second(blender, 3.0) == Approx(std::sqrt((1 + 1.0 / 1500) * s2)).epsilon(0.08));
  const std::vector<tsm::BandCalibration> found = tsm::calibrate_bands(set, metric);
  CHECK(found[0].coverage95 == Approx(0.95).margin(0.01));
}

TEST_CASE("calibrated on seeded noisy sets, the band covers new demonstrations' samples at its nominal rates",
          "[band]") {
  // Six sets of 100 demonstrations, each calibrated on itself and tested on 200 new
  // demonstrations of the same process at fresh queries. One set's offsets pin its
  // band's scale to about 1 / sqrt(2 * 100) = 7 % (and the test's 200 to 5 %), a 95 %
  // band's coverage to about +-2.5 points; over six sets, to about 1 point.
  const NoisyTask task;
  double inside68 = 0, inside95 = 0, samples = 0;
  for (int seed = 11; seed <= 16; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, task.dataset(100, rng));
    tsm::Metric metric =
        tsm::test::one_piece_metric({"q"}, 2.0, Eigen::MatrixXd::Identity(1, 1), 20.0, tsm::Kernel::local_linear);
    metric.pieces[0].ridge = 1e-4;
    const std::vector<tsm::BandCalibration> found = tsm::calibrate_bands(set, metric);
    REQUIRE(found.size() == 1);
    REQUIRE(metric.pieces[0].band);
    CHECK(found[0].coverage95 == Approx(0.95).margin(0.03));
    tsm::BlendOptions options;
    options.uncertainty = true;
    options.grid_step = 0.02;
    tsm::Blender blender(set, metric, Eigen::VectorXd::Constant(1, 0.5), options);
    std::uniform_real_distribution<double> u(0.05, 0.95);
    Eigen::VectorXd y(1);
    for (int n = 0; n < 200; ++n) {
      const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, u(rng));
      const tsm::Trajectory truth = task.draw(q(0), rng);
      blender.reset(q);
      for (Eigen::Index k = 0; k < truth.t.size(); ++k) {
        blender.step(truth.t(k) * blender.duration() / 2.0, q, y);
        const double z = std::fabs(truth.y(k, 0) - y(0)) / blender.band()(0);
        inside68 += z <= 1 ? 1 : 0;
        inside95 += z <= 1.959963984540054 ? 1 : 0;
        samples += 1;
      }
    }
  }
  CHECK(inside68 / samples == Approx(0.6827).margin(0.03));
  CHECK(inside95 / samples == Approx(0.95).margin(0.02));
}

TEST_CASE("a local-linear band widens outside the demonstrations; the Blender's band step allocates nothing",
          "[band]") {
  const NoisyTask task;
  std::mt19937 rng(3);
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, task.dataset(20, rng));
  tsm::Metric metric =
      tsm::test::one_piece_metric({"q"}, 2.0, Eigen::MatrixXd::Identity(1, 1), 5.0, tsm::Kernel::local_linear);
  metric.pieces[0].ridge = 1e-4;
  tsm::calibrate_bands(set, metric);
  tsm::Blender blender = band_blender(set, metric);
  Eigen::VectorXd y(1);
  auto band_at = [&](double q) { return band_at_one_second(blender, q); };
  const double inside = band_at(0.5), out1 = band_at(1.5), out2 = band_at(3.0);
  CHECK(out1 > 1.5 * inside);
  CHECK(out2 > 1.5 * out1);
  blender.reset(Eigen::VectorXd::Constant(1, 0.5));
  blender.step(0.0, Eigen::VectorXd::Constant(1, 0.5), y);
  const std::size_t allocations = tsm::test::allocations_during([&] {
    for (int k = 1; k <= 100; ++k) blender.step(0.01 * k, Eigen::VectorXd::Constant(1, k < 50 ? 0.5 : 0.7), y);
  });
  if (tsm::test::counting_allocations()) CHECK(allocations == 0);
}

TEST_CASE("noise-free demonstrations at random queries: the band narrows near a demonstration", "[band]") {
  // The blend error of a smooth function grows with the distance to the demonstrations;
  // the held-out errors show it (their nearest others lie at various distances), so
  // the calibration takes a distance exponent > 0, and the band at a demonstration's
  // own query is below half the band midway in the widest gap.
  NoisyTask task;
  task.offset_sd = task.sample_sd = 0;
  std::mt19937 rng(5);
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, task.dataset(30, rng));
  // A narrow Gaussian kernel (sd 0.035, about the queries' spacing): the blend nearly
  // reproduces a demonstration at its own query, and misses most between two.
  tsm::Metric metric = tsm::test::one_piece_metric({"q"}, 2.0, Eigen::MatrixXd::Identity(1, 1), 400.0);
  const std::vector<tsm::BandCalibration> found = tsm::calibrate_bands(set, metric);
  REQUIRE(found.size() == 1);
  CHECK(metric.pieces[0].band->distance > 0);
  std::vector<double> q;
  for (const tsm::Dmp& d : set.dmps) q.push_back(d.query(0));
  std::sort(q.begin(), q.end());
  std::size_t widest = 0;
  for (std::size_t k = 1; k + 1 < q.size(); ++k)
    if (q[k + 1] - q[k] > q[widest + 1] - q[widest]) widest = k;
  tsm::Blender blender = band_blender(set, metric);
  auto band_at = [&](double at) { return band_at_one_second(blender, at); };
  const double at_demo = band_at(q[widest]), midway = band_at(0.5 * (q[widest] + q[widest + 1]));
  CHECK(at_demo < 0.5 * midway);
}

TEST_CASE("the band is written with the metric and read back; without one, --uncertainty is refused", "[band]") {
  const tsm::DmpSet set = resting_set({0.1, 0.2, 0.4});
  tsm::RecordedMetric metric;
  static_cast<tsm::Metric&>(metric) = tsm::test::one_piece_metric({"q"}, 1.0, Eigen::MatrixXd::Identity(1, 1), 1.0);
  tsm::BlendOptions options;
  options.uncertainty = true;
  try {
    tsm::Blender blender(set, metric, Eigen::VectorXd::Zero(1), options);
    FAIL("a metric without a band was taken");
  } catch (const tsm::UsageError& e) {
    CHECK(std::string(e.what()) ==
          "the metric's piece 1 has no calibrated band, which the uncertainty needs: metric-init, metric-refine and "
          "segment write one");
  }
  metric.pieces[0].band = tsm::PieceBand{1.25, 0.0625};
  const tsm::RecordedMetric back =
      tsm::metric_from_document(tsm::parse_json_document(tsm::to_json_text(tsm::metric_to_json(metric)), "m.json"));
  REQUIRE(back.pieces[0].band);
  CHECK(back.pieces[0].band->scale == 1.25);
  CHECK(back.pieces[0].band->pooling == 0.0625);
}
