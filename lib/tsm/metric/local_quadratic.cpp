// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/local_quadratic.hpp"

#include <cmath>

namespace tsm {

LocalQuadratic::LocalQuadratic(Eigen::Index q, Eigen::Index n)
    : q_(q), p_(regressors(q)), metric_eigen_(q), system_eigen_(regressors(q)), t_(q, q), u_(q, n),
      x_(regressors(q), n), system_(regressors(q), regressors(q)), scale_(regressors(q)), b_(regressors(q)),
      projected_(regressors(q)) {}

bool LocalQuadratic::weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
                             const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = k.size();
  // T = V diag(sqrt(max(lambda, 0))), so T T^T = A; u = T^T e.
  metric_eigen_.compute(A);
  const auto& lambda = metric_eigen_.eigenvalues();
  for (Eigen::Index c = 0; c < q_; ++c)
    t_.col(c) = metric_eigen_.eigenvectors().col(c) * std::sqrt(std::max(lambda(c), 0.0));
  u_.leftCols(n).noalias() = t_.transpose() * e;
  const double total = k.sum();
  for (Eigen::Index j = 0; j < n; ++j) {
    x_(0, j) = 1;
    Eigen::Index r = 1;
    for (Eigen::Index a = 0; a < q_; ++a) x_(r++, j) = u_(a, j);
    for (Eigen::Index a = 0; a < q_; ++a)
      for (Eigen::Index b = a; b < q_; ++b) x_(r++, j) = u_(a, j) * u_(b, j);
  }
  system_.setZero();
  Eigen::Index with_weight = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double kj = k(j) / total;
    if (kj == 0) continue;
    ++with_weight;
    system_.noalias() += kj * x_.col(j) * x_.col(j).transpose();
  }
  for (Eigen::Index r = 1; r < p_; ++r) system_(r, r) += ridge;
  // S^+ e1 as D S'^+ D e1, S' = D S D with unit diagonal, D = diag(S)^-1/2: the
  // tolerance then does not depend on the scales of the regressors.
  for (Eigen::Index r = 0; r < p_; ++r) scale_(r) = system_(r, r) > 0 ? 1 / std::sqrt(system_(r, r)) : 1.0;
  system_ = scale_.asDiagonal() * system_ * scale_.asDiagonal();
  system_eigen_.compute(system_);
  const auto& values = system_eigen_.eigenvalues();
  const double tolerance = 1e-12 * values.cwiseAbs().maxCoeff();
  Eigen::Index rank = 0;
  projected_.noalias() = system_eigen_.eigenvectors().row(0).transpose() * scale_(0);
  for (Eigen::Index r = 0; r < p_; ++r) {
    if (values(r) > tolerance) {
      projected_(r) /= values(r);
      ++rank;
    } else {
      projected_(r) = 0;
    }
  }
  b_.noalias() = system_eigen_.eigenvectors() * projected_;
  b_.array() *= scale_.array();
  for (Eigen::Index j = 0; j < n; ++j) out(j) = k(j) / total * x_.col(j).dot(b_);
  return rank == p_ && with_weight >= p_;
}

}  // namespace tsm
