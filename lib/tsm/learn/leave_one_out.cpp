#include "tsm/learn/leave_one_out.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/io/errors.hpp"
#include "tsm/metric/weights.hpp"
#include "tsm/stats.hpp"

namespace tsm {

LeaveOneOut::LeaveOneOut(const DmpSet& set, NormalizedRollouts rollouts, double duration)
    : rollouts_(std::move(rollouts)), duration_(duration), dofs_(static_cast<Eigen::Index>(set.dof_names.size())) {
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  if (n < 2) throw UsageError("leave-one-out needs at least two demonstrations");
  queries_.resize(static_cast<Eigen::Index>(set.query_names.size()), n);
  for (Eigen::Index i = 0; i < n; ++i) queries_.col(i) = set.dmps[static_cast<std::size_t>(i)].query;
}

std::pair<std::size_t, std::size_t> LeaveOneOut::node_range(double t_begin, double t_end) const {
  const double last = static_cast<double>(rollouts_.nodes - 1);
  auto lo = static_cast<std::size_t>(std::ceil(t_begin / duration_ * last - 1e-9));
  auto hi = static_cast<std::size_t>(std::floor(t_end / duration_ * last + 1e-9)) + 1;
  hi = std::min(hi, rollouts_.nodes);
  lo = std::min(lo, hi - 1);
  return {lo, std::max(hi, lo + 1)};
}

double LeaveOneOut::held_out_error(const MetricPiece& piece, Eigen::Index i, std::size_t lo, std::size_t hi,
                                   bool nearest_only) const {
  // The held-out demonstration's duplicates under the metric (squared distance below
  // 1e-6 of the median) are left out with it: they are the same situation, and
  // keeping them would make any large bandwidth look perfect along a direction the
  // metric calls irrelevant. When every other demonstration is such a duplicate,
  // they are kept.
  const Eigen::Index n = queries_.cols();
  const double duplicate = 1e-6 * median_squared_distance(piece.M);
  std::vector<Eigen::Index> index, all;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (j == i) continue;
    all.push_back(j);
    const Eigen::VectorXd diff = queries_.col(j) - queries_.col(i);
    if (diff.dot(piece.M * diff) > duplicate) index.push_back(j);
  }
  if (index.empty()) index = all;
  const auto m = static_cast<Eigen::Index>(index.size());
  Eigen::MatrixXd others(queries_.rows(), m);
  for (Eigen::Index k = 0; k < m; ++k) others.col(k) = queries_.col(index[static_cast<std::size_t>(k)]);
  KernelWeights kernel(others);
  Eigen::VectorXd w(m);
  kernel.compute(piece, queries_.col(i), w);
  if (nearest_only) {
    Eigen::Index best = 0;
    kernel.squared_distances().minCoeff(&best);
    w.setZero();
    w(best) = 1;
  }
  Eigen::VectorXd full = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 0; k < m; ++k) full(index[static_cast<std::size_t>(k)]) = w(k);
  double sum = 0;
  for (std::size_t j = lo; j < hi; ++j) {
    const auto y = rollouts_.node_positions(j);
    sum += (y * full - y.col(i)).squaredNorm();
  }
  return sum;
}

double LeaveOneOut::piece_cost(const MetricPiece& piece) const {
  const auto [lo, hi] = node_range(piece.t_begin, piece.t_end);
  double sum = 0;
  for (Eigen::Index i = 0; i < queries_.cols(); ++i) sum += held_out_error(piece, i, lo, hi, false);
  return sum / static_cast<double>(queries_.cols() * dofs_ * static_cast<Eigen::Index>(hi - lo));
}

double LeaveOneOut::cost(const Metric& metric) const {
  double sum = 0;
  std::size_t count = 0;
  std::size_t start = 0;
  for (std::size_t p = 0; p < metric.pieces.size(); ++p) {
    auto [lo, hi] = node_range(metric.pieces[p].t_begin, metric.pieces[p].t_end);
    lo = std::max(lo, start);  // a node on a boundary belongs to the earlier piece
    if (lo >= hi) continue;
    for (Eigen::Index i = 0; i < queries_.cols(); ++i) sum += held_out_error(metric.pieces[p], i, lo, hi, false);
    count += hi - lo;
    start = hi;
  }
  return sum / static_cast<double>(queries_.cols() * dofs_ * static_cast<Eigen::Index>(count));
}

std::vector<double> LeaveOneOut::demo_rmse(const Metric& metric) const {
  std::vector<double> out;
  for (Eigen::Index i = 0; i < queries_.cols(); ++i) {
    double sum = 0;
    std::size_t count = 0, start = 0;
    for (const MetricPiece& piece : metric.pieces) {
      auto [lo, hi] = node_range(piece.t_begin, piece.t_end);
      lo = std::max(lo, start);
      if (lo >= hi) continue;
      sum += held_out_error(piece, i, lo, hi, false);
      count += hi - lo;
      start = hi;
    }
    out.push_back(std::sqrt(sum / static_cast<double>(dofs_ * static_cast<Eigen::Index>(count))));
  }
  return out;
}

std::vector<double> LeaveOneOut::nearest_neighbour_rmse(const MetricPiece& piece) const {
  std::vector<double> out;
  for (Eigen::Index i = 0; i < queries_.cols(); ++i)
    out.push_back(std::sqrt(held_out_error(piece, i, 0, rollouts_.nodes, true) /
                            static_cast<double>(dofs_ * static_cast<Eigen::Index>(rollouts_.nodes))));
  return out;
}

double LeaveOneOut::median_squared_distance(const Eigen::MatrixXd& M) const {
  std::vector<double> d2;
  for (Eigen::Index i = 0; i < queries_.cols(); ++i)
    for (Eigen::Index j = i + 1; j < queries_.cols(); ++j) {
      const Eigen::VectorXd diff = queries_.col(i) - queries_.col(j);
      const double d = diff.dot(M * diff);
      if (d > 0) d2.push_back(d);
    }
  return d2.empty() ? 1.0 : median(d2);
}

double tune_bandwidth(const LeaveOneOut& loo, MetricPiece& piece) {
  auto cost_at = [&](double log_alpha) {
    MetricPiece p = piece;
    p.alpha = std::exp(log_alpha);
    return loo.piece_cost(p);
  };
  // Scan 14 decades of alpha around 1 / (median squared distance), then refine the
  // best bracket by golden-section search.
  const double centre = -std::log(loo.median_squared_distance(piece.M));
  const double lo = centre + std::log(1e-6), hi = centre + std::log(1e8);
  const int scan = 57;
  double best_x = lo, best = cost_at(lo);
  for (int k = 1; k < scan; ++k) {
    const double x = lo + (hi - lo) * k / (scan - 1);
    const double c = cost_at(x);
    if (c < best) {
      best = c;
      best_x = x;
    }
  }
  const double step = (hi - lo) / (scan - 1);
  double a = best_x - step, b = best_x + step;
  const double ratio = 0.6180339887498949;
  double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a);
  double f1 = cost_at(x1), f2 = cost_at(x2);
  for (int it = 0; it < 40; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - ratio * (b - a);
      f1 = cost_at(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + ratio * (b - a);
      f2 = cost_at(x2);
    }
  }
  const double x = f1 < f2 ? x1 : x2;
  const double fx = std::min(f1, f2);
  piece.alpha = std::exp(fx <= best ? x : best_x);
  return std::min(fx, best);
}

}  // namespace tsm
