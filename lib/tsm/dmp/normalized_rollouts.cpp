// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/normalized_rollouts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tsm/dmp/rollout.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/parallel.hpp"
#include "tsm/base/quaternion.hpp"

namespace tsm {

namespace {
// The groups' rows from each demonstration's goal-relative rotation vector to the
// chart at the nodes' reference orientations (normalized_rollouts.hpp).
void into_chart(const DmpSet& set, const std::vector<bool>& only, NormalizedRollouts& out) {
  using namespace quaternion;
  const PoseLayout layout = set.layout();
  const Eigen::Index n = out.demos, nodes = static_cast<Eigen::Index>(out.nodes);
  const double h = 1.0 / static_cast<double>(nodes - 1), delta = 1e-6;
  Eigen::VectorXd participates = Eigen::VectorXd::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i)
    if (!only.empty() && !only[static_cast<std::size_t>(i)]) participates(i) = 0;
  Eigen::Matrix4Xd q(4, n * nodes);  // demonstration i's orientation at node j in column j * n + i
  out.moments.setZero(6 * static_cast<Eigen::Index>(layout.groups.size()), n * nodes);
  out.moment_slopes.setZero(out.moments.rows(), n * nodes);
  for (std::size_t g = 0; g < layout.groups.size(); ++g) {
    const Eigen::Index row = layout.groups[g].row;
    out.group_rows.push_back(row);
    Eigen::Matrix4Xd reference(4, nodes);
    auto orientation = [&](Eigen::Index j, Eigen::Index i, double ds) {
      const Eigen::Vector3d e = out.positions.block<3, 1>(row, j * n + i) + ds * out.slopes.block<3, 1>(row, j * n + i);
      return multiply(exp_map(e), Quat(set.dmps[static_cast<std::size_t>(i)].orientation_goals.col(static_cast<Eigen::Index>(g))));
    };
    for (Eigen::Index j = 0; j < nodes; ++j) {
      for (Eigen::Index i = 0; i < n; ++i) q.col(j * n + i) = participates(i) > 0 ? orientation(j, i, 0) : identity();
      reference.col(j) = markley_mean(q.middleCols(j * n, n), participates, j ? Quat(reference.col(j - 1)) : identity());
    }
    for (Eigen::Index j = 0; j < nodes; ++j) {
      const Quat r = reference.col(j);
      // r(s_j +- delta), slerped towards the neighbouring nodes
      const Quat before = j > 0 ? slerp(r, reference.col(j - 1), delta / h) : r;
      const Quat after = j + 1 < nodes ? slerp(r, reference.col(j + 1), delta / h) : r;
      const double lo = j > 0 ? delta : 0, hi = j + 1 < nodes ? delta : 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (participates(i) == 0) continue;
        auto chart = [&](const Quat& orientation, const Quat& frame) {
          return log_map(hemisphere(multiply(orientation, conjugate(frame)), identity()));
        };
        const Eigen::Vector3d c = chart(Quat(q.col(j * n + i)), r);
        const Eigen::Vector3d slope = (chart(orientation(j, i, hi), after) - chart(orientation(j, i, -lo), before)) / (hi + lo);
        out.positions.block<3, 1>(row, j * n + i) = c;
        out.slopes.block<3, 1>(row, j * n + i) = slope;
        auto m = out.moments.block<6, 1>(6 * static_cast<Eigen::Index>(g), j * n + i);
        auto dm = out.moment_slopes.block<6, 1>(6 * static_cast<Eigen::Index>(g), j * n + i);
        m << c(0) * c(0), c(1) * c(1), c(2) * c(2), c(0) * c(1), c(0) * c(2), c(1) * c(2);
        dm << 2 * c(0) * slope(0), 2 * c(1) * slope(1), 2 * c(2) * slope(2), slope(0) * c(1) + c(0) * slope(1),
            slope(0) * c(2) + c(0) * slope(2), slope(1) * c(2) + c(1) * slope(2);
      }
    }
    out.references.push_back(std::move(reference));
  }
}

// RK4 steps per node interval: intervals no longer than tau / (4 alpha_z) and sigma tau / 4.
int node_substeps(const Formulation& formulation, double duration, Eigen::Index nodes) {
  const double max_step = duration * std::min(0.25 / formulation.alpha_z, 0.25 * formulation.sigma());
  const double interval = duration / static_cast<double>(nodes - 1);
  return std::max(1, static_cast<int>(std::ceil(interval / max_step)));
}
}  // namespace

NormalizedRollouts normalized_rollouts(const DmpSet& set, std::size_t nodes, const std::vector<bool>& only,
                                       int threads) {
  if (nodes < 2) throw UsageError("normalized rollouts need at least 2 nodes");
  if (!only.empty() && only.size() != set.dmps.size())
    throw UsageError("the demonstrations to roll out are " + std::to_string(only.size()) + " flags for " +
                     std::to_string(set.dmps.size()) + " demonstrations");
  NormalizedRollouts out;
  out.nodes = nodes;
  out.demos = static_cast<Eigen::Index>(set.dmps.size());
  const auto dofs = static_cast<Eigen::Index>(set.dof_names.size());
  const auto n = static_cast<Eigen::Index>(nodes);
  out.positions.resize(dofs, out.demos * n);
  out.slopes.resize(dofs, out.demos * n);
  if (!only.empty()) {
    out.positions.setZero();
    out.slopes.setZero();
  }
  // Each call writes demonstration i's columns only.
  parallel_for(set.dmps.size(), threads, [&](std::size_t demo) {
    const auto i = static_cast<Eigen::Index>(demo);
    if (!only.empty() && !only[demo]) return;
    const Dmp& dmp = set.dmps[demo];
    Eigen::VectorXd velocity(dofs);
    DmpIntegrator integrator(set.formulation, dmp);
    const double interval = dmp.duration / static_cast<double>(n - 1);
    const int substeps = node_substeps(set.formulation, dmp.duration, n);
    double finite = 0;  // x - x is 0 for a finite x and NaN otherwise: 0 while every value is finite
    for (Eigen::Index j = 0; j < n; ++j) {
      if (j > 0)
        for (int k = 0; k < substeps; ++k) integrator.step(interval / substeps);
      integrator.velocity(velocity);
      auto position = out.positions.col(j * out.demos + i);
      auto slope = out.slopes.col(j * out.demos + i);
      position = integrator.position();
      slope = velocity * dmp.duration;
      for (Eigen::Index r = 0; r < dofs; ++r) finite += (position(r) - position(r)) + (slope(r) - slope(r));
    }
    if (!(finite == 0))
      for (Eigen::Index j = 0; j < n; ++j) {
        require_finite_rollout(dmp, out.positions.col(j * out.demos + i));
        require_finite_rollout(dmp, out.slopes.col(j * out.demos + i));
      }
  });
  if (!set.orientations.empty()) into_chart(set, only, out);
  return out;
}

StreamedRollouts::StreamedRollouts(const DmpSet& set, std::size_t nodes, int threads) {
  if (nodes < 2) throw UsageError("normalized rollouts need at least 2 nodes");
  if (!set.orientations.empty()) throw UsageError("streamed rollouts take no orientation groups");
  const auto dofs = static_cast<Eigen::Index>(set.dof_names.size());
  const auto n = static_cast<Eigen::Index>(nodes);
  out_.nodes = nodes;
  out_.demos = static_cast<Eigen::Index>(set.dmps.size());
  // Written (NaN: not yet rolled out), so that the whole result is resident before the
  // first node and the memory stays flat while the workers fill it (zeros would let
  // the compiler turn the allocation into a calloc of untouched pages).
  const double unset = std::numeric_limits<double>::quiet_NaN();
  out_.positions.setConstant(dofs, out_.demos * n, unset);
  out_.slopes.setConstant(dofs, out_.demos * n, unset);
  const Eigen::Index count = std::max<Eigen::Index>(1, std::min<Eigen::Index>(std::max(1, threads), out_.demos));
  for (Eigen::Index w = 0; w < count; ++w) {
    auto worker = std::make_unique<Worker>();
    worker->first = out_.demos * w / count;
    worker->last = out_.demos * (w + 1) / count;
    worker->speed.setZero(dofs, n);
    workers_.push_back(std::move(worker));
  }
  for (auto& w : workers_)
    for (Eigen::Index i = w->first; i < w->last; ++i) {
      const Dmp& dmp = set.dmps[static_cast<std::size_t>(i)];
      w->integrators.emplace_back(set.formulation, dmp);
      w->interval.push_back(dmp.duration / static_cast<double>(n - 1));
      w->substeps.push_back(node_substeps(set.formulation, dmp.duration, n));
      w->velocity.resize(dofs);
    }
  try {
    for (std::size_t w = 0; w < workers_.size(); ++w) threads_.emplace_back([this, w] { work(w); });
  } catch (...) {  // no thread: the ones started stop before the error leaves
    stop_.store(true, std::memory_order_relaxed);
    for (std::thread& t : threads_) t.join();
    throw;
  }
}

void StreamedRollouts::work(std::size_t w) {
  // normalized_rollouts' loop with the nodes outermost; no allocation but an error's.
  Worker& me = *workers_[w];
  const auto n = static_cast<Eigen::Index>(out_.nodes);
  const std::size_t count = me.integrators.size();
  const std::vector<int>& substeps = me.substeps;
  const std::vector<double>& interval = me.interval;
  Eigen::VectorXd& velocity = me.velocity;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (stop_.load(std::memory_order_relaxed)) return;
    auto speed = me.speed.col(j);
    for (std::size_t k = 0; k < count; ++k) {
      DmpIntegrator& integrator = me.integrators[k];
      if (j > 0)
        for (int s = 0; s < substeps[k]; ++s) integrator.step(interval[k] / substeps[k]);
      integrator.velocity(velocity);
      const Eigen::Index column = j * out_.demos + me.first + static_cast<Eigen::Index>(k);
      auto position = out_.positions.col(column);
      auto slope = out_.slopes.col(column);
      position = integrator.position();
      const Dmp& dmp = integrator.dmp();
      slope = velocity * dmp.duration;
      if (!(position.allFinite() && slope.allFinite())) {
        try {
          require_finite_rollout(dmp, position);
          require_finite_rollout(dmp, slope);
        } catch (...) {
          me.failure = std::current_exception();
        }
        me.failed.store(true, std::memory_order_release);
        return;
      }
      speed = speed.cwiseMax(slope.cwiseAbs() / dmp.duration);
    }
    me.done.store(static_cast<std::size_t>(j + 1), std::memory_order_release);
  }
}

StreamedRollouts::~StreamedRollouts() {
  stop_.store(true, std::memory_order_relaxed);
  for (std::thread& t : threads_) t.join();
}

void StreamedRollouts::wait_slow(std::size_t j) const {
  for (;;) {
    std::size_t ready = out_.nodes;
    for (const auto& w : workers_) ready = std::min(ready, w->done.load(std::memory_order_acquire));
    ready_hint_.store(ready, std::memory_order_release);
    if (j < ready) return;
    // The lowest block that failed at or before node j (blocks are in demonstration order).
    for (const auto& w : workers_)
      if (w->failed.load(std::memory_order_acquire) && w->done.load(std::memory_order_acquire) <= j)
        std::rethrow_exception(w->failure);
    std::this_thread::yield();
  }
}

void StreamedRollouts::speed(std::size_t j, Eigen::Ref<Eigen::VectorXd> out) const {
  const auto c = static_cast<Eigen::Index>(j);
  out = workers_.front()->speed.col(c);
  for (std::size_t w = 1; w < workers_.size(); ++w) out = out.cwiseMax(workers_[w]->speed.col(c));
}

NormalizedRollouts without_demo(const NormalizedRollouts& rollouts, Eigen::Index j) {
  if (!rollouts.group_rows.empty() || rollouts.error_weights.size() > 0)
    throw UsageError("rollouts with orientation groups or error weights depend on the whole set");
  if (j < 0 || j >= rollouts.demos) throw UsageError("no demonstration " + std::to_string(j) + " in the rollouts");
  NormalizedRollouts out;
  out.nodes = rollouts.nodes;
  out.demos = rollouts.demos - 1;
  const Eigen::Index rows = rollouts.positions.rows(), n = rollouts.demos;
  out.positions.resize(rows, out.demos * static_cast<Eigen::Index>(out.nodes));
  out.slopes.resize(rollouts.slopes.rows(), out.positions.cols());
  for (std::size_t node = 0; node < rollouts.nodes; ++node) {
    const Eigen::Index from = static_cast<Eigen::Index>(node) * n, to = static_cast<Eigen::Index>(node) * out.demos;
    out.positions.middleCols(to, j) = rollouts.positions.middleCols(from, j);
    out.positions.middleCols(to + j, n - j - 1) = rollouts.positions.middleCols(from + j + 1, n - j - 1);
    out.slopes.middleCols(to, j) = rollouts.slopes.middleCols(from, j);
    out.slopes.middleCols(to + j, n - j - 1) = rollouts.slopes.middleCols(from + j + 1, n - j - 1);
  }
  return out;
}

}  // namespace tsm
