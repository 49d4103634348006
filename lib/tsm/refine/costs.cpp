// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/refine/costs.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/base/model_selector.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/sim/task.hpp"
#include "tsm/base/text.hpp"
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

LooCost::LooCost(const LooCost& base, std::size_t piece)
    : loo_(base.loo_), pieces_{base.pieces_.at(piece)}, weightings_{base.weightings_.at(piece)},
      samples_(base.pieces_[piece].samples) {}

Metric LooCost::rechoose_kernels(const Metric& metric, const std::vector<bool>& kept, const std::vector<double>& ridges,
                                 std::vector<KernelSwitch>& switches) const {
  Metric out = metric;
  switches.clear();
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
    std::vector<std::pair<Kernel, double>> candidates;
    for (const KernelType& type : kernel_types()) {
      if (!type.chosen_by_default) continue;
      if (!type.ridge) candidates.emplace_back(type.kernel, 0.0);
      else
        for (double r : ridges)
          if (r <= type.largest_default_ridge) candidates.emplace_back(type.kernel, r);
    }
    std::vector<MetricPiece> tuned;
    for (const auto& [kernel, ridge] : candidates) {
      if (kernel == current.kernel && (!kernel_type(kernel).ridge || ridge == current.ridge)) continue;
      MetricPiece candidate = current;
      candidate.kernel = kernel;
      candidate.ridge = kernel_type(kernel).ridge ? ridge : 0.0;
      tuned.push_back(candidate);
    }
    // All at the piece's matrix, so tuned together (each alpha as its own search's);
    // coarse: the search after a switch refines alpha.
    tune_bandwidths(*loo_, data, tuned, true);
    std::optional<MetricPiece> best;
    std::vector<double> best_rmse;
    double best_cost = now_cost;
    for (const MetricPiece& candidate : tuned) {
      std::vector<double> r = rmse(candidate);
      const double c = cost_of(r);
      if (c < best_cost) {
        best_cost = c;
        best = candidate;
        best_rmse = std::move(r);
      }
    }
    if (!best) continue;
    if (!ModelSelector::higher(now, best_rmse, ModelSelector::material(now))) continue;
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

std::unique_ptr<MetricCost> make_cost(const CostSpec& spec, const DmpSet& set, const Metric& layout) {
  if (spec.external) {
    if (spec.name != "loo") throw UsageError("a cost command replaces the named cost; give one of them");
    return spec.external(set, layout);
  }
  if (spec.leave_one_out()) return std::make_unique<LooCost>(set, layout);
  if (spec.name == "truth" || spec.name == "task") {
    if (!spec.task) throw UsageError("the " + spec.name + " cost needs a task");
    if (spec.name == "truth") return std::make_unique<TruthCost>(set, spec.task, spec.queries);
    return std::make_unique<TaskCost>(set, spec.task, spec.queries);
  }
  throw UsageError("the cost: expected loo, truth or task, got \"" + spec.name + "\"");
}

}  // namespace tsm
