// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Locally weighted quadratic regression on the query (Cleveland and Devlin, Locally
// weighted regression, JASA 1988), the third kernel of kernels.hpp: with the whitened
// query differences u_j = T^T e_j (T T^T = A, the effective metric), the regressors
//
//   x_j = [1, u_j, (u_ja u_jb) for a <= b],   p = 1 + q + q (q + 1) / 2 of them,
//
// and w = e1^T (X^T K X + lambda R)^+ X^T K with K = diag(k) (normalized) and
// R = diag(0, I): anything quadratic in the query is reproduced exactly (a bilinear
// term such as the paper task's 0.1 h v (t - 3) too), the weights sum to 1, and may be
// negative. The ridge acts on the whitened slopes and curvatures, so it is
// dimensionless. Fewer than p demonstrations with weight (in general position) and no
// ridge: the minimum-norm fit (the eigenvalues of the diagonally scaled system below
// 1e-12 of the largest are dropped), and weights() says so.
#include <Eigen/Eigenvalues>

#include "tsm/metric/kernels.hpp"

namespace tsm {

class LocalQuadratic : public KernelWeighting {
 public:
  LocalQuadratic(Eigen::Index query_dims, Eigen::Index demos);
  bool weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
               const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) override;
  static Eigen::Index regressors(Eigen::Index q) { return 1 + q + q * (q + 1) / 2; }

 private:
  Eigen::Index q_, p_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> metric_eigen_, system_eigen_;
  Eigen::MatrixXd t_, u_, x_, system_;
  Eigen::VectorXd scale_, b_, projected_;
};

}  // namespace tsm
