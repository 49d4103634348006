// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Whether a query lies within the demonstrations' support under a metric (blend's
// extrapolation warning). For each piece whose metric means something (alpha > 0),
// the queries are projected onto the directions its matrix M weighs (the eigenvectors
// of M with an eigenvalue above 1e-9 of the largest), and a query's distance is its
// Mahalanobis distance from the demonstrations' centroid there, in their own
// covariance S (regularized by 1e-12 trace S):
//
//   d_p(q)^2 = (P_p (q - c))^T S_p^{-1} (P_p (q - c)),
//   ratio(q) = max_p d_p(q) / max_i d_p(q_i).
//
// A query extrapolates when ratio(q) > kThreshold (1.1): it is farther out than 1.1
// times the farthest demonstration, in the demonstrations' own spread. The ellipsoid
// through the corners of a box holds the whole box, so a query inside a grid of
// demonstrations' range never extrapolates; outside, it does once the query is a
// tenth beyond that ellipsoid. Mahalanobis distances do not depend on the scale of M,
// only on which directions it weighs.
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"

namespace tsm {

class QuerySupport {
 public:
  static constexpr double kThreshold = 1.1;

  // queries: one column per demonstration.
  QuerySupport(const Eigen::MatrixXd& queries, const Metric& metric);

  struct Verdict {
    bool outside = false;
    double ratio = 0;      // the largest over the pieces that mean something (0: none does)
    std::size_t piece = 0; // where it is largest
  };
  Verdict check(const Eigen::Ref<const Eigen::VectorXd>& query) const;

 private:
  struct Piece {
    Eigen::MatrixXd whiten;  // k x q: S^{-1/2} P
    double farthest = 0;     // max_i |whiten (q_i - c)|
    std::size_t index = 0;
  };
  Eigen::VectorXd centroid_;
  std::vector<Piece> pieces_;
};

}  // namespace tsm
