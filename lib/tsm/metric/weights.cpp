// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/weights.hpp"

#include <cmath>
#include <limits>

#include "tsm/base/errors.hpp"

namespace tsm {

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
