// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/weights.hpp"

#include <cmath>
#include <limits>

#include "tsm/base/errors.hpp"

namespace tsm {

LocalLinear::LocalLinear(Eigen::Index q, Eigen::Index n)
    : eigen_(q + 1), metric_eigen_(q), system_(q + 1, q + 1), ae_(q, n), b_(q + 1), rhs_(q + 1), projected_(q + 1),
      scale_(q + 1), rank_of_(q, q), chol_(q + 1, q + 1) {}

bool LocalLinear::factor() {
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
  return det > 1e-12 * std::pow(static_cast<double>(m), static_cast<double>(m));
}

void LocalLinear::solve(const Eigen::Ref<const Eigen::VectorXd>& c, Eigen::Ref<Eigen::VectorXd> out) {
  // S^+ c as D S'^+ D c, S' = D S D with unit diagonal (D = diag(S)^-1/2), so that the
  // tolerance does not depend on the scales of the intercept, the slopes and the ridge.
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

bool LocalLinear::weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
                          const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index q = e.rows(), n = k.size();
  const double total = k.sum();
  // ae = A e by plain loops: at q of a few, a general matrix product's packing costs
  // more than its arithmetic (the same sums in the same order, so the same bits).
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* ei = e.col(i).data();
    double* out_i = ae_.col(i).data();
    for (Eigen::Index r = 0; r < q; ++r) {
      double s = A(r, 0) * ei[0];
      for (Eigen::Index c = 1; c < q; ++c) s += A(r, c) * ei[c];
      out_i[r] = s;
    }
  }
  // The normal equations of the weighted fit, with the kernel values scaled to sum 1.
  // (Element by element, in the order and with the operations of the vector form
  // ki * a_i a_i^T, so the same bits at a fraction of the cost for small q.)
  system_.setZero();
  double* sys = system_.data();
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
  system_.block(0, 1, 1, q) = system_.block(1, 0, q, 1).transpose();
  system_.bottomRightCorner(q, q).noalias() += ridge * A;
  for (Eigen::Index r = 0; r <= q; ++r) scale_(r) = system_(r, r) > 0 ? 1 / std::sqrt(system_(r, r)) : 0.0;
  system_ = scale_.asDiagonal() * system_ * scale_.asDiagonal();
  cholesky_ = factor();
  if (!cholesky_) eigen_.compute(system_);
  rhs_.setZero();
  rhs_(0) = 1;
  solve(rhs_, b_);
  for (Eigen::Index i = 0; i < n; ++i) out(i) = k(i) == 0 ? 0.0 : k(i) / total * (b_(0) + b_.tail(q).dot(ae_.col(i)));
  const double sum = out.sum();  // `k` and `out` must not overlap
  // Rank of S against 1 + rank(A): fewer means the fit is underdetermined.
  Eigen::Index s_rank = q + 1;
  if (!cholesky_) {
    const double s_tolerance = 1e-12 * eigen_.eigenvalues().cwiseAbs().maxCoeff();
    s_rank = (eigen_.eigenvalues().array() > s_tolerance).count();
  }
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

KernelWeights::KernelWeights(const Eigen::MatrixXd& queries)
    : queries_(queries), diff_(queries.rows(), queries.cols()), mdiff_(queries.rows(), queries.cols()),
      d2_(queries.cols()), r_(queries.cols()), delta_(queries.cols()),
      mu_(queries.rows(), queries.cols()), anchor_(queries.rows()),
      effective_(queries.rows(), queries.rows()), gaussian_(queries.cols()) {
  if (queries.cols() == 0) throw UsageError("weights need at least one demonstration");
  for (const KernelType& type : kernel_types())
    weightings_.push_back(type.make ? type.make(queries.rows(), queries.cols()) : nullptr);
}

void KernelWeights::compute(const MetricPiece& piece, const Eigen::Ref<const Eigen::VectorXd>& query,
                            Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = queries_.cols();
  // e_i = q_i - q; where that overflows (|q| near the largest double), e_i / 2.
  diff_ = queries_.colwise() - query;
  double halve = 1;
  if (!diff_.allFinite()) {
    diff_ = queries_ * 0.5;
    diff_.colwise() -= query * 0.5;
    halve = 2;
  }
  const double largest = diff_.cwiseAbs().maxCoeff();
  if (!(largest > 0)) {
    d2_.setZero();
    out.setConstant(1.0 / static_cast<double>(n));
    return;
  }
  // Squared distances in scaled units (a power of two near the largest difference, so
  // exact), for the ranking and the cutoff: r_i = d_i^2 / c^2, always finite.
  const double c = std::ldexp(1.0, std::ilogb(largest));
  diff_ /= c;
  mdiff_.noalias() = piece.M * diff_;
  r_ = diff_.cwiseProduct(mdiff_).colwise().sum().transpose().cwiseMax(0.0);
  diff_ *= c;
  const double scale = c * halve;
  d2_ = r_ * (scale * scale);  // may be infinite for a far query; the weights do not use it
  Eigen::Index nearest = 0;
  r_.minCoeff(&nearest);
  // log s_i - log s_nearest = -alpha (d_i^2 - d_n^2), with the difference taken without
  // cancellation: d_i^2 - d_n^2 = (q_i - q_n)^T M (e_i + e_n). For a query far from
  // every demonstration, d_i^2 itself has lost the demonstrations' differences; this
  // keeps them, so the nearest dominates as it should.
  anchor_ = diff_.col(nearest);
  mdiff_ = queries_.colwise() - queries_.col(nearest);  // q_i - q_n
  diff_.colwise() += anchor_;                            // (e_i + e_n) / halve
  mu_.noalias() = piece.M * mdiff_;
  delta_ = mu_.cwiseProduct(diff_).colwise().sum().transpose();
  const double delta_min = delta_.minCoeff(&nearest);  // the true nearest, if rounding misranked
  const double a = piece.alpha * halve;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double gap = delta_(i) - delta_min;
    out(i) = gap <= 0 || piece.alpha == 0 ? 1.0 : std::exp(-a * gap);
  }
  if (piece.rho) {
    const double limit = *piece.rho * r_.mean();
    for (Eigen::Index i = 0; i < n; ++i)
      if (r_(i) > limit && i != nearest) out(i) = 0.0;
  }
  out /= out.sum();  // >= 1: the nearest term is exactly 1
  fell_back_ = false;
  KernelWeighting* weighting = nullptr;
  for (std::size_t t = 0; t < weightings_.size(); ++t)
    if (kernel_types()[t].kernel == piece.kernel) weighting = weightings_[t].get();
  if (weighting && piece.alpha > 0) {
    diff_ = queries_.colwise() - query;  // e_i = q_i - q
    if (!diff_.allFinite()) return;      // a query beyond the doubles: the Gaussian weights stand
    effective_ = piece.alpha * piece.M;
    gaussian_ = out;
    fell_back_ = !weighting->weights(gaussian_, diff_, effective_, piece.ridge, out);
    if (fell_back_) ++fallbacks_;
  }
}

}  // namespace tsm
