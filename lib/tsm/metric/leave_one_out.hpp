// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The leave-one-out reproduction cost: each demonstration is blended from the
// others at its own query (paper eq. 1-2, in normalized time, each piece's weights
// over its own time range, no transitions) and compared with its own rollout; the
// cost is the mean squared error over times, degrees of freedom and demonstrations.
// No simulator is needed: it asks only that the demonstrations explain each other.
//
// A held-out demonstration's twins are left out with it: the demonstrations whose
// trajectories are the same as its own (mean squared distance below 1e-4 of the
// median pairwise one, 1 % in RMS) over a window of the time axis. A twin cannot test
// generalization, and along a query direction that does not matter there (h and v in
// the paper task before t = 3) keeping it would make a nearest-neighbour bandwidth
// along the other directions look perfect. The windows are fixed, 20 equal ones of
// the time axis whatever the metric's pieces (one, the whole axis, above 256
// demonstrations, where every block would multiply the weights' O(n^2) work per
// evaluation); runs of windows with the same twins form twin segments, and a piece
// over several is scored as blocks, each with its own twins. So the cost of a metric
// does not depend on how its time axis is cut: one piece and the same piece written
// three times cost the same (a test checks that). The rule depends on the
// trajectories only, so the cost stays a smooth function of the metric. When every
// other demonstration is a twin, all are kept.
//
// Per piece, with Y the stacked samples (rows: times x DOFs, columns:
// demonstrations), the squared error of held-out i is ||Y (w_i - e_i)||^2, w_i its
// weights over the others. Two forms compute it; they agree to rounding (a test
// checks that):
//  - the Gram form, for up to 256 demonstrations: with G = Y^T Y the error is
//    (w_i - e_i)^T G (w_i - e_i); an evaluation costs O(n^2 q^2 + n^3), or, where a
//    piece (or block) has S samples with 2 S < n, O(n^2 q^2 + n^2 S) by the direct
//    form ||Y (w_i - e_i)||^2, which the same code computes as Y^T (Y w);
//  - the factor form, above: as w_i - e_i sums to 0 the rows of Y may be centred,
//    and the centred samples are kept as F (r x n) with F^T F = Yc^T Yc, r their
//    numerical rank, found by pivoted Cholesky one Gram column at a time (it stops
//    when no residual diagonal entry exceeds 1e-13 of the largest) and turned to the
//    principal axes. Weights below e^-50 of the nearest one are dropped (less than
//    1e-18 of the sum for 10^4 demonstrations), so an evaluation costs
//    O(n^2 q + nnz (r + q)) with nnz the kept weights, and no n x n matrix is
//    stored: 10,000 demonstrations fit in memory. Above 1,000 demonstrations (and
//    when no per-demonstration errors are asked for) every k-th one is held out,
//    k = ceil(n / 1000), and the sum scaled by n over the number held out.
// The gradient with respect to the effective metric A = alpha M is (Weinberger and
// Tesauro, Metric Learning for Kernel Regression, 2007, for one output)
//
//   dC/dA = sum_i sum_k w_ik (gbar_i - g_ik) (q_i - q_k)(q_i - q_k)^T,
//   g_i = 2 Y^T Y (w_i - e_i),  gbar_i = sum_k w_ik g_ik,
//
// which the factor form sums as Q diag(s + c) Q^T - Q U^T - U Q^T with
// c_ik = w_ik (gbar_i - g_ik), s_i = sum_k c_ik, c_k = sum_i c_ik, u_i = sum_k c_ik q_k.
//
// The median pairwise distances (the twin rule's and the bandwidth scan's centre)
// are taken over every pair up to 2,000 demonstrations, and over the pairs of every
// k-th demonstration above (k = ceil(n / 2000), about 2 million pairs).
#include <functional>
#include <optional>
#include <vector>

#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/metric.hpp"

namespace tsm {

// The time nodes of every leave-one-out (metric-init's, metric-refine's, the nested
// checks'): one per 10 ms of the metric's duration, at least 201.
std::size_t loo_nodes(double duration);

// The median positive squared distance (q_i - q_j)^T M (q_i - q_j) over pairs of the
// queries (one column each; over every k-th, k = ceil(n / 2000)); 1 when none is positive.
double median_squared_distance(const Eigen::MatrixXd& queries, const Eigen::MatrixXd& M);

// How the held-out demonstration's weights are made, beyond the effective metric:
// the piece's kernel, its ridge and its cutoff rho, as blend makes them
// (metric/weights.hpp; the cutoff's mean is over the demonstrations it is blended from).
struct LooWeighting {
  Kernel kernel = Kernel::gaussian;
  double ridge = 0;
  std::optional<double> rho;
  static LooWeighting of(const MetricPiece& piece) { return {piece.kernel, piece.ridge, piece.rho}; }
};

class LeaveOneOut {
 public:
  enum class Form { automatic, gram, factor };
  static constexpr Eigen::Index gram_form_limit = 256;  // demonstrations; above, the factor form
  static constexpr std::size_t twin_windows = 20;        // windows of the time axis the twins are found in
  static constexpr Eigen::Index window_twin_limit = 256;  // demonstrations; above, one window

  // What one piece's cost needs: its samples in one of the two forms and the twins.
  struct Piece {
    bool factored = false;
    Eigen::MatrixXd gram;                          // n x n (Gram form)
    // The samples themselves (rows: times x DOFs, n columns), kept in the Gram form
    // when there are fewer than half as many rows as demonstrations: G w is then
    // Y^T (Y w), 2 S n operations instead of n^2 (a piece's blocks of a few nodes).
    Eigen::MatrixXd direct;
    Eigen::MatrixXd factor;                        // r x n, factor^T factor = centred Gram (factor form)
    std::vector<std::vector<Eigen::Index>> twins;  // left out with each held-out demonstration
    double samples = 1;                            // times x DOFs in the piece
    double nodes = 0;                              // time nodes in the piece
    // A piece that overlaps several twin segments: one block per overlap, each with
    // its own samples and twins (then `twins` is empty); the piece's error is theirs
    // summed. gram / factor still hold the whole piece's samples (the scaling uses them).
    std::vector<Piece> blocks;
    // Gram form with blocks: where several blocks give a held-out demonstration the
    // same twins, one weight vector serves them all, so their Gram matrices are summed
    // once here and G w made once per group, not once per block. group_of[i][b]
    // indexes group_grams for the group that block b starts for held-out i (-1: none,
    // a group of one block, or not kept: over 64 MiB of matrices). group_first, the
    // grouping itself, is kept for every Gram-form piece with blocks (the factor form
    // groups as it goes).
    std::vector<Eigen::MatrixXd> group_grams;
    std::vector<std::vector<int>> group_of;
    std::vector<std::vector<std::size_t>> group_first;  // [i][b]: the first block of b's group
  };

  // `duration` is the metric time axis length (the metric's duration). `form`
  // forces one form (for tests); by default the Gram form up to gram_form_limit.
  LeaveOneOut(const DmpSet& set, NormalizedRollouts rollouts, double duration, Form form = Form::automatic);

  // The piece over the nodes whose metric time lies in [t_begin, t_end]; with
  // `after_node`, nodes up to that one are left out (they belong to the piece before).
  Piece prepare(double t_begin, double t_end, std::ptrdiff_t after_node = -1) const;
  std::vector<Piece> prepare(const Metric& metric) const;  // one per piece, each node once

  // Sum over held-out demonstrations of the squared error (not yet averaged), under
  // the effective metric A = alpha M; with `gradient`, dC/dA is written there.
  // Through a regression's weights (local-linear, local-quadratic) the gradient is
  // analytic in both forms (KernelWeighting::add_gradient).
  double squared_error(const Piece& piece, const Eigen::MatrixXd& A, Eigen::MatrixXd* gradient = nullptr,
                       std::vector<double>* per_demo = nullptr, bool nearest_only = false,
                       const LooWeighting& weighting = {}) const;

  // squared_error of each of `weightings` (all with one rho) at A, without gradient:
  // the same numbers as one call each, with the distances, the Gaussian weights and
  // the held-out groups made once for them all in the Gram form.
  void squared_errors(const Piece& piece, const Eigen::MatrixXd& A, const std::vector<LooWeighting>& weightings,
                      std::vector<double>& out) const;

  // Mean squared error over the piece's time range.
  double piece_cost(const MetricPiece& piece) const;
  // Per node whose metric time lies in [t_begin, t_end]: its time and the squared error
  // there, summed over held-out demonstrations and DOFs, under `piece`'s effective metric
  // and weighting (whatever the piece's own range), each node with its twin segment's
  // twins. The weights do not depend on the node, so over the nodes of a piece inside
  // one twin segment these sum to squared_error of the piece (a test checks that).
  // Segmentation's boundary search compares two pieces' errors node by node.
  std::vector<std::pair<double, double>> node_errors(const MetricPiece& piece, double t_begin, double t_end) const;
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
  bool factored() const { return factored_; }

 private:
  Piece prepare_gram(std::size_t lo, std::size_t hi) const;
  std::vector<std::vector<Eigen::Index>> find_twins(const Piece& piece) const;
  Piece prepare_factor(std::size_t lo, std::size_t hi) const;
  // The Gram form's errors for `count` weightings at once (totals[c]; gradient and
  // per_demo only with one).
  void gram_error(const Piece& whole, const std::vector<const Piece*>& parts, const Eigen::MatrixXd& A,
                  Eigen::MatrixXd* gradient, std::vector<double>* per_demo, bool nearest_only,
                  const LooWeighting* weightings, std::size_t count, double* totals) const;
  void group_blocks(Piece& piece) const;
  double factor_error(const std::vector<const Piece*>& parts, const Eigen::MatrixXd& A, Eigen::MatrixXd* gradient,
                      std::vector<double>* per_demo, bool nearest_only, const LooWeighting& weighting) const;

  std::pair<std::size_t, std::size_t> node_range(double t_begin, double t_end) const;

  NormalizedRollouts rollouts_;
  Eigen::MatrixXd queries_;  // q x n
  Eigen::MatrixXd centred_;  // q x n, queries_ minus their mean (the factor form's distances, both forms' gradients)
  double duration_;
  bool factored_ = false;
  Eigen::Index dofs_;
  // The time axis cut into runs of windows with the same twins.
  struct TwinSegment {
    std::size_t begin, end;  // nodes [begin, end)
    std::vector<std::vector<Eigen::Index>> twins;
  };
  std::vector<TwinSegment> segments_;
};

// The bandwidth of `piece` that minimizes the leave-one-out cost over its time
// range: a scan of log alpha over 14 decades around 1 / (median squared distance),
// then Brent's method (stats.hpp) on the best point's bracket. The Gram form scans
// four points a decade (57) and refines to 1e-5 in log alpha in at most 20
// evaluations; the factor form, whose evaluations cost more, and the nested choices'
// inner folds scan one point a decade (15) and refine to 0.01 in at most 13.
// Returns the cost at the chosen alpha. `evaluated` (if set) is called after each
// evaluation with the count so far, the most planned, and the alpha and cost there.
struct BandwidthEvaluation {
  int evaluation = 0, planned = 0;
  double alpha = 0, cost = 0;
};
using BandwidthProgress = std::function<void(const BandwidthEvaluation&)>;
double tune_bandwidth(const LeaveOneOut& loo, MetricPiece& piece, const BandwidthProgress& evaluated = {});
// The same on a piece already prepared over the piece's time range.
// `coarse` takes the factor form's 15 + 13 evaluations in either form (the nested
// choices' inner folds).
double tune_bandwidth(const LeaveOneOut& loo, const LeaveOneOut::Piece& data, MetricPiece& piece,
                      const BandwidthProgress& evaluated = {}, bool coarse = false);
// tune_bandwidth of each of `pieces` (one matrix M and one rho among them: candidates
// that differ in kernel and ridge), each alpha and cost what a call of its own gives,
// the scan's evaluations shared (LeaveOneOut::squared_errors). Returns the costs.
std::vector<double> tune_bandwidths(const LeaveOneOut& loo, const LeaveOneOut::Piece& data,
                                    std::vector<MetricPiece>& pieces, bool coarse = false);

}  // namespace tsm
