// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/regression_system.hpp"

#include <cmath>

namespace tsm {

void metric_times(const Eigen::MatrixXd& A, const Eigen::Ref<const Eigen::MatrixXd>& e, Eigen::Index n,
                  Eigen::MatrixXd& out) {
  const Eigen::Index q = e.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* ei = e.col(i).data();
    double* out_i = out.col(i).data();
    for (Eigen::Index r = 0; r < q; ++r) {
      double s = A(r, 0) * ei[0];
      for (Eigen::Index c = 1; c < q; ++c) s += A(r, c) * ei[c];
      out_i[r] = s;
    }
  }
}

RegressionSystem::RegressionSystem(Eigen::Index m) : eigen_(m), system_(m, m), chol_(m, m), projected_(m), scale_(m) {}

bool RegressionSystem::factor() {
  // Cholesky S' = L L^T, with det S' = prod L_jj^2. S' has unit diagonal, so its
  // largest eigenvalue is at most its trace m, and its smallest at least
  // det / m^(m-1): det > 1e-12 m^m proves every eigenvalue above 1e-12 of the
  // largest, where the pseudo-inverse is the inverse.
  const Eigen::Index m = system_.rows();
  double det = 1;
  for (Eigen::Index j = 0; j < m; ++j) {
    double d = system_(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= chol_(j, k) * chol_(j, k);
    if (!(d > 0)) return false;
    det *= d;
    const double l = std::sqrt(d);
    chol_(j, j) = l;
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double v = system_(i, j);
      for (Eigen::Index k = 0; k < j; ++k) v -= chol_(i, k) * chol_(j, k);
      chol_(i, j) = v / l;
    }
  }
  const double size = static_cast<double>(m);
  if (det > 1e-12 * std::pow(size, size)) return true;
  // Else the smallest eigenvalue is 1 / ||L^-1||_2^2 >= 1 / ||L^-1||_F^2 (L^-1 by
  // forward substitution, column by column): above 1e-12 m it is above 1e-12 of
  // the largest too. Tighter than the determinant where several eigenvalues are
  // small but none is near the tolerance, as in a quadratic fit's regressors.
  double frobenius = 0;
  for (Eigen::Index c = 0; c < m; ++c) {
    for (Eigen::Index i = c; i < m; ++i) {
      double v = i == c ? 1.0 : 0.0;
      for (Eigen::Index k = c; k < i; ++k) v -= chol_(i, k) * projected_(k);
      projected_(i) = v / chol_(i, i);
      frobenius += projected_(i) * projected_(i);
    }
  }
  return frobenius * 1e-12 * size < 1;
}

void RegressionSystem::prepare() {
  const Eigen::Index m = system_.rows();
  for (Eigen::Index r = 0; r < m; ++r) scale_(r) = system_(r, r) > 0 ? 1 / std::sqrt(system_(r, r)) : 0.0;
  system_ = scale_.asDiagonal() * system_ * scale_.asDiagonal();
  cholesky_ = factor();
  if (!cholesky_) eigen_.compute(system_);
}

void RegressionSystem::solve(const Eigen::Ref<const Eigen::VectorXd>& c, Eigen::Ref<Eigen::VectorXd> out) {
  if (cholesky_) {
    const Eigen::Index m = chol_.rows();
    for (Eigen::Index i = 0; i < m; ++i) {  // L y = D c
      double v = scale_(i) * c(i);
      for (Eigen::Index k = 0; k < i; ++k) v -= chol_(i, k) * projected_(k);
      projected_(i) = v / chol_(i, i);
    }
    for (Eigen::Index i = m - 1; i >= 0; --i) {  // L^T x = y
      double v = projected_(i);
      for (Eigen::Index k = i + 1; k < m; ++k) v -= chol_(k, i) * projected_(k);
      projected_(i) = v / chol_(i, i);
    }
    out = scale_.cwiseProduct(projected_);
    return;
  }
  const auto& values = eigen_.eigenvalues();
  const double tolerance = 1e-12 * values.cwiseAbs().maxCoeff();
  projected_.noalias() = eigen_.eigenvectors().transpose() * scale_.cwiseProduct(c);
  for (Eigen::Index k = 0; k < values.size(); ++k) projected_(k) = values(k) > tolerance ? projected_(k) / values(k) : 0.0;
  out.noalias() = eigen_.eigenvectors() * projected_;
  out.array() *= scale_.array();
}

Eigen::Index RegressionSystem::rank() const {
  if (cholesky_) return system_.rows();
  const double tolerance = 1e-12 * eigen_.eigenvalues().cwiseAbs().maxCoeff();
  return (eigen_.eigenvalues().array() > tolerance).count();
}

}  // namespace tsm
