// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/local_quadratic.hpp"

#include <cmath>

namespace tsm {

LocalQuadratic::LocalQuadratic(Eigen::Index q, Eigen::Index n)
    : q_(q), p_(regressors(q)), system_(regressors(q)), sums_(regressors(q), regressors(q)), metric_eigen_(q), v_(q, n), xt_(n, regressors(q)), kxt_(n, regressors(q)),
      b_(regressors(q)), rhs_(regressors(q)), a_(q, q), rank_of_(q, q) {}

bool LocalQuadratic::weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
                             const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = k.size(), q = q_;
  const double total = k.sum();
  a_ = A;
  // The regressors one per column of xt (n x p), so that each entry of the normal
  // matrix is a dot product over the demonstrations; a demonstration without weight
  // gets zeros (its regressors may overflow for a far query).
  metric_times(A, e, n, v_);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double* vj = v_.col(j).data();
    const double kj = k(j) / total;
    if (kj == 0) {
      xt_.row(j).setZero();
      kxt_.row(j).setZero();
      continue;
    }
    xt_(j, 0) = 1;
    Eigen::Index r = 1;
    for (Eigen::Index a = 0; a < q; ++a) xt_(j, r++) = vj[a];
    for (Eigen::Index a = 0; a < q; ++a)
      for (Eigen::Index b = a; b < q; ++b) xt_(j, r++) = vj[a] * vj[b];
    kxt_.row(j) = kj * xt_.row(j);
  }
  // The normal equations, the kernel values scaled to sum 1 (the lower triangle, then
  // mirrored).
  for (Eigen::Index c = 0; c < p_; ++c)
    for (Eigen::Index r = c; r < p_; ++r) sums_(r, c) = kxt_.col(c).head(n).dot(xt_.col(r).head(n));
  return weights_with_ridge(k, ridge, out);
}

bool LocalQuadratic::weights_with_ridge(const Eigen::Ref<const Eigen::VectorXd>& k, double ridge,
                                        Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = k.size(), q = q_;
  const double total = k.sum();
  const Eigen::MatrixXd& A = a_;
  Eigen::MatrixXd& system = system_.matrix();
  system = sums_;
  // The ridge: lambda A on the slopes, lambda P on the curvatures.
  for (Eigen::Index c = 0; c < q; ++c)
    for (Eigen::Index r = c; r < q; ++r) system(1 + r, 1 + c) += ridge * A(r, c);
  {
    Eigen::Index col = 1 + q;
    for (Eigen::Index c = 0; c < q; ++c)
      for (Eigen::Index d = c; d < q; ++d, ++col) {
        Eigen::Index row = 1 + q;
        for (Eigen::Index a = 0; a < q; ++a)
          for (Eigen::Index b = a; b < q; ++b, ++row)
            if (row >= col) system(row, col) += ridge * 0.5 * (A(a, c) * A(b, d) + A(a, d) * A(b, c));
      }
  }
  system.triangularView<Eigen::StrictlyUpper>() = system.transpose();
  system_.prepare();
  rhs_.setZero();
  rhs_(0) = 1;
  system_.solve(rhs_, b_);
  out.head(n).noalias() = xt_.topRows(n) * b_;
  for (Eigen::Index j = 0; j < n; ++j) out(j) = k(j) == 0 ? 0.0 : k(j) / total * out(j);
  const double sum = out.sum();
  if (a_rank_ < 0 || rank_of_ != A) {
    metric_eigen_.compute(A, Eigen::EigenvaluesOnly);
    const double a_tolerance = 1e-12 * metric_eigen_.eigenvalues().cwiseAbs().maxCoeff();
    a_rank_ = (metric_eigen_.eigenvalues().array() > a_tolerance).count();
    rank_of_ = A;
  }
  if (!(std::fabs(sum) > 1e-12) || !std::isfinite(sum) || !out.allFinite()) {
    out = k / total;  // nothing sensible (a query so far that the fit overflows): the Gaussian weights
    return false;
  }
  out /= sum;  // 1 up to the solve's rounding; exactly 1 after
  return system_.rank() >= regressors(a_rank_);
}

void LocalQuadratic::curvature(const Eigen::VectorXd& coefficients, Eigen::MatrixXd& out) const {
  Eigen::Index r = 1 + q_;
  for (Eigen::Index a = 0; a < q_; ++a)
    for (Eigen::Index b = a; b < q_; ++b, ++r) {
      out(a, b) = a == b ? coefficients(r) : 0.5 * coefficients(r);
      out(b, a) = out(a, b);
    }
}

bool LocalQuadratic::add_gradient(const Eigen::Ref<const Eigen::VectorXd>& s, const Eigen::Ref<const Eigen::MatrixXd>& e,
                                  const Eigen::Ref<const Eigen::VectorXd>& g, double ridge, Eigen::MatrixXd& gradient) {
  const Eigen::Index m = s.size(), q = q_;
  if (c_.size() != p_) {
    c_.resize(p_);
    beta_.resize(p_);
    p_k_.resize(v_.cols());
    m_k_.resize(v_.cols());
    slope_.resize(q);
    x_sum_.resize(q, q);
    g_b_.resize(q, q);
    g_beta_.resize(q, q);
    product_.resize(q, q);
  }
  c_.setZero();
  for (Eigen::Index k = 0; k < m; ++k)
    if (s(k) != 0) c_.noalias() += (g(k) * s(k)) * xt_.row(k).transpose();
  system_.solve(c_, beta_);
  double phibar = 0;
  for (Eigen::Index k = 0; k < m; ++k) {
    p_k_(k) = xt_.row(k).dot(b_);
    m_k_(k) = xt_.row(k).dot(beta_);
    phibar += s(k) * p_k_(k) * (g(k) - m_k_(k));
  }
  curvature(b_, g_b_);
  curvature(beta_, g_beta_);
  x_sum_.setZero();
  for (Eigen::Index k = 0; k < m; ++k) {
    if (s(k) == 0) continue;
    const double phi = p_k_(k) * (g(k) - m_k_(k));
    gradient.noalias() -= (s(k) * (phi - phibar)) * e.col(k) * e.col(k).transpose();
    const auto vk = v_.col(k);
    slope_ = (g(k) - m_k_(k)) * b_.segment(1, q) - p_k_(k) * beta_.segment(1, q);
    slope_.noalias() += (2 * (g(k) - m_k_(k))) * (g_b_ * vk);
    slope_.noalias() -= (2 * p_k_(k)) * (g_beta_ * vk);
    x_sum_.noalias() += s(k) * slope_ * e.col(k).transpose();
  }
  x_sum_.noalias() -= ridge * beta_.segment(1, q) * b_.segment(1, q).transpose();
  gradient += 0.5 * (x_sum_ + x_sum_.transpose());
  product_.noalias() = g_b_ * a_ * g_beta_;
  gradient -= ridge * (product_ + product_.transpose());
  return true;
}

}  // namespace tsm
