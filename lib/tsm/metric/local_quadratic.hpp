// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Locally weighted quadratic regression on the query (Cleveland and Devlin, Locally
// weighted regression, JASA 1988), the third kernel of kernels.hpp. In whitened query
// differences u_j = T^T e_j (T T^T = A, the effective metric) it fits
//
//   f(u) = a + b^T u + u^T C u   (C symmetric),  minimizing
//   sum_j k_j (y_j - f(u_j))^2 + lambda (||b||^2 + ||C||_F^2),
//
// and w_j are the coefficients of the y_j in a: anything quadratic in the query is
// reproduced exactly (a bilinear term such as the paper task's 0.1 h v (t - 3) too),
// the weights sum to 1, and may be negative. The ridge acts on the whitened slopes and
// curvatures, so it is dimensionless, and it does not depend on the whitening's
// rotation (T Q gives the same weights for any orthogonal Q). Computed, as
// local-linear is, in dual variables with no square root of A: with v = A e the
// regressors are
//
//   x_j = [1, v_j, (v_ja v_jb) for a <= b],   p = 1 + q + q (q + 1) / 2 of them,
//
// (f = a + g^T v + v^T G v, b = T^T g, C = T^T G T), and the ridge is
// lambda (g^T A g + tr(G A G A)): in the coefficients c_ab of v_a v_b
// (G_aa = c_aa, G_ab = G_ba = c_ab / 2), the block P_(ab),(cd) = (A_ac A_bd + A_ad A_bc) / 2.
// The weights are then a smooth function of A. S = X^T K X + lambda diag(0, A, P) is
// solved by its pseudo-inverse (regression_system.hpp); fewer demonstrations with
// weight than 1 + r + r (r + 1) / 2 (r = rank A, in general position) and no ridge:
// the minimum-norm fit, and weights() says so.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "tsm/metric/kernels.hpp"
#include "tsm/metric/regression_system.hpp"

namespace tsm {

class LocalQuadratic : public KernelWeighting {
 public:
  LocalQuadratic(Eigen::Index query_dims, Eigen::Index demos);
  bool weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
               const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) override;
  bool weights_with_ridge(const Eigen::Ref<const Eigen::VectorXd>& k, double ridge,
                          Eigen::Ref<Eigen::VectorXd> out) override;
  // The gradient of local_linear.hpp with these regressors: with G_b and G_beta the
  // curvature matrices of b = S^+ e1 and beta = S^+ c,
  //   dE/dA = -sum_k s_k (phi_k - phibar) e_k e_k^T
  //           + sym(sum_k s_k ((g_k - m_k) (b_g + 2 G_b v_k) - p_k (beta_g + 2 G_beta v_k)) e_k^T)
  //           - lambda (sym(beta_g b_g^T) + G_b A G_beta + G_beta A G_b).
  bool add_gradient(const Eigen::Ref<const Eigen::VectorXd>& s, const Eigen::Ref<const Eigen::MatrixXd>& e,
                    const Eigen::Ref<const Eigen::VectorXd>& g, double ridge, Eigen::MatrixXd& gradient) override;
  static Eigen::Index regressors(Eigen::Index q) { return 1 + q + q * (q + 1) / 2; }

 private:
  // The curvature matrix G of a coefficient vector (its last q (q + 1) / 2 entries).
  void curvature(const Eigen::VectorXd& coefficients, Eigen::MatrixXd& out) const;
  Eigen::Index q_, p_;
  RegressionSystem system_;
  Eigen::MatrixXd sums_;  // the normal equations without the ridge (lower triangle)
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> metric_eigen_;
  Eigen::MatrixXd v_, xt_, kxt_;  // A e (q x n); the regressors (n x p), times k
  Eigen::VectorXd b_, rhs_;
  Eigen::MatrixXd a_;        // the last weights()' A
  Eigen::MatrixXd rank_of_;  // rank(A) for the A it was last found for
  Eigen::Index a_rank_ = -1;
  // add_gradient's buffers, made at its first call.
  Eigen::VectorXd c_, beta_, p_k_, m_k_, slope_;
  Eigen::MatrixXd x_sum_, g_b_, g_beta_, product_;
};

}  // namespace tsm
