// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/metric_init.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/parallel.hpp"
#include "tsm/base/model_selector.hpp"
#include "tsm/base/text.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

std::vector<double> piece_boundaries(double duration, const MetricInitOptions& options) {
  std::vector<double> b{0.0};
  if (!options.times.empty()) {
    if (options.pieces) throw UsageError("give a number of pieces or their centre times, not both");
    for (std::size_t k = 0; k < options.times.size(); ++k) {
      const double t = options.times[k];
      if (!(t > 0 && t < duration))
        throw UsageError("a piece centre time " + format_number(t) + " is outside (0, " + format_number(duration) +
                         "), the demonstrations' mean duration");
      if (k > 0 && !(t > options.times[k - 1])) throw UsageError("the piece centre times must be strictly increasing");
      if (k > 0) b.push_back(0.5 * (options.times[k - 1] + t));
    }
  } else {
    const int n = options.pieces.value_or(1);
    if (n < 1 || n > 10000) throw UsageError("the number of pieces must be from 1 to 10000");
    for (int k = 1; k < n; ++k) b.push_back(duration * k / n);
  }
  b.push_back(duration);
  return b;
}

namespace {
// Classical MDS (Gram form) of the mean squared trajectory distances over the nodes
// whose time lies in [a, b] (at least one: the node nearest the piece's centre): the
// embedding x (n x k), one column per positive eigenvalue of the double-centred matrix.
Eigen::MatrixXd gram_embedding(const NormalizedRollouts& rollouts, double duration, double a, double b) {
  const Eigen::Index n = rollouts.demos;
  const std::size_t nodes = rollouts.nodes;
  Eigen::MatrixXd d2 = Eigen::MatrixXd::Zero(n, n);
  int count = 0;
  std::size_t closest = 0;
  double closest_gap = 1e300;
  for (std::size_t j = 0; j < nodes; ++j) {
    const double t = duration * static_cast<double>(j) / static_cast<double>(nodes - 1);
    const double centre_gap = std::fabs(t - 0.5 * (a + b));
    if (centre_gap < closest_gap) {
      closest_gap = centre_gap;
      closest = j;
    }
    if (t < a - 1e-12 || t > b + 1e-12) continue;
    const auto y = rollouts.node_positions(j);
    const Eigen::VectorXd sq = y.colwise().squaredNorm().transpose();
    d2 += (sq.replicate(1, n) + sq.transpose().replicate(n, 1) - 2 * y.transpose() * y);
    ++count;
  }
  if (count == 0) {
    const auto y = rollouts.node_positions(closest);
    const Eigen::VectorXd sq = y.colwise().squaredNorm().transpose();
    d2 = sq.replicate(1, n) + sq.transpose().replicate(n, 1) - 2 * y.transpose() * y;
    count = 1;
  }
  d2 /= count;
  d2 = d2.cwiseMax(0.0);
  d2.diagonal().setZero();

  const Eigen::MatrixXd centring = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd::Constant(n, n, 1.0 / n);
  const Eigen::MatrixXd bmat = -0.5 * centring * d2 * centring;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (bmat + bmat.transpose()));
  const double top = eig.eigenvalues().maxCoeff();
  std::vector<Eigen::Index> kept;
  for (Eigen::Index k = 0; k < n; ++k)
    if (top > 0 && eig.eigenvalues()(k) > 1e-10 * top) kept.push_back(k);
  Eigen::MatrixXd x(n, static_cast<Eigen::Index>(kept.size()));
  for (std::size_t c = 0; c < kept.size(); ++c)
    x.col(static_cast<Eigen::Index>(c)) = eig.eigenvectors().col(kept[c]) * std::sqrt(eig.eigenvalues()(kept[c]));
  return x;
}

// The metric that maps the centred queries (n x q) onto the embedding x by least
// squares (paper eq. 4: x ~ Z (q - mean q), M = Z^T Z), with the queries' Gram matrix
// regularized by 1e-9 of its mean diagonal; `residual` (if set) gets the relative fit
// residual.
Eigen::MatrixXd embedding_metric(const Eigen::MatrixXd& centred, const Eigen::MatrixXd& x, double* residual = nullptr) {
  const Eigen::Index q = centred.cols();
  if (x.cols() == 0) {
    if (residual) *residual = 0;
    return Eigen::MatrixXd::Zero(q, q);
  }
  Eigen::MatrixXd gram = centred.transpose() * centred;
  gram.diagonal().array() += 1e-9 * gram.trace() / static_cast<double>(q);
  const Eigen::MatrixXd map = gram.ldlt().solve(centred.transpose() * x);  // A: q x k
  if (residual) *residual = (centred * map - x).squaredNorm() / x.squaredNorm();
  return map * map.transpose();  // Z^T Z with Z = A^T
}

// diag(1 / var(q_j)) of the centred queries, unit trace (0 for a variable that never varies).
Eigen::MatrixXd standardized_metric(const Eigen::MatrixXd& centred) {
  const Eigen::Index q = centred.cols();
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(q, q);
  for (Eigen::Index c = 0; c < q; ++c) {
    const double var = centred.col(c).squaredNorm() / static_cast<double>(centred.rows());
    m(c, c) = var > 0 ? 1.0 / var : 0.0;
  }
  return m / m.trace();
}
}  // namespace

double mean_duration(const DmpSet& set) {
  double duration = 0;
  for (const Dmp& d : set.dmps) duration += d.duration;
  return set.dmps.empty() ? 0.0 : duration / static_cast<double>(set.dmps.size());
}

RecordedMetric init_metric(const DmpSet& set, const MetricInitOptions& options, MetricInitReport* report,
                           const std::string& file) {
  const double duration = mean_duration(set);
  if (set.sub_tasks.empty() || options.pieces || !options.times.empty())
    return init_metric_on(set, piece_boundaries(duration, options), options, report, file);
  std::vector<double> b{0.0};  // registered sub-tasks: one piece each
  for (Eigen::Index k = 0; k < set.sub_tasks.phases.size(); ++k) b.push_back(set.sub_tasks.phases(k) * duration);
  b.push_back(duration);
  return init_metric_on(set, b, options, report, file);
}

namespace init_stages {

Queries validate_queries(const DmpSet& set, const std::string& file, MetricInitReport& out) {
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  const auto q = static_cast<Eigen::Index>(set.query_names.size());
  if (n < q + 1)
    throw InputError(file, 0,
                     "metric-init needs at least " + std::to_string(q + 1) + " demonstrations for " +
                         std::to_string(q) + " query variables, found " + std::to_string(n));
  Queries out_q;
  Eigen::MatrixXd& queries = out_q.rows;
  queries.resize(n, q);
  for (Eigen::Index i = 0; i < n; ++i) queries.row(i) = set.dmps[static_cast<std::size_t>(i)].query.transpose();
  out_q.centred = queries.rowwise() - queries.colwise().mean();
  const Eigen::MatrixXd& centred = out_q.centred;
  const Eigen::MatrixXd gram = centred.transpose() * centred;
  if (!(gram.trace() > 0)) throw InputError(file, 0, "every demonstration has the same query: no metric can be learned");
  {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram);
    if (eig.eigenvalues().minCoeff() < 1e-10 * eig.eigenvalues().maxCoeff())
      out.warnings.push_back("the queries are collinear (they span fewer than " + std::to_string(q) +
                             " dimensions): the metric along the missing directions is set by regularization to 0");
  }
  {
    // Demonstrations that share a query, found by sorting (not pair by pair), and said
    // once: with 1,000 identical queries a line per pair would be half a million.
    std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
    auto less = [&](Eigen::Index a, Eigen::Index b) {
      for (Eigen::Index c = 0; c < q; ++c)
        if (queries(a, c) != queries(b, c)) return queries(a, c) < queries(b, c);
      return a < b;
    };
    std::sort(order.begin(), order.end(), less);
    std::size_t shared = 0, groups = 0;
    std::string example;
    for (std::size_t k = 0; k < order.size();) {
      std::size_t e = k + 1;
      while (e < order.size() && queries.row(order[e]) == queries.row(order[k])) ++e;
      if (e - k > 1) {
        shared += e - k;
        ++groups;
        if (example.empty())
          example = set.dmps[static_cast<std::size_t>(order[k])].id + " and " +
                    set.dmps[static_cast<std::size_t>(order[k + 1])].id + (e - k > 2 ? " and " + std::to_string(e - k - 2) + " more" : "");
      }
      k = e;
    }
    if (groups == 1 && shared == 2)
      out.warnings.push_back("demonstrations " + example +
                             " have the same query: their trajectory distance cannot be explained by a metric");
    else if (groups > 0)
      out.warnings.push_back(std::to_string(shared) + " demonstrations share " + std::to_string(groups) +
                             " queries with others (first: " + example +
                             "): their trajectory distances cannot be explained by a metric");
  }
  // The isotropic alternative in standardized units.
  out_q.standardized = standardized_metric(centred);
  return out_q;

}

Bound bind_queries(const DmpSet& set, double duration, const MetricInitOptions& options, MetricInitReport& out) {
  // The bindings first: every leave-one-out below compares what the weights blend under them.
  const std::size_t nodes = loo_nodes(duration);
  if (options.progress) options.progress("rolling out " + std::to_string(set.dmps.size()) + " demonstrations");
  NormalizedRollouts rolled = normalized_rollouts(set, nodes, {}, options.threads);
  std::vector<QueryBinding> bindings = options.bindings ? *options.bindings : detect_bindings(set, rolled);
  out.bindings_detected = !options.bindings && !bindings.empty();
  {
    const QueryBinding::Transport transport =
        options.transport ? *options.transport
                          : (similarity_applies(set, bindings) ? QueryBinding::Transport::similarity
                                                               : QueryBinding::Transport::offset);
    for (QueryBinding& b : bindings)
      if (b.to == QueryBinding::To::start && !b.orientation()) b.transport = transport;
    for (const QueryBinding& b : bindings)
      out.decisions.push_back(b.orientation() ? describe_binding(b) + (options.bindings ? " (given)" : " (found in every demonstration)") :
          "query " + b.query + " bound to the " + QueryBinding::to_names.name(b.to) + " of " + b.dof +
          (options.bindings ? " (given)" : " (equal to it in every demonstration)") +
          (b.to == QueryBinding::To::start
               ? std::string(b.transport == QueryBinding::Transport::similarity ? ", similarity transport" : ", offset transport") +
                     (options.transport ? " (given)"
                      : b.transport == QueryBinding::Transport::similarity ? " (every DOF's start is bound)"
                                                                            : " (not every DOF's start is bound)")
               : std::string()));
    if (bindings.empty())
      out.decisions.push_back(options.bindings ? "no query bindings (given)"
                                               : "no query bindings: no query variable equals a DOF's start or goal in "
                                                 "every demonstration");
  }
  remove_bound_parts(set, bindings, rolled);
  return Bound{bindings, LeaveOneOut(set, std::move(rolled), duration, options.loo_form)};
}

Plan plan_choice(const DmpSet& set, const LeaveOneOut& loo, const std::vector<QueryBinding>& bindings, double duration,
                 const MetricInitOptions& options, MetricInitReport& out) {
  // Up to nested_choice_limit demonstrations a choice among candidate kernels, ridges
  // and matrices is made by nested leave-one-out: each candidate's bandwidth is tuned
  // without demonstration j and j is scored under it, for every j. The inner folds'
  // leave-one-outs, built once.
  const Eigen::Index n = loo.demos();
  Plan plan;
  const bool choosing = options.bandwidth == BandwidthRule::loo &&
                        (!options.kernel || !options.shape || (kernel_type(*options.kernel).ridge && !options.ridge));
  const bool nested = choosing && n <= static_cast<Eigen::Index>(nested_choice_limit) && n >= 4 && !loo.factored();
  {
    std::string rule = "bandwidth rule " + bandwidth_rule_name(options.bandwidth);
    if (options.bandwidth == BandwidthRule::fixed) rule += " (alpha " + format_number(options.alpha) + ")";
    out.decisions.push_back(rule + (options.bandwidth == BandwidthRule::loo
                                        ? ": per piece, the alpha of the lowest leave-one-out cost"
                                        : ""));
    if (choosing && nested)
      out.decisions.push_back("the kernel, ridge and matrix chosen by nested leave-one-out over " + std::to_string(n) +
                              " folds: the simplest candidate not significantly worse than the lowest (one-sided "
                              "signed-rank test, 5 %)");
    else if (choosing)
      out.decisions.push_back(
          "the kernel, ridge and matrix chosen by the lowest leave-one-out cost alone (no nested choice: " +
          (n > static_cast<Eigen::Index>(nested_choice_limit)
               ? std::to_string(n) + " demonstrations, more than " + std::to_string(nested_choice_limit)
           : n < 4 ? std::to_string(n) + " demonstrations, fewer than 4"
                   : std::string("the leave-one-out's factor form")) +
          (!options.shape ? "; the learned matrix only" : "") + ")");
  }
  plan.choosing = choosing;
  plan.nested = nested;
  if (nested) {
    const std::size_t nodes = loo_nodes(duration);
    if (options.progress) options.progress("nested leave-one-out: " + std::to_string(n) + " folds");
    for (Eigen::Index j = 0; j < n; ++j) {
      DmpSet others = set;
      others.dmps.erase(others.dmps.begin() + j);
      plan.folds.emplace_back(others, loo_rollouts(others, nodes, bindings), duration, options.loo_form);
    }
  }
  return plan;
}

Embedding embed_piece(const LeaveOneOut& loo, const Queries& queries, double a, double b) {
  Embedding out;
  Eigen::MatrixXd& x = out.x;
  std::optional<LeaveOneOut::Piece>& samples = out.samples;
  if (loo.factored()) {
    // Classical MDS of the mean squared trajectory distances over the piece: the
    // double-centred distance matrix is B = Yc^T Yc / nodes, so the embedding is the
    // piece's centred samples in their principal axes, which the leave-one-out factor
    // already is (F^T F = Yc^T Yc): x = F^T / sqrt(nodes), no n x n matrix.
    samples = loo.prepare(a, b);
    const double nodes_in_piece = std::max(1.0, samples->nodes);
    const Eigen::VectorXd lambda = samples->factor.rowwise().squaredNorm() / nodes_in_piece;
    const double top = lambda.size() ? lambda.maxCoeff() : 0.0;
    Eigen::Index k = 0;
    while (k < lambda.size() && top > 0 && lambda(k) > 1e-10 * top) ++k;
    x = samples->factor.topRows(k).transpose() / std::sqrt(nodes_in_piece);
  } else {
    x = gram_embedding(loo.rollouts(), loo.duration(), a, b);
  }
  out.raw = embedding_metric(queries.centred, x, &out.residual);
  return out;
}

std::vector<Candidate> score_candidates(const PieceTask& task, MetricPiece piece) {
  const LeaveOneOut& loo = task.loo;
  const MetricInitOptions& options = task.options;
  const std::vector<LeaveOneOut>& folds = task.plan.folds;
  const bool nested = task.plan.nested;
  const double a = piece.t_begin, b = piece.t_end, duration = loo.duration();
  const Eigen::Index n = loo.demos(), q = task.queries.rows.cols();
  const Eigen::MatrixXd& queries = task.queries.rows;
  const bool choose = !options.kernel;
  const bool choose_shape = !options.shape && !loo.factored();
  // alpha with the kernel and the ridge: the best alpha for each candidate (the
  // Gaussian first when the kernel is chosen too; ties keep the earlier). A kernel
  // given is the only one.
  std::vector<std::pair<Kernel, double>> kernels;
  for (const KernelType& type : kernel_types()) {
    if (choose ? !type.chosen_by_default : type.kernel != piece.kernel) continue;
    if (!type.ridge) kernels.emplace_back(type.kernel, 0.0);
    else if (options.ridge) kernels.emplace_back(type.kernel, *options.ridge);
    else
      for (double ridge : options.ridge_candidates)
        if (!choose || ridge <= type.largest_default_ridge) kernels.emplace_back(type.kernel, ridge);
  }
  std::vector<std::pair<MetricShape, Eigen::MatrixXd>> shapes;
  if (options.shape != MetricShape::standardized) shapes.emplace_back(MetricShape::mds, piece.M);
  if (choose_shape || options.shape == MetricShape::standardized)
    shapes.emplace_back(MetricShape::standardized, task.queries.standardized);
  // The nested score of the candidate in `piece`: its bandwidth tuned on
  // every fold, the fold's held-out demonstration scored on the whole set.
  // The folds are independent: on options.threads threads, each into its own slot.
  std::optional<LeaveOneOut::Piece> whole;
  std::vector<std::optional<LeaveOneOut::Piece>> fold_data(folds.size());
  // Each fold's own matrices, learned without its held-out demonstration: a
  // scaling that has seen it would score the learned matrix too well.
  std::vector<Eigen::MatrixXd> fold_mds(folds.size()), fold_standardized(folds.size());
  if (nested) {
    whole = loo.prepare(a, b);
    parallel_for(folds.size(), options.threads, [&](std::size_t j) {
      fold_data[j] = folds[j].prepare(a, b);
      Eigen::MatrixXd others(n - 1, q);
      for (Eigen::Index i = 0, r = 0; i < n; ++i)
        if (i != static_cast<Eigen::Index>(j)) others.row(r++) = queries.row(i);
      const Eigen::MatrixXd fold_centred = others.rowwise() - others.colwise().mean();
      fold_standardized[j] = standardized_metric(fold_centred);
      const Eigen::MatrixXd raw_j =
          embedding_metric(fold_centred, gram_embedding(folds[j].rollouts(), duration, a, b));
      fold_mds[j] = raw_j.trace() > 0 ? Eigen::MatrixXd(raw_j / raw_j.trace()) : fold_standardized[j];
    });
  }
  // Per fold: each candidate's held-out squared error per sample, for the candidates
  // of one matrix from `first` on, their bandwidths tuned together on the fold
  // (tune_bandwidths: the same alphas as one search each, the scan shared).
  std::vector<Candidate> scored;
  auto nested_errors = [&](std::size_t first, MetricShape shape) {
    const std::size_t count = scored.size() - first;
    std::vector<std::vector<double>> errors(count, std::vector<double>(folds.size()));
    parallel_for(folds.size(), options.threads, [&](std::size_t j) {
      std::vector<double> per_demo;
      std::vector<MetricPiece> inner;
      for (std::size_t c = 0; c < count; ++c) {
        inner.push_back(scored[first + c].piece);
        inner.back().M = shape == MetricShape::mds ? fold_mds[j] : fold_standardized[j];
      }
      tune_bandwidths(folds[j], *fold_data[j], inner, true);
      for (std::size_t c = 0; c < count; ++c) {
        loo.squared_error(*whole, inner[c].alpha * inner[c].M, nullptr, &per_demo, false, LooWeighting::of(inner[c]));
        errors[c][j] = per_demo[j] / std::max(whole->samples, 1.0);
      }
    });
    for (std::size_t c = 0; c < count; ++c) {
      scored[first + c].errors = std::move(errors[c]);
      scored[first + c].mean = mean(scored[first + c].errors);
    }
  };
  for (const auto& [shape, matrix] : shapes) {
    const std::size_t first = scored.size();
    for (std::size_t k = 0; k < kernels.size(); ++k) {
      piece.M = matrix;
      piece.kernel = kernels[k].first;
      piece.ridge = kernels[k].second;
      const double cost = task.tune(piece, scored.size());
      Candidate c{piece, shape, 0, {}, cost, cost};
      // The standardized matrix before the learned one (whose entries the scaling
      // estimates), then the kernels in the table's order (the Gaussian first) and a
      // larger ridge before a smaller one (a stiffer fit).
      const auto table_rank = static_cast<int>(&kernel_type(c.piece.kernel) - kernel_types().data());
      const int kernel_rank =
          1000 * table_rank + static_cast<int>(std::count_if(kernels.begin(), kernels.end(), [&](const auto& other) {
            return other.first == c.piece.kernel && other.second > c.piece.ridge;
          }));
      c.simplicity = kernel_rank + (shape == MetricShape::mds ? 1000000 : 0);
      scored.push_back(std::move(c));
    }
    if (nested) nested_errors(first, shape);
  }
  return scored;
}

ModelSelector::Choice select_candidate(const std::vector<Candidate>& scored, bool nested) {
  // The lowest cost (ties keep the earlier). Nested: the simplest candidate not
  // significantly worse than the lowest on the folds' held-out RMSE (ModelSelector;
  // differences of rounding only, below 1e-12 of the lowest RMSE, are ties).
  std::vector<double> means;
  for (const Candidate& c : scored) means.push_back(c.mean);
  ModelSelector::Choice choice;
  choice.lowest = static_cast<std::size_t>(std::min_element(means.begin(), means.end()) - means.begin());
  choice.pick = choice.lowest;
  choice.p.resize(scored.size());
  if (!nested) return choice;
  std::vector<std::vector<double>> rmse;
  std::vector<int> simplicity;
  for (const Candidate& c : scored) {
    rmse.emplace_back(c.errors.size());
    for (std::size_t j = 0; j < c.errors.size(); ++j) rmse.back()[j] = std::sqrt(c.errors[j]);
    simplicity.push_back(c.simplicity);
  }
  return ModelSelector::simplest_within(rmse, means, simplicity, 1e-12 * std::sqrt(means[choice.lowest]));
}

MetricProvenance record_provenance(const MetricInitOptions& options, const MetricInitReport& report, bool nested) {
  auto step = std::make_shared<InitStep>();
  step->rules.bandwidth = options.bandwidth;
  step->rules.alpha = options.alpha;
  step->rules.kernels_chosen = !options.kernel && options.bandwidth == BandwidthRule::loo;
  step->rules.kernel =
      step->rules.kernels_chosen ? std::nullopt : std::optional<Kernel>(options.kernel.value_or(Kernel::gaussian));
  for (const PieceReport& r : report.pieces) {
    step->rules.matrix.push_back(r.shape);
    step->fit_residual.push_back(r.residual);
  }
  step->rules.matrix_chosen =
      std::any_of(report.pieces.begin(), report.pieces.end(), [](const PieceReport& r) { return r.shape_chosen; });
  step->nested = nested;
  MetricProvenance provenance;
  provenance.init = step->rules;
  provenance.made = std::move(step);
  return provenance;
}

}  // namespace init_stages

namespace {
// One piece of metric-init: its scaling (embed), then its bandwidth by the rule, and
// with the loo rule its kernel, ridge and matrix (candidates, select).
std::pair<MetricPiece, PieceReport> learn_piece(init_stages::PieceTask& task, std::size_t p, double a, double b,
                                                const std::string& file) {
  using namespace init_stages;
  const MetricInitOptions& options = task.options;
  const LeaveOneOut& loo = task.loo;
  task.say("scaling " + std::to_string(loo.demos()) + " demonstrations");
  const Embedding embedding = embed_piece(loo, task.queries, a, b);
  task.samples = &embedding.samples;
  PieceReport piece_report;
  piece_report.embedding_dims = embedding.x.cols();
  piece_report.residual = embedding.residual;
  if (embedding.x.cols() == 0)
    task.out.warnings.push_back("piece " + std::to_string(p) + " [" + format_number(a) + ", " + format_number(b) +
                                "]: every trajectory is identical there: all demonstrations weigh the same (alpha 0)");
  piece_report.raw_M = embedding.raw;

  MetricPiece piece;
  piece.t_begin = a;
  piece.t_end = b;
  piece.rho = options.rho;
  piece.kernel = options.kernel.value_or(Kernel::gaussian);
  if (kernel_type(piece.kernel).ridge)
    piece.ridge = options.ridge.value_or(options.ridge_candidates.empty() ? 0.0 : options.ridge_candidates.front());
  normalize_piece(embedding.raw, 1.0, piece);
  if (options.shape == MetricShape::standardized && piece.alpha > 0) {
    piece.M = task.queries.standardized;
    piece_report.shape = MetricShape::standardized;
  }
  if (!(piece.alpha > 0)) {
    piece_report.choice = PieceChoice::identical;
    return {piece, piece_report};
  }
  switch (options.bandwidth) {
    case BandwidthRule::fixed:
      piece.alpha = options.alpha;
      break;
    case BandwidthRule::paper:
      if (!(piece.M(0, 0) > 1e-12))
        throw InputError(file, 0, "piece " + std::to_string(p) + ": M[0][0] is 0, the paper's M[0][0] = 1 "
                                  "normalization is undefined; use another bandwidth rule");
      piece.alpha = 1.0 / piece.M(0, 0);  // M / M[0][0] with alpha 1, in unit-trace form
      break;
    case BandwidthRule::nearest:
      piece.alpha = nearest_bandwidth(task.queries.rows, piece.M, 1e-6 * loo.median_squared_distance(piece.M));
      break;
    case BandwidthRule::loo: {
      const bool choose_shape = !options.shape && !loo.factored();
      if (!options.kernel || choose_shape || (kernel_type(piece.kernel).ridge && !options.ridge)) {
        const std::vector<Candidate> scored = score_candidates(task, piece);
        const ModelSelector::Choice choice = select_candidate(scored, task.plan.nested);
        if (task.plan.nested && choose_shape) piece_report.shape_chosen = true;
        for (std::size_t k = 0; k < scored.size(); ++k) {
          CandidateReport c;
          c.kernel = scored[k].piece.kernel;
          c.ridge = scored[k].piece.ridge;
          c.shape = scored[k].shape;
          c.alpha = scored[k].piece.alpha;
          c.loo_cost = scored[k].loo_cost;
          if (task.plan.nested) {
            c.nested_error = scored[k].mean;
            c.p = choice.p[k];
          }
          c.chosen = k == choice.pick;
          piece_report.candidates.push_back(c);
        }
        piece_report.lowest = choice.lowest;
        piece_report.choice = scored.size() == 1            ? PieceChoice::only
                              : !task.plan.nested           ? PieceChoice::lowest_cost
                              : choice.pick == choice.lowest ? PieceChoice::lowest_nested
                                                             : PieceChoice::simplest_within;
        piece_report.shape = scored[choice.pick].shape;
        piece = scored[choice.pick].piece;
      } else {
        const double cost = task.tune(piece, 0);
        piece_report.candidates.push_back({piece.kernel, piece.ridge, piece_report.shape, piece.alpha, cost, {}, {}, true});
        piece_report.choice = PieceChoice::given;
      }
      break;
    }
  }
  return {piece, piece_report};
}
}  // namespace

PieceLearner::PieceLearner(const DmpSet& set, double duration, const MetricInitOptions& options,
                           MetricInitReport& report, const std::string& file, bool log)
    : set_(set),
      options_(options),
      out_(report),
      file_(file),
      log_(log),
      queries_(init_stages::validate_queries(set, file, report)),
      bound_(init_stages::bind_queries(set, duration, options, report)),
      plan_(init_stages::plan_choice(set, bound_.loo, bound_.bindings, duration, options, report)) {}

std::pair<MetricPiece, PieceReport> PieceLearner::learn(double t0, double t1, std::size_t index, std::size_t of) {
  using namespace init_stages;
  PieceTask task{bound_.loo, plan_, queries_, options_, out_, {}, {}, nullptr};
  task.say = [&](const std::string& what) {
    if (options_.progress)
      options_.progress("piece " + std::to_string(index + 1) + "/" + std::to_string(of) + ": " + what);
  };
  // The loo rule's bandwidth search on the whole set, logged per candidate.
  task.tune = [&](MetricPiece& piece, std::size_t candidate) {
    auto evaluated = [&](const BandwidthEvaluation& e) {
      if (log_) out_.evaluations.push_back({index, candidate, e});
      task.say("bandwidth search, evaluation " + std::to_string(e.evaluation) + " of at most " +
               std::to_string(e.planned));
    };
    const BandwidthProgress report_to = log_ || options_.progress ? BandwidthProgress(evaluated) : BandwidthProgress();
    return task.samples && *task.samples ? tune_bandwidth(bound_.loo, **task.samples, piece, report_to)
                                         : tune_bandwidth(bound_.loo, piece, report_to);
  };
  return learn_piece(task, index, t0, t1, file_);
}

RecordedMetric init_metric_on(const DmpSet& set, const std::vector<double>& boundaries, const MetricInitOptions& options,
                              MetricInitReport* report, const std::string& file) {
  using namespace init_stages;
  MetricInitReport local;
  MetricInitReport& out = report ? *report : local;
  out = MetricInitReport{};
  if (boundaries.size() < 2) throw UsageError("a metric needs at least one piece");
  const double duration = boundaries.back();
  PieceLearner learner(set, duration, options, out, file, report != nullptr);

  Metric metric;
  metric.query_names = set.query_names;
  metric.bindings = learner.bindings();
  metric.duration = duration;
  for (std::size_t p = 0; p + 1 < boundaries.size(); ++p) {
    auto [piece, piece_report] = learner.learn(boundaries[p], boundaries[p + 1], p, boundaries.size() - 1);
    metric.pieces.push_back(piece);
    out.pieces.push_back(piece_report);
  }
  return RecordedMetric(std::move(metric), record_provenance(options, out, learner.nested()));
}

RecordedMetric init_metric_around(const DmpSet& set, double t0, double t1, double end,
                                  const MetricInitOptions& options, std::size_t& at) {
  std::vector<double> around{0.0};
  if (t0 > 0) around.push_back(t0);
  around.push_back(t1);
  if (t1 < end) around.push_back(end);
  at = t0 > 0 ? 1 : 0;
  return init_metric_on(set, around, options);
}

Eigen::MatrixXd scaling_matrix(const DmpSet& set, double t0, double t1, double end,
                               const std::vector<QueryBinding>& bindings) {
  MetricInitOptions scaling;
  scaling.shape = MetricShape::mds;
  scaling.kernel = Kernel::gaussian;
  scaling.bandwidth = BandwidthRule::fixed;
  scaling.bindings = bindings;
  std::size_t at = 0;
  return init_metric_around(set, t0, t1, end, scaling, at).pieces[at].M;
}

std::vector<Eigen::MatrixXd> comparison_matrices(const DmpSet& set, const RecordedMetric& metric) {
  const std::vector<bool> chosen = standardized_by_choice(metric);
  std::vector<Eigen::MatrixXd> out;
  for (std::size_t k = 0; k < metric.pieces.size(); ++k) {
    const MetricPiece& p = metric.pieces[k];
    out.push_back(k < chosen.size() && chosen[k] ? scaling_matrix(set, p.t_begin, p.t_end, metric.duration, metric.bindings)
                                                 : p.M);
  }
  return out;
}

}  // namespace tsm
