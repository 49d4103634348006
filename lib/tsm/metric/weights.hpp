// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The weights of paper eq. 1 from the metric of eq. 2: for demonstration i with
// query q_i, d_i^2 = (q - q_i)^T M (q - q_i) and s_i = exp(-alpha d_i^2), normalized to
// sum 1 in log space (log-sum-exp): a query far from every demonstration gets a
// finite result dominated by the nearest one, never 0/0. With a cutoff rho, s_i = 0
// where d_i^2 > rho * mean_j d_j^2, except for the nearest demonstration, which always
// keeps its weight.
//
// A piece whose kernel reweights (kernels.hpp: local-linear, local-quadratic) turns
// those kernel values into its regression's weights.
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/kernels.hpp"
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
  // Whether the last compute() of a local-regression piece had a singular system (fewer
  // demonstrations with weight than the fit needs), and how often that happened so far.
  bool fell_back() const { return fell_back_; }
  long fallbacks() const { return fallbacks_; }
  Eigen::Index demos() const { return queries_.cols(); }

 private:
  Eigen::MatrixXd queries_;
  Eigen::MatrixXd diff_, mdiff_;
  Eigen::VectorXd d2_, r_, delta_;
  Eigen::MatrixXd mu_;
  Eigen::VectorXd anchor_;
  // One workspace per kernel that reweights (kernel_types(), in its order; null for
  // the Gaussian), all made with the KernelWeights.
  std::vector<std::unique_ptr<KernelWeighting>> weightings_;
  Eigen::MatrixXd effective_;
  Eigen::VectorXd gaussian_;
  bool fell_back_ = false;
  long fallbacks_ = 0;
};

}  // namespace tsm
