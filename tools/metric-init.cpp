// SPDX-License-Identifier: BSD-3-Clause
// metric-init: the first estimate of the metric by multidimensional scaling.

#include <algorithm>
#include <array>
#include <thread>

#include "tool.hpp"
#include "tsm/formats/logs.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/segment/boundaries.hpp"

namespace {
std::string matrix_text(const Eigen::MatrixXd& m) {
  std::string s = "(";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    s += r ? ", (" : "(";
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      s += (c ? ", " : "") + tsm::tool::num(m(r, c));
    }
    s += ")";
  }
  return s + ")";
}
// The bindings --bind-start and --bind-goal give (DOF=QUERY items; --no-bind: none).
std::vector<tsm::QueryBinding> given_bindings(const tsm::DmpSet& set, const std::vector<std::string>& start,
                                              const std::vector<std::string>& goal) {
  std::vector<tsm::QueryBinding> bindings;
  for (const auto& [list, to] :
       {std::pair{&start, tsm::QueryBinding::To::start}, std::pair{&goal, tsm::QueryBinding::To::goal}})
    for (const std::string& item : *list) {
      const auto eq = item.find('=');
      if (eq == std::string::npos)
        throw tsm::UsageError("--bind-start/--bind-goal: expected DOF=QUERY, got \"" + item + "\"");
      tsm::QueryBinding b{item.substr(eq + 1), item.substr(0, eq), to};
      if (std::count(b.query.begin(), b.query.end(), '/') == 3) {  // GROUP=W/X/Y/Z: a quaternion
        std::array<std::string, 4> four;
        std::size_t at = 0;
        for (std::string& name : four) {
          const std::size_t end = std::min(b.query.find('/', at), b.query.size());
          name = b.query.substr(at, end - at);
          at = end + 1;
        }
        b.query = four[0];
        b.quaternion = four;
      }
      tsm::add_binding(set, b, bindings);
    }
  return bindings;
}

// Why a piece kept its kernel, matrix and alpha (--verbose).
std::string kept_text(const tsm::MetricPiece& piece, const tsm::PieceReport& r, const tsm::MetricInitOptions& options) {
  using tsm::tool::num;
  std::string kept = "  kept: " + tsm::kernel_name(piece.kernel) +
                     (tsm::kernel_type(piece.kernel).ridge ? " ridge " + num(piece.ridge) : "") +
                     (r.shape == tsm::MetricShape::mds ? ", learned M" : ", standardized M");
  switch (r.choice) {
    case tsm::PieceChoice::identical: return "  kept: alpha 0, every trajectory is identical over the piece";
    case tsm::PieceChoice::rule: return kept + ", alpha by the " + tsm::bandwidth_rule_name(options.bandwidth) + " rule";
    case tsm::PieceChoice::given: return kept + " as given, alpha by the leave-one-out";
    case tsm::PieceChoice::only: return kept + ": the only candidate";
    case tsm::PieceChoice::lowest_cost: return kept + ": the lowest leave-one-out cost";
    case tsm::PieceChoice::lowest_nested: return kept + ": the lowest nested error, no simpler candidate within it";
    case tsm::PieceChoice::simplest_within:
      return kept + ": the simplest candidate not significantly worse than the lowest (candidate " +
             std::to_string(r.lowest + 1) + ")";
  }
  return kept;
}

// The summary on stderr: each piece, with --verbose the decisions and every candidate,
// then the distances between adjacent pieces as segment compares them.
void print_report(const tsm::DmpSet& set, const tsm::RecordedMetric& metric, const tsm::MetricInitReport& report,
                  const tsm::MetricInitOptions& options, bool verbose) {
  using tsm::tool::num;
  if (verbose)
    for (const std::string& d : report.decisions) tsm::tool::note("metric-init: " + d);
  if (report.bindings_detected && !verbose)
    for (const tsm::QueryBinding& b : metric.bindings)
      tsm::tool::note(tsm::describe_binding(b) +
                      (b.transport == tsm::QueryBinding::Transport::similarity ? ", similarity transport" : "") +
                      (b.axis         ? " (turns about one axis by it in every demonstration; --no-bind blends it instead)"
                       : b.quaternion ? " (equal to it in every demonstration; --no-bind blends it instead)"
                              : " (equal in every demonstration; --no-bind blends it instead)"));
  for (std::size_t p = 0; p < metric.pieces.size(); ++p) {
    const tsm::MetricPiece& piece = metric.pieces[p];
    std::string line = "piece " + std::to_string(p) + " [" + num(piece.t_begin) + ", " + num(piece.t_end) +
                       "] s: fit residual " + num(report.pieces[p].residual) + ", " +
                       std::to_string(report.pieces[p].embedding_dims) + " embedding dims, alpha " + num(piece.alpha);
    if (report.pieces[p].shape == tsm::MetricShape::standardized) line += ", standardized isotropic M";
    if (tsm::kernel_type(piece.kernel).ridge) line += ", " + tsm::kernel_name(piece.kernel) + ", ridge " + num(piece.ridge);
    tsm::tool::note(line);
    if (verbose) {
      const tsm::PieceReport& r = report.pieces[p];
      for (std::size_t k = 0; k < r.candidates.size(); ++k) {
        const tsm::CandidateReport& c = r.candidates[k];
        std::string text = std::string(c.chosen ? "  * " : "    ") + std::to_string(k + 1) + " " + tsm::kernel_name(c.kernel);
        if (tsm::kernel_type(c.kernel).ridge) text += " ridge " + num(c.ridge);
        text += std::string(c.shape == tsm::MetricShape::mds ? ", learned M" : ", standardized M") + ": alpha " +
                num(c.alpha) + ", leave-one-out cost " + num(c.loo_cost);
        if (c.nested_error) text += ", nested error " + num(*c.nested_error);
        if (c.p) text += ", p " + num(*c.p) + " that the lowest beats it";
        tsm::tool::note(text);
      }
      tsm::tool::note(kept_text(piece, r, options));
    }
    tsm::tool::note("  M (unit trace) = " + matrix_text(piece.M) +
                    "   M / M[0][0] = " + matrix_text(tsm::paper_form(piece)));
  }
  // Adjacent pieces compared as segment compares them (comparison_matrices).
  const std::vector<Eigen::MatrixXd> compared = tsm::comparison_matrices(set, metric);
  for (std::size_t p = 0; p + 1 < metric.pieces.size(); ++p) {
    const bool scaled = compared[p] != metric.pieces[p].M || compared[p + 1] != metric.pieces[p + 1].M;
    tsm::tool::note("||M_" + std::to_string(p) + " - M_" + std::to_string(p + 1) +
                    "||_F = " + num((compared[p] - compared[p + 1]).norm()) + " (unit trace" +
                    (scaled ? "; the scaling's matrix for a standardized piece, as segment compares them" : "") + ")");
  }
}
}  // namespace

// The tool's options (CLI11), then one library call per step (Kaldi's layout): its
// length is the options'.
int main(int argc, char** argv) {
  tsm::tool::App app("metric-init",
                      "Estimates a metric on query space from the demonstrations by classical multidimensional scaling "
                      "of their trajectory distances (paper II.C): one piece, N uniform pieces, or pieces centred at "
                      "given times.",
                      "metric-init dmps.json -o metric.json --times 1,2.5,4");
  std::string dmps, output = "-", times_text, alpha_text = "loo";
  std::optional<int> pieces;
  std::optional<double> rho;
  bool quiet = false;
  app.add_option("DMPS", dmps, "DMP set (from dmp-fit)")->required();
  app.add_option("-o,--output", output, "metric file to write (JSON), - for stdout")->capture_default_str();
  app.add_option("--pieces", pieces, "N uniform pieces over the mean duration (default: one, or one per sub-task of a set from dmp-fit --segments)");
  app.add_option("--times", times_text, "pieces centred at these times (s), boundaries at the midpoints");
  std::string split = "uniform";
  app.add_option("--split", split, "uniform, or extrema: boundaries at the mean trajectory's extrema and speed minima")
      ->capture_default_str();
  app.add_option("--alpha", alpha_text,
                 "bandwidth: loo (minimizes the leave-one-out cost), nearest (1 / median nearest-neighbour d^2), paper "
                 "(M / M[0][0] with alpha 1), or a number")
      ->capture_default_str();
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("--threads", threads, "threads for the nested choice's folds (default: all cores)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--rho", rho, "cutoff written into every piece: s_i = 0 where d_i^2 > rho mean d^2")
      ->check(tsm::tool::finite_number());
  std::string kernel = "loo";
  std::optional<double> ridge;
  app.add_option("--kernel", kernel,
                 "loo (per piece, chosen among gaussian, local-linear and local-quadratic by nested leave-one-out, "
                 "with --alpha loo), gaussian (paper eq. 1, a convex combination), local-linear or local-quadratic "
                 "(locally weighted linear or quadratic regression on the whitened query)")
      ->capture_default_str();
  app.add_option("--ridge", ridge, "local-linear, local-quadratic: the ridge on the whitened slopes (and curvatures) "
                                   "(default: chosen with alpha by the leave-one-out from 1e-4, 0.01, 1, 100; for "
                                   "local-quadratic in the default choice from 1e-4 and 0.01)")
      ->check(tsm::tool::finite_number());
  std::vector<std::string> bind_start, bind_goal;
  app.add_option("--bind-start", bind_start,
                 "DOF=QUERY: roll the blend out from the query variable's value for that degree of freedom (for "
                 "LASA: x=x0 y=y0)")
      ->delimiter(',');
  app.add_option("--bind-goal", bind_goal, "DOF=QUERY: roll the blend out to the query variable's value (DOF an orientation group: QUERY is an angle in radians about the axis the demonstrations' goals turn about, or W/X/Y/Z four query variables that are the goal's quaternion)")->delimiter(',');
  std::string transport;
  app.add_option("--transport", transport,
                 "how the start bindings carry the demonstrations: offset (the DMP's own start adaptation) or "
                 "similarity (each demonstration rotated and scaled about the mean goal onto the bound start; needs "
                 "every DOF's start bound; the default where it applies, else offset)");
  bool no_bind = false;
  app.add_flag("--no-bind", no_bind,
               "no query bindings (by default a query variable equal to a DOF's start or goal in every demonstration "
               "is bound to it; none with --alpha paper)")
      ->excludes(app.get_option("--bind-start"))
      ->excludes(app.get_option("--bind-goal"));
  std::string matrix = "loo";
  app.add_option("--matrix", matrix,
                 "loo (per piece, the learned or the standardized matrix, whichever the nested leave-one-out "
                 "prefers, with --alpha loo; mds without it), mds (multidimensional scaling) or standardized "
                 "(isotropic in units of each query variable's standard deviation)")
      ->capture_default_str();
  std::string log_path;
  app.add_option("--log", log_path,
                 "CSV of every bandwidth evaluation (piece, candidate, kernel, ridge, matrix, evaluation, alpha, "
                 "loo_cost, chosen), one row each");
  bool verbose = false;
  app.add_flag("-q,--quiet", quiet, "print no report and no progress");
  app.add_flag("-v,--verbose", verbose,
               "also print the decisions: the bandwidth rule, bindings and transport, and per piece every candidate "
               "kernel and matrix with its scores and why the one kept won")
      ->excludes(app.get_option("--quiet"));
  tsm::tool::Progress progress;
  progress.add_to(app);

  return tsm::tool::run(app, argc, argv, [&] {
    tsm::MetricInitOptions options;
    options.pieces = pieces;
    options.threads = threads;
    if (split != "uniform" && split != "extrema") throw tsm::UsageError("--split: expected uniform or extrema");
    if (split == "extrema" && (pieces || !times_text.empty()))
      throw tsm::UsageError("--split extrema takes no --pieces or --times");
    if (!times_text.empty()) {
      const Eigen::VectorXd t = tsm::tool::parse_numbers(times_text, "--times");
      options.times.assign(t.data(), t.data() + t.size());
    }
    tsm::tool::parse_bandwidth(alpha_text, options);
    if (rho && !(*rho > 0)) throw tsm::UsageError("--rho must be positive");
    options.kernel = tsm::kernel_rule_from_name(kernel, "--kernel");
    if (ridge && !(*ridge >= 0)) throw tsm::UsageError("--ridge must be >= 0");
    if (ridge && options.kernel && !tsm::kernel_type(*options.kernel).ridge)
      throw tsm::UsageError("--ridge needs a kernel that takes one (" + tsm::ridge_kernel_names() + ")");
    options.ridge = ridge;
    options.shape = tsm::matrix_rule_from_name(matrix, "--matrix");
    options.rho = rho;
    if (!transport.empty()) options.transport = tsm::QueryBinding::transport_names.parse(transport, "--transport");
    tsm::require_distinct_outputs({{"-o", output}, {"--log", log_path}});
    progress.start("metric-init", quiet);
    if (progress.on()) {
      options.progress = [&](const std::string& what) { progress(what); };
      progress("loading " + dmps);
    }
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    tsm::require_queries(set, dmps);
    if (!bind_start.empty() || !bind_goal.empty() || no_bind) {
      options.bindings = given_bindings(set, bind_start, bind_goal);
    } else if (options.bandwidth == tsm::BandwidthRule::paper) {
      options.bindings.emplace();  // the paper's setting: no bindings unless asked for
    }
    tsm::MetricInitReport report;
    tsm::RecordedMetric metric =
        split == "extrema"
            ? tsm::init_metric_on(set, tsm::extrema_boundaries(set, tsm::mean_duration(set)), options, &report, dmps)
            : tsm::init_metric(set, options, &report, dmps);
    progress("done");
    progress.done();
    tsm::tool::calibrate_band("metric-init", set, metric, quiet);
    tsm::OutputFiles outputs;
    if (!log_path.empty()) outputs.add(log_path, tsm::format_init_log(report));
    outputs.add(output, tsm::to_json_text(tsm::metric_to_json(metric)));
    outputs.commit();
    for (const std::string& w : report.warnings) tsm::tool::note("metric-init: warning: " + w);
    if (quiet) return;
    print_report(set, metric, report, options, verbose);
  });
}
