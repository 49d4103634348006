// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The costs metric-refine minimizes. Every cost is a function of the metric alone
// and is safe to evaluate from several threads at once.
//   loo      leave-one-out reproduction error (no simulator), with its gradient;
//   truth    mean squared error of the blend against the task's ground truth at the
//            given queries (the reward of the paper's simulated experiment);
//   task     the blend executed by the simulated task at each query: mean report cost;
// An external cost (CostSpec::external) is any other MetricCost, made by an adapter
// above the core: os/command_cost.hpp's command scores each blend (a real robot,
// another simulator).
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tsm/blend/blend.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/leave_one_out.hpp"

namespace tsm {

class SimulatedTask;  // sim/task.hpp: the task costs hold one

class MetricCost {
 public:
  virtual ~MetricCost() = default;
  virtual std::string name() const = 0;
  virtual double evaluate(const Metric& metric) const = 0;
  virtual bool differentiable() const { return false; }
  // The cost and dC/dA_k for each piece's effective metric A_k = alpha_k M_k.
  virtual double evaluate(const std::vector<Eigen::MatrixXd>& effective, std::vector<Eigen::MatrixXd>* gradient) const;
  // Per-piece parts, for the learning-curve log (empty when the cost has none).
  virtual std::vector<double> piece_costs(const Metric& /*metric*/) const { return {}; }
  // The cost and, in `pieces`, its per-piece parts: by default evaluate then
  // piece_costs; a cost that is a sum over pieces makes both in one evaluation.
  virtual double evaluate(const Metric& metric, std::vector<double>* pieces) const;
};

// A piece's kernel chosen again at its refined matrix (LooCost::rechoose_kernels).
struct KernelSwitch {
  std::size_t piece = 0;
  Kernel from = Kernel::gaussian, to = Kernel::gaussian;
  double from_ridge = 0, to_ridge = 0;
  double from_cost = 0, to_cost = 0;  // the piece's leave-one-out cost (per sample)
};

class LooCost : public MetricCost {
 public:
  // Pieces as in `layout` (the times of the metric being refined).
  LooCost(const DmpSet& set, const Metric& layout);
  // On `loo`'s data (its rollouts, shared, not copied), with the pieces of `layout`:
  // a cost for a layout of another metric without rolling the demonstrations out again
  // (segment's merges).
  LooCost(std::shared_ptr<const LeaveOneOut> loo, const Metric& layout);
  // The same data and pieces, with `layout`'s kernels, ridges and cutoffs.
  LooCost(const LooCost& base, const Metric& layout);
  // Piece `piece` of `base` alone: the cost of a one-piece metric made of that piece
  // (the cost is a sum over pieces, each weighted by its samples: samples()).
  LooCost(const LooCost& base, std::size_t piece);
  // Each piece not kept, at its matrix in `metric`: the Gaussian and the local-linear
  // kernel at each of `ridges`, each with its bandwidth tuned (tune_bandwidth), against
  // the piece as it is. The candidate of lowest cost replaces it only when its
  // held-out demonstrations' RMSE over the piece is significantly lower
  // (ModelSelector). metric-init chooses the kernel at the scaling's matrix, before
  // refinement; a refined matrix can favour another. Returns the metric with the
  // switches made, listed in `switches`.
  Metric rechoose_kernels(const Metric& metric, const std::vector<bool>& kept, const std::vector<double>& ridges,
                          std::vector<KernelSwitch>& switches) const;
  std::string name() const override { return "loo"; }
  double evaluate(const Metric& metric) const override;
  bool differentiable() const override { return true; }
  double evaluate(const std::vector<Eigen::MatrixXd>& effective, std::vector<Eigen::MatrixXd>* gradient) const override;
  std::vector<double> piece_costs(const Metric& metric) const override;
  double evaluate(const Metric& metric, std::vector<double>* pieces) const override;
  // The samples of piece k, and of all: the cost is sum_k samples(k) c_k / samples(),
  // c_k the piece's own cost (piece_costs).
  double samples(std::size_t k) const { return pieces_[k].samples; }
  double samples() const { return samples_; }
  std::size_t pieces() const { return pieces_.size(); }
  const LeaveOneOut& loo() const { return *loo_; }

 private:
  std::shared_ptr<const LeaveOneOut> loo_;  // shared by the costs made from one another
  std::vector<LeaveOneOut::Piece> pieces_;
  std::vector<LooWeighting> weightings_;  // the layout's kernels, ridges and cutoffs
  double samples_ = 0;
};

// Shared by the costs that blend: the DMP set, its rollouts, the output step.
struct BlendContext {
  const DmpSet* set = nullptr;
  std::shared_ptr<const NormalizedRollouts> rollouts;
  double dt = 0.01;
  std::vector<Eigen::VectorXd> queries;

  BlendContext(const DmpSet& set, std::vector<Eigen::VectorXd> queries);
  Trajectory blend_at(const Metric& metric, const Eigen::VectorXd& query) const;
};

class TruthCost : public MetricCost {
 public:
  TruthCost(const DmpSet& set, std::shared_ptr<const SimulatedTask> task, std::vector<Eigen::VectorXd> queries);
  std::string name() const override { return "truth"; }
  double evaluate(const Metric& metric) const override;

 private:
  BlendContext context_;
  std::shared_ptr<const SimulatedTask> task_;
  std::vector<Trajectory> truths_;
};

class TaskCost : public MetricCost {
 public:
  TaskCost(const DmpSet& set, std::shared_ptr<const SimulatedTask> task, std::vector<Eigen::VectorXd> queries);
  std::string name() const override { return "task"; }
  double evaluate(const Metric& metric) const override;

 private:
  BlendContext context_;
  std::shared_ptr<const SimulatedTask> task_;
};

// What a tool asks for: a cost by name, with what it needs.
struct CostSpec {
  std::string name = "loo";                   // loo, truth, task (none with an external cost)
  std::shared_ptr<const SimulatedTask> task;  // truth, task (formats/task_io.hpp reads one)
  std::vector<Eigen::VectorXd> queries;       // truth, task
  // A cost made outside the core for a DMP set and the pieces of a layout (an adapter:
  // os/command_cost.hpp's command that scores each blend). Set, it replaces `name`.
  std::function<std::unique_ptr<MetricCost>(const DmpSet& set, const Metric& layout)> external;
  bool leave_one_out() const { return !external && name == "loo"; }  // make_cost makes a LooCost
  // Whether its cost has a gradient (the LooCost alone), without making the cost.
  bool differentiable() const { return leave_one_out(); }
};
// The cost for `spec` over the pieces of `layout` (loo is per piece). UsageError
// for a cost that lacks what it needs.
std::unique_ptr<MetricCost> make_cost(const CostSpec& spec, const DmpSet& set, const Metric& layout);

}  // namespace tsm
