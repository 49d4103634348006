// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/band.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tsm/base/errors.hpp"
#include "tsm/base/model_selector.hpp"
#include "tsm/base/stats.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/metric/weights.hpp"

namespace tsm {

namespace {
constexpr double kZ95 = 1.959963984540054;
constexpr double kNearnessFloor = 1e-6;

// The piece that covers node j of a grid of `nodes` (metric time s_j * duration).
std::size_t node_piece(const Metric& metric, std::size_t j, std::size_t nodes) {
  const double s = nodes > 1 ? static_cast<double>(j) / static_cast<double>(nodes - 1) : 0.0;
  return metric.piece_at(s * metric.duration);
}

// Per piece, the held-out weights: column i is w_(-i), with a 0 at i (n x n).
Eigen::MatrixXd held_out_weights(const MetricPiece& piece, const Eigen::MatrixXd& queries) {
  const Eigen::Index n = queries.cols();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  if (n < 2) return W;
  Eigen::MatrixXd others(queries.rows(), n - 1);
  Eigen::VectorXd w(n - 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    others << queries.leftCols(i), queries.rightCols(n - 1 - i);
    KernelWeights kernel(others);
    kernel.compute(piece, queries.col(i), w);
    W.col(i).head(i) = w.head(i);
    W.col(i).tail(n - 1 - i) = w.tail(n - 1 - i);
  }
  return W;
}

// (q_i - q_j)^T M (q_i - q_j), n x n.
Eigen::MatrixXd pairwise_squared(const Eigen::MatrixXd& M, const Eigen::MatrixXd& queries) {
  const Eigen::Index n = queries.cols();
  Eigen::MatrixXd D(n, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::VectorXd e = queries.col(i) - queries.col(j);
      D(i, j) = std::max(0.0, e.dot(M * e));
    }
  return D;
}
}  // namespace

BandResiduals band_residuals(const NormalizedRollouts& samples, const Metric& metric, const Eigen::MatrixXd& queries) {
  const Eigen::Index n = queries.cols(), rows = samples.positions.rows();
  if (samples.demos != n) throw UsageError("the band's samples and queries hold different demonstrations");
  BandResiduals out;
  out.squared.setZero(rows, n * static_cast<Eigen::Index>(samples.nodes));
  out.normalized.setZero(rows, out.squared.cols());
  out.leverage.setOnes(static_cast<Eigen::Index>(metric.pieces.size()), n);
  out.nearness.setOnes(static_cast<Eigen::Index>(metric.pieces.size()), n);
  out.nearest_median.setOnes(static_cast<Eigen::Index>(metric.pieces.size()));
  if (n < 2) return out;
  std::vector<Eigen::MatrixXd> residual_map(metric.pieces.size());  // I - W per piece, made when first used
  for (std::size_t j = 0; j < samples.nodes; ++j) {
    const std::size_t p = node_piece(metric, j, samples.nodes);
    if (residual_map[p].size() == 0) {
      const Eigen::MatrixXd W = held_out_weights(metric.pieces[p], queries);
      out.leverage.row(static_cast<Eigen::Index>(p)) = (1.0 + W.colwise().squaredNorm().array()).matrix();
      residual_map[p] = Eigen::MatrixXd::Identity(n, n) - W;
      // d_(-i)^2, the squared distance to the nearest other, relative to its median.
      Eigen::MatrixXd D = pairwise_squared(metric.pieces[p].M, queries);
      D.diagonal().setConstant(std::numeric_limits<double>::infinity());
      const Eigen::VectorXd nearest = D.colwise().minCoeff().transpose();
      std::vector<double> sorted(nearest.data(), nearest.data() + n);
      std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
      const double median = sorted[static_cast<std::size_t>(n / 2)] > 0 ? sorted[static_cast<std::size_t>(n / 2)] : 1.0;
      out.nearest_median(static_cast<Eigen::Index>(p)) = median;
      for (Eigen::Index i = 0; i < n; ++i)
        out.nearness(static_cast<Eigen::Index>(p), i) = std::max(nearest(i) / median, kNearnessFloor);
    }
    const auto cols = Eigen::seqN(static_cast<Eigen::Index>(j) * n, n);
    out.squared(Eigen::all, cols) = (samples.node_positions(j) * residual_map[p]).array().square().matrix();
    const double gamma = metric.pieces[p].band ? metric.pieces[p].band->distance : 0.0;
    out.normalized(Eigen::all, cols) =
        out.squared(Eigen::all, cols).array().rowwise() /
        (out.leverage.row(static_cast<Eigen::Index>(p)).array() * out.nearness.row(static_cast<Eigen::Index>(p)).array().pow(gamma));
  }
  return out;
}

Eigen::VectorXd fit_variance(const DmpSet& set) {
  const auto rows = static_cast<Eigen::Index>(set.dof_names.size());
  Eigen::VectorXd f = Eigen::VectorXd::Zero(rows);
  std::size_t counted = 0;
  for (const Dmp& dmp : set.dmps) {
    if (dmp.rmse_per_dof.size() != rows) continue;
    f += dmp.rmse_per_dof.array().square().matrix();
    ++counted;
  }
  return counted ? Eigen::VectorXd(f / static_cast<double>(counted)) : f;
}

std::vector<std::pair<Eigen::Index, Eigen::Index>> band_parts(const DmpSet& set) {
  const PoseLayout layout = set.layout();
  std::vector<std::pair<Eigen::Index, Eigen::Index>> parts;
  for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(set.dof_names.size()); ++r) {
    const auto group = std::find_if(layout.groups.begin(), layout.groups.end(),
                                    [&](const PoseLayout::Group& g) { return r >= g.row && r < g.row + 3; });
    if (group == layout.groups.end()) parts.emplace_back(r, 1);
    else if (group->row == r) parts.emplace_back(r, 3);
  }
  return parts;
}

std::vector<std::string> band_names(const DmpSet& set) {
  const PoseLayout layout = set.layout();
  std::vector<std::string> names;
  for (const auto& [row, count] : band_parts(set)) {
    if (count == 1) {
      names.push_back(set.dof_names[static_cast<std::size_t>(row)] + "_sd");
      continue;
    }
    for (std::size_t g = 0; g < layout.groups.size(); ++g)
      if (layout.groups[g].row == row) names.push_back(set.orientations[g].name + "_sd");
  }
  return names;
}

double band_nearness(const MetricPiece& piece, double median, const Eigen::Ref<const Eigen::VectorXd>& squared_distances) {
  const double gamma = piece.band ? piece.band->distance : 0.0;
  if (gamma == 0) return 1.0;
  const double least = squared_distances.minCoeff();
  if (!std::isfinite(least)) return std::pow(1.0 / kNearnessFloor, gamma);  // beyond the doubles: as wide as it gets
  return std::pow(std::max(least / median, kNearnessFloor), gamma);
}

void band_kernel(const MetricPiece& piece, const Eigen::Ref<const Eigen::VectorXd>& squared_distances,
                 Eigen::Ref<Eigen::VectorXd> out) {
  const double beta = piece.band ? piece.band->pooling : 0.0;
  Eigen::Index nearest = 0;
  const double least = squared_distances.minCoeff(&nearest);
  const double a = beta * piece.alpha;
  if (!(a > 0)) {
    out.setConstant(1.0);
    return;
  }
  if (!squared_distances.allFinite() || !std::isfinite(least)) {
    out.setZero();
    out(nearest) = 1.0;
    return;
  }
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = std::exp(-a * (squared_distances(i) - least));
}

std::vector<BandCalibration> calibrate_bands(const DmpSet& set, Metric& metric) {
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  std::vector<BandCalibration> found(metric.pieces.size());
  if (n < 3) {
    for (std::size_t p = 0; p < metric.pieces.size(); ++p) metric.pieces[p].band = found[p].band = PieceBand{};
    return found;
  }
  Eigen::MatrixXd queries(static_cast<Eigen::Index>(set.query_names.size()), n);
  for (Eigen::Index i = 0; i < n; ++i) queries.col(i) = set.dmps[static_cast<std::size_t>(i)].query;
  const NormalizedRollouts samples = loo_rollouts(set, loo_nodes(metric.duration), metric.bindings);
  const BandResiduals r = band_residuals(samples, metric, queries);
  const Eigen::Index rows = samples.positions.rows();
  const std::size_t nodes = samples.nodes;
  const Eigen::Index step = (n + 399) / 400;
  std::vector<Eigen::Index> held;
  for (Eigen::Index j = 0; j < n; j += step) held.push_back(j);
  const auto h = static_cast<Eigen::Index>(held.size());

  for (std::size_t p = 0; p < metric.pieces.size(); ++p) {
    MetricPiece& piece = metric.pieces[p];
    std::vector<std::size_t> in_piece;
    for (std::size_t j = 0; j < nodes; ++j)
      if (node_piece(metric, j, nodes) == p) in_piece.push_back(j);
    // Per row, the scale its floor is relative to: the mean e^2 over the piece.
    Eigen::VectorXd row_scale = Eigen::VectorXd::Zero(rows);
    for (std::size_t j : in_piece)
      row_scale += r.squared.middleCols(static_cast<Eigen::Index>(j) * n, n).rowwise().sum();
    if (!in_piece.empty()) row_scale /= static_cast<double>(in_piece.size() * static_cast<std::size_t>(n));
    const Eigen::MatrixXd D = pairwise_squared(piece.M, queries);
    const auto lev = r.leverage.row(static_cast<Eigen::Index>(p));
    struct Scored {
      BandCalibration found;
      std::vector<double> per_demo;  // the interval score summed over each held-out demonstration's entries
      int simplicity = 0;
    };
    std::vector<Scored> candidates;
    const auto phi = r.nearness.row(static_cast<Eigen::Index>(p));
    Eigen::MatrixXd normalized(rows, n);
    for (double gamma : band_distance_candidates)
    for (double beta : band_pooling_candidates) {
      if (beta > 0 && !(piece.alpha > 0)) break;  // every pooling is the uniform one
      // K (n x h): column c pools the others of held-out held[c], normalized.
      Eigen::MatrixXd K(n, h);
      for (Eigen::Index c = 0; c < h; ++c) {
        const Eigen::Index j = held[static_cast<std::size_t>(c)];
        Eigen::VectorXd d = D.col(j);
        d(j) = std::numeric_limits<double>::infinity();
        Eigen::VectorXd k(n);
        if (beta * piece.alpha > 0) {
          Eigen::Index nearest = 0;
          const double least = d.minCoeff(&nearest);
          for (Eigen::Index i = 0; i < n; ++i) k(i) = i == j ? 0.0 : std::exp(-beta * piece.alpha * (d(i) - least));
        } else {
          k.setOnes();
          k(j) = 0;
        }
        K.col(c) = k / k.sum();
      }
      std::vector<double> sd, miss;  // s_j and |e_j| per entry
      std::vector<std::size_t> fold;  // its held-out demonstration (index into held)
      Eigen::MatrixXd V(rows, h);
      for (std::size_t j : in_piece) {
        normalized = r.squared.middleCols(static_cast<Eigen::Index>(j) * n, n).array().rowwise() /
                     (lev.array() * phi.array().pow(gamma));
        V.noalias() = normalized * K;
        for (Eigen::Index c = 0; c < h; ++c) {
          const Eigen::Index i = held[static_cast<std::size_t>(c)];
          for (Eigen::Index d = 0; d < rows; ++d) {
            if (!(row_scale(d) > 0)) continue;
            sd.push_back(std::sqrt(std::max(lev(i) * std::pow(phi(i), gamma) * V(d, c), 1e-12 * row_scale(d))));
            miss.push_back(std::sqrt(r.squared(d, static_cast<Eigen::Index>(j) * n + i)));
            fold.push_back(static_cast<std::size_t>(c));
          }
        }
      }
      if (sd.empty()) break;  // nothing varies in the piece: the band is the fit's alone
      // c: the 95 % quantile of |e| / s over 1.96, so that 95 % of the held-out
      // entries lie within 1.96 c s; its interval score decides the pooling.
      std::vector<double> z(sd.size());
      for (std::size_t k = 0; k < sd.size(); ++k) z[k] = miss[k] / sd[k];
      std::vector<double> sorted = z;
      const auto at = static_cast<std::ptrdiff_t>(std::ceil(0.95 * static_cast<double>(sorted.size()))) - 1;
      std::nth_element(sorted.begin(), sorted.begin() + std::max<std::ptrdiff_t>(0, at), sorted.end());
      const double c = std::max(sorted[static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, at))] / kZ95, 1e-150);
      double within68 = 0, within95 = 0;
      Scored scored;
      scored.per_demo.assign(static_cast<std::size_t>(h), 0.0);
      for (std::size_t k = 0; k < sd.size(); ++k) {
        const double half = kZ95 * c * sd[k];
        scored.per_demo[fold[k]] += 2 * half + 2 / 0.05 * std::max(0.0, miss[k] - half);
        within68 += z[k] <= c ? 1 : 0;
        within95 += z[k] <= kZ95 * c ? 1 : 0;
      }
      const auto entries = static_cast<double>(sd.size());
      scored.found.band = PieceBand{c, beta, gamma};
      scored.found.held_out = entries;
      scored.found.coverage68 = within68 / entries;
      scored.found.coverage95 = within95 / entries;
      scored.simplicity = (gamma > 0 ? 1 : 0) + (beta > 0 ? 1 : 0);
      candidates.push_back(std::move(scored));
    }
    // The project's rule (ModelSelector): the simplest candidate (no distance exponent,
    // no pooling) unless the lowest-score one is significantly better on the paired
    // held-out demonstrations' scores.
    BandCalibration best;
    if (!candidates.empty()) {
      std::vector<std::vector<double>> errors;
      std::vector<double> means;
      std::vector<int> simplicity;
      double scale = 0;
      for (const Scored& k : candidates) {
        errors.push_back(k.per_demo);
        means.push_back(mean(k.per_demo));
        simplicity.push_back(k.simplicity);
        scale = std::max(scale, means.back());
      }
      best = candidates[ModelSelector::simplest_within(errors, means, simplicity, 1e-12 * scale).pick].found;
    }
    piece.band = best.band;
    found[p] = best;
  }
  return found;
}

}  // namespace tsm
