// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// metric-refine: the MDS metric refined by policy search (paper II.C) or, for the
// leave-one-out cost, by L-BFGS on its exact gradient.
//
// The objective is the cost plus an anchoring penalty,
//
//   J(theta) = C(theta) + anchor * C(theta_0) * sum_k ||N_k(theta) - N_k(theta_0)||_F^2,
//
// N_k the normalized matrices and theta_0 the initial metric. Where a query variable
// does not matter in a piece the cost is flat along it, and without the penalty an
// optimizer may leave that part of M anywhere (and segmentation would then compare
// noise); with it, flat directions stay at metric-init's values. It is scaled by the
// initial cost so that `anchor` does not depend on the cost's units. It is needed
// where the parameters have flat directions of their own and the search is random:
// the default is 0.01 for the policy searches and 0 for lbfgs on the Cholesky
// parameterization, which has none, and whose gradient steps do not move along what
// the cost cannot see.
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tsm/base/names.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/optimizers.hpp"
#include "tsm/refine/parameters.hpp"
#include "tsm/metric/bandwidth.hpp"
#include "tsm/metric/provenance.hpp"

namespace tsm {

enum class RefineAlgorithm { power, pi2, pg, cmaes, lbfgs };
inline constexpr NameTable<RefineAlgorithm, 5> algorithm_names{{{{RefineAlgorithm::power, "power"},
                                                                 {RefineAlgorithm::pi2, "pi2"},
                                                                 {RefineAlgorithm::pg, "pg"},
                                                                 {RefineAlgorithm::cmaes, "cmaes"},
                                                                 {RefineAlgorithm::lbfgs, "lbfgs"}}}};
RefineAlgorithm algorithm_from_name(const std::string& name);  // UsageError otherwise
std::string algorithm_name(RefineAlgorithm algorithm);

// A warm-started fold of the nested check (nested_check), from the whole set's
// refined metric theta* (each searched piece's Cholesky parameters):
//  - newton: one Newton step on the fold's loo cost, theta* - H^-1 g_j, with g_j the
//    fold's gradient at theta* and H the whole set's Hessian there (central differences
//    of the analytic gradient, once for all folds; eigenvalues by magnitude, floored at
//    1e-8 of the largest), halved up to four times until the fold's cost is lower
//    (else theta*): the approximate leave-one-out of influence functions, one gradient
//    a fold and piece instead of a search. It moves a fold less far than its search
//    does, so its refined error is optimistic: when it finds the refined metric better
//    by less than a factor RefineOptions::nested_newton_margin, the folds are searched
//    and decide;
//  - search: the fold's own L-BFGS search from theta*.
enum class NestedFolds { newton, search };
inline constexpr NameTable<NestedFolds, 2> nested_fold_names{
    {{{NestedFolds::newton, "newton"}, {NestedFolds::search, "search"}}}};

struct RefineOptions {
  RefineAlgorithm algorithm = RefineAlgorithm::lbfgs;
  SearchOptions search;
  Normalization normalization = Normalization::trace;
  bool fix_alpha = false;
  std::optional<double> anchor;  // unset: 0.01, and 0 for lbfgs with the Cholesky parameterization
  // Pieces kept as they are, one flag per piece of the initial metric. Empty (the
  // default): with keep_chosen_standardized and the loo cost, the pieces whose matrix
  // metric-init's nested leave-one-out chose to be the standardized one
  // (standardized_by_choice). That choice found no learned matrix that generalizes
  // better on data it did not see; refining the matrix on the leave-one-out alone
  // would undo it where the leave-one-out is blind: on a grid of demonstrations
  // (the paper task's 5 x 3) a direction of the grid can make every held-out
  // demonstration exact while queries between the grid lines are not (the paper task,
  // t > 3: leave-one-out 0.0013 -> 6e-7, held-out RMSE 0.00066 -> 0.015). The loo cost
  // is a sum over pieces, so a kept piece leaves the others' optimum as it was; for the
  // task costs the kept pieces are restored after the search.
  std::vector<bool> keep;
  bool keep_chosen_standardized = true;
  // The learning curve's per-piece costs (RefineLogRow::piece_costs): one more cost
  // evaluation per logged iteration, so only when asked (metric-refine --log).
  bool log_piece_costs = false;
  // The loo cost: after the search, each piece's kernel and ridge chosen again at its
  // refined matrix (LooCost::rechoose_kernels, from ridge_candidates), and the metric
  // refined again from there when a piece switched. Unset: when metric-init chose the
  // initial metric's kernels (kernels_chosen: its --kernel loo, the default).
  std::optional<bool> rechoose_kernel;
  std::vector<double> ridge_candidates = default_ridge_candidates;
  // The nested check's folds (refine_checked): each refines from the metric the whole
  // set's refinement reached (warm) or from the initial metric (cold). They run on
  // search.threads threads; the check's numbers do not depend on how many.
  bool nested_warm_start = true;
  // How a warm-started fold reaches its metric (nested_check).
  NestedFolds nested_folds = NestedFolds::newton;
  // newton: the searches decide when the refined metric's nested error is not below
  // the initial one's by this factor (NestedFolds).
  double nested_newton_margin = 2;
  // L-BFGS on the loo cost without an anchor (the default): one search per piece, each
  // on that piece's cost alone (refine_metric). The cost is a sum over pieces, each
  // with its own parameters, so the minimum is the same; a joint search of many pieces
  // of different curvature crawls, and every one of its evaluations costs all pieces.
  // Off: one search of all pieces at once (the form before; a piece of alpha 0 also
  // makes the search joint).
  bool by_piece = true;
};

// The defaults of metric-refine, segment's relearning and the Python module: L-BFGS
// on a differentiable cost (the loo), else CMA-ES; 500 iterations for L-BFGS (its
// stopping rule usually ends it first), else 50 updates.
RefineAlgorithm default_algorithm(bool differentiable_cost);
int default_iterations(RefineAlgorithm algorithm);

// UsageError unless `keep` is empty or one flag per piece of a metric of `pieces`.
void check_keep_flags(const std::vector<bool>& keep, std::size_t pieces);

// The leave-one-out refinement judged on data it did not see (nested leave-one-out):
// for each demonstration j, `initial` is refined on the leave-one-out cost of the
// others (from `start` when given: the whole set's refinement, so that a fold moves
// only as far as leaving j out moves the optimum, and keeps its kernels: no kernel
// rechoice in the folds; there by options.nested_folds, NestedFolds), and j is
// blended from the others under the result; the mean over j of its
// squared error (over all nodes, per sample) is compared with the same under
// `initial`. With few demonstrations a refinement fits the cost it minimizes;
// metric-refine (lbfgs on loo) keeps the initial metric when the refined one does not
// do better here.
struct NestedCheck {
  double initial_error = 0, refined_error = 0;  // mean squared error per sample over the folds
  int folds = 0;
  std::string folds_by = "search";  // how the folds' metrics were reached: newton, search, cold search, newton, then search
  bool refined_better() const { return std::isfinite(refined_error) && refined_error < initial_error; }
};
constexpr std::size_t nested_check_limit = 64;  // demonstrations; above, metric-refine does not check
// metric-refine's account of a refinement (the metric file's record: made_by
// metric-refine): what was searched, how, and what came of it.
struct RefineStep : ProvenanceStep {
  RefineAlgorithm algorithm = RefineAlgorithm::lbfgs;
  std::string cost;                    // the cost's name
  double initial_cost = 0, final_cost = 0;
  long evaluations = 0;
  bool kept_initial = false;           // the refined metric scored worse when evaluated again
  double anchor = 0;                   // the anchoring weight used
  bool cholesky = false;               // the parameterization: Cholesky factors, else Z and log alpha
  Normalization normalization = Normalization::trace;
  bool fix_alpha = false;
  SearchOptions search;                // the policy searches' settings (seed, iterations, rollouts, sigma)
  bool converged = false;              // lbfgs: the gradient test passed (norm and tolerance below)
  std::string stopped_by;              // lbfgs: the criterion that ended the search (SearchResult::stopped_by)
  bool by_piece = false;               // one search per piece (RefineOptions::by_piece); stopped_by the weakest
  double gradient_norm = -1, gradient_tolerance = -1;
  std::vector<bool> kept;              // the pieces kept as they were (empty: none)
  MetricProvenance initial;            // how the initial metric was made
  // The loo cost's second choice of kernels at the refined matrix (rechoose_kernel):
  // the switches made, and when the search after them did not do better, its cost.
  std::optional<std::vector<KernelSwitch>> kernel_rechoice;
  std::optional<double> kernel_rechoice_kept;
  std::optional<NestedCheck> nested;   // refine_checked's nested leave-one-out
};

struct RefineLogRow {
  SearchLogRow search;
  std::vector<double> piece_costs;  // of the best metric so far (loo only; with log_piece_costs)
};

struct RefineResult {
  RecordedMetric metric;  // with its provenance: `step`, the initial one inside
  RefineStep step;
  std::vector<RefineLogRow> log;  // one row per iteration; with every piece kept, the initial metric's alone
  SearchResult search;
  double initial_cost = 0, final_cost = 0;     // the cost without the penalty
  std::vector<double> initial_piece_costs, final_piece_costs;
  std::vector<bool> kept;  // the pieces kept as they were (empty: none)
  // Among them, the pieces of alpha 0 (every demonstration weighs the same there; empty:
  // none): a search has no log alpha to start them from.
  std::vector<bool> equal_weights;
  // The search's best scored worse than the initial metric when evaluated again (a
  // noisy cost): `metric` is then the initial one, and search.notes says so.
  bool ended_worse = false;
};

// The initial metric's provenance says which pieces keep_chosen_standardized keeps and
// whether the kernels are chosen again (rechoose_kernel unset); a metric without one
// (RecordedMetric(metric)) has neither.
RefineResult refine_metric(const RecordedMetric& initial, const MetricCost& cost, const RefineOptions& options,
                           const SearchProgress& progress = {});

NestedCheck nested_check(const DmpSet& set, const RecordedMetric& initial, const RefineOptions& options,
                         const RecordedMetric* start = nullptr);

// metric-refine's whole step: refine_metric, then, with `nested`, on the loo cost with
// L-BFGS, from 3 to nested_check_limit demonstrations and some piece not kept, the
// nested check: when the refined metric does not generalize better on data it did not
// see, the initial one is used (its step's `nested` says which). `checking` is called
// before the nested check starts (it refines once per demonstration).
struct CheckedRefinement {
  RefineResult result;                 // the refinement itself
  RecordedMetric metric;               // the one to use: refined, or the initial one
  std::optional<NestedCheck> nested;
  bool all_kept = false;               // every piece kept as it was: nothing to refine
};
CheckedRefinement refine_checked(const DmpSet& set, const RecordedMetric& initial, const MetricCost& cost,
                                 const RefineOptions& options, bool nested, const SearchProgress& progress = {},
                                 const std::function<void()>& checking = {});

}  // namespace tsm
