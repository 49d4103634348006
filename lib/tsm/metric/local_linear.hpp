// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Locally weighted linear regression on the query (Ude, Gams, Asfour and Morimoto,
// Task-specific generalization of discrete and periodic dynamic movement primitives,
// IEEE T-RO 2010; Cleveland 1979), the second kernel of kernels.hpp: the Gaussian
// kernel values s_i become the weights
//
//   w = e1^T (X^T K X + lambda R)^-1 X^T K,  X = [1, u_i^T],  K = diag(s_i),  R = diag(0, I),
//
// with u_i = T^T (q_i - q) the whitened query differences (T T^T = alpha M, so
// ||u_i||^2 = alpha d_i^2) and lambda the piece's ridge, so that anything linear in the
// query is reproduced exactly, off the demonstrations' grid too. The weights still sum
// to 1 and the blend stays a linear combination of the demonstrations (eq. 1), but
// they may be negative; lambda -> infinity gives back the Gaussian blend. The ridge acts
// on whitened slopes, so it is dimensionless and does not depend on the units of the
// query. When the system is singular (no ridge and fewer than q + 1 demonstrations with
// weight, in general position) the minimum-norm fit is used and the call says so.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "tsm/metric/kernels.hpp"
#include "tsm/metric/regression_system.hpp"

namespace tsm {

class LocalLinear : public KernelWeighting {
 public:
  // Buffers for q query variables and up to n demonstrations.
  LocalLinear(Eigen::Index query_dims, Eigen::Index demos);

  // The local-linear weights from kernel values `k` (>= 0, any scale; zeros are left
  // out; `k` and `out` must not overlap), query differences `e` (q x n, e_j = q_j - q) and the effective metric A =
  // alpha M. The fit uses the regressors x_j = [1, (A e_j)^T] with the ridge
  // lambda diag(0, A): the whitened form above in its dual variables (slope c = T^T g
  // for x = [1, A e]), the same weights with no square root of A, so that they are a
  // smooth function of A. S = X^T K X + lambda diag(0, A) is solved by its
  // pseudo-inverse (regression_system.hpp): the directions A ignores drop out. Returns
  // false when S has a smaller rank than 1 + rank(A) (fewer demonstrations with weight
  // than the fit needs; the minimum-norm fit is used then). No allocation.
  bool weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
               const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) override;
  bool weights_with_ridge(const Eigen::Ref<const Eigen::VectorXd>& k, double ridge,
                          Eigen::Ref<Eigen::VectorXd> out) override;

  // With b = S^+ e1, p_k = x_k^T b (w_k = s_k p_k, s the normalized kernel values),
  // c = sum_k g_k s_k x_k, beta = S^+ c, m_k = x_k^T beta and phi_k = p_k (g_k - m_k):
  //   dE/dA = -sum_k s_k (phi_k - phibar) e_k e_k^T
  //           + sym(sum_k s_k ((g_k - m_k) b_u - p_k beta_u) e_k^T) - lambda sym(beta_u b_u^T),
  // b_u and beta_u the slope parts, phibar = sum_k s_k phi_k.
  bool add_gradient(const Eigen::Ref<const Eigen::VectorXd>& s, const Eigen::Ref<const Eigen::MatrixXd>& e,
                    const Eigen::Ref<const Eigen::VectorXd>& g, double ridge, Eigen::MatrixXd& gradient) override;

 private:
  RegressionSystem system_;
  Eigen::MatrixXd sums_, a_;  // the normal equations without the ridge, and A, of the last weights()
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> metric_eigen_;
  Eigen::MatrixXd ae_;  // the regressors A e (q x n)
  Eigen::VectorXd b_, rhs_;
  // rank(A) for the A it was last found for: a leave-one-out asks for the weights of
  // every held-out demonstration under one A.
  Eigen::MatrixXd rank_of_;
  Eigen::Index a_rank_ = -1;
  // add_gradient's buffers, made at its first call.
  Eigen::VectorXd c_, beta_, p_, m_;
  Eigen::MatrixXd x_sum_;
};

}  // namespace tsm
