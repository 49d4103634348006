// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/local_linear.hpp"

#include <cmath>

namespace tsm {

LocalLinear::LocalLinear(Eigen::Index q, Eigen::Index n)
    : system_(q + 1), sums_(q + 1, q + 1), a_(q, q), metric_eigen_(q), ae_(q, n), b_(q + 1), rhs_(q + 1), rank_of_(q, q) {}

bool LocalLinear::weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
                          const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index q = e.rows(), n = k.size();
  const double total = k.sum();
  metric_times(A, e, n, ae_);
  // The normal equations of the weighted fit, with the kernel values scaled to sum 1.
  // (Element by element, in the order and with the operations of the vector form
  // ki * a_i a_i^T, so the same bits at a fraction of the cost for small q.)
  Eigen::MatrixXd& system = sums_;
  a_ = A;
  system.setZero();
  double* sys = system.data();
  const Eigen::Index stride = q + 1;  // column-major
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ki = k(i) / total;
    if (ki == 0) continue;
    const double* a = ae_.col(i).data();
    sys[0] += ki;
    for (Eigen::Index r = 0; r < q; ++r) sys[1 + r] += ki * a[r];
    for (Eigen::Index c = 0; c < q; ++c) {
      double* column = sys + (c + 1) * stride + 1;
      for (Eigen::Index r = 0; r < q; ++r) column[r] += (ki * a[r]) * a[c];
    }
  }
  system.block(0, 1, 1, q) = system.block(1, 0, q, 1).transpose();
  return weights_with_ridge(k, ridge, out);
}

bool LocalLinear::weights_with_ridge(const Eigen::Ref<const Eigen::VectorXd>& k, double ridge,
                                     Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index q = a_.rows(), n = k.size();
  const double total = k.sum();
  const Eigen::MatrixXd& A = a_;
  Eigen::MatrixXd& system = system_.matrix();
  system = sums_;
  system.bottomRightCorner(q, q).noalias() += ridge * A;
  system_.prepare();
  rhs_.setZero();
  rhs_(0) = 1;
  system_.solve(rhs_, b_);
  for (Eigen::Index i = 0; i < n; ++i) out(i) = k(i) == 0 ? 0.0 : k(i) / total * (b_(0) + b_.tail(q).dot(ae_.col(i)));
  const double sum = out.sum();  // `k` and `out` must not overlap
  // Rank of S against 1 + rank(A): fewer means the fit is underdetermined.
  const Eigen::Index s_rank = system_.rank();
  if (a_rank_ < 0 || rank_of_.rows() != A.rows() || rank_of_.cols() != A.cols() || rank_of_ != A) {
    metric_eigen_.compute(A, Eigen::EigenvaluesOnly);
    const double a_tolerance = 1e-12 * metric_eigen_.eigenvalues().cwiseAbs().maxCoeff();
    a_rank_ = (metric_eigen_.eigenvalues().array() > a_tolerance).count();
    rank_of_ = A;
  }
  const Eigen::Index a_rank = a_rank_;
  if (!(std::fabs(sum) > 1e-12) || !std::isfinite(sum) || !out.allFinite()) {
    out = k / total;  // nothing sensible (a query so far that the fit overflows): the Gaussian weights
    return false;
  }
  out /= sum;  // 1 up to the solve's rounding; exactly 1 after
  return s_rank >= 1 + a_rank;
}

bool LocalLinear::add_gradient(const Eigen::Ref<const Eigen::VectorXd>& s, const Eigen::Ref<const Eigen::MatrixXd>& e,
                               const Eigen::Ref<const Eigen::VectorXd>& g, double ridge, Eigen::MatrixXd& gradient) {
  const Eigen::Index m = s.size(), q = e.rows();
  if (c_.size() != q + 1 || p_.size() < m) {
    c_.resize(q + 1);
    beta_.resize(q + 1);
    p_.resize(ae_.cols());
    m_.resize(ae_.cols());
    x_sum_.resize(q, q);
  }
  const auto ae = ae_.leftCols(m);
  c_.setZero();
  for (Eigen::Index k = 0; k < m; ++k) {
    if (s(k) == 0) continue;
    c_(0) += g(k) * s(k);
    c_.tail(q) += g(k) * s(k) * ae.col(k);
  }
  system_.solve(c_, beta_);
  double phibar = 0;
  for (Eigen::Index k = 0; k < m; ++k) {
    p_(k) = b_(0) + b_.tail(q).dot(ae.col(k));
    m_(k) = beta_(0) + beta_.tail(q).dot(ae.col(k));
    phibar += s(k) * p_(k) * (g(k) - m_(k));
  }
  x_sum_.setZero();
  for (Eigen::Index k = 0; k < m; ++k) {
    if (s(k) == 0) continue;
    const double phi = p_(k) * (g(k) - m_(k));
    gradient.noalias() -= (s(k) * (phi - phibar)) * e.col(k) * e.col(k).transpose();
    x_sum_.noalias() += s(k) * ((g(k) - m_(k)) * b_.tail(q) - p_(k) * beta_.tail(q)) * e.col(k).transpose();
  }
  x_sum_.noalias() -= ridge * beta_.tail(q) * b_.tail(q).transpose();
  gradient += 0.5 * (x_sum_ + x_sum_.transpose());
  return true;
}

}  // namespace tsm
