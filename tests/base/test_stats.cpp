// SPDX-License-Identifier: BSD-3-Clause
// base/stats: the statistics every model choice and search shares, against closed forms
// and scipy's values (Debian's python3-scipy).
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <vector>

#include "tsm/base/stats.hpp"

TEST_CASE("median, mean and standard error, by hand", "[base][stats]") {
  // 3.5, -1.25, 7, 2, 0.5: sorted -1.25, 0.5, 2, 3.5, 7; mean 11.75 / 5 = 2.35; the
  // sample standard deviation (Python's statistics.stdev) over sqrt(5).
  const std::vector<double> v{3.5, -1.25, 7.0, 2.0, 0.5};
  CHECK(tsm::median(v) == 2.0);
  CHECK(tsm::median({4.0, 1.0, 3.0, 2.0}) == 2.5);
  CHECK(tsm::mean(v) == Approx(2.35).epsilon(1e-15));
  CHECK(tsm::standard_error(v) == Approx(3.1404617494884413 / std::sqrt(5.0)).epsilon(1e-12));
}

TEST_CASE("the one-sided 95 % t quantile: scipy's values, table and expansion", "[base][stats]") {
  // scipy.stats.t.ppf(0.95, df), Debian's python3-scipy.
  const std::vector<std::pair<std::size_t, double>> scipy{
      {1, 6.313751514800932},   {2, 2.919985580355516},  {5, 2.015048372669157},   {6, 1.9431802803927816},
      {14, 1.7613101357748562}, {29, 1.6991270265334972}, {30, 1.6972608943617378}, {31, 1.6955187891366663},
      {40, 1.68385101138658},   {63, 1.6694022215079607}, {1000, 1.6463788172854639}};
  for (const auto& [df, t] : scipy) CHECK(tsm::student_t_95(df) == Approx(t).margin(1e-6));
  CHECK_THROWS(tsm::student_t_95(0));
}

TEST_CASE("Wilcoxon's signed-rank test, one-sided: scipy's p-values, and ties counted exactly", "[base][stats]") {
  // scipy.stats.wilcoxon(d, alternative="greater") (Debian's python3-scipy 1.10; exact,
  // or with mode="approx", correction=True above 100).
  CHECK(tsm::wilcoxon_greater_p({0.3, -0.1, 0.5, 0.2, 0.7, 0.4}) == Approx(0.03125));
  CHECK(tsm::wilcoxon_greater_p({0.3, -0.1, 0.5, -0.2, 0.7, 0.4}) == Approx(0.078125));
  CHECK(tsm::wilcoxon_greater_p({1, 2, 3, 4, 5, 6}) == Approx(0.015625));  // 1 / 2^6: six folds can say no more
  CHECK(tsm::wilcoxon_greater_p({-1, -2, -3, -4, -5, -6}) == Approx(1.0));
  CHECK(tsm::wilcoxon_greater_p({0, 0}) == 1.0);
  std::vector<double> d40, d150;
  for (int k = 1; k <= 40; ++k) d40.push_back(std::sin(1.3 * k) + 0.2);
  for (int k = 1; k <= 150; ++k) d150.push_back(std::sin(1.3 * k) + 0.1);
  CHECK(tsm::wilcoxon_greater_p(d40) == Approx(0.026541326487858896).epsilon(1e-9));
  CHECK(tsm::wilcoxon_greater_p(d150) == Approx(0.022046535797377857).epsilon(1e-6));
  // Ties take their mean rank (2, 2, 2, 5, 5, 5, 7; W+ = 26) and are counted exactly:
  // 4 of the 128 sign patterns reach 26 (enumerated in Python).
  CHECK(tsm::wilcoxon_greater_p({1, 1, 2, 2, 2, -1, 3}) == Approx(4.0 / 128));
}

TEST_CASE("Brent's method: the closed-form minima, in fewer evaluations than golden section", "[base][stats]") {
  // f1 = (x - 1.3)^2 (1 + (x - 1.3)^2) has its minimum at 1.3; f2 = x - log(x) on
  // (0.1, 5) at x = 1 (f2' = 1 - 1/x); f3 = |x - 0.7|, not smooth, at 0.7. Each starts
  // from the bracket's middle, its value known, as the bandwidth search starts.
  struct Case {
    std::function<double(double)> f;
    double a, b, minimum;
  };
  const std::vector<Case> cases{{[](double x) { return std::pow(x - 1.3, 2) * (1 + std::pow(x - 1.3, 2)); }, -2, 3, 1.3},
                                {[](double x) { return x - std::log(x); }, 0.1, 5, 1.0},
                                {[](double x) { return std::fabs(x - 0.7); }, -1, 2, 0.7}};
  for (const Case& c : cases) {
    int brent = 0, golden = 0;
    auto counted = [&](int& count) {
      return [&c, &count](double x) {
        ++count;
        CHECK(x >= c.a);
        CHECK(x <= c.b);
        return c.f(x);
      };
    };
    const double start = 0.5 * (c.a + c.b);
    const auto [x, fx] = tsm::brent_minimize(counted(brent), c.a, c.b, start, c.f(start), 1e-6, 100);
    const auto [xg, fg] = tsm::golden_section(counted(golden), c.a, c.b, 1e-6);
    CHECK(x == Approx(c.minimum).margin(1e-5));
    CHECK(fx == Approx(c.f(x)));
    CHECK(xg == Approx(c.minimum).margin(1e-5));
    if (c.minimum != 0.7) CHECK(brent * 2 < golden);  // smooth: superlinear
    CHECK(brent <= golden + 10);
  }
  // The evaluation budget is kept.
  int count = 0;
  tsm::brent_minimize([&](double x) { return ++count, std::cos(x); }, 0, 6, 1, std::cos(1.0), 0, 7);
  CHECK(count == 7);
}
