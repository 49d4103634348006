// SPDX-License-Identifier: BSD-3-Clause
// metric-refine: refine a metric by policy search or by L-BFGS on the leave-one-out cost.

#include <algorithm>
#include <chrono>
#include <optional>

#include "refine_cli.hpp"
#include "tool.hpp"
#include "tsm/formats/logs.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/sim/task.hpp"

int main(int argc, char** argv) {
  tsm::tool::App app("metric-refine",
      "Refines a metric (from metric-init) by policy search (PoWER, PI^2, PGPE, CMA-ES) or by L-BFGS on the exact "
      "gradient of the leave-one-out cost. Default algorithm: lbfgs for the loo cost, cmaes for the others.",
      "metric-refine dmps.json --metric init.json -o refined.json --algorithm cmaes --seed 3 --log curve.csv");
  std::string dmps, metric_path, output = "-", log_path;
  tsm::tool::RefineCli refine_cli;
  bool quiet = false, no_nested = false, nested_cold = false;
  app.add_option("DMPS", dmps, "DMP set (from dmp-fit)")->required();
  app.add_option("--metric", metric_path, "the metric to refine")->required();
  app.add_option("-o,--output", output, "refined metric to write (JSON), - for stdout")->capture_default_str();
  refine_cli.add_to(app);
  app.add_option("--log", log_path, "learning curve CSV");
  app.add_flag("--no-nested", no_nested,
               "lbfgs on loo, up to 64 demonstrations: keep the refined metric even when a nested leave-one-out "
               "finds the initial one generalizes better");
  app.add_flag("--nested-cold", nested_cold,
               "start each fold of the nested check from the initial metric, not from the refined one and its "
               "kernels (slower: a fold's search then goes the whole way, and chooses the kernels again)")
      ->excludes(app.get_option("--no-nested"));
  std::string nested_folds = "newton";
  app.add_option("--nested-folds", nested_folds,
                 "how a warm-started fold of the nested check reaches its metric: newton (one Newton step from the "
                 "refined metric, with the whole set's Hessian) or search (the fold's own L-BFGS search)")
      ->capture_default_str()
      ->excludes(app.get_option("--no-nested"))
      ->excludes(app.get_option("--nested-cold"));
  bool verbose = false;
  app.add_flag("-q,--quiet", quiet, "no progress and no summary on stderr");
  app.add_flag("-v,--verbose", verbose, "also print the decisions: the algorithm and why, kernel rechoice, the nested check")
      ->excludes(app.get_option("--quiet"));
  tsm::tool::Progress progress;
  progress.add_to(app);

  return tsm::tool::run(app, argc, argv, [&] {
    tsm::tool::require_one_stdin({{"DMPS", dmps}, {"--metric", metric_path}});
    tsm::require_distinct_outputs({{"-o", output}, {"--log", log_path}});
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    tsm::require_queries(set, dmps);
    const tsm::RecordedMetric initial = tsm::load_metric(metric_path);
    tsm::require_same_queries(initial, set.query_names, metric_path);
    const std::unique_ptr<tsm::MetricCost> cost = tsm::make_cost(refine_cli.cost(set), set, initial);
    tsm::RefineOptions options = refine_cli.refine(cost->differentiable());
    options.log_piece_costs = !log_path.empty();
    options.nested_warm_start = !nested_cold;
    const std::optional<tsm::NestedFolds> folds = tsm::nested_fold_names.find(nested_folds);
    if (!folds)
      throw tsm::UsageError("unknown --nested-folds \"" + tsm::excerpt(nested_folds) + "\", expected " +
                            tsm::nested_fold_names.list());
    options.nested_folds = *folds;

    // Said before the work: when every piece is one that metric-init chose standardized
    // by nested leave-one-out, and kept as such, there is nothing to refine.
    std::vector<bool> keeping = options.keep_chosen_standardized && cost->name() == "loo"
                                    ? tsm::standardized_by_choice(initial) : std::vector<bool>{};
    keeping.resize(initial.pieces.size(), false);
    bool all_equal = true;
    for (std::size_t k = 0; k < initial.pieces.size(); ++k) {
      const bool equal = !(initial.pieces[k].alpha > 0);
      all_equal = all_equal && equal;
      keeping[k] = keeping[k] || equal;
    }
    if (!quiet && all_equal)
      tsm::tool::note("metric-refine: nothing to refine: every piece has alpha 0 (every demonstration weighs the "
                      "same: metric-init's choice where the trajectories are identical)");
    else if (!quiet && std::all_of(keeping.begin(), keeping.end(), [](bool k) { return k; }))
      tsm::tool::note("metric-refine: nothing to refine: metric-init chose every piece's standardized matrix by "
                      "nested leave-one-out, and those are kept as they are; --refine-all refines them");
    progress.start("metric-refine", quiet);
    const auto started = std::chrono::steady_clock::now();
    const tsm::CheckedRefinement checked = tsm::refine_checked(
        set, initial, *cost, options, !no_nested,
        [&](const tsm::SearchLogRow& row) {
          progress("iteration " + std::to_string(row.iteration + 1) + ", " + std::to_string(row.evaluations) +
                   " evaluations, best " + tsm::tool::num(row.best_cost));
        },
        [&] {
          progress.done();
          progress("nested leave-one-out, " + std::to_string(set.dmps.size()) + " folds");
        });
    progress.done();
    const tsm::RefineResult& result = checked.result;
    tsm::RecordedMetric chosen = checked.metric;
    tsm::tool::calibrate_band("metric-refine", set, chosen, quiet);
    const std::optional<tsm::NestedCheck>& nested = checked.nested;
    const bool all_kept = checked.all_kept;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    tsm::OutputFiles outputs;
    if (!log_path.empty()) outputs.add(log_path, tsm::format_refine_log(result));
    outputs.add(output, tsm::to_json_text(tsm::metric_to_json(chosen)));
    outputs.commit();
    for (const std::string& note : result.search.notes) tsm::tool::note("metric-refine: note: " + note);
    if (quiet) return;
    using tsm::tool::num;
    if (verbose) {
      tsm::tool::note("metric-refine: algorithm " + tsm::algorithm_name(options.algorithm) +
                      (refine_cli.algorithm_given() ? " (given)"
                       : cost->differentiable()     ? " (the default for a differentiable cost)"
                                                    : " (the default for a cost without gradient)") +
                      ", at most " + std::to_string(options.search.iterations) + " iterations");
      if (options.rechoose_kernel.value_or(tsm::kernels_chosen(initial)) && cost->differentiable())
        tsm::tool::note("metric-refine: each piece's kernel and ridge chosen again at its refined matrix "
                        "(metric-init chose the initial ones)");
      if (!nested && !all_kept)
        tsm::tool::note(no_nested ? "metric-refine: no nested check (--no-nested)"
                                  : "metric-refine: no nested check (it needs lbfgs on the loo cost and 3 to " +
                                    std::to_string(tsm::nested_check_limit) + " demonstrations)");
    }
    tsm::tool::note("metric-refine: " + tsm::algorithm_name(options.algorithm) + " on the " + cost->name() +
                    " cost: " + num(result.initial_cost) + " -> " + num(result.final_cost) + " (" +
                    (result.initial_cost > 0 ? tsm::tool::percent((result.final_cost - result.initial_cost) / result.initial_cost)
                                             : std::string("no error to lower")) + "), " +
                    std::to_string(result.search.evaluations) + " cost evaluations, " + num(seconds) + " s");
    if (all_kept) {
      tsm::tool::note("metric-refine: every piece kept as it was: nothing to refine");
    } else if (options.algorithm == tsm::RefineAlgorithm::lbfgs) {
      const tsm::SearchOptions& so = options.search;
      const std::string& by = result.search.stopped_by;
      tsm::tool::note("metric-refine: gradient norm " + num(result.search.gradient_norm) + " (tolerance " +
                      num(result.search.gradient_tolerance) + "): " +
                      (result.search.converged ? std::string("converged")
                       : by == "relative change"
                           ? "not converged; stopped by the relative change (the cost fell by less than " +
                                 num(so.change) + " over " + std::to_string(so.change_iterations) + " iterations)"
                       : by == "iterations" ? "not converged; stopped by the iteration bound (" +
                                                  std::to_string(so.iterations) + ")"
                                            : "not converged; stopped by the " + by));
    }
    if (nested)
      tsm::tool::note("metric-refine: nested leave-one-out over " + std::to_string(nested->folds) + " folds (" +
                      nested->folds_by + "): " +
                      num(nested->initial_error) + " initial, " + num(nested->refined_error) + " refined: kept the " +
                      (nested->refined_better() ? "refined" : "initial") + " metric");
    for (std::size_t k = 0; k < result.final_piece_costs.size(); ++k) {
      const bool kept = k < result.kept.size() && result.kept[k];
      const bool equal = k < result.equal_weights.size() && result.equal_weights[k];
      tsm::tool::note("  piece " + std::to_string(k) + ": cost " + num(result.initial_piece_costs[k]) + " -> " +
                      num(result.final_piece_costs[k]) +
                      (equal  ? " (kept: alpha 0, every demonstration weighs the same there, as metric-init chose "
                                "where every trajectory is identical; give it a positive alpha to refine it)"
                       : kept ? " (kept: metric-init chose its standardized matrix by nested leave-one-out; "
                                "--refine-all refines it)"
                            : ""));
    }
  });
}
