// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Every demonstration's DMP rolled out on one grid of normalized time
// s_j = j / (nodes - 1), so that demonstrations of different durations can be
// compared and blended sample by sample: positions y_i(s_j) and slopes dy_i/ds.
#include <atomic>
#include <cstddef>
#include <exception>
#include <memory>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "tsm/dmp/dmp.hpp"
#include "tsm/dmp/rollout.hpp"

namespace tsm {

struct NormalizedRollouts {
  std::size_t nodes = 0;
  Eigen::Index demos = 0;
  Eigen::MatrixXd positions;   // dofs x (demos * nodes): node j is columns [j demos, (j + 1) demos)
  Eigen::MatrixXd slopes;      // dy/ds (= tau y'), same layout
  // Per demonstration, the factor a leave-one-out multiplies its squared error by
  // (empty: 1). The similarity transport's samples are each demonstration in a common
  // frame, and a held-out one's error there is its real error over its scale squared
  // (metric/bindings.hpp).
  Eigen::VectorXd error_weights;
  // With orientation groups (DmpSet::orientations), per group: its first row, and
  // the reference orientation r(s_j) of every node (4 x nodes): Markley's mean of the
  // demonstrations' orientations there, signed continuously along s. The group's rows
  // then hold the chart coordinates
  //   c_i(s_j) = Log(q_i(s_j) r(s_j)^-1),  q_i = Exp(e_i) g_i  (taken in r's hemisphere),
  // not the DMP's own goal-relative e_i, so that every demonstration is in one chart and
  // a blend sum_i w_i c_i(s) is one orientation, Exp(sum_i w_i c_i) r(s), whatever any
  // q_i's sign; |c_i - c_k| is their geodesic angle to first order. Between nodes, r is
  // slerped; the slopes are dc_i/ds with that r (the mean of the two one-sided
  // derivatives at an inner node).
  std::vector<Eigen::Index> group_rows;
  std::vector<Eigen::Matrix4Xd> references;
  // Per group, the six entries (xx, yy, zz, xy, xz, yz) of c_i c_i^T, and their slopes
  // (6 groups x (demos * nodes), the layout of `positions`): blended with the same
  // weights they give the second moment S = sum_i w_i c_i c_i^T, and with it the
  // Karcher mean to third order (Blender; docs/method.md, "Orientations").
  Eigen::MatrixXd moments, moment_slopes;
  auto node_moments(std::size_t j) const { return moments.middleCols(static_cast<Eigen::Index>(j) * demos, demos); }
  auto node_moment_slopes(std::size_t j) const {
    return moment_slopes.middleCols(static_cast<Eigen::Index>(j) * demos, demos);
  }

  auto node_positions(std::size_t j) const { return positions.middleCols(static_cast<Eigen::Index>(j) * demos, demos); }
  auto node_slopes(std::size_t j) const { return slopes.middleCols(static_cast<Eigen::Index>(j) * demos, demos); }
};

// nodes >= 2. RK4 with the same sub-step bound as rollout_positions. With `only`
// (one flag per demonstration), the others are not rolled out: their positions and
// slopes are zero (an offline blend that knows which demonstrations it weighs). The
// demonstrations are rolled out on up to `threads` threads, each its own, so the
// result does not depend on the count; of several that leave the range of a double,
// the first one's error is thrown.
NormalizedRollouts normalized_rollouts(const DmpSet& set, std::size_t nodes, const std::vector<bool>& only = {},
                                       int threads = 1);

// normalized_rollouts(set, nodes) filled node by node on worker threads while its
// reader runs, so that a controller's first setpoint does not wait for the last node:
// every demonstration's integrator takes the same steps as there, so node j holds
// the same numbers to the bit once wait(j) has returned. The workers take contiguous
// blocks of demonstrations, each roll its block out node after node and publishes
// its progress (release; wait() acquires). For sets without orientation groups
// (whose chart needs every demonstration at a node and the next node's mean).
// A rollout that leaves the range of a double stops its worker; wait() for that node
// or a later one throws its RunError (normalized_rollouts' message).
class StreamedRollouts {
 public:
  // Allocates the result (filled with NaN, so that it is resident from the start) and starts
  // min(threads, demonstrations) workers (at least 1).
  // UsageError for orientation groups or fewer than 2 nodes.
  StreamedRollouts(const DmpSet& set, std::size_t nodes, int threads);
  ~StreamedRollouts();  // stops the workers and joins them
  StreamedRollouts(const StreamedRollouts&) = delete;
  StreamedRollouts& operator=(const StreamedRollouts&) = delete;

  // Node j's columns (and speed(j)) are complete after wait(j); the others are being written.
  const NormalizedRollouts& rollouts() const { return out_; }
  // Returns once node j is rolled out (spinning with yields: the workers are meant to
  // be ahead of the reader). No allocation once it has returned for the last node.
  void wait(std::size_t j) const {
    if (j < ready_hint_.load(std::memory_order_acquire)) return;
    wait_slow(j);
  }
  bool finished() const { return ready_hint_.load(std::memory_order_acquire) >= out_.nodes; }
  // Per DOF, max_i |y_i'| at node j in the demonstrations' own time (the Blender's node
  // speed), into `out` (size dofs); after wait(j).
  void speed(std::size_t j, Eigen::Ref<Eigen::VectorXd> out) const;

 private:
  void work(std::size_t worker);
  void wait_slow(std::size_t j) const;

  NormalizedRollouts out_;
  struct Worker {
    Eigen::Index first = 0, last = 0;       // its demonstrations [first, last)
    std::vector<DmpIntegrator> integrators;  // one per demonstration of the block
    std::vector<int> substeps;               // RK4 steps per node interval, per demonstration
    std::vector<double> interval;            // seconds between nodes, per demonstration
    Eigen::VectorXd velocity;                // work's buffer: the worker allocates nothing
    Eigen::MatrixXd speed;                   // dofs x nodes: the max over its block
    std::atomic<std::size_t> done{0};        // nodes complete
    std::exception_ptr failure;              // set before `failed`
    std::atomic<bool> failed{false};
  };
  std::vector<std::unique_ptr<Worker>> workers_;
  mutable std::atomic<std::size_t> ready_hint_{0};  // min over the workers' done, as last seen
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

// The same rollouts without demonstration `j` (its columns dropped from every node):
// what normalized_rollouts gives for the set without it, bit for bit, when there are
// no orientation groups (whose reference orientations are means over the set).
// UsageError for rollouts with orientation groups or per-demonstration error weights.
NormalizedRollouts without_demo(const NormalizedRollouts& rollouts, Eigen::Index j);

}  // namespace tsm
