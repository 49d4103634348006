// SPDX-License-Identifier: BSD-3-Clause
// metric-refine: refine a metric by policy search or by L-BFGS on the leave-one-out cost.

#include <algorithm>
#include <chrono>
#include <optional>
#include <cstdio>

#include "refine_cli.hpp"
#include "tool.hpp"
#include "tsm/dmp/dmp_set_io.hpp"
#include "tsm/io/errors.hpp"
#include "tsm/io/text.hpp"
#include "tsm/learn/refine.hpp"
#include "tsm/sim/task.hpp"

int main(int argc, char** argv) {
  CLI::App app("", "metric-refine");
  tsm::tool::describe(
      app,
      "Refines a metric (from metric-init) by policy search (PoWER, PI^2, PGPE, CMA-ES) or by L-BFGS on the exact "
      "gradient of the leave-one-out cost. Default algorithm: lbfgs for the loo cost, cmaes for the others.",
      "metric-refine dmps.json --metric init.json -o refined.json --algorithm cmaes --seed 3 --log curve.csv");
  std::string dmps, metric_path, output = "-", log_path;
  tsm::tool::RefineCli refine_cli;
  bool quiet = false, no_nested = false;
  app.add_option("DMPS", dmps, "DMP set (from dmp-fit)")->required();
  app.add_option("--metric", metric_path, "the metric to refine")->required();
  app.add_option("-o,--output", output, "refined metric to write (JSON), - for stdout")->capture_default_str();
  refine_cli.add_to(app);
  app.add_option("--log", log_path, "learning curve CSV");
  app.add_flag("--no-nested", no_nested,
               "lbfgs on loo, up to 64 demonstrations: keep the refined metric even when a nested leave-one-out "
               "finds the initial one generalizes better");
  app.add_flag("-q,--quiet", quiet, "no progress and no summary on stderr");
  tsm::tool::Progress progress;
  progress.add_to(app);

  return tsm::tool::run(app, argc, argv, [&] {
    tsm::require_distinct_outputs({{"-o", output}, {"--log", log_path}});
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    const tsm::Metric initial = tsm::load_metric(metric_path);
    tsm::require_same_queries(initial, set.query_names, metric_path);
    const std::unique_ptr<tsm::MetricCost> cost = tsm::make_cost(refine_cli.cost(set), set, initial);
    tsm::RefineOptions options = refine_cli.refine(cost->differentiable());
    options.log_piece_costs = !log_path.empty();

    progress.start("metric-refine", quiet);
    const auto started = std::chrono::steady_clock::now();
    const tsm::CheckedRefinement checked = tsm::refine_checked(
        set, initial, *cost, options, !no_nested,
        [&](const tsm::SearchLogRow& row) {
          char text[128];
          std::snprintf(text, sizeof text, "iteration %d, %ld evaluations, best %.6g", row.iteration + 1,
                        row.evaluations, row.best_cost);
          progress(text);
        },
        [&] {
          progress.done();
          progress("nested leave-one-out, " + std::to_string(set.dmps.size()) + " folds");
        });
    progress.done();
    const tsm::RefineResult& result = checked.result;
    const tsm::Metric& chosen = checked.metric;
    const std::optional<tsm::NestedCheck>& nested = checked.nested;
    const bool all_kept = checked.all_kept;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    tsm::OutputFiles outputs;
    if (!log_path.empty()) outputs.add(log_path, tsm::format_refine_log(result));
    outputs.add(output, tsm::to_json_text(tsm::metric_to_json(chosen)));
    outputs.commit();
    for (const std::string& note : result.search.notes) tsm::tool::note("metric-refine: note: " + note);
    if (quiet) return;
    char line[512];
    std::snprintf(line, sizeof line,
                  "metric-refine: %s on the %s cost: %.6g -> %.6g (%.2f %%), %ld cost evaluations, %.3f s",
                  tsm::algorithm_name(options.algorithm).c_str(), cost->name().c_str(), result.initial_cost,
                  result.final_cost, 100 * (result.final_cost - result.initial_cost) / result.initial_cost,
                  result.search.evaluations, seconds);
    tsm::tool::note(line);
    if (all_kept) {
      tsm::tool::note("metric-refine: every piece kept as it was: nothing to refine");
    } else if (options.algorithm == tsm::RefineAlgorithm::lbfgs) {
      std::snprintf(line, sizeof line, "metric-refine: gradient norm %.3g (tolerance %.3g): %s", result.search.gradient_norm,
                    result.search.gradient_tolerance, result.search.converged ? "converged" : "not converged");
      tsm::tool::note(line);
    }
    if (nested) {
      std::snprintf(line, sizeof line,
                    "metric-refine: nested leave-one-out over %d folds: %.6g initial, %.6g refined: kept the %s metric",
                    nested->folds, nested->initial_error, nested->refined_error,
                    nested->refined_better() ? "refined" : "initial");
      tsm::tool::note(line);
    }
    for (std::size_t k = 0; k < result.final_piece_costs.size(); ++k) {
      const bool kept = k < result.kept.size() && result.kept[k];
      std::snprintf(line, sizeof line, "  piece %zu: cost %.6g -> %.6g%s", k, result.initial_piece_costs[k],
                    result.final_piece_costs[k],
                    kept ? " (kept: metric-init chose its standardized matrix by nested leave-one-out; "
                           "--refine-all refines it)"
                         : "");
      tsm::tool::note(line);
    }
  });
}
