#pragma once
// The leave-one-out reproduction cost: each demonstration is blended from the
// others at its own query (paper eq. 1-2, in normalized time, each piece's weights
// over its own time range, no transitions) and compared with its own rollout; the
// cost is the mean squared error over times, degrees of freedom and demonstrations.
// No simulator is needed: it asks only that the demonstrations explain each other.
// The held-out demonstration's duplicates under the metric (squared distance below
// 1e-6 of the median pairwise one) are left out with it.
#include <vector>

#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/metric.hpp"

namespace tsm {

class LeaveOneOut {
 public:
  // `duration` is the metric time axis length (the metric's duration).
  LeaveOneOut(const DmpSet& set, NormalizedRollouts rollouts, double duration);

  // Mean squared error over the nodes whose metric time lies in [t_begin, t_end].
  double piece_cost(const MetricPiece& piece) const;
  // Over the whole time axis, each node judged with the piece that covers it.
  double cost(const Metric& metric) const;
  // Per held-out demonstration: the RMSE over all nodes (for reports).
  std::vector<double> demo_rmse(const Metric& metric) const;
  // The nearest-neighbour baseline under `piece` (the nearest other demonstration alone).
  std::vector<double> nearest_neighbour_rmse(const MetricPiece& piece) const;

  // The median positive squared distance (q_i - q_j)^T M (q_i - q_j) over pairs.
  double median_squared_distance(const Eigen::MatrixXd& M) const;

  const NormalizedRollouts& rollouts() const { return rollouts_; }
  double duration() const { return duration_; }

 private:
  // Sum of squared errors of demonstration i over nodes [lo, hi) under `piece`.
  double held_out_error(const MetricPiece& piece, Eigen::Index i, std::size_t lo, std::size_t hi,
                        bool nearest_only) const;
  std::pair<std::size_t, std::size_t> node_range(double t_begin, double t_end) const;

  NormalizedRollouts rollouts_;
  Eigen::MatrixXd queries_;  // q x n
  double duration_;
  Eigen::Index dofs_;
};

// The bandwidth of `piece` that minimizes the leave-one-out cost over its time
// range: a scan of log alpha over 14 decades around 1 / (median squared distance)
// then golden-section refinement. Returns the cost at the chosen alpha.
double tune_bandwidth(const LeaveOneOut& loo, MetricPiece& piece);

}  // namespace tsm
