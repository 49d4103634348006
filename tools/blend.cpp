// SPDX-License-Identifier: BSD-3-Clause
// blend: a new trajectory for a new query, from the demonstrations' DMPs and a
// metric (paper eq. 1-3), offline to a CSV or online as a streaming controller.
#include <algorithm>
#include <iostream>
#include <thread>

#include "tool.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/blend/stream.hpp"
#include "tsm/formats/query_csv.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/formats/trajectory_csv.hpp"
#include "tsm/metric/band.hpp"
#include "tsm/metric/support.hpp"


namespace {
// The extrapolation check (tsm::QuerySupport): one stable line per query outside the
// demonstrations' support, `blend: warning: extrapolation: ...` even with -q, or with
// --refuse-extrapolation an error (exit 1, nothing written).
struct Extrapolation {
  const tsm::QuerySupport support;
  const std::vector<std::string>& names;
  bool refuse;
  void check(const Eigen::VectorXd& q, const std::string& where) const {
    const tsm::QuerySupport::Verdict v = support.check(q);
    if (!v.outside) return;
    std::string query;
    for (std::size_t j = 0; j < names.size(); ++j)
      query += (j ? ", " : "") + names[j] + " = " + tsm::format_number(q(static_cast<Eigen::Index>(j)));
    const std::string text = "extrapolation: " + where + "the query " + query + " lies " +
                             tsm::tool::num(v.ratio) + " times as far out as the farthest demonstration (piece " +
                             std::to_string(v.piece) + "'s metric; the limit is " +
                             tsm::format_number(tsm::QuerySupport::kThreshold) + ")";
    if (refuse) throw tsm::RunError(text + "; --refuse-extrapolation");
    tsm::tool::note("blend: warning: " + text);
  }
};

// The trajectory with the band's columns after its own.
tsm::Trajectory with_band(const tsm::BlendResult& r) {
  tsm::Trajectory out = r.trajectory;
  if (r.band.cols() == 0) return out;
  out.dof_names.insert(out.dof_names.end(), r.band_names.begin(), r.band_names.end());
  out.y.conservativeResize(Eigen::NoChange, out.y.cols() + r.band.cols());
  out.y.rightCols(r.band.cols()) = r.band;
  return out;
}

// blend --queries: each query blended on its own, the trajectories one after another in
// one table whose first column is the query's row (from 0).
void blend_many(const tsm::DmpSet& set, const tsm::Metric& metric, const std::vector<Eigen::VectorXd>& queries,
                double step, tsm::BlendOptions options, const std::string& output, bool quiet,
                const Extrapolation& extrapolation) {
  for (std::size_t k = 0; k < queries.size(); ++k) extrapolation.check(queries[k], "row " + std::to_string(k) + ": ");
  options.keep_weights = false;
  std::vector<Eigen::MatrixXd> parts;
  Eigen::Index rows = 0;
  long fallbacks = 0;
  for (std::size_t k = 0; k < queries.size(); ++k) {
    const tsm::BlendResult r = tsm::blend(set, metric, queries[k], step, options);
    fallbacks += r.weight_fallbacks;
    Eigen::MatrixXd part(r.trajectory.t.size(), 2 + r.trajectory.y.cols() + r.band.cols());
    part.col(0).setConstant(static_cast<double>(k));
    part.col(1) = r.trajectory.t;
    part.middleCols(2, r.trajectory.y.cols()) = r.trajectory.y;
    if (r.band.cols() > 0) part.rightCols(r.band.cols()) = r.band;
    rows += part.rows();
    parts.push_back(std::move(part));
  }
  std::vector<std::string> columns = set.output_names();
  if (options.uncertainty) {
    const std::vector<std::string> band = tsm::band_names(set);
    columns.insert(columns.end(), band.begin(), band.end());
  }
  Eigen::MatrixXd table(rows, 2 + static_cast<Eigen::Index>(columns.size()));
  Eigen::Index at = 0;
  for (const Eigen::MatrixXd& part : parts) {
    table.middleRows(at, part.rows()) = part;
    at += part.rows();
  }
  std::vector<std::string> names{"query", "t"};
  names.insert(names.end(), columns.begin(), columns.end());
  tsm::OutputFiles outputs;
  outputs.add(output, tsm::format_csv_table(names, table));
  outputs.commit();
  if (fallbacks > 0)
    tsm::tool::note("blend: warning: " + std::to_string(fallbacks) +
                    " weight computation(s) of a local-linear piece had fewer demonstrations with weight than its "
                    "query needs (q + 1): the minimum-norm fit was used");
  if (!quiet) tsm::tool::note("blend: " + std::to_string(queries.size()) + " queries blended, " + std::to_string(rows) + " rows");
}
}  // namespace

int main(int argc, char** argv) {
  tsm::tool::App app("blend",
      "Blends the demonstrations' DMP rollouts for a new query (paper eq. 1) with weights from the metric piece that "
      "covers each time (eq. 2), moving the weights smoothly at piece boundaries and query changes (eq. 3).",
      "blend dmps.json --metric metric.json --query 6,2.5 -o blend.csv --weights-out weights.csv");
  std::string dmps, metric_path, query_text, output = "-", schedule_path, weights_out, queries_path;
  std::optional<double> dt, alpha_s;
  bool streaming = false, quiet = false;
  app.add_option("DMPS", dmps, "DMP set (from dmp-fit)")->required();
  app.add_option("--metric", metric_path, "metric file (from metric-init, metric-refine or segment)")->required();
  app.add_option("--query", query_text, "the query, comma-separated, one value per query name");
  app.add_option("--queries", queries_path,
                 "CSV of many queries, one per row, its columns the query names (any order): every one blended, "
                 "all in one CSV whose first column `query` is the row's index from 0")
      ->excludes(app.get_option("--query"));
  app.add_option("-o,--output", output, "trajectory CSV to write, - for stdout")->capture_default_str();
  app.add_option("--dt", dt, "output (control) step in seconds (default: the demonstrations' median step)")
      ->check(tsm::tool::finite_number());
  app.add_option("--alpha-s", alpha_s, "fixed eq. 3 transition rate in 1/s (default: chosen per change from the gap "
                                       "and the demonstrations' speed)")
      ->check(tsm::tool::finite_number());
  app.add_option("--schedule", schedule_path, "CSV of query changes during execution: columns t and the query names");
  app.add_option("--weights-out", weights_out, "CSV of every demonstration's weight over time");
  app.add_flag("--stream", streaming,
               "read `t q1 q2 ...` lines from stdin, write `t y1 y2 ...` setpoints to stdout: every dt up to each "
               "update's time; an update after the movement's end gets one line, its time and the last setpoint held");
  app.add_flag("-q,--quiet", quiet, "print no transition report");
  bool refuse_extrapolation = false, uncertainty = false;
  app.add_flag("--uncertainty", uncertainty,
               "add the predictive band: one column NAME_sd per DOF (an orientation group's as an angle in rad) after "
               "the trajectory's, the standard deviation of a new demonstration at the query (calibrated by "
               "leave-one-out in the metric; docs/method.md, 'Uncertainty'); with --weights-out also the effective "
               "number of demonstrations, 1 / sum w_i^2; with --stream the band after each setpoint");
  app.add_flag("--refuse-extrapolation", refuse_extrapolation,
               "a query outside the demonstrations' support is an error (exit 1, nothing written), not a warning: "
               "farther from their centroid than 1.1 times the farthest of them, in their own covariance along the "
               "directions a piece's metric weighs (docs/method.md)");

  return tsm::tool::run(app, argc, argv, [&] {
    tsm::tool::require_one_stdin({{"DMPS", dmps}, {"--metric", metric_path}});
    tsm::require_distinct_outputs({{"-o", output}, {"--weights-out", weights_out}});
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    tsm::require_queries(set, dmps);
    const tsm::Metric metric = tsm::load_metric(metric_path);  // blending needs no record
    tsm::require_same_queries(metric, set.query_names, metric_path);
    const auto q = static_cast<Eigen::Index>(set.query_names.size());
    Eigen::MatrixXd demo_queries(q, static_cast<Eigen::Index>(set.dmps.size()));
    for (Eigen::Index i = 0; i < demo_queries.cols(); ++i) demo_queries.col(i) = set.dmps[static_cast<std::size_t>(i)].query;
    const Extrapolation extrapolation{tsm::QuerySupport(demo_queries, metric), set.query_names, refuse_extrapolation};
    tsm::BlendOptions options;
    options.alpha_s = alpha_s;
    options.uncertainty = uncertainty;
    options.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    if (alpha_s && !(*alpha_s > 0)) throw tsm::UsageError("--alpha-s must be positive");
    const double step = dt.value_or(tsm::default_blend_step(set));
    std::optional<Eigen::VectorXd> query;
    if (!query_text.empty()) query = tsm::tool::parse_numbers(query_text, "--query", q);

    if (!queries_path.empty()) {
      if (streaming || !schedule_path.empty() || !weights_out.empty())
        throw tsm::UsageError("--queries blends each row from t = 0; it takes no --stream, --schedule or --weights-out");
      blend_many(set, metric, tsm::read_queries(queries_path, set.query_names), step, options, output, quiet,
                 extrapolation);
      return;
    }
    if (streaming) {
      if (!schedule_path.empty() || !weights_out.empty() || output != "-")
        throw tsm::UsageError("--stream writes setpoints to stdout; it takes no --schedule, --weights-out or -o");
      // Unsynchronized with C stdio, and reading does not flush first: each setpoint
      // is flushed as it is written, so neither is needed (stream.hpp).
      std::ios::sync_with_stdio(false);
      std::cin.tie(nullptr);
      tsm::stream_blend(set, metric, query, step, options, std::cin, std::cout, "stdin",
                        [&](double t, const Eigen::VectorXd& at) {
                          extrapolation.check(at, "at t = " + tsm::tool::num(t) + " s, ");
                        });
      return;
    }
    std::optional<tsm::QuerySchedule> schedule;
    if (!schedule_path.empty()) schedule = tsm::read_query_schedule(schedule_path, set.query_names);
    if (!query) {
      if (!schedule || schedule->times.front() > 0)
        throw tsm::UsageError("give --query, or a --schedule whose first row is at t <= 0");
      query = schedule->queries.front();
    }
    extrapolation.check(*query, "");
    if (schedule)
      for (std::size_t k = 0; k < schedule->queries.size(); ++k)
        if (schedule->queries[k] != *query)
          extrapolation.check(schedule->queries[k], "at t = " + tsm::tool::num(schedule->times[k]) + " s, ");
    options.keep_weights = !weights_out.empty();
    const tsm::BlendResult result =
        tsm::blend(set, metric, *query, step, options, schedule ? &*schedule : nullptr);
    tsm::OutputFiles outputs;
    if (!weights_out.empty()) {
      std::vector<std::string> names{"t"};
      for (const tsm::Dmp& d : set.dmps) names.push_back(d.id);
      if (uncertainty) names.push_back("effective_demos");
      Eigen::MatrixXd rows(result.weights.rows(), result.weights.cols() + 1 + (uncertainty ? 1 : 0));
      rows.col(0) = result.trajectory.t;
      rows.middleCols(1, result.weights.cols()) = result.weights;
      if (uncertainty) rows.col(rows.cols() - 1) = result.weights.rowwise().squaredNorm().cwiseInverse();
      outputs.add(weights_out, tsm::format_csv_table(names, rows));
    }
    outputs.add(output, tsm::format_trajectory_csv(with_band(result)));
    outputs.commit();
    if (result.weight_fallbacks > 0)
      tsm::tool::note("blend: warning: " + std::to_string(result.weight_fallbacks) +
                      " weight computation(s) of a local-linear piece had fewer demonstrations with weight than "
                      "its query needs (q + 1): the minimum-norm fit was used, with no slope along the missing "
                      "directions");
    if (quiet) return;
    using tsm::tool::num;
    if (!set.sub_tasks.empty()) {
      std::string ends;
      for (Eigen::Index k = 1; k < result.sub_task_times.size(); ++k) ends += (k > 1 ? ", " : "") + num(result.sub_task_times(k));
      tsm::tool::note("blend: sub-tasks end at t = " + ends + " s");
      for (std::size_t k = 0; k < result.timing_choices.size(); ++k)
        tsm::tool::note("blend: sub-task " + std::to_string(k) + "'s duration from " + result.timing_choices[k]);
    }
    for (const tsm::TransitionEvent& e : result.transitions) {
      const std::string head = std::string("blend: ") +
                               (e.kind == tsm::TransitionKind::boundary ? "piece boundary" : "query change") +
                               " at t = " + num(e.time) + " s (piece " + std::to_string(e.piece) + "): ";
      tsm::tool::note(head + (std::isfinite(e.rate) ? "alpha_s = " + num(e.rate) + " /s, 95 % settled after " +
                                                          num(tsm::settle_time(e.rate)) + " s"
                                                    : std::string("no gap, instant")));
    }
  });
}
