#include "tsm/learn/leave_one_out.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/io/errors.hpp"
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
  auto lo = static_cast<std::size_t>(std::max(0.0, std::ceil(t_begin / duration_ * last - 1e-9)));
  auto hi = static_cast<std::size_t>(std::max(0.0, std::floor(t_end / duration_ * last + 1e-9))) + 1;
  hi = std::min(hi, rollouts_.nodes);
  lo = std::min(lo, hi - 1);
  return {lo, hi};
}

LeaveOneOut::Piece LeaveOneOut::prepare(double t_begin, double t_end, std::ptrdiff_t after_node) const {
  auto [lo, hi] = node_range(t_begin, t_end);
  if (after_node >= 0) lo = std::max(lo, static_cast<std::size_t>(after_node + 1));
  const Eigen::Index n = demos();
  Piece piece;
  piece.gram = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t j = lo; j < hi; ++j) {
    const auto y = rollouts_.node_positions(j);
    piece.gram.selfadjointView<Eigen::Lower>().rankUpdate(y.transpose());
  }
  piece.gram = piece.gram.selfadjointView<Eigen::Lower>();
  piece.samples = static_cast<double>(std::max<std::size_t>(hi, lo) - lo) * static_cast<double>(dofs_);
  // Twins: mean squared trajectory distance below 1e-4 of the median pairwise one.
  std::vector<double> distances;
  Eigen::MatrixXd d2(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      d2(i, j) = std::max(0.0, piece.gram(i, i) + piece.gram(j, j) - 2 * piece.gram(i, j));
      if (j > i) distances.push_back(d2(i, j));
    }
  const double twin = distances.empty() ? 0.0 : 1e-4 * median(distances);
  piece.allowed.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    auto& allowed = piece.allowed[static_cast<std::size_t>(i)];
    for (Eigen::Index j = 0; j < n; ++j)
      if (j != i && d2(i, j) > twin) allowed.push_back(j);
    if (allowed.empty())
      for (Eigen::Index j = 0; j < n; ++j)
        if (j != i) allowed.push_back(j);
  }
  return piece;
}

std::vector<LeaveOneOut::Piece> LeaveOneOut::prepare(const Metric& metric) const {
  std::vector<Piece> pieces;
  std::ptrdiff_t last_node = -1;
  for (const MetricPiece& p : metric.pieces) {
    pieces.push_back(prepare(p.t_begin, p.t_end, last_node));
    last_node = static_cast<std::ptrdiff_t>(node_range(p.t_begin, p.t_end).second) - 1;
  }
  return pieces;
}

double LeaveOneOut::squared_error(const Piece& piece, const Eigen::MatrixXd& A, Eigen::MatrixXd* gradient,
                                  std::vector<double>* per_demo, bool nearest_only) const {
  const Eigen::Index n = demos(), q = queries_.rows();
  if (gradient) gradient->setZero(q, q);
  if (per_demo) per_demo->assign(static_cast<std::size_t>(n), 0.0);
  if (piece.samples <= 0) return 0;
  double total = 0;
  Eigen::VectorXd w(n), g(n), d(n);
  Eigen::VectorXd diff(q);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& allowed = piece.allowed[static_cast<std::size_t>(i)];
    double d_min = 1e300;
    Eigen::Index nearest = allowed.front();
    for (Eigen::Index k : allowed) {
      diff = queries_.col(i) - queries_.col(k);
      d(k) = std::max(0.0, diff.dot(A * diff));
      if (d(k) < d_min) {
        d_min = d(k);
        nearest = k;
      }
    }
    w.setZero();
    double sum = 0;
    for (Eigen::Index k : allowed) sum += (w(k) = nearest_only ? (k == nearest ? 1.0 : 0.0) : std::exp(-(d(k) - d_min)));
    w /= sum;
    w(i) -= 1;  // w - e_i
    g.noalias() = piece.gram * w;
    const double error = w.dot(g);
    total += error;
    if (per_demo) (*per_demo)[static_cast<std::size_t>(i)] = error;
    if (gradient && !nearest_only) {
      w(i) += 1;
      g *= 2;
      double gbar = 0;
      for (Eigen::Index k : allowed) gbar += w(k) * g(k);
      for (Eigen::Index k : allowed) {
        diff = queries_.col(i) - queries_.col(k);
        gradient->noalias() += (w(k) * (gbar - g(k))) * diff * diff.transpose();
      }
    }
  }
  return total;
}

double LeaveOneOut::piece_cost(const MetricPiece& piece) const {
  const Piece data = prepare(piece.t_begin, piece.t_end);
  return squared_error(data, piece.alpha * piece.M) / (static_cast<double>(demos()) * data.samples);
}

double LeaveOneOut::cost(const Metric& metric) const {
  const std::vector<Piece> pieces = prepare(metric);
  double sum = 0, samples = 0;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    sum += squared_error(pieces[p], metric.pieces[p].alpha * metric.pieces[p].M);
    samples += pieces[p].samples;
  }
  return sum / (static_cast<double>(demos()) * samples);
}

std::vector<double> LeaveOneOut::demo_rmse(const Metric& metric) const {
  const std::vector<Piece> pieces = prepare(metric);
  std::vector<double> total(static_cast<std::size_t>(demos()), 0.0), part;
  double samples = 0;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    squared_error(pieces[p], metric.pieces[p].alpha * metric.pieces[p].M, nullptr, &part);
    for (std::size_t i = 0; i < total.size(); ++i) total[i] += part[i];
    samples += pieces[p].samples;
  }
  for (double& t : total) t = std::sqrt(t / samples);
  return total;
}

std::vector<double> LeaveOneOut::nearest_neighbour_rmse(const MetricPiece& piece) const {
  const Piece data = prepare(0, duration_);
  std::vector<double> out;
  squared_error(data, piece.alpha * piece.M, nullptr, &out, true);
  for (double& e : out) e = std::sqrt(e / data.samples);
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
  const LeaveOneOut::Piece data = loo.prepare(piece.t_begin, piece.t_end);
  const double norm = static_cast<double>(loo.demos()) * data.samples;
  auto cost_at = [&](double log_alpha) { return loo.squared_error(data, std::exp(log_alpha) * piece.M) / norm; };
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
  const auto [x, fx] = golden_section(cost_at, best_x - step, best_x + step, 0, 40);
  piece.alpha = std::exp(fx <= best ? x : best_x);
  return std::min(fx, best);
}

}  // namespace tsm
