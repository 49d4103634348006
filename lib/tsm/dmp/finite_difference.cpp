// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/finite_difference.hpp"

#include "tsm/base/errors.hpp"

namespace tsm {

void differentiate(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, Eigen::MatrixXd& dy,
                   Eigen::MatrixXd& ddy) {
  const Eigen::Index n = t.size();
  if (n < 3) throw UsageError("differentiate needs at least 3 samples");
  dy.resize(n, y.cols());
  ddy.resize(n, y.cols());
  // Coefficients of the quadratic through samples k-1, k, k+1 (steps h1, h2).
  auto second = [&](Eigen::Index k) {
    const double h1 = t(k) - t(k - 1), h2 = t(k + 1) - t(k);
    return (2.0 / (h1 * (h1 + h2))) * y.row(k - 1) - (2.0 / (h1 * h2)) * y.row(k) +
           (2.0 / (h2 * (h1 + h2))) * y.row(k + 1);
  };
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    const double h1 = t(k) - t(k - 1), h2 = t(k + 1) - t(k);
    dy.row(k) = (-h2 / (h1 * (h1 + h2))) * y.row(k - 1) + ((h2 - h1) / (h1 * h2)) * y.row(k) +
                (h1 / (h2 * (h1 + h2))) * y.row(k + 1);
    ddy.row(k) = second(k);
  }
  {
    const double h1 = t(1) - t(0), h2 = t(2) - t(1);
    dy.row(0) = (-(2 * h1 + h2) / (h1 * (h1 + h2))) * y.row(0) + ((h1 + h2) / (h1 * h2)) * y.row(1) -
                (h1 / (h2 * (h1 + h2))) * y.row(2);
    ddy.row(0) = second(1);
  }
  {
    const Eigen::Index m = n - 1;
    const double h1 = t(m - 1) - t(m - 2), h2 = t(m) - t(m - 1);
    dy.row(m) = (h2 / (h1 * (h1 + h2))) * y.row(m - 2) - ((h1 + h2) / (h1 * h2)) * y.row(m - 1) +
                ((2 * h2 + h1) / (h2 * (h1 + h2))) * y.row(m);
    ddy.row(m) = second(m - 1);
  }
}

}  // namespace tsm
