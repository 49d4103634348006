#include "tsm/metric/weights.hpp"

#include <cmath>
#include <limits>

#include "tsm/io/errors.hpp"

namespace tsm {

KernelWeights::KernelWeights(const Eigen::MatrixXd& queries)
    : queries_(queries), diff_(queries.rows(), queries.cols()), mdiff_(queries.rows(), queries.cols()),
      d2_(queries.cols()), r_(queries.cols()) {
  if (queries.cols() == 0) throw UsageError("weights need at least one demonstration");
}

void KernelWeights::compute(const MetricPiece& piece, const Eigen::Ref<const Eigen::VectorXd>& query,
                            Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = queries_.cols();
  // Scale before squaring: the differences are divided by a power of two near their
  // largest magnitude, so d_i^2 = c^2 r_i with every r_i finite, and the bandwidth
  // absorbs c^2. A query far from every demonstration (|q| up to the largest double)
  // then still ranks them by distance instead of overflowing to uniform weights.
  diff_ = queries_.colwise() - query;
  double halve = 1;
  if (!diff_.allFinite()) {  // |q - q_i| beyond the largest double: halve first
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
  const double c = std::ldexp(1.0, std::ilogb(largest));
  diff_ /= c;
  mdiff_.noalias() = piece.M * diff_;
  r_ = diff_.cwiseProduct(mdiff_).colwise().sum().transpose().cwiseMax(0.0);
  const double scale = c * halve;
  d2_ = r_ * (scale * scale);  // may be infinite for a far query; the weights do not use it
  Eigen::Index nearest = 0;
  const double r_min = r_.minCoeff(&nearest);
  // log s_i - log s_nearest = -alpha c^2 (r_i - r_min): the largest weight is exp(0).
  const double a = piece.alpha > 0 ? piece.alpha * scale * scale : 0.0;
  if (std::isinf(a)) {
    for (Eigen::Index i = 0; i < n; ++i) out(i) = r_(i) == r_min ? 1.0 : 0.0;
  } else {
    out = (-a * (r_.array() - r_min)).exp().matrix();
  }
  if (piece.rho) {
    const double limit = *piece.rho * r_.mean();
    for (Eigen::Index i = 0; i < n; ++i)
      if (r_(i) > limit && i != nearest) out(i) = 0.0;
  }
  out /= out.sum();  // >= 1: the nearest term is exactly 1
}

}  // namespace tsm
