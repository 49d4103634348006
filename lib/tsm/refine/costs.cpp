// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/refine/costs.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "tsm/io/cleanup.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/io/trajectory_csv.hpp"
#include "tsm/sim/task.hpp"
#include "tsm/io/output.hpp"
#include "tsm/io/process.hpp"
#include "tsm/io/text.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

double MetricCost::evaluate(const std::vector<Eigen::MatrixXd>& /*effective*/,
                            std::vector<Eigen::MatrixXd>* /*gradient*/) const {
  throw UsageError("the " + name() + " cost has no gradient");
}

// ---------------------------------------------------------------------------------
LooCost::LooCost(const DmpSet& set, const Metric& layout)
    : loo_(std::make_shared<const LeaveOneOut>(set, loo_rollouts(set, loo_nodes(layout.duration), layout.bindings),
                                               layout.duration)),
      pieces_(loo_->prepare(layout)) {
  for (const auto& p : pieces_) samples_ += p.samples;
  for (const MetricPiece& p : layout.pieces) weightings_.push_back(LooWeighting::of(p));
}

LooCost::LooCost(std::shared_ptr<const LeaveOneOut> loo, const Metric& layout)
    : loo_(std::move(loo)), pieces_(loo_->prepare(layout)) {
  for (const auto& p : pieces_) samples_ += p.samples;
  for (const MetricPiece& p : layout.pieces) weightings_.push_back(LooWeighting::of(p));
}

LooCost::LooCost(const LooCost& base, const Metric& layout)
    : loo_(base.loo_), pieces_(base.pieces_), samples_(base.samples_) {
  if (layout.pieces.size() != pieces_.size()) throw UsageError("the layout's pieces differ from the cost's");
  for (const MetricPiece& p : layout.pieces) weightings_.push_back(LooWeighting::of(p));
}

Metric LooCost::rechoose_kernels(const Metric& metric, const std::vector<bool>& kept, const std::vector<double>& ridges,
                                 std::vector<KernelSwitch>& switches) const {
  Metric out = metric;
  switches.clear();
  const Eigen::Index n = loo_->demos();
  const double critical = student_t_95(static_cast<std::size_t>(n - 1));
  for (std::size_t k = 0; k < pieces_.size(); ++k) {
    if (k < kept.size() && kept[k]) continue;
    const LeaveOneOut::Piece& data = pieces_[k];
    const double samples = std::max(data.samples, 1.0);
    auto rmse = [&](const MetricPiece& piece) {
      std::vector<double> per_demo;
      loo_->squared_error(data, piece.alpha * piece.M, nullptr, &per_demo, false, LooWeighting::of(piece));
      for (double& e : per_demo) e = std::sqrt(e / samples);
      return per_demo;
    };
    auto cost_of = [&](const std::vector<double>& r) {
      double c = 0;
      for (double e : r) c += e * e;
      return c / static_cast<double>(r.size());
    };
    const MetricPiece& current = metric.pieces[k];
    const std::vector<double> now = rmse(current);
    const double now_cost = cost_of(now);
    std::vector<std::pair<Kernel, double>> candidates{{Kernel::gaussian, 0.0}};
    for (double r : ridges) candidates.emplace_back(Kernel::local_linear, r);
    std::optional<MetricPiece> best;
    std::vector<double> best_rmse;
    double best_cost = now_cost;
    for (const auto& [kernel, ridge] : candidates) {
      if (kernel == current.kernel && (kernel == Kernel::gaussian || ridge == current.ridge)) continue;
      MetricPiece candidate = current;
      candidate.kernel = kernel;
      candidate.ridge = kernel == Kernel::local_linear ? ridge : 0.0;
      tune_bandwidth(*loo_, data, candidate, {}, true);  // coarse: the search after a switch refines alpha
      std::vector<double> r = rmse(candidate);
      const double c = cost_of(r);
      if (c < best_cost) {
        best_cost = c;
        best = candidate;
        best_rmse = std::move(r);
      }
    }
    if (!best) continue;
    std::vector<double> gain(now.size());
    for (std::size_t j = 0; j < now.size(); ++j) gain[j] = now[j] - best_rmse[j];
    if (!(mean(gain) > critical * standard_error(gain))) continue;
    switches.push_back({k, current.kernel, best->kernel, current.ridge, best->ridge, now_cost, best_cost});
    out.pieces[k] = *best;
  }
  return out;
}

double LooCost::evaluate(const std::vector<Eigen::MatrixXd>& effective, std::vector<Eigen::MatrixXd>* gradient) const {
  const double norm = static_cast<double>(loo_->demos()) * samples_;
  double sum = 0;
  if (gradient) gradient->resize(pieces_.size());
  for (std::size_t p = 0; p < pieces_.size(); ++p) {
    sum += loo_->squared_error(pieces_[p], effective[p], gradient ? &(*gradient)[p] : nullptr, nullptr, false,
                              weightings_[p]);
    if (gradient) (*gradient)[p] /= norm;
  }
  return sum / norm;
}

double LooCost::evaluate(const Metric& metric) const {
  std::vector<Eigen::MatrixXd> a;
  for (const MetricPiece& p : metric.pieces) a.push_back(p.alpha * p.M);
  return evaluate(a, nullptr);
}

std::vector<double> LooCost::piece_costs(const Metric& metric) const {
  std::vector<double> out;
  evaluate(metric, &out);
  return out;
}

double LooCost::evaluate(const Metric& metric, std::vector<double>* pieces) const {
  if (pieces) pieces->clear();
  const auto n = static_cast<double>(loo_->demos());
  double sum = 0;
  for (std::size_t p = 0; p < pieces_.size(); ++p) {
    const double error = loo_->squared_error(pieces_[p], metric.pieces[p].alpha * metric.pieces[p].M, nullptr, nullptr,
                                            false, weightings_[p]);
    sum += error;
    if (pieces) pieces->push_back(error / (n * std::max(pieces_[p].samples, 1.0)));
  }
  return sum / (n * samples_);
}

double MetricCost::evaluate(const Metric& metric, std::vector<double>* pieces) const {
  const double value = evaluate(metric);
  if (pieces) *pieces = piece_costs(metric);
  return value;
}

// ---------------------------------------------------------------------------------
BlendContext::BlendContext(const DmpSet& s, std::vector<Eigen::VectorXd> q) : set(&s), queries(std::move(q)) {
  if (queries.empty()) throw UsageError("this cost needs queries: the situations to blend and score");
  for (const auto& query : queries)
    if (query.size() != static_cast<Eigen::Index>(s.query_names.size()))
      throw UsageError("a query to score has the wrong number of values");
  dt = default_blend_step(s);
  double longest = 0;
  for (const Dmp& d : s.dmps) longest = std::max(longest, d.duration);
  const auto nodes = static_cast<std::size_t>(std::max(2.0, std::round(longest / dt) + 1));
  rollouts = std::make_shared<const NormalizedRollouts>(normalized_rollouts(s, nodes));
}

Trajectory BlendContext::blend_at(const Metric& metric, const Eigen::VectorXd& query) const {
  return blend(*set, metric, query, dt, {}, nullptr, rollouts).trajectory;
}

namespace {
// The mean squared error of `blended` against `truth` over every sample and DOF of the
// truth: the blend interpolated linearly at each of the truth's times (held at its ends).
double mean_squared_error(const Trajectory& blended, const Trajectory& truth) {
  double sum = 0;
  Eigen::Index k = 0;
  const Eigen::Index n = blended.samples();
  for (Eigen::Index j = 0; j < truth.samples(); ++j) {
    const double t = truth.t(j);
    while (k + 2 < n && blended.t(k + 1) < t) ++k;
    Eigen::RowVectorXd y;
    if (t <= blended.t(0)) {
      y = blended.y.row(0);
    } else if (t >= blended.t(n - 1)) {
      y = blended.y.row(n - 1);
    } else {
      const double u = (t - blended.t(k)) / (blended.t(k + 1) - blended.t(k));
      y = (1 - u) * blended.y.row(k) + u * blended.y.row(k + 1);
    }
    sum += (y - truth.y.row(j)).squaredNorm();
  }
  return sum / static_cast<double>(truth.samples() * truth.dofs());
}
}  // namespace

TruthCost::TruthCost(const DmpSet& set, std::shared_ptr<const SimulatedTask> task, std::vector<Eigen::VectorXd> queries)
    : context_(set, std::move(queries)), task_(std::move(task)) {
  if (task_->dof_names() != set.dof_names) throw UsageError("the task's degrees of freedom differ from the DMP set's");
  for (const auto& q : context_.queries) truths_.push_back(task_->truth(q));
}

double TruthCost::evaluate(const Metric& metric) const {
  double sum = 0;
  for (std::size_t k = 0; k < context_.queries.size(); ++k)
    sum += mean_squared_error(context_.blend_at(metric, context_.queries[k]), truths_[k]);
  return sum / static_cast<double>(context_.queries.size());
}

TaskCost::TaskCost(const DmpSet& set, std::shared_ptr<const SimulatedTask> task, std::vector<Eigen::VectorXd> queries)
    : context_(set, std::move(queries)), task_(std::move(task)) {}

double TaskCost::evaluate(const Metric& metric) const {
  double sum = 0;
  for (const auto& q : context_.queries)
    sum += task_->run(context_.blend_at(metric, q), q, "blend", nullptr).cost;
  return sum / static_cast<double>(context_.queries.size());
}

double run_cost_command(const std::string& command, const std::vector<std::string>& args, double timeout) {
  const ShellResult run = run_shell(command, args, timeout);
  if (run.timed_out)
    throw RunError("cost command `" + command + "` timed out after " + format_number(timeout) + " s");
  if (run.signal)
    throw RunError("cost command `" + command + "` was killed by signal " + std::to_string(run.signal));
  if (run.exit_status != 0)
    throw RunError("cost command `" + command + "` failed with exit status " + std::to_string(run.exit_status));
  const std::string& output = run.output;
  // The last token on stdout that reads as a finite number.
  std::istringstream tokens(output);
  std::string word;
  double value = 0;
  bool found = false, overflow = false;
  while (tokens >> word) {
    double v = 0;
    const char* first = word.data() + (word[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(first, word.data() + word.size(), v);
    if (r.ptr == word.data() + word.size() && r.ec == std::errc::result_out_of_range) {
      overflow = true;
      found = false;
    } else if (r.ec == std::errc() && r.ptr == word.data() + word.size() && std::isfinite(v)) {
      value = v;
      found = true;
      overflow = false;
    }
  }
  if (overflow)
    throw RunError("cost command `" + command + "` printed a number beyond the range of a double");
  if (!found) throw RunError("cost command `" + command + "` printed no number on stdout (exit status 0)");
  // A cost so large that the mean of a few of them overflows is no cost to optimize.
  if (std::abs(value) > 1e300)
    throw RunError("cost command `" + command + "` printed " + format_number(value) +
                   ", beyond the usable range (|cost| <= 1e300)");
  return value;
}

CommandCost::CommandCost(const DmpSet& set, std::string command, std::vector<Eigen::VectorXd> queries, double timeout)
    : context_(set, std::move(queries)), command_(std::move(command)), timeout_(timeout) {
  if (!(timeout > 0) || !std::isfinite(timeout)) throw UsageError("the cost command's timeout must be a positive finite number of seconds");
}

double CommandCost::evaluate(const Metric& metric) const {
  double sum = 0;
  for (const auto& q : context_.queries) {
    const Trajectory blended = context_.blend_at(metric, q);
    std::string path = (std::filesystem::temp_directory_path() / "tsm-cost-XXXXXX.csv").string();
    int fd = ::mkstemps(path.data(), 4);
    if (fd < 0) throw RunError(std::string("cannot create a temporary file: ") + std::strerror(errno));
    const TemporaryFileGuard guard(path);
    std::string query;
    for (Eigen::Index k = 0; k < q.size(); ++k) query += (k ? "," : "") + format_number(q(k));
    try {
      write_to_descriptor(fd, format_trajectory_csv(blended), path);
      ::close(fd);
      fd = -1;
      sum += run_cost_command(command_, {path, query}, timeout_);
    } catch (...) {
      if (fd >= 0) ::close(fd);
      ::unlink(path.c_str());
      throw;
    }
    ::unlink(path.c_str());
  }
  return sum / static_cast<double>(context_.queries.size());
}

std::unique_ptr<MetricCost> make_cost(const CostSpec& spec, const DmpSet& set, const Metric& layout) {
  if (!spec.command.empty()) {
    if (spec.name != "loo") throw UsageError("a cost command replaces the named cost; give one of them");
    return std::make_unique<CommandCost>(set, spec.command, spec.queries, spec.timeout);
  }
  if (spec.leave_one_out()) return std::make_unique<LooCost>(set, layout);
  if (spec.name == "truth" || spec.name == "task") {
    if (spec.task_path.empty()) throw UsageError("the " + spec.name + " cost needs a task");
    std::shared_ptr<const SimulatedTask> task = load_task(spec.task_path);
    if (spec.name == "truth") return std::make_unique<TruthCost>(set, task, spec.queries);
    return std::make_unique<TaskCost>(set, task, spec.queries);
  }
  throw UsageError("the cost: expected loo, truth or task, got \"" + spec.name + "\"");
}

}  // namespace tsm
