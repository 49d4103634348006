// SPDX-License-Identifier: BSD-3-Clause
// metric-init: the first estimate of the metric by multidimensional scaling.

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "tool.hpp"
#include "tsm/dmp/dmp_set_io.hpp"
#include "tsm/io/errors.hpp"
#include "tsm/io/text.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/mds.hpp"

namespace {
std::string matrix_text(const Eigen::MatrixXd& m) {
  std::string s = "(";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    s += r ? ", (" : "(";
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%s%.4f", c ? ", " : "", m(r, c));
      s += buffer;
    }
    s += ")";
  }
  return s + ")";
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app("", "metric-init");
  tsm::tool::describe(app,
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
  app.add_option("--pieces", pieces, "N uniform pieces over the mean duration");
  app.add_option("--times", times_text, "pieces centred at these times (s), boundaries at the midpoints");
  std::string split = "uniform";
  app.add_option("--split", split, "uniform, or extrema: boundaries at the mean trajectory's extrema and speed minima")
      ->capture_default_str();
  app.add_option("--alpha", alpha_text,
                 "bandwidth: loo (minimizes the leave-one-out cost), nearest (1 / median nearest-neighbour d^2), paper "
                 "(M / M[0][0] with alpha 1), or a number")
      ->capture_default_str();
  app.add_option("--rho", rho, "cutoff written into every piece: s_i = 0 where d_i^2 > rho mean d^2")
      ->check(tsm::tool::finite_number());
  std::string kernel = "loo";
  std::optional<double> ridge;
  app.add_option("--kernel", kernel,
                 "loo (per piece, whichever of the two below has the lowest leave-one-out cost, with --alpha loo), "
                 "gaussian (paper eq. 1, a convex combination) or local-linear (locally weighted linear regression "
                 "on the whitened query)")
      ->capture_default_str();
  app.add_option("--ridge", ridge, "local-linear: the ridge on the whitened slopes (default: chosen with alpha by the "
                                   "leave-one-out from 1e-4, 0.01, 1, 100)")
      ->check(tsm::tool::finite_number());
  std::vector<std::string> bind_start, bind_goal;
  app.add_option("--bind-start", bind_start,
                 "DOF=QUERY: roll the blend out from the query variable's value for that degree of freedom (for "
                 "LASA: x=x0 y=y0)")
      ->delimiter(',');
  app.add_option("--bind-goal", bind_goal, "DOF=QUERY: roll the blend out to the query variable's value")->delimiter(',');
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
  app.add_flag("-q,--quiet", quiet, "print no report and no progress");
  tsm::tool::Progress progress;
  progress.add_to(app);

  return tsm::tool::run(app, argc, argv, [&] {
    tsm::MetricInitOptions options;
    options.pieces = pieces;
    if (split == "extrema") options.split_extrema = true;
    else if (split != "uniform") throw tsm::UsageError("--split: expected uniform or extrema");
    if (!times_text.empty()) {
      const Eigen::VectorXd t = tsm::tool::parse_numbers(times_text, "--times");
      options.times.assign(t.data(), t.data() + t.size());
    }
    tsm::tool::parse_bandwidth(alpha_text, options);
    if (rho && !(*rho > 0)) throw tsm::UsageError("--rho must be positive");
    if (kernel == "local-linear") options.kernel = tsm::Kernel::local_linear;
    else if (kernel == "gaussian") options.kernel = tsm::Kernel::gaussian;
    else if (kernel != "loo") throw tsm::UsageError("--kernel: expected loo, gaussian or local-linear");
    if (ridge && !(*ridge >= 0)) throw tsm::UsageError("--ridge must be >= 0");
    if (ridge && options.kernel == tsm::Kernel::gaussian) throw tsm::UsageError("--ridge needs a local-linear kernel");
    options.ridge = ridge;
    if (matrix == "mds") options.shape = tsm::MetricShape::mds;
    else if (matrix == "standardized") options.shape = tsm::MetricShape::standardized;
    else if (matrix == "loo") options.shape.reset();
    else throw tsm::UsageError("--matrix: expected loo, mds or standardized");
    options.rho = rho;
    if (transport == "similarity") options.transport = tsm::QueryBinding::Transport::similarity;
    else if (transport == "offset") options.transport = tsm::QueryBinding::Transport::offset;
    else if (!transport.empty()) throw tsm::UsageError("--transport: expected offset or similarity");
    progress.start("metric-init", quiet);
    if (progress.on()) {
      options.progress = [&](const std::string& what) { progress(what); };
      progress("loading " + dmps);
    }
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    if (!bind_start.empty() || !bind_goal.empty() || no_bind) {
      std::vector<tsm::QueryBinding> bindings;
      for (const auto& [list, to] : {std::pair{&bind_start, tsm::QueryBinding::To::start},
                                     std::pair{&bind_goal, tsm::QueryBinding::To::goal}})
        for (const std::string& item : *list) {
          const auto eq = item.find('=');
          if (eq == std::string::npos)
            throw tsm::UsageError("--bind-start/--bind-goal: expected DOF=QUERY, got \"" + item + "\"");
          tsm::add_binding(set, {item.substr(eq + 1), item.substr(0, eq), to}, bindings);
        }
      options.bindings = bindings;
    } else if (options.bandwidth == tsm::BandwidthRule::paper) {
      options.bindings.emplace();  // the paper's setting: no bindings unless asked for
    }
    tsm::MetricInitReport report;
    tsm::Metric metric = tsm::init_metric(set, options, &report, dmps);
    progress("done");
    progress.done();
    tsm::write_output_file(output, tsm::to_json_text(tsm::metric_to_json(metric)));
    for (const std::string& w : report.warnings) tsm::tool::note("metric-init: warning: " + w);
    if (quiet) return;
    if (report.bindings_detected)
      for (const tsm::QueryBinding& b : metric.bindings)
        tsm::tool::note("query " + b.query + " bound to the " +
                        (b.to == tsm::QueryBinding::To::start ? "start" : "goal") + " of " + b.dof +
                        (b.transport == tsm::QueryBinding::Transport::similarity ? ", similarity transport" : "") +
                        " (equal in every demonstration; --no-bind blends it instead)");
    for (std::size_t p = 0; p < metric.pieces.size(); ++p) {
      const tsm::MetricPiece& piece = metric.pieces[p];
      char line[512];
      std::snprintf(line, sizeof line, "piece %zu [%g, %g] s: fit residual %.4g, %ld embedding dims, alpha %.6g", p,
                    piece.t_begin, piece.t_end, report.pieces[p].residual,
                    static_cast<long>(report.pieces[p].embedding_dims), piece.alpha);
      if (report.pieces[p].shape == tsm::MetricShape::standardized)
        std::snprintf(line + std::strlen(line), sizeof line - std::strlen(line), ", standardized isotropic M");
      if (piece.kernel == tsm::Kernel::local_linear)
        std::snprintf(line + std::strlen(line), sizeof line - std::strlen(line), ", local-linear, ridge %g", piece.ridge);
      tsm::tool::note(line);
      tsm::tool::note("  M (unit trace) = " + matrix_text(piece.M) +
                      "   M / M[0][0] = " + matrix_text(tsm::paper_form(piece)));
    }
    // Adjacent pieces compared as segment compares them (comparison_matrices).
    const std::vector<Eigen::MatrixXd> compared = tsm::comparison_matrices(set, metric);
    for (std::size_t p = 0; p + 1 < metric.pieces.size(); ++p) {
      const bool scaled = compared[p] != metric.pieces[p].M || compared[p + 1] != metric.pieces[p + 1].M;
      char line[256];
      std::snprintf(line, sizeof line, "||M_%zu - M_%zu||_F = %.6g (unit trace%s)", p, p + 1,
                    (compared[p] - compared[p + 1]).norm(),
                    scaled ? "; the scaling's matrix for a standardized piece, as segment compares them" : "");
      tsm::tool::note(line);
    }
  });
}
