#include "tsm/metric/weights.hpp"

#include <cmath>
#include <limits>

#include "tsm/io/errors.hpp"

namespace tsm {

KernelWeights::KernelWeights(const Eigen::MatrixXd& queries)
    : queries_(queries), diff_(queries.rows(), queries.cols()), mdiff_(queries.rows(), queries.cols()),
      d2_(queries.cols()) {
  if (queries.cols() == 0) throw UsageError("weights need at least one demonstration");
}

void KernelWeights::compute(const MetricPiece& piece, const Eigen::Ref<const Eigen::VectorXd>& query,
                            Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = queries_.cols();
  diff_ = queries_.colwise() - query;
  mdiff_.noalias() = piece.M * diff_;
  d2_ = diff_.cwiseProduct(mdiff_).colwise().sum().transpose().cwiseMax(0.0);
  Eigen::Index nearest = 0;
  const double d2_min = d2_.minCoeff(&nearest);
  // log s_i - log s_nearest = -alpha (d_i^2 - d_min^2): the largest weight is exp(0).
  out = (-piece.alpha * (d2_.array() - d2_min)).exp().matrix();
  if (piece.rho) {
    const double limit = *piece.rho * d2_.mean();
    for (Eigen::Index i = 0; i < n; ++i)
      if (d2_(i) > limit && i != nearest) out(i) = 0.0;
  }
  out /= out.sum();  // >= 1: the nearest term is exactly 1
}

}  // namespace tsm
