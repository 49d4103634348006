// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "tsm/base/errors.hpp"
#include "tsm/refine/optimizers.hpp"

namespace {
// Rosenbrock's function, 100 (y - x^2)^2 + (1 - x)^2: its minimum 0 at (1, 1).
double rosenbrock(const Eigen::VectorXd& p, Eigen::VectorXd& g) {
  const double x = p(0), y = p(1);
  g.resize(2);
  g(0) = -400 * x * (y - x * x) - 2 * (1 - x);
  g(1) = 200 * (y - x * x);
  return 100 * (y - x * x) * (y - x * x) + (1 - x) * (1 - x);
}
}  // namespace

TEST_CASE("lbfgs finds Rosenbrock's minimum at (1, 1)", "[learn][optimizers]") {
  tsm::SearchOptions o;
  o.iterations = 500;
  o.tolerance = 1e-12;
  const tsm::SearchResult r = tsm::search_lbfgs(rosenbrock, Eigen::Vector2d(-1.2, 1.0), o);
  CHECK(r.best(0) == Approx(1).margin(1e-4));
  CHECK(r.best(1) == Approx(1).margin(1e-4));
  CHECK(r.best_cost < 1e-8);
  CHECK(r.non_finite == 0);
}

TEST_CASE("lbfgs refuses trial points whose cost is not finite and never evaluates a point that is not",
          "[learn][optimizers]") {
  // sum (x_k - 3)^2, NaN beyond x_0 = 2 (a cost undefined there): the search goes as far
  // as it can towards (3, 3) and ends with a finite best, saying what it refused.
  long calls = 0, non_finite_points = 0;
  auto f = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    ++calls;
    if (!x.allFinite()) ++non_finite_points;
    g = 2 * (x.array() - 3).matrix();
    if (x(0) > 2) return std::numeric_limits<double>::quiet_NaN();
    return (x.array() - 3).square().sum();
  };
  tsm::SearchOptions o;
  o.iterations = 200;
  const tsm::SearchResult r = tsm::search_lbfgs(f, Eigen::Vector2d(0, 0), o);
  CHECK(non_finite_points == 0);
  CHECK(std::isfinite(r.best_cost));
  CHECK(r.best_cost < 18);  // below the start's
  CHECK(r.best(0) <= 2);
  CHECK(r.non_finite > 0);
  REQUIRE_FALSE(r.notes.empty());
  CHECK(r.notes.back().find("not finite") != std::string::npos);
  CHECK(r.evaluations == calls);
}

TEST_CASE("lbfgs passes on the objective's own errors instead of restarting", "[learn][optimizers]") {
  int calls = 0;
  auto f = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    if (++calls == 3) throw tsm::RunError("the cost command failed");
    g = 2 * x;
    return x.squaredNorm() + 1;
  };
  tsm::SearchOptions o;
  o.iterations = 50;
  CHECK_THROWS_AS(tsm::search_lbfgs(f, Eigen::Vector2d(1, 2), o), tsm::RunError);
  CHECK(calls == 3);
}
