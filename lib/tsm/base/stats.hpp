// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Small summary statistics and one-dimensional search used across the library.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <utility>
#include <vector>

namespace tsm {

// The median (mean of the two middle values for an even count).
inline double median(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("median of no values");
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(values.begin(), mid));
}

// The mean (0 for no values).
inline double mean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

// The standard error of the mean: the sample standard deviation (n - 1) over sqrt(n);
// 0 for fewer than two values.
inline double standard_error(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  const double m = mean(values);
  double var = 0;
  for (double v : values) var += (v - m) * (v - m);
  return std::sqrt(var / static_cast<double>(values.size() - 1) / static_cast<double>(values.size()));
}

// The 95 % quantile of Student's t distribution with `df` degrees of freedom (the
// critical value of a one-sided test at the 5 % level): a table to 30 (scipy's
// t.ppf(0.95, df) to six decimals), the Cornish-Fisher expansion in 1/df above
// (Abramowitz and Stegun 26.7.5; within 1e-6 of scipy's from 31 on). df >= 1.
inline double student_t_95(std::size_t df) {
  static constexpr double table[] = {6.313752, 2.919986, 2.353363, 2.131847, 2.015048, 1.943180, 1.894579, 1.859548,
                                     1.833113, 1.812461, 1.795885, 1.782288, 1.770933, 1.761310, 1.753050, 1.745884,
                                     1.739607, 1.734064, 1.729133, 1.724718, 1.720743, 1.717144, 1.713872, 1.710882,
                                     1.708141, 1.705618, 1.703288, 1.701131, 1.699127, 1.697261};
  if (df == 0) throw std::invalid_argument("a t quantile needs at least one degree of freedom");
  if (df <= 30) return table[df - 1];
  const double z = 1.6448536269514722, n = static_cast<double>(df);  // the normal's 95 % quantile
  const double g1 = (z * z * z + z) / 4, g2 = (5 * std::pow(z, 5) + 16 * z * z * z + 3 * z) / 96,
               g3 = (3 * std::pow(z, 7) + 19 * std::pow(z, 5) + 17 * z * z * z - 15 * z) / 384;
  return z + g1 / n + g2 / (n * n) + g3 / (n * n * n);
}

// The one-sided p-value of Wilcoxon's signed-rank test that the differences d are
// centred above 0 (H1: d tends to be positive): zeros dropped, ties given their mean
// rank, W+ the rank sum of the positive ones, p = P(W+ >= observed) under random
// signs. Exact (every sign pattern counted, on doubled ranks so that mean ranks stay
// integers) up to 100 nonzero differences; above, the normal approximation with the
// tie correction and a continuity correction of 1/2. 1 when no difference is nonzero.
// (As scipy.stats.wilcoxon(d, alternative="greater"), exact or approximate.)
inline double wilcoxon_greater_p(const std::vector<double>& d) {
  std::vector<std::pair<double, bool>> v;  // |d|, positive
  for (double x : d)
    if (x != 0) v.emplace_back(std::fabs(x), x > 0);
  const std::size_t n = v.size();
  if (n == 0) return 1.0;
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<long> rank2(n);  // twice the mean rank
  double ties = 0;             // sum of t^3 - t over tie groups
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && v[j].first == v[i].first) ++j;
    for (std::size_t k = i; k < j; ++k) rank2[k] = static_cast<long>(i + j + 1);  // 2 x mean of i+1 .. j
    const auto t = static_cast<double>(j - i);
    ties += t * t * t - t;
    i = j;
  }
  long observed = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (v[k].second) observed += rank2[k];
  const auto m = static_cast<double>(n);
  if (n <= 100) {
    long total = 0;
    for (long r : rank2) total += r;
    std::vector<double> count(static_cast<std::size_t>(total) + 1, 0.0);
    count[0] = 1;
    long reach = 0;
    for (long r : rank2) {
      for (long s = reach; s >= 0; --s) count[static_cast<std::size_t>(s + r)] += count[static_cast<std::size_t>(s)];
      reach += r;
    }
    double tail = 0;
    for (long s = observed; s <= total; ++s) tail += count[static_cast<std::size_t>(s)];
    return std::min(1.0, tail / std::pow(2.0, m));
  }
  const double mu = m * (m + 1) / 4, var = m * (m + 1) * (2 * m + 1) / 24 - ties / 48;
  const double z = (static_cast<double>(observed) / 2 - mu - 0.5) / std::sqrt(var);
  return 0.5 * std::erfc(z / std::sqrt(2.0));
}

// Golden-section search for the minimum of a unimodal f on [a, b], until the bracket
// is narrower than `tolerance` or after `iterations` steps. Returns (x, f(x)).
template <class F>
std::pair<double, double> golden_section(F&& f, double a, double b, double tolerance, int iterations = 200) {
  constexpr double ratio = 0.6180339887498949;
  double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < iterations && b - a > tolerance; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - ratio * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + ratio * (b - a);
      f2 = f(x2);
    }
  }
  return f1 < f2 ? std::make_pair(x1, f1) : std::make_pair(x2, f2);
}

// Brent's method for the minimum of f on [a, b] (R. P. Brent, Algorithms for
// Minimization without Derivatives, 1973, ch. 5): parabolic interpolation through
// the three best points, a golden-section step where the parabola is not trusted.
// It starts from x in (a, b) whose value fx is known (no evaluation spent on it),
// and stops when the minimum is located within about `tolerance` or after
// `evaluations` evaluations. On a smooth minimum it converges superlinearly: a
// dozen evaluations where golden section takes forty. Returns (x, f(x)), the best
// point evaluated.
template <class F>
std::pair<double, double> brent_minimize(F&& f, double a, double b, double x, double fx, double tolerance,
                                         int evaluations) {
  constexpr double golden = 0.3819660112501051;  // (3 - sqrt 5) / 2
  double w = x, v = x, fw = fx, fv = fx;
  double d = 0, e = 0;
  for (int k = 0; k < evaluations; ++k) {
    const double m = 0.5 * (a + b);
    const double tol1 = tolerance + 1e-10 * std::fabs(x), tol2 = 2 * tol1;
    if (std::fabs(x - m) <= tol2 - 0.5 * (b - a)) break;
    bool parabolic = false;
    if (std::fabs(e) > tol1) {
      // The parabola through (x, fx), (w, fw), (v, fv): its vertex is x + p / q.
      const double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2 * (q - r);
      if (q > 0) p = -p;
      else q = -q;
      const double previous = e;
      e = d;
      // Trusted when it moves less than half the step before last and stays inside.
      if (std::fabs(p) < std::fabs(0.5 * q * previous) && p > q * (a - x) && p < q * (b - x)) {
        d = p / q;
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = x < m ? tol1 : -tol1;
        parabolic = true;
      }
    }
    if (!parabolic) {
      e = x < m ? b - x : a - x;
      d = golden * e;
    }
    const double u = std::fabs(d) >= tol1 ? x + d : x + (d > 0 ? tol1 : -tol1);
    const double fu = f(u);
    if (fu <= fx) {
      (u < x ? b : a) = x;
      v = w, fv = fw;
      w = x, fw = fx;
      x = u, fx = fu;
    } else {
      (u < x ? a : b) = u;
      if (fu <= fw || w == x) {
        v = w, fv = fw;
        w = u, fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u, fv = fu;
      }
    }
  }
  return {x, fx};
}

}  // namespace tsm
