// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/refine/refine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include "tsm/base/errors.hpp"
#include "tsm/base/parallel.hpp"
#include "tsm/base/text.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/refine/parameters.hpp"

#include <Eigen/Eigenvalues>

namespace tsm {

RefineAlgorithm algorithm_from_name(const std::string& name) {
  if (const std::optional<RefineAlgorithm> a = algorithm_names.find(name)) return *a;
  throw UsageError("unknown algorithm \"" + excerpt(name) + "\", expected " + algorithm_names.list());
}

std::string algorithm_name(RefineAlgorithm algorithm) { return algorithm_names.name(algorithm); }

RefineAlgorithm default_algorithm(bool differentiable_cost) {
  return differentiable_cost ? RefineAlgorithm::lbfgs : RefineAlgorithm::cmaes;
}

int default_iterations(RefineAlgorithm algorithm) { return algorithm == RefineAlgorithm::lbfgs ? 500 : 50; }

void check_keep_flags(const std::vector<bool>& keep, std::size_t pieces) {
  if (!keep.empty() && keep.size() != pieces)
    throw UsageError("the pieces to keep are " + std::to_string(keep.size()) + " flags for a metric of " +
                     std::to_string(pieces) + " pieces");
}

namespace {
// `metric` made by `step`: the initial metric's rules carried on.
void recorded(RecordedMetric& metric, const RefineStep& step) {
  metric.provenance.init = step.initial.init;
  metric.provenance.made = std::make_shared<RefineStep>(step);
}

// Long by design: one search from setup to its account, the state shared by the
// objective, the log and the result (the parameters, the anchor, the kept pieces).
RefineResult refine_once(const RecordedMetric& initial, const MetricCost& cost, const RefineOptions& options,
                         const SearchProgress& progress) {
  if (options.anchor && !(*options.anchor >= 0)) throw UsageError("the anchor weight must be at least 0");
  if (options.algorithm == RefineAlgorithm::lbfgs && !cost.differentiable())
    throw UsageError("lbfgs needs a cost with a gradient (loo); use power, pi2, pg or cmaes for the " + cost.name() +
                     " cost");
  // lbfgs searches the Cholesky factor of each piece's A (no flat directions) when
  // alpha is learned with the unit-trace normalization; the policy searches and the
  // other settings search Z and log alpha.
  const bool cholesky = options.algorithm == RefineAlgorithm::lbfgs && !options.fix_alpha &&
                        options.normalization == Normalization::trace;
  // A piece of alpha 0 (every demonstration weighs the same: metric-init's choice where
  // every trajectory is identical) has no log alpha to search from: it is kept as it
  // is, and the search starts it at alpha 1.
  Metric start_metric = initial;
  std::vector<bool> equal_weights(initial.pieces.size(), false);
  for (std::size_t k = 0; k < initial.pieces.size(); ++k)
    if (!(initial.pieces[k].alpha > 0)) {
      equal_weights[k] = true;
      start_metric.pieces[k].alpha = 1;
    }
  const MetricParameters params(start_metric, options.normalization, options.fix_alpha,
                                cholesky ? Parameterization::cholesky : Parameterization::factor);
  const Eigen::VectorXd theta0 = params.initial();
  const std::vector<Eigen::MatrixXd> n0 = params.normalized(theta0);

  RefineResult result;
  result.kept = options.keep;
  if (result.kept.empty() && options.keep_chosen_standardized && cost.name() == "loo")
    result.kept = standardized_by_choice(initial);
  check_keep_flags(result.kept, initial.pieces.size());
  if (std::find(equal_weights.begin(), equal_weights.end(), true) != equal_weights.end()) {
    result.equal_weights = equal_weights;
    if (result.kept.empty()) result.kept.assign(initial.pieces.size(), false);
    for (std::size_t k = 0; k < equal_weights.size(); ++k) result.kept[k] = result.kept[k] || equal_weights[k];
  }
  if (std::none_of(result.kept.begin(), result.kept.end(), [](bool k) { return k; })) result.kept.clear();
  const bool all_kept = !result.kept.empty() && std::all_of(result.kept.begin(), result.kept.end(), [](bool k) { return k; });
  // Costs outside the search: the initial metric's and the final one's, each with its
  // pieces' in one evaluation, and the final one only when it differs from the initial.
  const Metric start = params.decode(theta0);
  result.initial_cost = cost.evaluate(start, &result.initial_piece_costs);
  const double anchor = options.anchor.value_or(cholesky ? 0.0 : 0.01);
  const double weight = anchor * result.initial_cost;
  auto penalty = [&](const std::vector<Eigen::MatrixXd>& n) {
    double p = 0;
    for (std::size_t k = 0; k < n.size(); ++k) p += (n[k] - n0[k]).squaredNorm();
    return weight * p;
  };
  const SearchProgress logged = [&](const SearchLogRow& row) {
    RefineLogRow entry;
    entry.search = row;
    if (options.log_piece_costs) entry.piece_costs = cost.piece_costs(params.decode(row.best));
    entry.search.best.resize(0);
    result.log.push_back(std::move(entry));
    if (progress) progress(row);
  };
  const Objective objective = [&](const Eigen::VectorXd& theta) {
    return cost.evaluate(params.decode(theta)) + penalty(params.normalized(theta));
  };
  if (all_kept) {  // nothing to search: the log is the initial metric, as iteration 0
    result.search.best = theta0;
    result.search.best_cost = result.search.start_cost = result.initial_cost;
    result.search.converged = true;
    result.search.stopped_by = "nothing to search";
    RefineLogRow entry;  // no search, so no search evaluations (the initial cost is evaluated outside it)
    entry.search.iteration = 0;
    entry.search.evaluations = 0;
    entry.search.mean_cost = entry.search.best_cost = result.initial_cost;
    if (options.log_piece_costs) entry.piece_costs = result.initial_piece_costs;
    result.log.push_back(std::move(entry));
  } else
  switch (options.algorithm) {
    case RefineAlgorithm::power: result.search = search_power(objective, theta0, options.search, logged); break;
    case RefineAlgorithm::pi2: result.search = search_pi2(objective, theta0, options.search, logged); break;
    case RefineAlgorithm::pg: result.search = search_pgpe(objective, theta0, options.search, logged); break;
    case RefineAlgorithm::cmaes: result.search = search_cmaes(objective, theta0, options.search, logged); break;
    case RefineAlgorithm::lbfgs: {
      long evaluation = 0;
      const GradientObjective with_gradient = [&](const Eigen::VectorXd& theta, Eigen::VectorXd& grad) {
        std::vector<Eigen::MatrixXd> d_a;
        const std::vector<Eigen::MatrixXd> effective = params.effective(theta);
        const double c = cost.evaluate(effective, &d_a);
        ++evaluation;
        // A cost that is NaN at a finite metric is a fault of the cost, not a step to
        // refuse: said, with where it happened.
        if (std::isnan(c) && std::all_of(effective.begin(), effective.end(), [](const Eigen::MatrixXd& a) { return a.allFinite(); }))
          throw RunError("the " + cost.name() + " cost is NaN at a finite metric (evaluation " +
                         std::to_string(evaluation) + " of the L-BFGS search; effective metric of piece 0: " +
                         format_number(effective.front()(0, 0)) + " ...)");
        const std::vector<Eigen::MatrixXd> n = params.normalized(theta);
        std::vector<Eigen::MatrixXd> d_n;
        for (std::size_t k = 0; k < n.size(); ++k) d_n.push_back(2 * weight * (n[k] - n0[k]));
        grad = params.chain(theta, d_a, d_n);
        return c + penalty(n);
      };
      result.search = search_lbfgs(with_gradient, theta0, options.search, logged);
      break;
    }
  }
  result.metric = RecordedMetric(all_kept ? Metric(initial) : params.decode(result.search.best));
  for (std::size_t k = 0; k < result.kept.size(); ++k)
    if (result.kept[k]) result.metric.pieces[k] = initial.pieces[k];
  if (all_kept) {
    result.final_cost = result.initial_cost;
    result.final_piece_costs = result.initial_piece_costs;
  } else {
    result.final_cost = cost.evaluate(result.metric, &result.final_piece_costs);
  }
  // A noisy cost (a command on a real robot) can make the best point of the search score
  // worse than the start when it is evaluated again: then the start is the best metric
  // seen, and it is the one returned.
  if (result.final_cost > result.initial_cost) {
    result.search.notes.push_back("the refined metric scored " + format_number(result.final_cost) +
                                  " when evaluated again, worse than the initial " +
                                  format_number(result.initial_cost) +
                                  " (a noisy cost, or a search that failed): the initial metric is kept");
    result.metric = initial;
    result.final_cost = result.initial_cost;
    result.final_piece_costs = result.initial_piece_costs;
    result.ended_worse = true;
  }
  RefineStep& step = result.step;
  step.algorithm = options.algorithm;
  step.cost = cost.name();
  step.initial_cost = result.initial_cost;
  step.final_cost = result.final_cost;
  step.evaluations = result.search.evaluations;
  step.kept_initial = result.ended_worse;
  step.anchor = anchor;
  step.cholesky = cholesky;
  step.normalization = options.normalization;
  step.fix_alpha = options.fix_alpha;
  step.search = options.search;
  step.converged = result.search.converged;
  step.stopped_by = result.search.stopped_by;
  step.gradient_norm = result.search.gradient_norm;
  step.gradient_tolerance = result.search.gradient_tolerance;
  step.kept = result.kept;
  step.initial = initial.provenance;
  recorded(result.metric, step);
  return result;
}

// The criterion that says least of how far a search got, of those of the pieces:
// line search, then iterations, relative change, gradient, nothing to search.
std::string weakest_stop(const std::vector<std::string>& stops) {
  static const char* order[] = {"line search", "iterations", "relative change", "gradient", "nothing to search"};
  for (const char* o : order)
    if (std::find(stops.begin(), stops.end(), o) != stops.end()) return o;
  return stops.empty() ? std::string("nothing to search") : stops.front();
}

// Whether the weights under A sit on a plateau: for most demonstrations (columns of
// `queries`) every other one weighs, under a Gaussian of A, either as much as the
// nearest (within 1e-3: a tie, as along a direction A ignores) or below e^-7 (1e-3)
// of it, so that each held-out one is a copy of its nearest neighbours and nothing in
// between. There the leave-one-out cost is flat in A and its gradient vanishes: a
// plateau, not a minimum.
bool near_one_hot(const Eigen::MatrixXd& queries, const Eigen::MatrixXd& A) {
  const Eigen::Index n = queries.cols();
  if (n < 3) return false;
  Eigen::Index flat = 0;
  Eigen::VectorXd d(n);
  const Eigen::MatrixXd aq = A * queries;  // (q_k - q_i)^T A (q_k - q_i) without a temporary per pair
  for (Eigen::Index i = 0; i < n; ++i) {
    double first = std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k < n; ++k) {
      if (k == i) continue;
      d(k) = (queries.col(k) - queries.col(i)).dot(aq.col(k) - aq.col(i));
      first = std::min(first, d(k));
    }
    bool plateau = true;
    for (Eigen::Index k = 0; k < n && plateau; ++k) {
      if (k == i) continue;
      const double gap = d(k) - first;
      if (gap > 1e-3 && gap < 7) plateau = false;
    }
    if (plateau) ++flat;
  }
  return 2 * flat > n;
}

// A one-piece search (`part`, on `piece_cost`) that ended on a plateau (weights near
// one-hot, or a lower cost at a hundred times less alpha: a bandwidth so narrow that
// the gradient does not see the wider ones) starts again from the bandwidth the
// leave-one-out prefers for its matrix (tune_bandwidth's scan over 14 decades); the
// restart's end replaces `part`, with a note saying why, when its cost is lower by more
// than 1e-9 of it.
void restart_from_plateau(const RecordedMetric& initial, const LooCost& cost, const LooCost& piece_cost,
                          const RefineOptions& one, RefineResult& part) {
  const MetricPiece& end = part.metric.pieces.front();
  if (!(end.alpha > 0)) return;
  Metric restart = initial;
  restart.pieces = {end};
  const double plateau_cost = part.final_cost;
  const LooCost end_cost(piece_cost, restart);
  Metric wider = restart;
  wider.pieces.front().alpha /= 100;
  const bool one_hot = near_one_hot(cost.loo().queries(), end.alpha * end.M);
  if (!one_hot && !(end_cost.evaluate(wider) < plateau_cost)) return;
  tune_bandwidth(end_cost.loo(), restart.pieces.front());
  RefineResult again = refine_metric(RecordedMetric(restart, initial.provenance), LooCost(piece_cost, restart), one);
  // Kept when lower beyond rounding; otherwise the first end was the minimum after
  // all, and nothing is said.
  if (!(again.final_cost < plateau_cost * (1 - 1e-9))) return;
  const std::string note =
      std::string("the search ended on a plateau (") +
      (one_hot ? "weights near one-hot" : "a lower cost at a hundred times less alpha") + ", cost " +
      format_number(plateau_cost) + "); restarted from the bandwidth the leave-one-out prefers for its matrix: " +
      format_number(again.final_cost) + ", kept";
  again.search.evaluations += part.search.evaluations;
  again.search.notes.insert(again.search.notes.begin(), part.search.notes.begin(), part.search.notes.end());
  again.search.notes.push_back(note);
  for (RefineLogRow& row : again.log) row.search.evaluations += part.search.evaluations;
  part.log.insert(part.log.end(), again.log.begin(), again.log.end());
  again.log = std::move(part.log);
  part = std::move(again);
}

// refine_metric's L-BFGS on the loo cost, one search per piece (by_piece): the cost is a
// sum over pieces, each of its own parameters, so this is the same minimum, found
// with one piece's evaluations at a time. Each piece is refined, and its kernel chosen
// again, as refine_metric does a one-piece metric; then the account is put together:
// the costs of the whole metric, the evaluations and notes of every piece, and the
// learning curve as the pieces' searches one after the other.
RefineResult refine_by_piece(const RecordedMetric& initial, const LooCost& cost, const RefineOptions& options,
                             const std::vector<bool>& kept, const SearchProgress& progress) {
  const std::size_t pieces = initial.pieces.size();
  std::vector<std::size_t> searched;
  for (std::size_t k = 0; k < pieces; ++k)
    if (!kept[k]) searched.push_back(k);
  RefineOptions one = options;
  one.keep.clear();
  one.keep_chosen_standardized = false;
  one.rechoose_kernel = options.rechoose_kernel.value_or(kernels_chosen(initial));
  one.by_piece = false;
  one.search.threads = 1;
  std::vector<RefineResult> parts(pieces);
  std::mutex shown;
  long shown_evaluations = 0;
  int shown_iterations = 0;
  parallel_for(searched.size(), options.search.threads, [&](std::size_t s) {
    const std::size_t k = searched[s];
    Metric piece_metric = initial;
    piece_metric.pieces = {initial.pieces[k]};
    const LooCost piece_cost(cost, k);
    long before = 0;
    const SearchProgress piece_progress = [&](const SearchLogRow& row) {
      if (!progress) return;
      const std::lock_guard<std::mutex> lock(shown);
      shown_evaluations += row.evaluations - before;
      before = row.evaluations;
      SearchLogRow r = row;
      r.iteration = shown_iterations++;
      r.evaluations = shown_evaluations;
      progress(r);
    };
    parts[k] = refine_metric(RecordedMetric(piece_metric, initial.provenance), piece_cost, one, piece_progress);
    restart_from_plateau(initial, cost, piece_cost, one, parts[k]);
  });

  RefineResult out;
  out.kept = std::any_of(kept.begin(), kept.end(), [](bool k) { return k; }) ? kept : std::vector<bool>{};
  Metric metric = initial;
  for (std::size_t k : searched) metric.pieces[k] = parts[k].metric.pieces.front();
  out.initial_cost = cost.evaluate(initial, &out.initial_piece_costs);
  // Under the refined pieces' kernels (a piece's kernel may have been chosen again).
  out.final_cost = LooCost(cost, metric).evaluate(metric, &out.final_piece_costs);
  // The learning curve: each piece's search in turn, the others at their start
  // before it and at their end after it; the costs are the whole metric's.
  auto weight = [&](std::size_t k) { return cost.samples(k) / std::max(cost.samples(), 1e-300); };
  std::vector<double> current = out.initial_piece_costs;
  double whole = out.initial_cost;
  SearchResult& search = out.search;
  search.start_cost = out.initial_cost;
  search.best_cost = out.final_cost;
  search.gradient_tolerance = options.search.tolerance * std::max(out.initial_cost, 1e-300);
  double gradient = 0;
  std::vector<std::string> stops;
  std::vector<KernelSwitch> switches;
  int iteration = 0;
  for (std::size_t k : searched) {
    const RefineResult& part = parts[k];
    const double start = current[k];
    for (const RefineLogRow& piece_row : part.log) {
      RefineLogRow row;
      row.search.iteration = iteration++;
      row.search.evaluations = search.evaluations + piece_row.search.evaluations;
      row.search.best_cost = whole + weight(k) * (piece_row.search.best_cost - start);
      row.search.mean_cost = whole + weight(k) * (piece_row.search.mean_cost - start);
      if (options.log_piece_costs) {
        row.piece_costs = current;
        row.piece_costs[k] = piece_row.search.best_cost;
      }
      out.log.push_back(std::move(row));
    }
    current[k] = out.final_piece_costs[k];
    whole += weight(k) * (current[k] - start);
    search.evaluations += part.search.evaluations;
    search.non_finite += part.search.non_finite;
    for (const std::string& note : part.search.notes)
      search.notes.push_back("piece " + std::to_string(k) + ": " + note);
    if (part.search.gradient_norm >= 0) gradient += std::pow(weight(k) * part.search.gradient_norm, 2);
    stops.push_back(part.search.stopped_by);
    if (part.step.kernel_rechoice)
      for (KernelSwitch w : *part.step.kernel_rechoice) {
        w.piece = k;
        switches.push_back(w);
      }
  }
  // The gradient test of the whole cost (the pieces' gradients weighted as the cost
  // weighs them), as a joint search makes it.
  search.gradient_norm = std::sqrt(gradient);
  search.converged = search.gradient_norm <= search.gradient_tolerance;
  search.stopped_by = search.converged ? "gradient" : weakest_stop(stops);

  out.metric = RecordedMetric(metric);
  RefineStep& step = out.step;
  step.algorithm = options.algorithm;
  step.cost = cost.name();
  step.initial_cost = out.initial_cost;
  step.final_cost = out.final_cost;
  step.evaluations = search.evaluations;
  step.anchor = 0;
  step.cholesky = parts[searched.front()].step.cholesky;
  step.normalization = options.normalization;
  step.fix_alpha = options.fix_alpha;
  step.search = options.search;
  step.converged = search.converged;
  step.stopped_by = search.stopped_by;
  step.gradient_norm = search.gradient_norm;
  step.gradient_tolerance = search.gradient_tolerance;
  step.kept = out.kept;
  step.initial = initial.provenance;
  step.by_piece = true;
  if (*one.rechoose_kernel) step.kernel_rechoice = switches;
  recorded(out.metric, step);
  return out;
}

}  // namespace

RefineResult refine_metric(const RecordedMetric& initial, const MetricCost& cost, const RefineOptions& options,
                           const SearchProgress& progress) {
  const auto* loo = dynamic_cast<const LooCost*>(&cost);
  // One search per piece where that is the same problem: L-BFGS on the loo cost without
  // an anchoring penalty, several pieces, and a piece to search that is not kept.
  if (options.by_piece && loo && options.algorithm == RefineAlgorithm::lbfgs && initial.pieces.size() > 1 &&
      options.anchor.value_or(0.0) == 0 && !options.fix_alpha && options.normalization == Normalization::trace) {
    std::vector<bool> kept = options.keep;
    if (kept.empty() && options.keep_chosen_standardized) kept = standardized_by_choice(initial);
    check_keep_flags(kept, initial.pieces.size());
    kept.resize(initial.pieces.size(), false);
    bool equal_weights = false;
    for (std::size_t k = 0; k < kept.size(); ++k)
      if (!(initial.pieces[k].alpha > 0)) equal_weights = true;
    if (!equal_weights && std::find(kept.begin(), kept.end(), false) != kept.end())
      return refine_by_piece(initial, *loo, options, kept, progress);
  }
  RefineResult first = refine_once(initial, cost, options, progress);
  if (!options.rechoose_kernel.value_or(kernels_chosen(initial)) || !loo || first.ended_worse) return first;
  std::vector<KernelSwitch> switches;
  const Metric rechosen = loo->rechoose_kernels(first.metric, first.kept, options.ridge_candidates, switches);
  first.step.kernel_rechoice = switches;
  if (switches.empty()) {
    recorded(first.metric, first.step);
    return first;
  }
  // The switched pieces' search again, from the rechosen metric (the others start at
  // their optimum and stay there: the cost is a sum over pieces).
  const LooCost second_cost(*loo, rechosen);
  RefineOptions again = options;
  again.rechoose_kernel = false;
  again.keep = first.kept.empty() ? std::vector<bool>(initial.pieces.size(), false) : first.kept;
  RefineResult second = refine_once(RecordedMetric(rechosen), second_cost, again, progress);
  if (second.ended_worse || !(second.final_cost <= first.final_cost)) {
    first.step.kernel_rechoice_kept = second.final_cost;
    recorded(first.metric, first.step);
    return first;
  }
  RefineResult out = std::move(second);
  out.initial_cost = first.initial_cost;
  out.initial_piece_costs = first.initial_piece_costs;
  out.search.evaluations += first.search.evaluations;
  out.search.notes.insert(out.search.notes.begin(), first.search.notes.begin(), first.search.notes.end());
  // One learning curve: the second search's rows continue the first's counts (its
  // first row right after the first search's last, whether the algorithm counts its
  // iterations from 0 or, as lbfgs, from 1).
  const int iterations = first.log.empty() || out.log.empty()
                             ? 0
                             : first.log.back().search.iteration + 1 - out.log.front().search.iteration;
  for (RefineLogRow& row : out.log) {
    row.search.iteration += iterations;
    row.search.evaluations += first.search.evaluations;
  }
  first.log.insert(first.log.end(), out.log.begin(), out.log.end());
  out.log = std::move(first.log);
  out.kept = first.kept;
  out.step = std::move(first.step);
  out.step.final_cost = out.final_cost;
  out.step.evaluations = out.search.evaluations;
  out.step.converged = out.search.converged;
  out.step.stopped_by = out.search.stopped_by;
  out.step.gradient_norm = out.search.gradient_norm;
  out.step.gradient_tolerance = out.search.gradient_tolerance;
  recorded(out.metric, out.step);
  return out;
}

namespace {

// The lbfgs search's parameters of piece `k` of `metric` alone (Cholesky factor of A),
// with the piece's loo cost and its gradient in them.
struct PieceProblem {
  Metric one;
  MetricParameters params;
  PieceProblem(const Metric& metric, std::size_t k)
      : one(piece_alone(metric, k)), params(one, Normalization::trace, false, Parameterization::cholesky) {}
  static Metric piece_alone(const Metric& metric, std::size_t k) {
    Metric m = metric;
    m.pieces = {metric.pieces[k]};
    return m;
  }
  double gradient(const LooCost& cost, const Eigen::VectorXd& theta, Eigen::VectorXd& grad) const {
    std::vector<Eigen::MatrixXd> d_a;
    const double c = cost.evaluate(params.effective(theta), &d_a);
    grad = params.chain(theta, d_a, {});
    return c;
  }
  double value(const LooCost& cost, const Eigen::VectorXd& theta) const {
    return cost.evaluate(params.effective(theta), nullptr);
  }
};

// H^-1 of the whole set's loo cost of one piece at theta, its Hessian taken by central
// differences of the analytic gradient (steps of 1e-4 of each parameter's scale), made
// symmetric, and positive definite by taking each eigenvalue's magnitude, floored at
// 1e-8 of the largest.
Eigen::MatrixXd inverse_curvature(const PieceProblem& problem, const LooCost& cost, const Eigen::VectorXd& theta) {
  const Eigen::Index p = theta.size();
  const double scale = std::max(theta.norm() / std::sqrt(static_cast<double>(p)), 1e-300);
  Eigen::MatrixXd h(p, p);
  Eigen::VectorXd plus, minus;
  for (Eigen::Index i = 0; i < p; ++i) {
    const double step = 1e-4 * std::max(std::fabs(theta(i)), scale);
    Eigen::VectorXd t = theta;
    t(i) += step;
    problem.gradient(cost, t, plus);
    t(i) = theta(i) - step;
    problem.gradient(cost, t, minus);
    h.col(i) = (plus - minus) / (2 * step);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (h + h.transpose()));
  Eigen::VectorXd values = eig.eigenvalues().cwiseAbs();
  const double floor = std::max(1e-8 * values.maxCoeff(), 1e-300);
  for (Eigen::Index i = 0; i < p; ++i) values(i) = 1 / std::max(values(i), floor);
  return eig.eigenvectors() * values.asDiagonal() * eig.eigenvectors().transpose();
}

// A fold's piece by one Newton step on the fold's cost from the whole set's optimum:
// theta - H^-1 g, halved up to four times until the fold's cost is lower; else theta.
Eigen::VectorXd newton_fold(const PieceProblem& problem, const LooCost& fold, const Eigen::VectorXd& theta,
                            const Eigen::MatrixXd& inverse) {
  Eigen::VectorXd grad;
  const double at = problem.gradient(fold, theta, grad);
  Eigen::VectorXd step = -(inverse * grad);
  for (int halving = 0; halving < 5; ++halving, step /= 2) {
    const Eigen::VectorXd next = theta + step;
    if (problem.value(fold, next) < at) return next;
  }
  return theta;
}

}  // namespace

NestedCheck nested_check(const DmpSet& set, const RecordedMetric& initial, const RefineOptions& options,
                         const RecordedMetric* start) {
  const std::size_t n = set.dmps.size();
  if (n < 3) throw UsageError("the nested leave-one-out needs at least three demonstrations");
  // The demonstrations rolled out once: without orientation groups a fold's rollouts
  // are the whole set's less one demonstration's columns, then its bound parts removed
  // as loo_rollouts does (bit for bit the same); with them, each fold rolls out its own.
  const std::size_t nodes = loo_nodes(initial.duration);
  const NormalizedRollouts raw = normalized_rollouts(set, nodes);
  const bool shared = raw.group_rows.empty();
  NormalizedRollouts whole = raw;
  remove_bound_parts(set, initial.bindings, whole);
  const auto outer = std::make_shared<const LeaveOneOut>(set, std::move(whole), initial.duration);
  const std::vector<double> before = outer->demo_rmse(initial);
  // The folds are independent, each on its own slot: on any number of threads the
  // same metrics, and the first failing fold's error.
  std::vector<Metric> refined(n);
  RefineOptions fold_options = options;
  fold_options.search.threads = 1;
  // Warm-started, a fold keeps the kernels its start has (the whole set's choice after
  // refinement) and refines their matrices and bandwidths: the kernel rechoice's
  // bandwidth scans were most of a fold's time.
  if (start) fold_options.rechoose_kernel = false;
  const RecordedMetric& from = start ? *start : initial;
  // The Newton folds: the pieces the whole set's refinement searched, each with the
  // inverse curvature of the whole set's cost at its optimum.
  const bool newton = start && options.nested_folds == NestedFolds::newton;
  std::vector<std::size_t> searched;
  std::vector<PieceProblem> problems;
  std::vector<Eigen::MatrixXd> inverses;
  if (newton) {
    std::vector<bool> kept = options.keep;
    if (kept.empty() && options.keep_chosen_standardized) kept = standardized_by_choice(initial);
    kept.resize(initial.pieces.size(), false);
    const LooCost full(outer, from);
    for (std::size_t k = 0; k < from.pieces.size(); ++k)
      if (!kept[k] && from.pieces[k].alpha > 0) searched.push_back(k);
    problems.reserve(searched.size());
    for (std::size_t k : searched) problems.emplace_back(from, k);
    inverses.resize(searched.size());
    parallel_for(searched.size(), options.search.threads, [&](std::size_t s) {
      const PieceProblem& problem = problems[s];
      inverses[s] = inverse_curvature(problem, LooCost(full, searched[s]), problem.params.initial());
    });
  }
  // Each fold's cost, under the kernels of the metric it starts from: made once, for
  // the Newton folds and, when they are not decisive, the searches.
  std::vector<std::optional<LooCost>> inner(n);
  parallel_for(n, options.search.threads, [&](std::size_t j) {
    DmpSet others = set;
    others.dmps.erase(others.dmps.begin() + static_cast<std::ptrdiff_t>(j));
    if (shared) {
      NormalizedRollouts r = without_demo(raw, static_cast<Eigen::Index>(j));
      remove_bound_parts(others, initial.bindings, r);
      inner[j].emplace(std::make_shared<const LeaveOneOut>(others, std::move(r), initial.duration), from);
    } else {
      inner[j].emplace(others, from);
    }
  });
  auto judged = [&](const std::vector<Metric>& refined, const char* folds_by) {
    NestedCheck check;
    check.folds_by = folds_by;
    for (std::size_t j = 0; j < n; ++j) {
      const double after = outer->demo_rmse(refined[j])[j];
      check.initial_error += before[j] * before[j];
      check.refined_error += after * after;
      ++check.folds;
    }
    check.initial_error /= static_cast<double>(n);
    check.refined_error /= static_cast<double>(n);
    return check;
  };
  auto searched_folds = [&](const char* folds_by) {
    parallel_for(n, options.search.threads,
                 [&](std::size_t j) { refined[j] = refine_metric(from, *inner[j], fold_options).metric; });
    return judged(refined, folds_by);
  };
  if (!newton) return searched_folds(start ? "search" : "cold search");
  parallel_for(n, options.search.threads, [&](std::size_t j) {
    Metric fold = from;
    for (std::size_t s = 0; s < searched.size(); ++s) {
      const PieceProblem& problem = problems[s];
      const Eigen::VectorXd theta =
          newton_fold(problem, LooCost(*inner[j], searched[s]), problem.params.initial(), inverses[s]);
      fold.pieces[searched[s]] = problem.params.decode(theta).pieces.front();
    }
    refined[j] = std::move(fold);
  });
  const NestedCheck check = judged(refined, "newton");
  // Newton's folds move less far than their searches (an optimistic refined error):
  // a margin below options.nested_newton_margin is decided by the searches.
  if (check.refined_better() && check.refined_error * options.nested_newton_margin > check.initial_error)
    return searched_folds("newton, then search");
  return check;
}

CheckedRefinement refine_checked(const DmpSet& set, const RecordedMetric& initial, const MetricCost& cost,
                                 const RefineOptions& options, bool nested, const SearchProgress& progress,
                                 const std::function<void()>& checking) {
  CheckedRefinement out;
  out.result = refine_metric(initial, cost, options, progress);
  out.metric = out.result.metric;
  const std::vector<bool>& kept = out.result.kept;
  out.all_kept = !kept.empty() && std::all_of(kept.begin(), kept.end(), [](bool k) { return k; });
  if (nested && cost.name() == "loo" && options.algorithm == RefineAlgorithm::lbfgs && !out.all_kept &&
      set.dmps.size() <= nested_check_limit && set.dmps.size() >= 3) {
    if (checking) checking();
    out.nested = nested_check(set, initial, options, options.nested_warm_start ? &out.result.metric : nullptr);
    RefineStep step = out.result.step;
    step.nested = out.nested;
    if (!out.nested->refined_better()) out.metric = initial;
    recorded(out.metric, step);
  }
  return out;
}

}  // namespace tsm
