// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/band.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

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

// Every k-th of `items`, k = ceil(size / limit).
template <typename T>
std::vector<T> every_kth(const std::vector<T>& items, std::size_t limit) {
  const std::size_t k = (items.size() + limit - 1) / limit;
  std::vector<T> out;
  for (std::size_t i = 0; i < items.size(); i += std::max<std::size_t>(1, k)) out.push_back(items[i]);
  return out;
}

// (q_i - q_j)^T M (q_i - q_j) for every i.
Eigen::VectorXd distances_from(const Eigen::MatrixXd& M, const Eigen::MatrixXd& queries, Eigen::Index j) {
  const Eigen::MatrixXd e = queries.colwise() - queries.col(j);
  return (e.array() * (M * e).array()).colwise().sum().transpose().cwiseMax(0.0);
}

// The held-out weights: column c is w_(-held[c]) over all n, with a 0 at held[c] (n x m).
Eigen::MatrixXd held_out_weights(const MetricPiece& piece, const Eigen::MatrixXd& queries,
                                 const std::vector<Eigen::Index>& held) {
  const Eigen::Index n = queries.cols();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(held.size()));
  Eigen::MatrixXd others(queries.rows(), n - 1);
  Eigen::VectorXd w(n - 1);
  for (std::size_t c = 0; c < held.size(); ++c) {
    const Eigen::Index i = held[c];
    others << queries.leftCols(i), queries.rightCols(n - 1 - i);
    KernelWeights kernel(others);
    kernel.compute(piece, queries.col(i), w);
    W.col(static_cast<Eigen::Index>(c)).head(i) = w.head(i);
    W.col(static_cast<Eigen::Index>(c)).tail(n - 1 - i) = w.tail(n - 1 - i);
  }
  return W;
}
}  // namespace

BandResiduals band_residuals(const NormalizedRollouts& samples, const Metric& metric, const Eigen::MatrixXd& queries) {
  const Eigen::Index n = queries.cols(), rows = samples.positions.rows();
  if (samples.demos != n) throw UsageError("the band's samples and queries hold different demonstrations");
  const auto pieces = static_cast<Eigen::Index>(metric.pieces.size());
  BandResiduals out;
  out.squared.setZero(rows, n * static_cast<Eigen::Index>(samples.nodes));
  out.normalized.setZero(rows, out.squared.cols());
  out.leverage.setOnes(pieces, n);
  out.nearness.setOnes(pieces, n);
  out.nearest_median.setOnes(pieces);
  out.mask.setZero(n);
  if (n < 2) return out;
  std::vector<Eigen::Index> all(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) all[static_cast<std::size_t>(i)] = i;
  out.held = every_kth(all, BandResiduals::held_limit);
  for (Eigen::Index i : out.held) out.mask(i) = 1;
  const auto m = static_cast<Eigen::Index>(out.held.size());
  for (std::size_t p = 0; p < metric.pieces.size(); ++p) {
    const auto row = static_cast<Eigen::Index>(p);
    std::vector<std::size_t> nodes;
    for (std::size_t j = 0; j < samples.nodes; ++j)
      if (node_piece(metric, j, samples.nodes) == p) nodes.push_back(j);
    if (nodes.empty()) continue;
    const MetricPiece& piece = metric.pieces[p];
    const Eigen::MatrixXd W = held_out_weights(piece, queries, out.held);
    // d_(-i)^2, the squared distance to the nearest other, relative to its median.
    std::vector<double> nearest;
    for (std::size_t c = 0; c < out.held.size(); ++c) {
      const Eigen::Index i = out.held[c];
      out.leverage(row, i) = 1 + W.col(static_cast<Eigen::Index>(c)).squaredNorm();
      Eigen::VectorXd d = distances_from(piece.M, queries, i);
      d(i) = std::numeric_limits<double>::infinity();
      nearest.push_back(d.minCoeff());
    }
    std::vector<double> sorted = nearest;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2] > 0 ? sorted[sorted.size() / 2] : 1.0;
    out.nearest_median(row) = median;
    for (std::size_t c = 0; c < out.held.size(); ++c)
      out.nearness(row, out.held[c]) = std::max(nearest[c] / median, kNearnessFloor);
    const double gamma = piece.band ? piece.band->distance : 0.0;
    Eigen::MatrixXd E(rows, m);
    for (std::size_t j : nodes) {
      const auto Y = samples.node_positions(j);
      E.noalias() = -(Y * W);
      for (std::size_t c = 0; c < out.held.size(); ++c) {
        const Eigen::Index i = out.held[c], at = static_cast<Eigen::Index>(j) * n + i;
        const auto e = E.col(static_cast<Eigen::Index>(c)) + Y.col(i);
        out.squared.col(at) = e.array().square().matrix();
        out.normalized.col(at) = out.squared.col(at) / (out.leverage(row, i) * std::pow(out.nearness(row, i), gamma));
      }
    }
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
                 const Eigen::Ref<const Eigen::VectorXd>& mask, Eigen::Ref<Eigen::VectorXd> out) {
  const double a = (piece.band ? piece.band->pooling : 0.0) * piece.alpha;
  if (!(a > 0)) {
    out = mask;
    return;
  }
  Eigen::Index nearest = -1;
  double least = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < out.size(); ++i)
    if (mask(i) > 0 && (nearest < 0 || squared_distances(i) < least)) {
      least = squared_distances(i);
      nearest = i;
    }
  if (nearest < 0) {
    out = mask;
    return;
  }
  if (!std::isfinite(least)) {
    out.setZero();
    out(nearest) = 1.0;
    return;
  }
  for (Eigen::Index i = 0; i < out.size(); ++i)
    out(i) = mask(i) > 0 && std::isfinite(squared_distances(i)) ? std::exp(-a * (squared_distances(i) - least)) : 0.0;
}

namespace {
// One candidate's scores on the held-out demonstrations of a piece.
struct Scored {
  BandCalibration found;
  std::vector<double> per_demo;  // the interval score summed over each held-out demonstration's entries
  int simplicity = 0;
};

// What every candidate of a piece is scored on.
struct PieceEntries {
  const BandResiduals& r;
  Eigen::Index piece, n, rows;
  std::vector<std::size_t> nodes;      // the piece's nodes scored
  std::vector<Eigen::Index> held;      // the demonstrations held out
  std::vector<Eigen::VectorXd> dist;   // per held-out one: squared distances to all under the piece's M
  Eigen::VectorXd row_scale;           // per row: the mean e^2 (the floor's scale)
};

// The candidate (gamma, beta): each held-out j gets s_j^2 = lev_j phi_j^gamma V_(-j), c
// the 95 % quantile of |e_j| / s_j over 1.96, scored by the interval score.
std::optional<Scored> score(const PieceEntries& x, const MetricPiece& piece, double gamma, double beta) {
  const Eigen::Index n = x.n, h = static_cast<Eigen::Index>(x.held.size());
  const auto lev = x.r.leverage.row(x.piece);
  const auto phi = x.r.nearness.row(x.piece);
  // K (n x h): column c pools the residuals of the others of held-out held[c].
  MetricPiece pooled = piece;
  pooled.band = PieceBand{1, beta, gamma};
  Eigen::MatrixXd K(n, h);
  Eigen::VectorXd mask(n);
  for (Eigen::Index c = 0; c < h; ++c) {
    const Eigen::Index j = x.held[static_cast<std::size_t>(c)];
    mask = x.r.mask;
    mask(j) = 0;
    band_kernel(pooled, x.dist[static_cast<std::size_t>(c)], mask, K.col(c));
    K.col(c) /= K.col(c).sum();
  }
  const Eigen::VectorXd divisor = (lev.array() * phi.array().pow(gamma)).matrix().transpose();
  std::vector<double> sd, miss;
  std::vector<std::size_t> fold;
  Eigen::MatrixXd normalized(x.rows, n), V(x.rows, h);
  for (std::size_t j : x.nodes) {
    const auto squared = x.r.squared.middleCols(static_cast<Eigen::Index>(j) * n, n);
    normalized = squared.array().rowwise() / divisor.transpose().array();
    V.noalias() = normalized * K;
    for (Eigen::Index c = 0; c < h; ++c) {
      const Eigen::Index i = x.held[static_cast<std::size_t>(c)];
      for (Eigen::Index d = 0; d < x.rows; ++d) {
        if (!(x.row_scale(d) > 0)) continue;
        sd.push_back(std::sqrt(std::max(divisor(i) * V(d, c), 1e-12 * x.row_scale(d))));
        miss.push_back(std::sqrt(squared(d, i)));
        fold.push_back(static_cast<std::size_t>(c));
      }
    }
  }
  if (sd.empty()) return std::nullopt;  // nothing varies in the piece: the band is the fit's alone
  std::vector<double> z(sd.size());
  for (std::size_t k = 0; k < sd.size(); ++k) z[k] = miss[k] / sd[k];
  std::vector<double> sorted = z;
  const auto at = static_cast<std::size_t>(
      std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>(std::ceil(0.95 * static_cast<double>(z.size()))) - 1));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(at), sorted.end());
  const double c = std::max(sorted[at] / kZ95, 1e-150);
  Scored scored;
  scored.per_demo.assign(static_cast<std::size_t>(h), 0.0);
  double within68 = 0, within95 = 0;
  for (std::size_t k = 0; k < sd.size(); ++k) {
    const double half = kZ95 * c * sd[k];
    scored.per_demo[fold[k]] += 2 * half + 2 / 0.05 * std::max(0.0, miss[k] - half);
    within68 += z[k] <= c ? 1 : 0;
    within95 += z[k] <= kZ95 * c ? 1 : 0;
  }
  const auto entries = static_cast<double>(sd.size());
  scored.found = BandCalibration{PieceBand{c, beta, gamma}, entries, within68 / entries, within95 / entries};
  scored.simplicity = (gamma > 0 ? 1 : 0) + (beta > 0 ? 1 : 0);
  return scored;
}
}  // namespace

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
  for (std::size_t p = 0; p < metric.pieces.size(); ++p) {
    MetricPiece& piece = metric.pieces[p];
    PieceEntries x{r, static_cast<Eigen::Index>(p), n, samples.positions.rows(), {}, {}, {}, {}};
    std::vector<std::size_t> nodes;
    for (std::size_t j = 0; j < samples.nodes; ++j)
      if (node_piece(metric, j, samples.nodes) == p) nodes.push_back(j);
    x.nodes = every_kth(nodes, BandResiduals::calibration_nodes);
    x.held = every_kth(r.held, BandResiduals::calibration_limit);
    for (Eigen::Index j : x.held) x.dist.push_back(distances_from(piece.M, queries, j));
    x.row_scale.setZero(x.rows);
    for (std::size_t j : x.nodes) x.row_scale += r.squared.middleCols(static_cast<Eigen::Index>(j) * n, n).rowwise().sum();
    if (!x.nodes.empty()) x.row_scale /= static_cast<double>(x.nodes.size() * r.held.size());
    std::vector<Scored> candidates;
    for (double gamma : band_distance_candidates)
      for (double beta : band_pooling_candidates) {
        if (beta > 0 && !(piece.alpha > 0)) break;  // every pooling is the uniform one
        if (std::optional<Scored> s = score(x, piece, gamma, beta)) candidates.push_back(std::move(*s));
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
