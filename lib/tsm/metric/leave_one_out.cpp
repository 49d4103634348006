// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/leave_one_out.hpp"

#include <algorithm>
#include <optional>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Eigenvalues>

#include "tsm/base/errors.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/metric/weights.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

namespace {
// The parts of a piece grouped by the twins of held-out i (the part's index of the
// group's first, for each part), so that weights are made once per group.
void group_by_twins(const std::vector<const LeaveOneOut::Piece*>& parts, Eigen::Index i, std::vector<std::size_t>& first) {
  first.resize(parts.size());
  const auto at = static_cast<std::size_t>(i);
  for (std::size_t b = 0; b < parts.size(); ++b) {
    first[b] = b;
    for (std::size_t a = 0; a < b; ++a)
      if (first[a] == a && parts[a]->twins[at] == parts[b]->twins[at]) {
        first[b] = a;
        break;
      }
  }
}
}  // namespace

LeaveOneOut::LeaveOneOut(const DmpSet& set, NormalizedRollouts rollouts, double duration, Form form)
    : rollouts_(std::move(rollouts)), duration_(duration), dofs_(static_cast<Eigen::Index>(set.dof_names.size())) {
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  if (n < 2) throw UsageError("leave-one-out needs at least two demonstrations");
  queries_.resize(static_cast<Eigen::Index>(set.query_names.size()), n);
  for (Eigen::Index i = 0; i < n; ++i) queries_.col(i) = set.dmps[static_cast<std::size_t>(i)].query;
  factored_ = form == Form::factor || (form == Form::automatic && n > gram_form_limit);
  centred_ = queries_.colwise() - queries_.rowwise().mean();
  // The twins, once, in fixed windows of the time axis (layout-independent; see the header).
  const std::size_t nodes = rollouts_.nodes;
  const std::size_t windows = n <= window_twin_limit ? std::min<std::size_t>(twin_windows, nodes) : 1;
  for (std::size_t k = 0; k < windows; ++k) {
    const std::size_t a = k * nodes / windows, b = (k + 1) * nodes / windows;
    if (b <= a) continue;
    Piece window = factored_ ? prepare_factor(a, b) : prepare_gram(a, b);
    std::vector<std::vector<Eigen::Index>> twins = find_twins(window);
    if (!segments_.empty() && segments_.back().twins == twins)
      segments_.back().end = b;
    else
      segments_.push_back({a, b, std::move(twins)});
  }
}

std::size_t loo_nodes(double duration) {
  return static_cast<std::size_t>(std::max(201.0, 1 + std::ceil(duration / 0.01)));
}

std::pair<std::size_t, std::size_t> LeaveOneOut::node_range(double t_begin, double t_end) const {
  const double last = static_cast<double>(rollouts_.nodes - 1);
  auto lo = static_cast<std::size_t>(std::max(0.0, std::ceil(t_begin / duration_ * last - 1e-9)));
  auto hi = static_cast<std::size_t>(std::max(0.0, std::floor(t_end / duration_ * last + 1e-9))) + 1;
  hi = std::min(hi, rollouts_.nodes);
  lo = std::min(lo, hi - 1);
  return {lo, hi};
}

namespace {
// Every k-th index, k = ceil(n / 2000): the demonstrations whose pairs give a median.
std::vector<Eigen::Index> median_subset(Eigen::Index n) {
  const Eigen::Index stride = (n + 1999) / 2000;
  std::vector<Eigen::Index> out;
  for (Eigen::Index i = 0; i < n; i += stride) out.push_back(i);
  return out;
}
}  // namespace

LeaveOneOut::Piece LeaveOneOut::prepare(double t_begin, double t_end, std::ptrdiff_t after_node) const {
  auto [lo, hi] = node_range(t_begin, t_end);
  if (after_node >= 0) lo = std::max(lo, static_cast<std::size_t>(after_node + 1));
  Piece piece = factored_ ? prepare_factor(lo, hi) : prepare_gram(lo, hi);
  // The twin segments the piece overlaps: one gives the piece its twins; several
  // split it into blocks, each with its own samples and twins.
  std::vector<const TwinSegment*> overlap;
  for (const TwinSegment& segment : segments_)
    if (segment.begin < hi && segment.end > lo) overlap.push_back(&segment);
  if (overlap.size() == 1) {
    piece.twins = overlap.front()->twins;
  } else {
    for (const TwinSegment* segment : overlap) {
      const std::size_t a = std::max(lo, segment->begin), b = std::min(hi, segment->end);
      Piece block = factored_ ? prepare_factor(a, b) : prepare_gram(a, b);
      block.twins = segment->twins;
      block.nodes = static_cast<double>(b - a);
      block.samples = block.nodes * static_cast<double>(dofs_);
      piece.blocks.push_back(std::move(block));
    }
  }
  piece.nodes = static_cast<double>(std::max<std::size_t>(hi, lo) - lo);
  piece.samples = piece.nodes * static_cast<double>(dofs_);
  if (!factored_ && piece.blocks.size() > 1) group_blocks(piece);
  return piece;
}

void LeaveOneOut::group_blocks(Piece& piece) const {
  std::vector<const Piece*> parts;
  bool direct = false;
  for (const Piece& block : piece.blocks) {
    direct = direct || block.direct.size();
    parts.push_back(&block);
  }
  const Eigen::Index n = demos();
  piece.group_first.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) group_by_twins(parts, i, piece.group_first[static_cast<std::size_t>(i)]);
  if (direct) return;  // the direct form keeps its own products
  const std::size_t limit = (std::size_t{64} << 20) / (sizeof(double) * static_cast<std::size_t>(n * n));
  std::map<std::vector<std::size_t>, int> index;
  std::vector<std::size_t> members;
  piece.group_of.assign(static_cast<std::size_t>(n), std::vector<int>(parts.size(), -1));
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::vector<std::size_t>& first = piece.group_first[static_cast<std::size_t>(i)];
    for (std::size_t b = 0; b < parts.size(); ++b) {
      if (first[b] != b) continue;
      members.clear();
      for (std::size_t c = b; c < parts.size(); ++c)
        if (first[c] == b) members.push_back(c);
      if (members.size() < 2) continue;
      auto [at, added] = index.try_emplace(members, static_cast<int>(piece.group_grams.size()));
      if (added) {
        if (piece.group_grams.size() >= limit) {
          piece.group_grams.clear();
          piece.group_of.clear();
          return;
        }
        Eigen::MatrixXd sum = parts[members[0]]->gram;
        for (std::size_t m = 1; m < members.size(); ++m) sum += parts[members[m]]->gram;
        piece.group_grams.push_back(std::move(sum));
      }
      piece.group_of[static_cast<std::size_t>(i)][b] = at->second;
    }
  }
}

LeaveOneOut::Piece LeaveOneOut::prepare_gram(std::size_t lo, std::size_t hi) const {
  const Eigen::Index n = demos();
  Piece piece;
  piece.gram = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t j = lo; j < hi; ++j) {
    const auto y = rollouts_.node_positions(j);
    piece.gram.selfadjointView<Eigen::Lower>().rankUpdate(y.transpose());
  }
  piece.gram = piece.gram.selfadjointView<Eigen::Lower>();
  const auto rows = static_cast<Eigen::Index>(std::max<std::size_t>(hi, lo) - lo) * dofs_;
  if (2 * rows < n) {
    piece.direct.resize(rows, n);
    for (std::size_t j = lo; j < hi; ++j)
      piece.direct.middleRows(static_cast<Eigen::Index>(j - lo) * dofs_, dofs_) = rollouts_.node_positions(j);
  }
  return piece;
}

LeaveOneOut::Piece LeaveOneOut::prepare_factor(std::size_t lo, std::size_t hi) const {
  const Eigen::Index n = demos();
  Piece piece;
  piece.factored = true;
  // The centred samples Yc (rows: nodes x DOFs, columns: demonstrations).
  const auto rows = static_cast<Eigen::Index>(std::max<std::size_t>(hi, lo) - lo) * dofs_;
  Eigen::MatrixXd y(rows, n);
  for (std::size_t j = lo; j < hi; ++j)
    y.middleRows(static_cast<Eigen::Index>(j - lo) * dofs_, dofs_) = rollouts_.node_positions(j);
  if (rows > 0) y.colwise() -= y.rowwise().mean();
  // The factor by pivoted Cholesky of the Gram matrix G = Yc^T Yc, one column of G
  // (Yc^T y_p) at a time and never the whole: it stops when no residual diagonal
  // entry exceeds 1e-13 of the largest diagonal entry, at the numerical rank r, after
  // O(r n (samples + r)) work. The rows are then turned to G's principal axes
  // (F <- V^T F with F F^T = V diag(lambda) V^T, r x r), largest first, so that row k's
  // squared norm is the k-th eigenvalue of G and the embedding of multidimensional
  // scaling is F^T / sqrt(nodes).
  Eigen::VectorXd residual = rows > 0 ? Eigen::VectorXd(y.colwise().squaredNorm().transpose()) : Eigen::VectorXd::Zero(n);
  const double largest = residual.size() ? residual.maxCoeff() : 0.0;
  Eigen::MatrixXd lower(std::min(n, rows), n);
  Eigen::Index r = 0;
  Eigen::VectorXd column(n);
  while (r < lower.rows()) {
    Eigen::Index p = 0;
    const double pivot = residual.maxCoeff(&p);
    if (!(pivot > 1e-13 * largest) || !(largest > 0)) break;
    column.noalias() = y.transpose() * y.col(p);
    if (r > 0) column.noalias() -= lower.topRows(r).transpose() * lower.topRows(r).col(p);
    lower.row(r) = column.transpose() / std::sqrt(pivot);
    residual -= lower.row(r).transpose().cwiseAbs2();
    residual(p) = 0;
    ++r;
  }
  y.resize(0, 0);
  if (r == 0) {
    piece.factor = Eigen::MatrixXd::Zero(0, n);
  } else {
    const Eigen::MatrixXd inner = lower.topRows(r) * lower.topRows(r).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(inner);
    piece.factor.noalias() = eig.eigenvectors().rowwise().reverse().transpose() * lower.topRows(r);
  }
  return piece;
}

// Twins: mean squared trajectory distance over the whole time axis below 1e-4 of the
// median pairwise one (the median over the pairs of median_subset), from the Gram
// matrix or the factor's columns, one column of cross products at a time.
std::vector<std::vector<Eigen::Index>> LeaveOneOut::find_twins(const Piece& piece) const {
  const Eigen::Index n = demos();
  const Eigen::VectorXd norms = piece.factored ? Eigen::VectorXd(piece.factor.colwise().squaredNorm().transpose())
                                               : Eigen::VectorXd(piece.gram.diagonal());
  Eigen::VectorXd cross(n);
  auto cross_with = [&](Eigen::Index i) {
    if (piece.factored)
      cross.noalias() = piece.factor.transpose() * piece.factor.col(i);
    else
      cross = piece.gram.col(i);
  };
  const std::vector<Eigen::Index> subset = median_subset(n);
  std::vector<double> distances;
  distances.reserve(subset.size() * (subset.size() - 1) / 2);
  for (std::size_t a = 0; a < subset.size(); ++a) {
    cross_with(subset[a]);
    for (std::size_t b = a + 1; b < subset.size(); ++b)
      distances.push_back(std::max(0.0, norms(subset[a]) + norms(subset[b]) - 2 * cross(subset[b])));
  }
  const double twin = distances.empty() ? 0.0 : 1e-4 * median(std::move(distances));
  std::vector<std::vector<Eigen::Index>> twins(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    cross_with(i);
    auto& mine = twins[static_cast<std::size_t>(i)];
    for (Eigen::Index j = 0; j < n; ++j)
      if (j != i && !(std::max(0.0, norms(i) + norms(j) - 2 * cross(j)) > twin)) mine.push_back(j);
    if (static_cast<Eigen::Index>(mine.size()) == n - 1) mine.clear();  // all twins: keep them all
  }
  return twins;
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

namespace {
// The parts a piece is scored as: its twin blocks, or the piece itself.
std::vector<const LeaveOneOut::Piece*> scored_parts(const LeaveOneOut::Piece& piece) {
  std::vector<const LeaveOneOut::Piece*> parts;
  if (piece.blocks.empty())
    parts.push_back(&piece);
  else
    for (const LeaveOneOut::Piece& block : piece.blocks) parts.push_back(&block);
  return parts;
}
}  // namespace

double LeaveOneOut::squared_error(const Piece& piece, const Eigen::MatrixXd& A, Eigen::MatrixXd* gradient,
                                  std::vector<double>* per_demo, bool nearest_only,
                                  const LooWeighting& weighting) const {
  const Eigen::Index n = demos(), q = queries_.rows();
  if (gradient) gradient->setZero(q, q);
  if (per_demo) per_demo->assign(static_cast<std::size_t>(n), 0.0);
  if (piece.samples <= 0) return 0;
  if (gradient && !nearest_only && !kernel_type(weighting.kernel).analytic_gradient) {
    // Central differences over A's independent entries, each a symmetric step of
    // 1e-4 of A's largest entry (at least 1e-12; a regression's eigen-solves make the
    // cost's rounding noise larger than a Gaussian's, and 1e-6 let it show at 1e-3 of
    // the gradient): dC/dA_ab for a < b is half the derivative along the step of both
    // (a, b) and (b, a).
    const double value = squared_error(piece, A, nullptr, per_demo, nearest_only, weighting);
    const double h = std::max(1e-12, 1e-4 * A.cwiseAbs().maxCoeff());
    Eigen::MatrixXd step = A;
    for (Eigen::Index a = 0; a < q; ++a)
      for (Eigen::Index b = a; b < q; ++b) {
        step(a, b) += h;
        if (b != a) step(b, a) += h;
        const double up = squared_error(piece, step, nullptr, nullptr, nearest_only, weighting);
        step(a, b) -= 2 * h;
        if (b != a) step(b, a) -= 2 * h;
        const double down = squared_error(piece, step, nullptr, nullptr, nearest_only, weighting);
        step(a, b) = A(a, b);
        step(b, a) = A(b, a);
        const double d = (up - down) / (2 * h);
        (*gradient)(a, b) = b == a ? d : d / 2;
        (*gradient)(b, a) = (*gradient)(a, b);
      }
    return value;
  }
  // A piece over several twin segments is scored as its blocks, each held-out
  // demonstration's weights made once per distinct set of its twins.
  const std::vector<const Piece*> parts = scored_parts(piece);
  if (piece.factored) return factor_error(parts, A, gradient, per_demo, nearest_only, weighting);
  double total = 0;
  gram_error(piece, parts, A, gradient, per_demo, nearest_only, &weighting, 1, &total);
  return total;
}

void LeaveOneOut::squared_errors(const Piece& piece, const Eigen::MatrixXd& A,
                                 const std::vector<LooWeighting>& weightings, std::vector<double>& out) const {
  out.assign(weightings.size(), 0.0);
  if (piece.samples <= 0 || weightings.empty()) return;
  for (const LooWeighting& w : weightings)
    if (w.rho != weightings.front().rho) throw RunError("squared_errors: weightings with different cutoffs");
  if (piece.factored) {
    for (std::size_t c = 0; c < weightings.size(); ++c)
      out[c] = squared_error(piece, A, nullptr, nullptr, false, weightings[c]);
    return;
  }
  const std::vector<const Piece*> parts = scored_parts(piece);
  gram_error(piece, parts, A, nullptr, nullptr, false, weightings.data(), weightings.size(), out.data());
}

namespace {
// The Gaussian weights' gradient, dC/dA = sum_i sum_k c_ik (q_i - q_k)(q_i - q_k)^T
// (the header's formula, c_ik = w_ik (gbar_i - g_ik)), summed as
// C diag(s + c) C^T - C U^T - U C^T with C the centred queries, s_i = sum_k c_ik,
// c_k = sum_i c_ik and u_i = sum_k c_ik q_k: one q x n x q product at the end instead
// of an outer product per pair (a quarter of the Gram form's time at 15
// demonstrations). Both forms use it.
struct PairSums {
  Eigen::VectorXd s, columns;
  Eigen::MatrixXd u;
  PairSums(Eigen::Index q, Eigen::Index n) : s(Eigen::VectorXd::Zero(n)), columns(Eigen::VectorXd::Zero(n)), u(Eigen::MatrixXd::Zero(q, n)) {}
  void add(Eigen::Index i, const Eigen::VectorXd& c, const Eigen::MatrixXd& centred) {
    s(i) += c.sum();
    columns += c;
    u.col(i).noalias() += centred * c;
  }
  // Every pair at once: column i of `pairs` holds c_ik over k (the Gram form sums
  // them there, one vector operation per group, and makes U in one product).
  void add_all(const Eigen::MatrixXd& pairs, const Eigen::MatrixXd& centred) {
    s += pairs.colwise().sum().transpose();
    columns += pairs.rowwise().sum();
    u.noalias() += centred.lazyProduct(pairs);  // q x n x n: small, no packing
  }
  void add(Eigen::Index i, Eigen::Index k, double c, const Eigen::MatrixXd& centred) {
    s(i) += c;
    columns(k) += c;
    u.col(i).noalias() += c * centred.col(k);
  }
  Eigen::MatrixXd gradient(const Eigen::MatrixXd& centred) const {
    // q x n x q products: coefficient by coefficient (no packing for a few rows).
    const Eigen::MatrixXd cu = centred.lazyProduct(u.transpose());  // sum_i q_i u_i^T
    const Eigen::MatrixXd scaled = centred * (s + columns).asDiagonal();
    Eigen::MatrixXd out = scaled.lazyProduct(centred.transpose());
    out -= cu + cu.transpose();
    return out;
  }
};

// g += G w, four columns at a time up to 32 demonstrations (Eigen's general product
// costs more than the work there; four columns per pass over g halve the loads and
// stores of g against two).
void add_product(const Eigen::MatrixXd& G, const Eigen::VectorXd& w, Eigen::VectorXd& g) {
  const Eigen::Index rows = G.rows(), cols = G.cols();
  if (rows > 32) {  // Eigen's blocked product wins from a few dozen on (BM_LooGradientScale/100: 0.61 against 0.76 ms)
    g.noalias() += G * w;
    return;
  }
  double* out = g.data();
  Eigen::Index j = 0;
  for (; j + 4 <= cols; j += 4) {
    const double w0 = w(j), w1 = w(j + 1), w2 = w(j + 2), w3 = w(j + 3);
    const double* a = G.col(j).data();
    const double* b = G.col(j + 1).data();
    const double* c = G.col(j + 2).data();
    const double* e = G.col(j + 3).data();
    for (Eigen::Index k = 0; k < rows; ++k) out[k] += (a[k] * w0 + b[k] * w1) + (c[k] * w2 + e[k] * w3);
  }
  for (; j < cols; ++j) {
    const double w0 = w(j);
    const double* a = G.col(j).data();
    for (Eigen::Index k = 0; k < rows; ++k) out[k] += a[k] * w0;
  }
}

}  // namespace

// Long by design: the leave-one-out's hot path (BM_LooCostEvaluation, BM_LooGradient)
// makes each held-out demonstration's distances, kernel values, weights, error and
// gradient terms in one pass over preallocated buffers; split into functions, the
// buffers and the twin groups would have to be handed around or made again per call.
void LeaveOneOut::gram_error(const Piece& whole, const std::vector<const Piece*>& parts, const Eigen::MatrixXd& A,
                             Eigen::MatrixXd* gradient, std::vector<double>* per_demo, bool nearest_only,
                             const LooWeighting* weightings, std::size_t count, double* totals) const {
  const Eigen::Index n = demos(), q = queries_.rows();
  const LooWeighting& weighting = weightings[0];  // its rho is every weighting's
  // Each kernel that reweights (kernels.hpp): its workspace, and its gradient through
  // the fit (squared_error takes central differences instead for a kernel without one).
  // Candidates of one kernel share its workspace: the first makes the fit's sums, the
  // others solve them again with their own ridges (weights_with_ridge).
  std::vector<std::unique_ptr<KernelWeighting>> fits(count);
  std::vector<std::size_t> fit_of(count);  // the candidate whose workspace serves c
  bool any_local = false;
  for (std::size_t c = 0; c < count; ++c) {
    const KernelType& type = kernel_type(weightings[c].kernel);
    fit_of[c] = c;
    for (std::size_t b = 0; b < c; ++b)
      if (weightings[b].kernel == weightings[c].kernel) {
        fit_of[c] = b;
        break;
      }
    if (!nearest_only && type.make && fit_of[c] == c) fits[c] = type.make(q, n);
    any_local = any_local || fits[fit_of[c]] != nullptr;
  }
  const bool local = fits[0] != nullptr;  // the one weighting's, where gradients are asked for
  // The Gaussian weights are kept apart when a fit or another candidate needs them.
  const bool keep = any_local || count > 1;
  Eigen::MatrixXd e;
  Eigen::VectorXd kernel;
  if (keep) {
    e.resize(q, n);
    kernel.resize(n);
  }
  for (std::size_t c = 0; c < count; ++c) totals[c] = 0;
  Eigen::VectorXd w(n), g(n), d(n), yw;
  const bool pair_gradient = gradient && !local && !nearest_only;
  PairSums pairs(pair_gradient ? q : 0, pair_gradient ? n : 0);
  Eigen::MatrixXd pair_weights = Eigen::MatrixXd::Zero(pair_gradient ? n : 0, pair_gradient ? n : 0);
  Eigen::Index direct_rows = 0;
  for (const Piece* part : parts) direct_rows = std::max(direct_rows, part->direct.rows());
  yw.resize(direct_rows);
  std::vector<char> out(static_cast<std::size_t>(n), 0);  // left out with the held-out one
  std::vector<std::size_t> first;
  // (q_i - q_k)^T A (q_i - q_k) as (q_i - q_k) . (A q_i - A q_k): A Q once, no
  // matrix-vector product (and no temporary) per pair.
  const Eigen::MatrixXd aq = A * queries_;
  Eigen::VectorXd spread(n);  // exp(-(d_k - d_nearest)) over all k != i
  for (Eigen::Index i = 0; i < n; ++i) {
   // The grouping prepare() kept for a piece with blocks, else made here.
   if (whole.group_first.empty()) group_by_twins(parts, i, first);
   const std::vector<std::size_t>& firsts = whole.group_first.empty() ? first : whole.group_first[static_cast<std::size_t>(i)];
   if (per_demo) (*per_demo)[static_cast<std::size_t>(i)] = 0;
   // The distances and their exponentials once per held-out demonstration, whatever
   // its groups of twins: a group's weights are these over its kept ones, rescaled.
   double d_all = 1e300;
   {
     const Eigen::Index rows = queries_.rows();
     const double* qi = queries_.col(i).data();
     const double* ai = aq.col(i).data();
     for (Eigen::Index k = 0; k < n; ++k) {
       if (k == i) continue;
       const double* qk = queries_.col(k).data();
       const double* ak = aq.col(k).data();
       double dk = 0;
       for (Eigen::Index r = 0; r < rows; ++r) dk += (qi[r] - qk[r]) * (ai[r] - ak[r]);
       d(k) = dk = dk > 0 ? dk : 0.0;
       if (dk < d_all) d_all = dk;
     }
   }
   if (!nearest_only)
     for (Eigen::Index k = 0; k < n; ++k) spread(k) = k == i ? 0.0 : std::exp(-(d(k) - d_all));
   for (std::size_t group = 0; group < parts.size(); ++group) {
    if (firsts[group] != group) continue;
    const auto& twins = parts[group]->twins[static_cast<std::size_t>(i)];
    out[static_cast<std::size_t>(i)] = 1;
    for (Eigen::Index k : twins) out[static_cast<std::size_t>(k)] = 1;
    auto kept = [&](Eigen::Index k) { return !out[static_cast<std::size_t>(k)]; };
    double d_min = 1e300;
    Eigen::Index nearest = -1;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (!kept(k)) continue;
      if (nearest < 0) nearest = k;
      if (d(k) < d_min) {
        d_min = d(k);
        nearest = k;
      }
    }
    double limit = 1e300;
    if (weighting.rho && !nearest_only) {
      double mean = 0;
      int count = 0;
      for (Eigen::Index k = 0; k < n; ++k)
        if (kept(k)) mean += d(k), ++count;
      limit = *weighting.rho * mean / std::max(1, count);
    }
    // With the group's nearest within e^-300 of the overall nearest, the shared
    // exponentials keep every weight that matters (only one below e^-408 of the
    // group's nearest can fall into the subnormal range or underflow); farther, they
    // are taken again from the group's nearest.
    // (Plain loops here and below: at a few dozen demonstrations the fixed cost of
    // each small Eigen operation outweighs its work.)
    const bool shared = d_min - d_all <= 300;
    double* wp = w.data();
    double sum = 0;
    for (Eigen::Index k = 0; k < n; ++k) {
      double v = 0;
      if (kept(k) && (k == nearest || !(d(k) > limit)))
        v = nearest_only ? (k == nearest ? 1.0 : 0.0) : (shared ? spread(k) : std::exp(-(d(k) - d_min)));
      wp[k] = v;
      sum += v;
    }
    const double inverse = 1.0 / sum;
    for (Eigen::Index k = 0; k < n; ++k) wp[k] *= inverse;
    if (keep) {
      kernel = w;
      if (any_local) e = queries_.colwise() - queries_.col(i);  // e_k = q_k - q_i
    }
    for (std::size_t cand = 0; cand < count; ++cand) {
      KernelWeighting* fit = fits[fit_of[cand]].get();
      if (fit && fit_of[cand] == cand)
        fit->weights(kernel, e, A, weightings[cand].ridge, w);
      else if (fit)
        fit->weights_with_ridge(kernel, weightings[cand].ridge, w);
      else if (cand > 0)
        w = kernel;
      w(i) -= 1;  // w - e_i
      double* gp = g.data();
      for (Eigen::Index k = 0; k < n; ++k) gp[k] = 0;
      const int summed = whole.group_of.empty() ? -1 : whole.group_of[static_cast<std::size_t>(i)][group];
      if (summed >= 0) add_product(whole.group_grams[static_cast<std::size_t>(summed)], w, g);
      for (std::size_t b = group; summed < 0 && b < parts.size(); ++b) {
        if (firsts[b] != group) continue;
        if (parts[b]->direct.size()) {
          auto y = yw.head(parts[b]->direct.rows());
          y.noalias() = parts[b]->direct * w;
          g.noalias() += parts[b]->direct.transpose() * y;
        } else {
          add_product(parts[b]->gram, w, g);
        }
      }
      if (rollouts_.error_weights.size()) g *= rollouts_.error_weights(i);  // the similarity transport's |u_i|^2
      // A quadratic form of a PSD matrix: below 0 only by rounding (a demonstration
      // its neighbours reproduce exactly), which a square root downstream must not see.
      double form0 = 0, form1 = 0;
      Eigen::Index k2 = 0;
      for (; k2 + 2 <= n; k2 += 2) {
        form0 += wp[k2] * gp[k2];
        form1 += wp[k2 + 1] * gp[k2 + 1];
      }
      if (k2 < n) form0 += wp[k2] * gp[k2];
      const double form = form0 + form1;
      const double error = std::max(0.0, form);
      totals[cand] += error;
      if (per_demo) (*per_demo)[static_cast<std::size_t>(i)] += error;
      if (gradient && local) {
        g *= 2;
        fits[0]->add_gradient(kernel, e, g, weighting.ridge, *gradient);
      } else if (pair_gradient) {
        // gbar = 2 w^T g over the weights without the -1 at i; c_ik = w_k (gbar - 2 g_k).
        wp[i] = 0;
        const double gbar = 2 * (form + gp[i]);
        double* cp = pair_weights.col(i).data();
        for (Eigen::Index k = 0; k < n; ++k) cp[k] += wp[k] * (gbar - 2 * gp[k]);
      }
    }
    out[static_cast<std::size_t>(i)] = 0;
    for (Eigen::Index k : twins) out[static_cast<std::size_t>(k)] = 0;
   }
  }
  if (pair_gradient) {
    pairs.add_all(pair_weights, centred_);
    *gradient += pairs.gradient(centred_);
  }
}

// Long by design, as gram_error: one pass per held-out demonstration over the kept
// weights (sparse above e^-50 of the nearest), the error in the factor's rows and the
// gradient terms together.
double LeaveOneOut::factor_error(const std::vector<const Piece*>& parts, const Eigen::MatrixXd& A, Eigen::MatrixXd* gradient,
                                 std::vector<double>* per_demo, bool nearest_only,
                                 const LooWeighting& weighting) const {
  const KernelType& type = kernel_type(weighting.kernel);
  const std::unique_ptr<KernelWeighting> fit = !nearest_only && type.make ? type.make(queries_.rows(), demos()) : nullptr;
  const bool local = fit != nullptr;  // a kernel that reweights (kernels.hpp)
  const Eigen::Index n = demos(), q = queries_.rows();
  Eigen::Index r = 0;
  for (const Piece* part : parts) r = std::max(r, part->factor.rows());
  constexpr double cutoff = 50;  // weights below e^-50 of the nearest are dropped
  // d_k = ||z_k - z_i||^2 with z = L^T q, A = L L^T (from the symmetric part of A,
  // negative rounding eigenvalues clipped): differences, so no cancellation.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> split(0.5 * (A + A.transpose()));
  const Eigen::MatrixXd z =
      (split.eigenvectors() * split.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal()).transpose() * centred_;
  constexpr double inf = std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd aq = nearest_only ? Eigen::MatrixXd(A * queries_) : Eigen::MatrixXd();
  Eigen::VectorXd d(n), fv(r), g(n), w(n), c(n), kbuf(n);
  Eigen::MatrixXd ubuf(queries_.rows(), n);
  Eigen::MatrixXd fit_gradient = Eigen::MatrixXd::Zero(q, q);  // the part through a reweighting fit
  PairSums pairs(gradient ? q : 0, gradient ? n : 0);
  std::vector<Eigen::Index> index;
  std::vector<double> weight;
  index.reserve(static_cast<std::size_t>(n));
  weight.reserve(static_cast<std::size_t>(n));
  double total = 0;
  // Above 1,000 demonstrations, without per-demonstration errors, every k-th one is
  // held out (k = ceil(n / 1000)) and the sum scaled by n / held: an estimate
  // of the full sum on a systematic sample, k times cheaper.
  const Eigen::Index stride = per_demo ? 1 : (n + 999) / 1000;
  Eigen::Index held = 0;
  {
    std::vector<std::size_t> first;
    for (Eigen::Index i = 0; i < n; i += stride) {
      ++held;
      group_by_twins(parts, i, first);
      if (per_demo) (*per_demo)[static_cast<std::size_t>(i)] = 0;
      for (std::size_t group = 0; group < parts.size(); ++group) {
      if (first[group] != group) continue;
      // The group's parts: the factor blocks whose errors these weights make.
      auto each_part = [&](auto&& visit) {
        for (std::size_t b = group; b < parts.size(); ++b)
          if (first[b] == group) visit(parts[b]->factor);
      };
      const auto& twins = parts[group]->twins[static_cast<std::size_t>(i)];
      if (nearest_only) {
        // The Gram form's arithmetic, so that ties between equidistant demonstrations
        // fall the same way (a report, not the search's hot path).
        Eigen::VectorXd diff(q);
        for (Eigen::Index k = 0; k < n; ++k) {
          diff = queries_.col(i) - queries_.col(k);
          d(k) = std::max(0.0, diff.dot(aq.col(i) - aq.col(k)));
        }
      } else {
        d = (z.colwise() - z.col(i)).colwise().squaredNorm().transpose();
      }
      d(i) = inf;
      for (Eigen::Index k : twins) d(k) = inf;
      // Vectorized passes: the nearest distance, then the count of weights kept.
      const double d_min = d.minCoeff();
      if (weighting.rho && !nearest_only) {
        // The cutoff, as blend applies it: the nearest always stays.
        const auto finite = (d.array() < inf);
        const double mean = finite.select(d.array(), 0.0).sum() / std::max<Eigen::Index>(1, finite.count());
        const double rho_limit = std::max(d_min, *weighting.rho * mean);
        d = (d.array() > rho_limit).select(inf, d.array()).matrix();
      }
      const double limit = d_min + cutoff;
      const Eigen::Index kept = nearest_only ? 1 : (d.array() <= limit).count();
      double error = 0;
      if (kept * 4 > n) {
        // Most weights count: dense and vectorized. Eigen's vectorized exp(-inf) is
        // about 5.6e-309, not 0, so the left-out ones are zeroed after it.
        w = (d_min - d.array()).exp().matrix();
        for (Eigen::Index k = 0; k < n; ++k)
          if (d(k) == inf) w(k) = 0;
        w /= w.sum();
        if (local) {
          ubuf = queries_.colwise() - queries_.col(i);
          kbuf = w;
          fit->weights(kbuf, ubuf, A, weighting.ridge, w);
        }
        if (gradient) g.setZero();
        each_part([&](const Eigen::MatrixXd& f) {
          auto v = fv.head(f.rows());
          v.noalias() = f * w;
          v -= f.col(i);
          error += v.squaredNorm();
          if (gradient) g.noalias() += f.transpose() * v;
        });
        if (rollouts_.error_weights.size()) {  // the similarity transport's |u_i|^2
          error *= rollouts_.error_weights(i);
          if (gradient) g *= rollouts_.error_weights(i);
        }
        if (gradient && local) {
          g *= 2;
          fit->add_gradient(kbuf, ubuf, g, weighting.ridge, fit_gradient);
        } else if (gradient) {
          g *= 2;
          const double gbar = w.dot(g);
          c = w.cwiseProduct(Eigen::VectorXd::Constant(n, gbar) - g);
          pairs.add(i, c, centred_);
        }
      } else {
        index.clear();
        weight.clear();
        double sum = 0;
        if (nearest_only) {
          Eigen::Index nearest = 0;
          while (!(d(nearest) <= d_min)) ++nearest;  // the first at the smallest distance
          index.push_back(nearest);
          weight.push_back(1.0);
          sum = 1;
        } else {
          for (Eigen::Index k = 0; k < n; ++k) {
            if (!(d(k) <= limit)) continue;
            index.push_back(k);
            weight.push_back(std::exp(d_min - d(k)));
            sum += weight.back();
          }
        }
        for (double& wm : weight) wm /= sum;
        if (local) {
          const auto m = static_cast<Eigen::Index>(index.size());
          for (Eigen::Index j = 0; j < m; ++j) {
            kbuf(j) = weight[static_cast<std::size_t>(j)];
            ubuf.col(j) = queries_.col(index[static_cast<std::size_t>(j)]) - queries_.col(i);
          }
          fit->weights(kbuf.head(m), ubuf.leftCols(m), A, weighting.ridge, w.head(m));
          for (Eigen::Index j = 0; j < m; ++j) weight[static_cast<std::size_t>(j)] = w(j);
        }
        const bool differentiate = gradient && !nearest_only;
        if (differentiate) g.head(static_cast<Eigen::Index>(index.size())).setZero();
        each_part([&](const Eigen::MatrixXd& f) {
          auto v = fv.head(f.rows());
          v = -f.col(i);
          for (std::size_t m = 0; m < index.size(); ++m) v.noalias() += weight[m] * f.col(index[m]);
          error += v.squaredNorm();
          if (differentiate)
            for (std::size_t m = 0; m < index.size(); ++m) g(static_cast<Eigen::Index>(m)) += 2 * f.col(index[m]).dot(v);
        });
        if (rollouts_.error_weights.size()) {
          error *= rollouts_.error_weights(i);
          if (differentiate) g.head(static_cast<Eigen::Index>(index.size())) *= rollouts_.error_weights(i);
        }
        if (differentiate && local) {
          const auto m = static_cast<Eigen::Index>(index.size());
          fit->add_gradient(kbuf.head(m), ubuf.leftCols(m), g.head(m), weighting.ridge, fit_gradient);
        } else if (differentiate) {
          // g_k = 2 f_k . fv for the kept k (summed over the group's parts); c_k = w_k (gbar - g_k).
          double gbar = 0;
          for (std::size_t m = 0; m < index.size(); ++m) gbar += weight[m] * g(static_cast<Eigen::Index>(m));
          for (std::size_t m = 0; m < index.size(); ++m) {
            const double cm = weight[m] * (gbar - g(static_cast<Eigen::Index>(m)));
            pairs.add(i, index[m], cm, centred_);
          }
        }
      }
      total += error;
      if (per_demo) (*per_demo)[static_cast<std::size_t>(i)] += error;
      }
    }
  }
  const double scale = static_cast<double>(n) / static_cast<double>(held);
  if (gradient && !nearest_only) {
    *gradient = pairs.gradient(centred_);
    if (local) *gradient += fit_gradient;
    *gradient *= scale;
  }
  return total * scale;
}

double LeaveOneOut::piece_cost(const MetricPiece& piece) const {
  const Piece data = prepare(piece.t_begin, piece.t_end);
  return squared_error(data, piece.alpha * piece.M, nullptr, nullptr, false, LooWeighting::of(piece)) /
         (static_cast<double>(demos()) * data.samples);
}

std::vector<std::pair<double, double>> LeaveOneOut::node_errors(const MetricPiece& piece, double t_begin,
                                                                double t_end) const {
  const auto [lo, hi] = node_range(t_begin, t_end);
  const Eigen::MatrixXd A = piece.alpha * piece.M;
  const double last = static_cast<double>(rollouts_.nodes - 1);
  std::vector<std::pair<double, double>> out;
  for (std::size_t j = lo; j < hi; ++j) {
    Piece node = factored_ ? prepare_factor(j, j + 1) : prepare_gram(j, j + 1);
    for (const TwinSegment& segment : segments_)
      if (segment.begin <= j && j < segment.end) node.twins = segment.twins;
    node.nodes = 1;
    node.samples = static_cast<double>(dofs_);
    out.emplace_back(static_cast<double>(j) * duration_ / last,
                     squared_error(node, A, nullptr, nullptr, false, LooWeighting::of(piece)));
  }
  return out;
}

double LeaveOneOut::cost(const Metric& metric) const {
  const std::vector<Piece> pieces = prepare(metric);
  double sum = 0, samples = 0;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    sum += squared_error(pieces[p], metric.pieces[p].alpha * metric.pieces[p].M, nullptr, nullptr, false,
                         LooWeighting::of(metric.pieces[p]));
    samples += pieces[p].samples;
  }
  return sum / (static_cast<double>(demos()) * samples);
}

std::vector<double> LeaveOneOut::demo_rmse(const Metric& metric) const {
  const std::vector<Piece> pieces = prepare(metric);
  std::vector<double> total(static_cast<std::size_t>(demos()), 0.0), part;
  double samples = 0;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    squared_error(pieces[p], metric.pieces[p].alpha * metric.pieces[p].M, nullptr, &part, false,
                  LooWeighting::of(metric.pieces[p]));
    for (std::size_t i = 0; i < total.size(); ++i) total[i] += part[i];
    samples += pieces[p].samples;
  }
  for (double& t : total) t = std::sqrt(std::max(0.0, t) / samples);
  return total;
}

std::vector<double> LeaveOneOut::nearest_neighbour_rmse(const MetricPiece& piece) const {
  const Piece data = prepare(0, duration_);
  std::vector<double> out;
  squared_error(data, piece.alpha * piece.M, nullptr, &out, true);
  for (double& e : out) e = std::sqrt(e / data.samples);
  return out;
}

double median_squared_distance(const Eigen::MatrixXd& queries, const Eigen::MatrixXd& M) {
  std::vector<double> d2;
  const std::vector<Eigen::Index> subset = median_subset(queries.cols());
  for (std::size_t a = 0; a < subset.size(); ++a)
    for (std::size_t b = a + 1; b < subset.size(); ++b) {
      const Eigen::VectorXd diff = queries.col(subset[a]) - queries.col(subset[b]);
      const double d = diff.dot(M * diff);
      if (d > 0) d2.push_back(d);
    }
  return d2.empty() ? 1.0 : median(d2);
}

double LeaveOneOut::median_squared_distance(const Eigen::MatrixXd& M) const {
  return tsm::median_squared_distance(queries_, M);
}

namespace {
// The bandwidth search's evaluations (leave_one_out.hpp).
constexpr int bandwidth_scan_fine = 57, bandwidth_refine_fine = 20;
constexpr int bandwidth_scan_coarse = 15, bandwidth_refine_coarse = 13;

// The scan's range and counts for a piece prepared as `data` under matrix M.
struct BandwidthPlan {
  int scan, refine;
  double tolerance, lo, hi;
  BandwidthPlan(const LeaveOneOut& loo, const LeaveOneOut::Piece& data, const Eigen::MatrixXd& M, bool coarse) {
    const bool few = data.factored || coarse;
    scan = few ? bandwidth_scan_coarse : bandwidth_scan_fine;
    refine = few ? bandwidth_refine_coarse : bandwidth_refine_fine;
    tolerance = few ? 0.01 : 1e-5;
    const double centre = -std::log(loo.median_squared_distance(M));
    lo = centre + std::log(1e-6);
    hi = centre + std::log(1e8);
  }
  double point(int k) const { return lo + (hi - lo) * k / (scan - 1); }
  double step() const { return (hi - lo) / (scan - 1); }
  // Brent's method on the best scanned point's bracket; the alpha kept and its cost.
  template <class Cost>
  std::pair<double, double> refined(Cost&& cost_at, double best_x, double best) const {
    const auto [x, fx] = brent_minimize(cost_at, best_x - step(), best_x + step(), best_x, best, tolerance, refine);
    return {std::exp(fx <= best ? x : best_x), std::min(fx, best)};
  }
};
}  // namespace

double tune_bandwidth(const LeaveOneOut& loo, MetricPiece& piece, const BandwidthProgress& evaluated) {
  return tune_bandwidth(loo, loo.prepare(piece.t_begin, piece.t_end), piece, evaluated);
}

double tune_bandwidth(const LeaveOneOut& loo, const LeaveOneOut::Piece& data, MetricPiece& piece,
                      const BandwidthProgress& evaluated, bool coarse) {
  const double norm = static_cast<double>(loo.demos()) * data.samples;
  // Scan 14 decades of alpha around 1 / (median squared distance), then refine the
  // best bracket by Brent's method from the best scanned point.
  const BandwidthPlan plan(loo, data, piece.M, coarse);
  int evaluations = 0;
  auto cost_at = [&](double log_alpha) {
    const double c =
        loo.squared_error(data, std::exp(log_alpha) * piece.M, nullptr, nullptr, false, LooWeighting::of(piece)) / norm;
    ++evaluations;
    if (evaluated) evaluated({evaluations, plan.scan + plan.refine, std::exp(log_alpha), c});
    return c;
  };
  double best_x = plan.lo, best = cost_at(plan.lo);
  for (int k = 1; k < plan.scan; ++k) {
    const double x = plan.point(k);
    const double c = cost_at(x);
    if (c < best) {
      best = c;
      best_x = x;
    }
  }
  const auto [alpha, cost] = plan.refined(cost_at, best_x, best);
  piece.alpha = alpha;
  return cost;
}

std::vector<double> tune_bandwidths(const LeaveOneOut& loo, const LeaveOneOut::Piece& data,
                                    std::vector<MetricPiece>& pieces, bool coarse) {
  const std::size_t count = pieces.size();
  std::vector<double> out(count);
  if (count == 0) return out;
  for (const MetricPiece& p : pieces)
    if (p.M != pieces.front().M) throw RunError("tune_bandwidths: candidates with different matrices");
  const double norm = static_cast<double>(loo.demos()) * data.samples;
  const Eigen::MatrixXd& M = pieces.front().M;
  const BandwidthPlan plan(loo, data, M, coarse);
  std::vector<LooWeighting> weightings;
  for (const MetricPiece& p : pieces) weightings.push_back(LooWeighting::of(p));
  std::vector<double> best(count), best_x(count, plan.lo), costs;
  for (int k = 0; k < plan.scan; ++k) {
    const double x = k == 0 ? plan.lo : plan.point(k);
    loo.squared_errors(data, std::exp(x) * M, weightings, costs);
    for (std::size_t c = 0; c < count; ++c) {
      const double v = costs[c] / norm;
      if (k == 0 || v < best[c]) {
        best[c] = v;
        best_x[c] = x;
      }
    }
  }
  for (std::size_t c = 0; c < count; ++c) {
    auto cost_at = [&](double log_alpha) {
      return loo.squared_error(data, std::exp(log_alpha) * M, nullptr, nullptr, false, weightings[c]) / norm;
    };
    const auto [alpha, cost] = plan.refined(cost_at, best_x[c], best[c]);
    pieces[c].alpha = alpha;
    out[c] = cost;
  }
  return out;
}

}  // namespace tsm
