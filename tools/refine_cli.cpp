// SPDX-License-Identifier: BSD-3-Clause
#include "refine_cli.hpp"

#include <cctype>
#include <thread>

#include "tool.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/formats/query_csv.hpp"
#include "tsm/formats/task_io.hpp"
#include "tsm/os/command_cost.hpp"

namespace tsm::tool {

void RefineCli::add_to(CLI::App& app) {
  options_.search.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("--algorithm", algorithm_, "power, pi2, pg, cmaes or lbfgs (default: lbfgs for loo, else cmaes)");
  app.add_option("--cost", cost_name_, "loo, truth or task (or give --cost-command)")->capture_default_str();
  app.add_option("--task", task_path_, "task file or task name (as simulate-lwr's), for the truth and task costs");
  app.add_option("--queries", queries_path_, "CSV of queries (columns: the query names) for truth, task and command");
  app.add_option("--query", query_text_, "one query, comma-separated (instead of --queries)");
  app.add_option("--cost-command", command_, "score each blend by running CMD TRAJ.csv QUERY with /bin/sh -c (as make runs recipes), in "
                 "a process group of its own that is killed when it exits, times out or metric-refine is "
                 "interrupted; the cost is the last number it prints");
  app.add_option("--cost-timeout", timeout_, "seconds a cost command may take (inf, or beyond a year: no limit)")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& text) {
            std::string lower = text;
            for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            if (lower == "inf" || lower == "infinity") {
              text = "inf";
              return std::string();
            }
            return tsm::tool::finite_number()(text);
          },
          "SECONDS|inf"));
  app.add_option("--iterations", iterations_, "updates (default 50; lbfgs: at most 500 iterations)");
  app.add_option("--rollouts", options_.search.rollouts, "rollouts per update")->capture_default_str();
  app.add_option("--sigma", options_.search.sigma, "initial exploration per parameter")
      ->capture_default_str()
      ->check(tsm::tool::finite_number());
  app.add_option("--seed", options_.search.seed, "seed of the exploration")
      ->capture_default_str()
      ->check(tsm::tool::seed_number());
  app.add_option("--threads", options_.search.threads, "threads evaluating rollouts, and the nested check's folds (default: all cores)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--anchor", options_.anchor,
                 "weight of the penalty toward the initial metric (default 0.01; lbfgs: 0)")
      ->check(tsm::tool::finite_number());
  app.add_option("--normalization", normalization_, "trace (unit trace) or m00 (the seed authors' M[0][0] = 1)")
      ->capture_default_str();
  app.add_flag("--fix-alpha", options_.fix_alpha, "keep each piece's bandwidth (in the chosen normalization)");
  app.add_flag("--refine-all", refine_all_,
               "loo cost: refine the pieces whose standardized matrix metric-init chose by nested leave-one-out too "
               "(by default they are kept as they are)");
}

CostSpec RefineCli::cost(const DmpSet& set) const {
  CostSpec spec;
  spec.name = cost_name_;
  if (!queries_path_.empty() && !query_text_.empty()) throw UsageError("give --queries or --query, not both");
  if (!queries_path_.empty()) spec.queries = read_queries(queries_path_, set.query_names);
  if (!query_text_.empty())
    spec.queries.push_back(parse_numbers(query_text_, "--query", static_cast<Eigen::Index>(set.query_names.size())));
  // What the library would refuse, said in the tool's options.
  if (command_.empty() && cost_name_ != "loo" && cost_name_ != "truth" && cost_name_ != "task")
    throw UsageError("--cost: expected loo, truth or task");
  if (!command_.empty() && cost_name_ != "loo") throw UsageError("--cost-command replaces --cost; give one of them");
  if (!(command_.empty() && cost_name_ == "loo") && spec.queries.empty())
    throw UsageError("this cost needs --queries (or --query): the situations to blend and score");
  if (command_.empty() && (cost_name_ == "truth" || cost_name_ == "task") && task_path_.empty())
    throw UsageError("the " + cost_name_ + " cost needs --task");
  if (!command_.empty()) spec.external = command_cost_factory(command_, spec.queries, timeout_);
  else if (!task_path_.empty() && (cost_name_ == "truth" || cost_name_ == "task")) spec.task = load_task(task_path_);
  return spec;
}

RefineOptions RefineCli::refine(bool differentiable_cost) const {
  RefineOptions o = options_;
  o.keep_chosen_standardized = !refine_all_;
  o.normalization = normalization_names.parse(normalization_, "--normalization");
  o.algorithm = algorithm_.empty() ? default_algorithm(differentiable_cost) : algorithm_from_name(algorithm_);
  o.search.iterations = iterations_.value_or(default_iterations(o.algorithm));
  return o;
}

}  // namespace tsm::tool
