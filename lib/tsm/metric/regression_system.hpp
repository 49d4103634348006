// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The normal equations S b = c of a kernel's local regression (local_linear.hpp,
// local_quadratic.hpp): S symmetric positive semi-definite, m x m. prepare() scales S
// to S' = D S D with unit diagonal (D = diag(S)^-1/2, 0 where S_jj = 0), so that the
// tolerance below does not depend on the scales of the intercept, the slopes and the
// ridge; solve() returns S^+ c = D S'^+ D c, the pseudo-inverse dropping the
// eigenvalues of S' below 1e-12 of the largest. Where a Cholesky factorization of S'
// proves every eigenvalue above that tolerance (by its determinant, or by the
// Frobenius norm of its inverse), the pseudo-inverse is the inverse, solved by the
// factor. No allocation after construction.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace tsm {

// out.col(j) = A e.col(j) for the first n columns, by plain loops: at q of a few, a
// general matrix product's packing costs more than its arithmetic (the same sums in
// the same order as the product's, so the same bits).
void metric_times(const Eigen::MatrixXd& A, const Eigen::Ref<const Eigen::MatrixXd>& e, Eigen::Index n,
                  Eigen::MatrixXd& out);

class RegressionSystem {
 public:
  explicit RegressionSystem(Eigen::Index m);
  // S, to be filled (both triangles) before prepare().
  Eigen::MatrixXd& matrix() { return system_; }
  void prepare();
  void solve(const Eigen::Ref<const Eigen::VectorXd>& c, Eigen::Ref<Eigen::VectorXd> out);
  // The rank of S' at the tolerance (m when the Cholesky factor proved it).
  Eigen::Index rank() const;

 private:
  // The Cholesky factor of the scaled system; true when it proves full rank.
  bool factor();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen_;
  Eigen::MatrixXd system_, chol_;
  Eigen::VectorXd projected_, scale_;
  bool cholesky_ = false;  // the last system solved by chol_, else by eigen_
};

}  // namespace tsm
