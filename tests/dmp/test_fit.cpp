// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <random>

#include <Eigen/Cholesky>

#include "support/paper_fixture.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/base/errors.hpp"

namespace {
tsm::Trajectory sampled(const Eigen::VectorXd& t, const std::function<double(double)>& f) {
  tsm::Trajectory tr;
  tr.dof_names = {"y"};
  tr.t = t;
  tr.y.resize(t.size(), 1);
  for (Eigen::Index k = 0; k < t.size(); ++k) tr.y(k, 0) = f(t(k));
  return tr;
}
Eigen::VectorXd uniform(double t1, double dt) {
  const auto n = static_cast<Eigen::Index>(std::lround(t1 / dt)) + 1;
  Eigen::VectorXd t(n);
  for (Eigen::Index k = 0; k < n; ++k) t(k) = static_cast<double>(k) * dt;
  return t;
}
tsm::Formulation formulation(tsm::FormulationKind kind) {
  tsm::Formulation f;
  f.kind = kind;
  return f;
}
}  // namespace

TEST_CASE("the bump h exp(-(t-1)^2/1.2) is reproduced to 1e-3 h by the default formulation", "[dmp][fit]") {
  for (double h : {1.0, 7.0, 250.0}) {
    const tsm::Trajectory bump = sampled(uniform(5, 0.01), [h](double t) { return h * std::exp(-(t - 1) * (t - 1) / 1.2); });
    const tsm::Dmp dmp = tsm::fit_dmp(tsm::Formulation{}, 1e-9, bump);
    INFO("h = " << h << ", rmse = " << dmp.rmse);
    CHECK(dmp.rmse <= 1e-3 * h);
    // The reported RMSE is the reproduction's: a rollout on the demonstration's own
    // grid against the closed form, summed here.
    tsm::DmpSet set;
    set.formulation = tsm::Formulation{};
    set.dof_names = bump.dof_names;
    const tsm::Trajectory again = tsm::rollout(set, dmp);
    REQUIRE(again.samples() == bump.samples());
    double sum = 0;
    for (Eigen::Index k = 0; k < bump.samples(); ++k) sum += std::pow(again.y(k, 0) - bump.y(k, 0), 2);
    CHECK(dmp.rmse == Approx(std::sqrt(sum / static_cast<double>(bump.samples()))).epsilon(1e-6));
  }
}

TEST_CASE("on a non-uniform grid the bump is reproduced as well", "[dmp][fit]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> step(0.004, 0.016);
  std::vector<double> times{0.0};
  while (times.back() < 5.0) times.push_back(times.back() + step(rng));
  const Eigen::VectorXd t = Eigen::Map<Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size()));
  const tsm::Trajectory bump = sampled(t, [](double x) { return 3 * std::exp(-(x - 1) * (x - 1) / 1.2); });
  const tsm::Dmp dmp = tsm::fit_dmp(tsm::Formulation{}, 1e-9, bump);
  CHECK(!dmp.grid.uniform());
  CHECK(dmp.rmse <= 1e-3 * 3);
}

TEST_CASE("start equal to goal: linear-phase reproduces it, ijspeert2013 cannot", "[dmp][fit]") {
  // y(0) = y(T) = 0 exactly: the g - y0 scaling makes ijspeert2013's forcing vanish.
  const double pi = std::acos(-1.0);
  const tsm::Trajectory loop = sampled(uniform(2, 0.005), [pi](double t) { return 4 * std::pow(std::sin(pi * t / 2), 2); });
  const tsm::Dmp good = tsm::fit_dmp(formulation(tsm::FormulationKind::linear_phase), 1e-9, loop);
  CHECK(good.rmse <= 1e-3 * 4);
  const tsm::Dmp bad = tsm::fit_dmp(formulation(tsm::FormulationKind::ijspeert2013), 1e-9, loop);
  CHECK(bad.weights.isZero(0));
  CHECK(bad.rmse > 0.5);
}

TEST_CASE("fitting a DMP's own rollout reproduces it and recovers its forcing term", "[dmp][fit]") {
  // The rollout over [t0, t0 + tau] does not end at the source's goal, and the fit
  // takes the last sample as its goal g': so the forcing term it must find is the
  // source's shifted by alpha_z beta_z (g - g') (linear-phase), or that shift
  // rescaled by x (g' - y0') (ijspeert2013). Up to that shift, which 12 Gaussians
  // represent to about 1 %, the weights are identified.
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    tsm::Formulation f = formulation(kind);
    f.basis_count = 12;
    tsm::Dmp source;
    source.t0 = 0.5;
    source.duration = 2.0;
    source.start = Eigen::Vector2d(0.2, -1);
    source.goal = Eigen::Vector2d(1.3, 2);
    source.start_velocity = Eigen::Vector2d(0.1, 0);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> w(0, kind == tsm::FormulationKind::linear_phase ? 30 : 100);
    source.weights.resize(2, f.basis_count);
    for (Eigen::Index i = 0; i < source.weights.size(); ++i) source.weights(i) = w(rng);
    Eigen::VectorXd t(2001);
    for (Eigen::Index k = 0; k < t.size(); ++k) t(k) = 0.5 + 2.0 * static_cast<double>(k) / 2000.0;
    tsm::Trajectory demo;
    demo.dof_names = {"a", "b"};
    demo.t = t;
    demo.y = tsm::rollout_positions(f, source, {}, t);
    const tsm::Dmp fitted = tsm::fit_dmp(f, 1e-9, demo);
    CHECK(fitted.duration == Approx(2.0));
    CHECK(fitted.t0 == 0.5);
    CHECK(fitted.rmse <= 1e-4 * tsm::bounding_box_diagonal(demo.y));  // measured 6e-5 and 6e-6

    const double shift = f.alpha_z * f.beta_z;
    Eigen::VectorXd psi(f.basis_count);
    double error = 0, size = 0;
    for (double s = 0.05; s <= 0.95; s += 0.01) {
      f.basis(s, psi);
      const double x = f.gate(s);
      for (int d = 0; d < 2; ++d) {
        const double src = x * f.amplitude(source.start(d), source.goal(d)) * source.weights.row(d).dot(psi);
        const double expected = src + shift * (source.goal(d) - fitted.goal(d));
        const double found = x * f.amplitude(fitted.start(d), fitted.goal(d)) * fitted.weights.row(d).dot(psi);
        error = std::max(error, std::fabs(found - expected));
        size = std::max(size, std::fabs(expected));
      }
    }
    CHECK(error <= 2e-2 * size);  // measured 1.2 %
  }
}

TEST_CASE("the fit solves the ridge problem of the header with Phi written out", "[dmp][fit]") {
  // A second, plain implementation: Phi as a matrix, the normal equations by Eigen's
  // product and an LDLT, the targets from the fit's own ends and differences (what
  // the workspace keeps). The normal equations' condition number is about 1e9 (lambda
  // = 1e-9 of the mean diagonal), so the weights may differ by up to about 1e9
  // epsilon; measured 1.4e-12 and 3.1e-13 relative, and the forcing Phi w 5e-14 and
  // 7e-14 of its largest value.
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    tsm::Formulation f = formulation(kind);
    f.basis_count = 25;
    const tsm::Trajectory demo = sampled(uniform(2.0, 0.002), [](double t) { return std::sin(3 * t) + t * t; });
    tsm::FitWorkspace ws;
    tsm::Dmp dmp;
    tsm::fit_weights(f, 1e-9, demo, dmp, ws);
    const Eigen::Index n = demo.samples();
    Eigen::MatrixXd phi(n, f.basis_count);
    Eigen::VectorXd psi(f.basis_count);
    for (Eigen::Index k = 0; k < n; ++k) {
      const double s = (demo.t(k) - demo.t(0)) / dmp.duration;
      f.basis(s, psi);
      phi.row(k) = f.gate(s) * psi.transpose();
    }
    Eigen::MatrixXd gram = phi.transpose() * phi;
    gram.diagonal().array() += 1e-9 * gram.trace() / f.basis_count;
    const Eigen::VectorXd v = gram.ldlt().solve(phi.transpose() * ws.targets.col(0));
    const Eigen::VectorXd w = v / f.amplitude(dmp.start(0), dmp.goal(0));
    INFO(f.name());
    CHECK((dmp.weights.row(0).transpose() - w).norm() <= 1e-9 * w.norm());
    const Eigen::VectorXd forcing = phi * dmp.weights.row(0).transpose(), plain = phi * w;
    CHECK((forcing - plain).cwiseAbs().maxCoeff() <= 1e-11 * plain.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("fitting needs at least as many samples as basis functions", "[dmp][fit]") {
  const tsm::Trajectory short_demo = sampled(uniform(1, 0.1), [](double t) { return t; });  // 11 samples
  tsm::Formulation f;
  f.basis_count = 12;
  try {
    tsm::fit_dmp(f, 1e-9, short_demo, "short.csv");
    FAIL("no error");
  } catch (const tsm::InputError& e) {
    CHECK(e.file() == "short.csv");
    CHECK(std::string(e.what()).find("has 11 samples") != std::string::npos);
  }
  f.basis_count = 11;
  CHECK_NOTHROW(tsm::fit_dmp(f, 1e-9, short_demo));
}

TEST_CASE("a demonstration fits to the bit-identical weights another process stored", "[dmp][fit]") {
  // tests/golden/paper/dmps.json is dmp-fit's output for the paper's demonstrations
  // (tests/golden/pipeline.py writes and checks it); this process's fit of the same
  // demonstrations must give the same doubles, not merely close ones. (The sanitizer
  // build, at -O1, may round differently: there, to 1e-10 relative, as the golden
  // test allows it 1e-9. The rollout fit's weights are the least-squares solution to
  // about cond(R) epsilon: summing R^T (y - u) in another order moved them by 2.8e-12
  // of the largest, and the RMSE by 8.9e-14 of itself.)
#if defined(__SANITIZE_ADDRESS__)
  const double tolerance = 1e-10;
#else
  const double tolerance = 0;
#endif
  auto same = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() && a.size() > 0 &&
           (a - b).cwiseAbs().maxCoeff() <= tolerance * b.cwiseAbs().maxCoeff();
  };
  const tsm::DmpSet stored = tsm::load_dmp_set(TSM_SOURCE_DIR "/tests/golden/paper/dmps.json");
  // dmp-fit's defaults: the rollout fit, the basis count for the tolerance.
  const tsm::DmpSet here =
      tsm::fit_for_tolerance(tsm::Formulation{}, 1e-9, tsm::test::paper_dataset(), tsm::FitTarget::rollout).set;
  REQUIRE(stored.dmps.size() == here.dmps.size());
  for (std::size_t k = 0; k < here.dmps.size(); ++k) {
    INFO(here.dmps[k].id);
    CHECK(here.dmps[k].id == stored.dmps[k].id);
    CHECK(same(here.dmps[k].weights, stored.dmps[k].weights));
    CHECK(same(here.dmps[k].goal, stored.dmps[k].goal));
    CHECK(std::fabs(here.dmps[k].rmse - stored.dmps[k].rmse) <= tolerance * stored.dmps[k].rmse);
  }
}

TEST_CASE("the ends are fitted by a quadratic: exact where the movement is quadratic, noise averaged", "[dmp][fit]") {
  // y = 1 + 2 t + 3 t^2 near the start and 5 - (t - 2)^2 near the end (a movement
  // coming to rest): start 1, start velocity 2, goal 5, exactly.
  const Eigen::VectorXd t = uniform(2.0, 0.01);
  const tsm::Trajectory smooth = sampled(t, [](double s) {
    return s < 1 ? 1 + 2 * s + 3 * s * s : 5 - (s - 2) * (s - 2);
  });
  const tsm::Dmp exact = tsm::fit_dmp(tsm::Formulation{}, 1e-9, smooth);
  CHECK(exact.start(0) == Approx(1.0).epsilon(1e-12));
  CHECK(exact.start_velocity(0) == Approx(2.0).epsilon(1e-9));
  CHECK(exact.goal(0) == Approx(5.0).epsilon(1e-12));
  // White noise of 0.01 on every sample: the start velocity from the first samples
  // alone would be off by about 0.01 sqrt(2) / 0.01 = 1.4; the quadratic over 10
  // samples (0.09 s) has a standard deviation of about 0.01 sqrt(12 * 4 / 10) / 0.09 ~ 0.24.
  std::mt19937 random(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  double worst_velocity = 0, worst_start = 0;
  for (int trial = 0; trial < 20; ++trial) {
    tsm::Trajectory noisy = smooth;
    for (Eigen::Index k = 0; k < noisy.samples(); ++k) noisy.y(k, 0) += noise(random);
    const tsm::Dmp d = tsm::fit_dmp(tsm::Formulation{}, 1e-9, noisy);
    worst_velocity = std::max(worst_velocity, std::fabs(d.start_velocity(0) - 2.0));
    worst_start = std::max(worst_start, std::fabs(d.start(0) - 1.0));
  }
  INFO("worst start velocity error " << worst_velocity << ", worst start error " << worst_start);
  CHECK(worst_velocity < 0.8);
  CHECK(worst_start < 0.03);
}

TEST_CASE("default_basis_count: 100, fewer for short demonstrations, never below 50", "[dmp][fit]") {
  auto dataset_of = [](std::vector<int> samples) {
    tsm::Dataset d;
    for (int n : samples) {
      tsm::Demonstration demo;
      demo.trajectory.t = Eigen::VectorXd::LinSpaced(n, 0, 1);
      demo.trajectory.y = Eigen::MatrixXd::Zero(n, 1);
      d.demos.push_back(demo);
    }
    return d;
  };
  CHECK(tsm::default_basis_count(dataset_of({1000, 300})) == 100);
  CHECK(tsm::default_basis_count(dataset_of({1000, 60})) == 60);
  CHECK(tsm::default_basis_count(dataset_of({1000, 3})) == 50);
}

TEST_CASE("a trajectory of constant value is fitted and reproduced exactly", "[dmp][fit][edge]") {
  tsm::Trajectory c;
  c.dof_names = {"y"};
  c.t = Eigen::VectorXd::LinSpaced(101, 0, 2);
  c.y = Eigen::MatrixXd::Constant(101, 1, 0.7);
  tsm::Formulation f;
  f.basis_count = 30;
  const tsm::Dmp dmp = tsm::fit_dmp(f, 1e-9, c);
  CHECK(dmp.rmse < 1e-12);
  CHECK(dmp.weights.cwiseAbs().maxCoeff() < 1e-9);
  CHECK(dmp.goal(0) == Approx(0.7).epsilon(1e-12));
}

TEST_CASE("the rollout fit solves the ridge problem through the rollout, R from one rollout per basis function", "[dmp][fit]") {
  // A second, plain implementation: column i of R is rollout_positions of a DMP from
  // rest at 0 with goal 0 and weight 1 on basis function i alone, u the rollout with no
  // forcing (the integrator's own code, not the fit's vectorized copy of it), and the
  // ridge solved by Eigen's dense LDLT. 15 samples on a non-uniform grid (the ends are
  // not smoothed below 16), 2 DOFs, both formulations.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> step(0.05, 0.15);
  Eigen::VectorXd t(15);
  t(0) = 0.3;
  for (Eigen::Index k = 1; k < t.size(); ++k) t(k) = t(k - 1) + step(rng);
  tsm::Trajectory demo;
  demo.dof_names = {"a", "b"};
  demo.t = t;
  demo.y.resize(t.size(), 2);
  for (Eigen::Index k = 0; k < t.size(); ++k) demo.y.row(k) << std::sin(2 * t(k)) + 0.3, std::abs(t(k) - 1.0);
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    tsm::Formulation f = formulation(kind);
    f.basis_count = 6;
    tsm::FitWorkspace ws;
    tsm::Dmp dmp;
    tsm::fit_weights(f, 1e-6, demo, dmp, ws, tsm::FitTarget::rollout);
    const Eigen::VectorXd own = demo.t.array() - dmp.t0;
    Eigen::MatrixXd R(t.size(), f.basis_count);
    for (int i = 0; i < f.basis_count; ++i) {
      tsm::Dmp unit = dmp;
      unit.start = unit.goal = unit.start_velocity = Eigen::VectorXd::Zero(1);
      unit.weights = Eigen::MatrixXd::Zero(1, f.basis_count);
      unit.weights(0, i) = 1;
      // ijspeert2013's amplitude g - y0 is 0 here: its gate and basis only, with a = 1.
      if (kind == tsm::FormulationKind::ijspeert2013) unit.goal(0) = 1;
      R.col(i) = tsm::rollout_positions(f, unit, {}, own).col(0);
      if (kind == tsm::FormulationKind::ijspeert2013) {
        tsm::Dmp spring = unit;
        spring.weights.setZero();
        R.col(i) -= tsm::rollout_positions(f, spring, {}, own).col(0);  // the goal's own pull taken out
      }
    }
    tsm::Dmp still = dmp;
    still.weights.setZero();
    const Eigen::MatrixXd u = tsm::rollout_positions(f, still, {}, own);
    Eigen::MatrixXd gram = R.transpose() * R;
    gram.diagonal().array() += 1e-6 * gram.trace() / f.basis_count;
    for (Eigen::Index d = 0; d < 2; ++d) {
      const Eigen::VectorXd v = gram.ldlt().solve(R.transpose() * (demo.y.col(d) - u.col(d)));
      const Eigen::VectorXd w = v / f.amplitude(dmp.start(d), dmp.goal(d));
      INFO(f.name() << ", DOF " << d << ": fit " << dmp.weights.row(d) << ", plain " << w.transpose());
      CHECK((dmp.weights.row(d).transpose() - w).norm() <= 1e-8 * w.norm());
    }
  }
}

TEST_CASE("the paper task's demonstrations are reproduced within dmp-fit's tolerance", "[dmp][fit]") {
  // dmp-fit's default: the rollout fit, the basis count doubled from 100 until every
  // demonstration's RMSE is within 2e-5 of its bounding-box diagonal. The kink at
  // t = 3 (the reach starts with a jump in velocity) needs 400 basis functions; the
  // acceleration fit does not get there with 400 (its finite differences of the kink
  // are the floor: 2.7e-5 for h11-v3).
  const tsm::Dataset dataset = tsm::test::paper_dataset();
  const tsm::BasisChoice choice = tsm::fit_for_tolerance(tsm::Formulation{}, 1e-9, dataset, tsm::FitTarget::rollout);
  CHECK(choice.stop == tsm::BasisChoice::Stop::tolerance);
  CHECK(choice.set.formulation.basis_count == 400);
  REQUIRE(choice.tried.size() == 3);
  CHECK(choice.tried[0].first == 100);
  CHECK(choice.tried[1].first == 200);
  double worst = 0, worst_acceleration = 0;
  tsm::Formulation f;
  f.basis_count = 400;
  const tsm::DmpSet acceleration = tsm::fit_dmp_set(f, 1e-9, dataset, tsm::FitTarget::acceleration);
  for (std::size_t k = 0; k < dataset.demos.size(); ++k) {
    const double diagonal = tsm::bounding_box_diagonal(dataset.demos[k].trajectory.y);
    worst = std::max(worst, choice.set.dmps[k].rmse / diagonal);
    worst_acceleration = std::max(worst_acceleration, acceleration.dmps[k].rmse / diagonal);
  }
  INFO("largest RMSE / bbox diagonal: rollout fit " << worst << ", acceleration fit " << worst_acceleration);
  CHECK(worst <= tsm::default_reproduction_tolerance);
  CHECK(choice.tried.back().second == Approx(worst).epsilon(1e-12));
  CHECK(worst_acceleration > tsm::default_reproduction_tolerance);
}

TEST_CASE("the basis count stops where more basis functions would fit a recording's noise", "[dmp][fit]") {
  // A smooth movement with white noise of sd 1e-3: 100 basis functions leave about
  // the noise (sd sqrt(1 - 100 / 501) = 0.89 of it), 200 would leave 0.8 of it, less
  // than a quarter lower, so the count stays at 100. Without noise the same movement
  // meets the tolerance at 100.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, 1e-3);
  tsm::Dataset dataset;
  dataset.dof_names = {"y"};
  for (int i = 0; i < 3; ++i) {
    tsm::Demonstration d;
    d.id = "d" + std::to_string(i);
    d.trajectory = sampled(uniform(5, 0.01), [i](double x) { return (1 + i) * std::exp(-(x - 2) * (x - 2)); });
    dataset.demos.push_back(d);
  }
  const tsm::BasisChoice clean = tsm::fit_for_tolerance(tsm::Formulation{}, 1e-9, dataset, tsm::FitTarget::rollout);
  CHECK(clean.stop == tsm::BasisChoice::Stop::tolerance);
  CHECK(clean.set.formulation.basis_count == 100);
  for (tsm::Demonstration& d : dataset.demos)
    for (Eigen::Index k = 0; k < d.trajectory.samples(); ++k) d.trajectory.y(k, 0) += noise(rng);
  const tsm::BasisChoice noisy = tsm::fit_for_tolerance(tsm::Formulation{}, 1e-9, dataset, tsm::FitTarget::rollout);
  CHECK(noisy.stop == tsm::BasisChoice::Stop::no_gain);
  CHECK(noisy.set.formulation.basis_count == 100);
  REQUIRE(noisy.tried.size() == 2);
  CHECK(noisy.tried[1].second > 0.75 * noisy.tried[0].second);
  for (const tsm::Dmp& dmp : noisy.set.dmps) {
    CHECK(dmp.rmse > 0.8e-3);
    CHECK(dmp.rmse < 1.0e-3);
  }
  // Tolerance 0 and a limit of 150: 100, then 150 (the limit), and it stops there.
  const tsm::BasisChoice limited =
      tsm::fit_for_tolerance(tsm::Formulation{}, 1e-9, dataset, tsm::FitTarget::rollout, 0.0, 150);
  REQUIRE(limited.tried.size() >= 1);
  CHECK(limited.tried.back().first <= 150);
  CHECK(limited.set.formulation.basis_count <= 150);
}
