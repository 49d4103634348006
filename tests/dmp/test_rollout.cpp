// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "support/alloc_counter.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/rollout.hpp"

namespace {
tsm::Dmp random_dmp(const tsm::Formulation& f, int dofs, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  tsm::Dmp dmp;
  dmp.t0 = 0;
  dmp.duration = 1.5;
  dmp.start = Eigen::VectorXd::NullaryExpr(dofs, [&] { return n(rng); });
  dmp.goal = Eigen::VectorXd::NullaryExpr(dofs, [&] { return n(rng); });
  dmp.start_velocity = Eigen::VectorXd::Zero(dofs);
  dmp.weights = Eigen::MatrixXd::NullaryExpr(dofs, f.basis_count, [&] { return 50 * n(rng); });
  dmp.grid.t = Eigen::VectorXd::LinSpaced(301, 0, 1.5);
  return dmp;
}
}  // namespace

TEST_CASE("with zero forcing the rollout is the critically damped closed form", "[dmp][rollout]") {
  // tau^2 y'' + alpha_z tau y' + alpha_z beta_z (y - g) = 0 with beta_z = alpha_z / 4 has the double
  // root w = alpha_z / (2 tau): y = g + (A + B t) exp(-w t), A = y0 - g, B = y'(0) + w A.
  tsm::Formulation f;
  tsm::Dmp dmp;
  dmp.t0 = 0;
  dmp.duration = 2.0;
  dmp.start = Eigen::Vector2d(1.0, -3.0);
  dmp.goal = Eigen::Vector2d(0.25, 2.0);
  dmp.start_velocity = Eigen::Vector2d(0.5, 0.0);
  dmp.weights = Eigen::MatrixXd::Zero(2, f.basis_count);
  dmp.grid.t = Eigen::VectorXd::LinSpaced(2001, 0, 2);
  const Eigen::MatrixXd y = tsm::rollout_positions(f, dmp, {}, dmp.grid.t);
  const double w = f.alpha_z / (2 * dmp.duration);
  for (Eigen::Index k = 0; k < dmp.grid.t.size(); ++k) {
    const double t = dmp.grid.t(k);
    for (int d = 0; d < 2; ++d) {
      const double a = dmp.start(d) - dmp.goal(d);
      const double b = dmp.start_velocity(d) + w * a;
      REQUIRE(y(k, d) == Approx(dmp.goal(d) + (a + b * t) * std::exp(-w * t)).margin(1e-9));
    }
  }
}

TEST_CASE("RK4 converges at fourth order", "[dmp][rollout]") {
  tsm::Formulation f;
  f.basis_count = 10;
  const tsm::Dmp dmp = random_dmp(f, 2, 3);
  auto end_at = [&](int steps) {
    tsm::DmpIntegrator integrator(f, dmp);
    for (int k = 0; k < steps; ++k) integrator.step(dmp.duration / steps);
    return Eigen::VectorXd(integrator.position());
  };
  const Eigen::VectorXd reference = end_at(8000);
  const double e1 = (end_at(100) - reference).norm(), e2 = (end_at(200) - reference).norm();
  INFO("errors " << e1 << " " << e2);
  CHECK(e1 / e2 > 13.0);
  CHECK(e1 / e2 < 19.0);
}

TEST_CASE("the integrator equals a textbook RK4 with the Gaussians written out", "[dmp][rollout]") {
  // A second, plain implementation: the forcing from exp() per basis function (no
  // recurrence), the transformation system as one vector equation, the classical
  // RK4 stages. Same method, different arithmetic: they agree to rounding.
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    tsm::Formulation f;
    f.kind = kind;
    f.basis_count = 25;
    const tsm::Dmp dmp = random_dmp(f, 3, 8);
    const double tau = dmp.duration, az = f.alpha_z, bz = f.beta_z, sigma = f.sigma();
    auto forcing = [&](double t) {
      const double s = t / tau;
      Eigen::VectorXd psi(f.basis_count);
      for (int i = 0; i < f.basis_count; ++i) psi(i) = std::exp(-std::pow(s - f.center(i), 2) / (2 * sigma * sigma));
      if (kind == tsm::FormulationKind::ijspeert2013) psi /= psi.sum();
      Eigen::VectorXd out = dmp.weights * psi * f.gate(s);
      for (Eigen::Index d = 0; d < out.size(); ++d) out(d) *= f.amplitude(dmp.start(d), dmp.goal(d));
      return out;
    };
    auto derivative = [&](double t, const Eigen::VectorXd& x) {  // x = (y, z)
      const Eigen::Index n = dmp.dofs();
      Eigen::VectorXd dx(2 * n);
      dx.head(n) = x.tail(n) / tau;
      dx.tail(n) = (az * (bz * (dmp.goal - x.head(n)) - x.tail(n)) + forcing(t)) / tau;
      return dx;
    };
    Eigen::VectorXd x(2 * dmp.dofs());
    x << dmp.start, tau * dmp.start_velocity;
    tsm::DmpIntegrator integrator(f, dmp);
    const double h = 2e-3;
    double worst = 0;
    for (int k = 0; k < 1000; ++k) {
      const double t = k * h;
      const Eigen::VectorXd k1 = derivative(t, x), k2 = derivative(t + h / 2, x + h / 2 * k1),
                            k3 = derivative(t + h / 2, x + h / 2 * k2), k4 = derivative(t + h, x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      integrator.step(h);
      worst = std::max(worst, (integrator.position() - x.head(dmp.dofs())).cwiseAbs().maxCoeff() /
                                  x.head(dmp.dofs()).cwiseAbs().maxCoeff());
    }
    INFO(f.name() << ": largest relative difference " << worst);
    CHECK(worst <= 1e-13);  // measured 1.6e-15 and 2.2e-16
  }
}

TEST_CASE("a new duration replays the same path in scaled time", "[dmp][rollout]") {
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    tsm::Formulation f;
    f.kind = kind;
    f.basis_count = 15;
    tsm::Dmp dmp = random_dmp(f, 3, 9);
    dmp.start_velocity = Eigen::Vector3d(0.3, -0.2, 1.0);
    const Eigen::MatrixXd own = tsm::rollout_positions(f, dmp, {}, dmp.grid.t);
    tsm::RolloutOptions slow;
    slow.duration = 2.5 * dmp.duration;
    const Eigen::VectorXd times = tsm::rollout_times(dmp, slow);
    CHECK(times(times.size() - 1) == Approx(2.5 * dmp.duration));
    const Eigen::MatrixXd scaled = tsm::rollout_positions(f, dmp, slow, times);
    CHECK((scaled - own).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("ijspeert2013 with a new goal scales the movement about its start", "[dmp][rollout]") {
  // With the forcing term scaled by (g - y0) and a start at rest, y - y0 scales with
  // (g - y0): the invariance the formulation was designed for.
  tsm::Formulation f;
  f.kind = tsm::FormulationKind::ijspeert2013;
  f.basis_count = 20;
  const tsm::Dmp dmp = random_dmp(f, 2, 21);
  const Eigen::MatrixXd own = tsm::rollout_positions(f, dmp, {}, dmp.grid.t);
  tsm::RolloutOptions options;
  const Eigen::Vector2d factor(2.0, -0.5);
  options.goal = dmp.start + factor.cwiseProduct(dmp.goal - dmp.start);
  const Eigen::MatrixXd moved = tsm::rollout_positions(f, dmp, options, dmp.grid.t);
  for (int d = 0; d < 2; ++d) {
    const Eigen::VectorXd expected = dmp.start(d) + factor(d) * (own.col(d).array() - dmp.start(d));
    CHECK((moved.col(d) - expected).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("an RK4 step allocates nothing", "[dmp][rollout][alloc]") {
  TSM_REQUIRE_ALLOCATION_COUNTING();
  tsm::Formulation f;
  f.basis_count = 25;
  const tsm::Dmp dmp = random_dmp(f, 7, 4);
  tsm::DmpIntegrator integrator(f, dmp);
  const std::size_t allocations = tsm::test::allocations_during([&] {
    for (int k = 0; k < 1000; ++k) integrator.step(1e-3);
  });
  CHECK(allocations == 0);
  CHECK(integrator.position().allFinite());
}

TEST_CASE("rollout times: own grid, or a uniform step that ends at the duration", "[dmp][rollout]") {
  tsm::Formulation f;
  tsm::Dmp dmp = random_dmp(f, 1, 1);
  dmp.t0 = 2.0;
  dmp.grid.t = Eigen::Vector3d(2.0, 2.1, 3.5);
  CHECK(tsm::rollout_times(dmp, {}) == dmp.grid.t);
  tsm::RolloutOptions options;
  options.dt = 0.4;
  const Eigen::VectorXd t = tsm::rollout_times(dmp, options);
  REQUIRE(t.size() == 5);  // 2.0 2.4 2.8 3.2 3.5
  CHECK(t(3) == Approx(3.2));
  CHECK(t(4) == 3.5);
  options.dt = 0.5;
  CHECK(tsm::rollout_times(dmp, options).size() == 4);
}
