// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The weights of paper eq. 1 from the metric of eq. 2: for demonstration i with
// query q_i, d_i^2 = (q - q_i)^T M (q - q_i) and s_i = exp(-alpha d_i^2), normalized to
// sum 1 in log space (log-sum-exp): a query far from every demonstration gets a
// finite result dominated by the nearest one, never 0/0. With a cutoff rho, s_i = 0
// where d_i^2 > rho * mean_j d_j^2, except for the nearest demonstration, which always
// keeps its weight.
//
// A local-linear piece (Kernel::local_linear) turns those kernel values into the
// weights of locally weighted linear regression on the query (Ude, Gams, Asfour and
// Morimoto, Task-specific generalization of discrete and periodic dynamic movement
// primitives, IEEE T-RO 2010; Cleveland 1979), so that anything linear in the query is
// reproduced exactly, off the demonstrations' grid too:
//
//   w = e1^T (X^T K X + lambda R)^-1 X^T K,  X = [1, u_i^T],  K = diag(s_i),  R = diag(0, I),
//
// with u_i = T^T (q_i - q) the whitened query differences (T T^T = alpha M, so
// ||u_i||^2 = alpha d_i^2) and lambda the piece's ridge (computed in the equivalent
// dual form of LocalLinear::weights). The weights still sum to 1 and
// the blend stays a linear combination of the demonstrations (eq. 1), but they may be
// negative; lambda -> infinity gives back the Gaussian blend. The ridge acts on
// whitened slopes, so it is dimensionless and does not depend on the units of the
// query. When the system is singular (no ridge and fewer than q + 1 demonstrations
// with weight, in general position) the minimum-norm fit is used and the call says so.
#include <memory>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "tsm/metric/kernels.hpp"
#include "tsm/metric/metric.hpp"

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
  // pseudo-inverse (eigenvalues below 1e-12 of the largest dropped): the directions A
  // ignores drop out. Where a Cholesky factorization proves every eigenvalue above
  // that tolerance (factor()), the pseudo-inverse is the inverse, solved by it. Returns false when S has a smaller rank than 1 + rank(A) (fewer
  // demonstrations with weight than the fit needs; the minimum-norm fit is used then).
  // No allocation.
  bool weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
               const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) override;

  // After weights(): b = S^+ e1, the regressors A e (q x n), and S^+ c for any c.
  const Eigen::VectorXd& b() const { return b_; }
  auto regressors(Eigen::Index n) const { return ae_.leftCols(n); }
  void solve(const Eigen::Ref<const Eigen::VectorXd>& c, Eigen::Ref<Eigen::VectorXd> out);

 private:
  // The Cholesky factor of the scaled system; true when it proves full rank.
  bool factor();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen_, metric_eigen_;
  Eigen::MatrixXd system_, ae_;
  bool cholesky_ = false;  // the last system solved by chol_, else by eigen_
  Eigen::VectorXd b_, rhs_, projected_, scale_;
  // rank(A) for the A it was last found for: a leave-one-out asks for the weights of
  // every held-out demonstration under one A.
  Eigen::MatrixXd rank_of_;
  Eigen::Index a_rank_ = -1;
  Eigen::MatrixXd chol_;  // the Cholesky factor L of the scaled system (factor())
};

class KernelWeights {
 public:
  // queries: one column per demonstration. Allocates every buffer.
  explicit KernelWeights(const Eigen::MatrixXd& queries);

  // Normalized weights (sum 1) for `query` under `piece`. No allocation.
  void compute(const MetricPiece& piece, const Eigen::Ref<const Eigen::VectorXd>& query,
               Eigen::Ref<Eigen::VectorXd> out);

  // The squared distances of the last compute().
  const Eigen::VectorXd& squared_distances() const { return d2_; }
  // Whether the last compute() of a local-regression piece had a singular system (fewer
  // demonstrations with weight than the fit needs), and how often that happened so far.
  bool fell_back() const { return fell_back_; }
  long fallbacks() const { return fallbacks_; }
  Eigen::Index demos() const { return queries_.cols(); }

 private:
  Eigen::MatrixXd queries_;
  Eigen::MatrixXd diff_, mdiff_;
  Eigen::VectorXd d2_, r_, delta_;
  Eigen::MatrixXd mu_;
  Eigen::VectorXd anchor_;
  // One workspace per kernel that reweights (kernel_types(), in its order; null for
  // the Gaussian), all made with the KernelWeights.
  std::vector<std::unique_ptr<KernelWeighting>> weightings_;
  Eigen::MatrixXd effective_;
  Eigen::VectorXd gaussian_;
  bool fell_back_ = false;
  long fallbacks_ = 0;
};

}  // namespace tsm
