#include "tsm/metric/weights.hpp"

#include <cmath>
#include <limits>

#include "tsm/io/errors.hpp"

namespace tsm {

LocalLinear::LocalLinear(Eigen::Index q)
    : eigen_(q), root_(q, q), system_(q + 1, q + 1), slope_(q), b_(q + 1), solver_(q + 1) {}

const Eigen::MatrixXd& LocalLinear::whitening(const Eigen::MatrixXd& A) {
  system_.topLeftCorner(A.rows(), A.cols()) = 0.5 * (A + A.transpose());  // scratch: the symmetric part
  eigen_.compute(system_.topLeftCorner(A.rows(), A.cols()));
  for (Eigen::Index k = 0; k < A.rows(); ++k)
    root_.row(k) = std::sqrt(std::max(0.0, eigen_.eigenvalues()(k))) * eigen_.eigenvectors().col(k).transpose();
  return root_;
}

bool LocalLinear::weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& u,
                          double ridge, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index q = u.rows(), n = k.size();
  const double total = k.sum();
  // The normal equations of the weighted fit, with the kernel values scaled to sum 1.
  system_.setZero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ki = k(i) / total;
    if (ki == 0) continue;
    system_(0, 0) += ki;
    system_.block(1, 0, q, 1).noalias() += ki * u.col(i);
    system_.bottomRightCorner(q, q).noalias() += ki * u.col(i) * u.col(i).transpose();
  }
  system_.block(0, 1, 1, q) = system_.block(1, 0, q, 1).transpose();
  system_.bottomRightCorner(q, q).diagonal().array() += ridge;
  solver_.compute(system_);
  const auto& d = solver_.vectorD();
  const double largest = d.cwiseAbs().maxCoeff();
  if (solver_.info() != Eigen::Success || !(d.minCoeff() > 1e-12 * largest)) {
    out = k / total;
    return false;
  }
  b_.setZero();
  b_(0) = 1;
  solver_.solveInPlace(b_);
  slope_ = b_.tail(q);
  for (Eigen::Index i = 0; i < n; ++i) out(i) = k(i) == 0 ? 0.0 : k(i) / total * (b_(0) + slope_.dot(u.col(i)));
  out /= out.sum();  // 1 up to the solve's rounding; exactly 1 after
  return true;
}

KernelWeights::KernelWeights(const Eigen::MatrixXd& queries)
    : queries_(queries), diff_(queries.rows(), queries.cols()), mdiff_(queries.rows(), queries.cols()),
      d2_(queries.cols()), r_(queries.cols()), delta_(queries.cols()),
      mu_(queries.rows(), queries.cols()), anchor_(queries.rows()), local_(queries.rows()),
      whitened_(queries.rows(), queries.cols()), effective_(queries.rows(), queries.rows()) {
  if (queries.cols() == 0) throw UsageError("weights need at least one demonstration");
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
  if (piece.kernel == Kernel::local_linear && piece.alpha > 0) {
    // u_i = T^T (q_i - q), T T^T = alpha M (the differences as computed above, e_i / halve).
    diff_ = queries_.colwise() - query;
    if (!diff_.allFinite()) return;  // a query beyond the doubles: the Gaussian weights stand
    effective_ = piece.alpha * piece.M;
    whitened_.noalias() = local_.whitening(effective_) * diff_;
    fell_back_ = !local_.weights(out, whitened_, piece.ridge, out);
    if (fell_back_) ++fallbacks_;
  }
}

}  // namespace tsm
