#pragma once
// The weights of paper eq. 1 from the metric of eq. 2: for demonstration i with
// query q_i, d_i^2 = (q - q_i)^T M (q - q_i) and s_i = exp(-alpha d_i^2), normalized to
// sum 1 in log space (log-sum-exp): a query far from every demonstration gets a
// finite result dominated by the nearest one, never 0/0. With a cutoff rho, s_i = 0
// where d_i^2 > rho * mean_j d_j^2, except for the nearest demonstration, which always
// keeps its weight.
#include <Eigen/Core>

#include "tsm/metric/metric.hpp"

namespace tsm {

class KernelWeights {
 public:
  // queries: one column per demonstration. Allocates every buffer.
  explicit KernelWeights(const Eigen::MatrixXd& queries);

  // Normalized weights (sum 1) for `query` under `piece`. No allocation.
  void compute(const MetricPiece& piece, const Eigen::Ref<const Eigen::VectorXd>& query,
               Eigen::Ref<Eigen::VectorXd> out);

  // The squared distances of the last compute().
  const Eigen::VectorXd& squared_distances() const { return d2_; }
  Eigen::Index demos() const { return queries_.cols(); }

 private:
  Eigen::MatrixXd queries_;
  Eigen::MatrixXd diff_, mdiff_;
  Eigen::VectorXd d2_, r_, delta_;
  Eigen::MatrixXd mu_;
  Eigen::VectorXd anchor_;
};

}  // namespace tsm
