// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "tsm/dmp/finite_difference.hpp"

namespace {
Eigen::VectorXd random_grid(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(0.5, 1.5);
  Eigen::VectorXd t(n);
  t(0) = -0.3;
  for (int k = 1; k < n; ++k) t(k) = t(k - 1) + step(rng) * 0.01;
  return t;
}
}  // namespace

TEST_CASE("finite differences are exact for quadratics on a non-uniform grid", "[dmp][fd]") {
  const Eigen::VectorXd t = random_grid(40, 1);
  Eigen::MatrixXd y(t.size(), 2);
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    y(k, 0) = 3 - 2 * t(k) + 5 * t(k) * t(k);
    y(k, 1) = 0.5 * t(k);
  }
  Eigen::MatrixXd dy, ddy;
  tsm::differentiate(t, y, dy, ddy);
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    CHECK(dy(k, 0) == Approx(-2 + 10 * t(k)).margin(1e-9));
    CHECK(ddy(k, 0) == Approx(10).margin(1e-7));
    CHECK(dy(k, 1) == Approx(0.5).margin(1e-10));
    CHECK(ddy(k, 1) == Approx(0).margin(1e-7));
  }
}

TEST_CASE("the interior first derivative converges at second order on non-uniform grids", "[dmp][fd]") {
  // sin on grids of mean step h and h/2 with the same relative jitter: the error
  // should fall by about 4 (second order), not 2 (what a uniform-step formula gives).
  auto max_error = [](double scale) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> jitter(0.5, 1.5);
    std::vector<double> times{0.0};
    while (times.back() < 1.0) times.push_back(times.back() + scale * jitter(rng));
    Eigen::VectorXd t = Eigen::Map<Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size()));
    Eigen::MatrixXd y = t.array().sin().matrix();
    Eigen::MatrixXd dy, ddy;
    tsm::differentiate(t, y, dy, ddy);
    double e = 0;
    for (Eigen::Index k = 1; k + 1 < t.size(); ++k) e = std::max(e, std::fabs(dy(k, 0) - std::cos(t(k))));
    return e;
  };
  const double coarse = max_error(0.02), fine = max_error(0.01);
  CHECK(coarse / fine > 3.0);
}
