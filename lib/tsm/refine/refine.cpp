// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/refine/refine.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/metric/bindings.hpp"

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
  step.gradient_norm = result.search.gradient_norm;
  step.gradient_tolerance = result.search.gradient_tolerance;
  step.kept = result.kept;
  step.initial = initial.provenance;
  recorded(result.metric, step);
  return result;
}

}  // namespace

RefineResult refine_metric(const RecordedMetric& initial, const MetricCost& cost, const RefineOptions& options,
                           const SearchProgress& progress) {
  RefineResult first = refine_once(initial, cost, options, progress);
  const auto* loo = dynamic_cast<const LooCost*>(&cost);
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
  // One learning curve: the second search's rows continue the first's counts.
  const int iterations = first.log.empty() ? 0 : first.log.back().search.iteration + 1;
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
  out.step.gradient_norm = out.search.gradient_norm;
  out.step.gradient_tolerance = out.search.gradient_tolerance;
  recorded(out.metric, out.step);
  return out;
}

NestedCheck nested_check(const DmpSet& set, const RecordedMetric& initial, const RefineOptions& options) {
  const std::size_t n = set.dmps.size();
  if (n < 3) throw UsageError("the nested leave-one-out needs at least three demonstrations");
  const LeaveOneOut outer(set, loo_rollouts(set, loo_nodes(initial.duration), initial.bindings), initial.duration);
  const std::vector<double> before = outer.demo_rmse(initial);
  NestedCheck check;
  for (std::size_t j = 0; j < n; ++j) {
    DmpSet others = set;
    others.dmps.erase(others.dmps.begin() + static_cast<std::ptrdiff_t>(j));
    const LooCost inner(others, initial);
    const Metric refined = refine_metric(initial, inner, options).metric;
    const double after = outer.demo_rmse(refined)[j];
    check.initial_error += before[j] * before[j];
    check.refined_error += after * after;
    ++check.folds;
  }
  check.initial_error /= static_cast<double>(n);
  check.refined_error /= static_cast<double>(n);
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
    out.nested = nested_check(set, initial, options);
    RefineStep step = out.result.step;
    step.nested = out.nested;
    if (!out.nested->refined_better()) out.metric = initial;
    recorded(out.metric, step);
  }
  return out;
}

}  // namespace tsm
