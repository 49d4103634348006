// metric-refine: refine a metric by policy search or by L-BFGS on the leave-one-out cost.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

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
  std::string dmps, metric_path, output = "-", algorithm, cost_name = "loo", task_path, queries_path, query_text,
                                 command, log_path, normalization = "trace";
  std::optional<int> iterations;
  tsm::RefineOptions options;
  options.search.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  double timeout = 60;
  bool quiet = false;
  app.add_option("DMPS", dmps, "DMP set (from dmp-fit)")->required();
  app.add_option("--metric", metric_path, "the metric to refine")->required();
  app.add_option("-o,--output", output, "refined metric to write (JSON), - for stdout")->capture_default_str();
  app.add_option("--algorithm", algorithm, "power, pi2, pg, cmaes or lbfgs");
  app.add_option("--cost", cost_name, "loo, truth or task (or give --cost-command)")->capture_default_str();
  app.add_option("--task", task_path, "task file, for the truth and task costs");
  app.add_option("--queries", queries_path, "CSV of queries (columns: the query names) for truth, task and command");
  app.add_option("--query", query_text, "one query, comma-separated (instead of --queries)");
  app.add_option("--cost-command", command, "score each blend by running CMD TRAJ.csv QUERY; the last number it prints");
  app.add_option("--cost-timeout", timeout, "seconds a cost command may take")->capture_default_str();
  app.add_option("--iterations", iterations, "updates (default 50; lbfgs: at most 500 iterations)");
  app.add_option("--rollouts", options.search.rollouts, "rollouts per update")->capture_default_str();
  app.add_option("--sigma", options.search.sigma, "initial exploration per parameter")->capture_default_str();
  app.add_option("--seed", options.search.seed, "seed of the exploration")->capture_default_str();
  app.add_option("--threads", options.search.threads, "threads evaluating rollouts (default: all cores)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--anchor", options.anchor, "weight of the penalty toward the initial metric")->capture_default_str();
  app.add_option("--normalization", normalization, "trace (unit trace) or m00 (the seed authors' M[0][0] = 1)")
      ->capture_default_str();
  app.add_flag("--fix-alpha", options.fix_alpha, "keep each piece's bandwidth (in the chosen normalization)");
  app.add_option("--log", log_path, "learning curve CSV");
  app.add_flag("-q,--quiet", quiet, "no progress and no summary on stderr");

  return tsm::tool::run(app, argc, argv, [&] {
    if (normalization == "trace") options.normalization = tsm::Normalization::trace;
    else if (normalization == "m00") options.normalization = tsm::Normalization::m00;
    else throw tsm::UsageError("--normalization: expected trace or m00");
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    const tsm::Metric initial = tsm::load_metric(metric_path);
    tsm::require_same_queries(initial, set.query_names, metric_path);

    std::vector<Eigen::VectorXd> queries;
    if (!queries_path.empty() && !query_text.empty()) throw tsm::UsageError("give --queries or --query, not both");
    if (!queries_path.empty()) queries = tsm::read_queries(queries_path, set.query_names);
    if (!query_text.empty())
      queries.push_back(tsm::tool::parse_numbers(query_text, "--query", static_cast<Eigen::Index>(set.query_names.size())));
    std::unique_ptr<tsm::MetricCost> cost;
    if (!command.empty()) {
      if (cost_name != "loo") throw tsm::UsageError("--cost-command replaces --cost; give one of them");
      cost = std::make_unique<tsm::CommandCost>(set, command, queries, timeout);
    } else if (cost_name == "loo") {
      cost = std::make_unique<tsm::LooCost>(set, initial);
    } else if (cost_name == "truth" || cost_name == "task") {
      if (task_path.empty()) throw tsm::UsageError("the " + cost_name + " cost needs --task");
      std::shared_ptr<const tsm::SimulatedTask> task = tsm::load_task(task_path);
      if (cost_name == "truth") cost = std::make_unique<tsm::TruthCost>(set, task, queries);
      else cost = std::make_unique<tsm::TaskCost>(set, task, queries);
    } else {
      throw tsm::UsageError("--cost: expected loo, truth or task");
    }
    options.algorithm = algorithm.empty() ? (cost->differentiable() ? tsm::RefineAlgorithm::lbfgs
                                                                    : tsm::RefineAlgorithm::cmaes)
                                          : tsm::algorithm_from_name(algorithm);
    options.search.iterations = iterations.value_or(options.algorithm == tsm::RefineAlgorithm::lbfgs ? 500 : 50);

    const bool show_progress = !quiet && ::isatty(STDERR_FILENO);
    const auto started = std::chrono::steady_clock::now();
    const tsm::RefineResult result = tsm::refine_metric(initial, *cost, options, [&](const tsm::SearchLogRow& row) {
      if (!show_progress) return;
      std::fprintf(stderr, "\rmetric-refine: iteration %d, %ld evaluations, best %.6g   ", row.iteration + 1,
                   row.evaluations, row.best_cost);
      std::fflush(stderr);
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (show_progress) std::fprintf(stderr, "\n");
    if (!log_path.empty()) tsm::write_text_file_atomic(log_path, tsm::format_refine_log(result));
    tsm::write_text_file_atomic(output, tsm::to_json_text(tsm::metric_to_json(result.metric)));
    for (const std::string& note : result.search.notes) tsm::tool::note("metric-refine: note: " + note);
    if (quiet) return;
    char line[512];
    std::snprintf(line, sizeof line,
                  "metric-refine: %s on the %s cost: %.6g -> %.6g (%.2f %%), %ld cost evaluations, %.3f s",
                  tsm::algorithm_name(options.algorithm).c_str(), cost->name().c_str(), result.initial_cost,
                  result.final_cost, 100 * (result.final_cost - result.initial_cost) / result.initial_cost,
                  result.search.evaluations, seconds);
    tsm::tool::note(line);
    if (options.algorithm == tsm::RefineAlgorithm::lbfgs) {
      std::snprintf(line, sizeof line, "metric-refine: gradient norm %.3g (tolerance %.3g): %s", result.search.gradient_norm,
                    result.search.gradient_tolerance, result.search.converged ? "converged" : "not converged");
      tsm::tool::note(line);
    }
    for (std::size_t k = 0; k < result.final_piece_costs.size(); ++k) {
      std::snprintf(line, sizeof line, "  piece %zu: cost %.6g -> %.6g", k, result.initial_piece_costs[k],
                    result.final_piece_costs[k]);
      tsm::tool::note(line);
    }
  });
}
