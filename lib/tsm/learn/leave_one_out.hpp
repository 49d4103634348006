#pragma once
// The leave-one-out reproduction cost: each demonstration is blended from the
// others at its own query (paper eq. 1-2, in normalized time, each piece's weights
// over its own time range, no transitions) and compared with its own rollout; the
// cost is the mean squared error over times, degrees of freedom and demonstrations.
// No simulator is needed: it asks only that the demonstrations explain each other.
//
// A held-out demonstration's twins, the demonstrations whose trajectories over the
// piece are the same as its own (mean squared distance below 1e-4 of the median
// pairwise one, 1 % in RMS), are left out with it: a twin cannot test
// generalization, and along a query direction that does not matter (h and v in
// the paper task before t = 3) keeping it would make any large bandwidth look
// perfect. The rule depends on the trajectories only, so the cost stays a smooth
// function of the metric. When every other demonstration is a twin, all are kept.
//
// Per piece, with Y the stacked samples (rows: times x DOFs, columns:
// demonstrations) and G = Y^T Y, the squared error of held-out i is
// (w_i - e_i)^T G (w_i - e_i), w_i its weights over the others; so after G is built
// a cost evaluation costs O(n^2 q^2 + n^3), independent of the sample count, and
// its gradient with respect to the effective metric A = alpha M is (Weinberger and
// Tesauro, Metric Learning for Kernel Regression, 2007, for one output)
//
//   dC/dA = sum_i sum_k w_ik (gbar_i - g_ik) (q_i - q_k)(q_i - q_k)^T,
//   g_i = 2 G (w_i - e_i),  gbar_i = sum_k w_ik g_ik.
#include <vector>

#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/metric.hpp"

namespace tsm {

class LeaveOneOut {
 public:
  // What one piece's cost needs: the Gram matrix of its samples and the twins.
  struct Piece {
    Eigen::MatrixXd gram;                       // n x n
    std::vector<std::vector<Eigen::Index>> allowed;  // the demonstrations each held-out one is blended from
    double samples = 1;                         // times x DOFs in the piece
  };

  // `duration` is the metric time axis length (the metric's duration).
  LeaveOneOut(const DmpSet& set, NormalizedRollouts rollouts, double duration);

  // The piece over the nodes whose metric time lies in [t_begin, t_end]; with
  // `after_node`, nodes up to that one are left out (they belong to the piece before).
  Piece prepare(double t_begin, double t_end, std::ptrdiff_t after_node = -1) const;
  std::vector<Piece> prepare(const Metric& metric) const;  // one per piece, each node once

  // Sum over held-out demonstrations of the squared error (not yet averaged), under
  // the effective metric A = alpha M; with `gradient`, dC/dA is written there.
  double squared_error(const Piece& piece, const Eigen::MatrixXd& A, Eigen::MatrixXd* gradient = nullptr,
                       std::vector<double>* per_demo = nullptr, bool nearest_only = false) const;

  // Mean squared error over the piece's time range.
  double piece_cost(const MetricPiece& piece) const;
  // Over the whole time axis, each node judged with the piece that covers it.
  double cost(const Metric& metric) const;
  // Per held-out demonstration: the RMSE over all nodes (for reports).
  std::vector<double> demo_rmse(const Metric& metric) const;
  // The nearest-neighbour baseline under `piece` (the nearest allowed demonstration alone).
  std::vector<double> nearest_neighbour_rmse(const MetricPiece& piece) const;
  // The median positive squared distance (q_i - q_j)^T M (q_i - q_j) over pairs.
  double median_squared_distance(const Eigen::MatrixXd& M) const;

  const NormalizedRollouts& rollouts() const { return rollouts_; }
  const Eigen::MatrixXd& queries() const { return queries_; }
  double duration() const { return duration_; }
  Eigen::Index demos() const { return queries_.cols(); }

 private:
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
