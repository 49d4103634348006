// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Sub-task registration (dmp-fit --segments). A demonstration with interior sub-task
// boundaries b_1 < ... < b_{K-1} (seconds from its first sample, in its own time
// r in [0, tau]) is fitted in registered time u in [0, tau], the piecewise-linear map
//
//   u(r) through the knots (0, 0), (b_k, p_k tau), (tau, tau),
//
// with the same phases p_k for every demonstration of the set: p_k = mean_i b_ik / tau_i.
// In registered time sub-task k spans the phases [p_{k-1}, p_k] in every demonstration,
// so a metric piece over those phases covers one sub-task in all of them, and the
// demonstrations' normalized rollouts (normalized_rollouts.hpp) are aligned.
//
// A blend maps back through the blended timing: sub-task k lasts
//   D_k = min_i d_ik + sum_i w_i (d_ik - min_i d_ik),   d_ik = b_ik - b_i,k-1,
// with the weights w of the sub-task's timing piece (the Blender chooses it by
// leave-one-out: the metric piece of its shape, or a standardized local-linear fit),
// floored at half the shortest demonstration's d_ik (local-linear weights may be
// negative), and the output time t is the piecewise-linear map through
// (sum_{j<=k} D_j, p_k).
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tsm {

// y(x) on the piecewise-linear curve through the knots (xs, ys) (both increasing, the
// same size >= 2), clamped to the end values outside [xs(0), xs(end)].
double piecewise_linear(double x, const Eigen::Ref<const Eigen::VectorXd>& xs,
                        const Eigen::Ref<const Eigen::VectorXd>& ys);

// The knots of one demonstration's map: (0, b_1, ..., b_{K-1}, tau) in its own time,
// and (0, p_1 tau, ..., p_{K-1} tau, tau) in registered time.
Eigen::VectorXd own_knots(const Eigen::VectorXd& boundaries, double tau);
Eigen::VectorXd registered_knots(const Eigen::VectorXd& phases, double tau);

// One demonstration's cut as a segmentation file gives it: interior boundaries
// (seconds from its first sample) and one label per segment.
struct SubTaskCut {
  std::string id;
  std::vector<double> boundaries;
  std::vector<int> labels;
};

// The sub-tasks every demonstration has, in order, and per demonstration the boundary
// where each of them but the first first starts; a label that some demonstrations lack
// is merged into the sub-task before it (listed in `merged`). UsageError naming the
// demonstration when its labels go back (segment's labels follow one reference's order,
// so they do not), or when fewer than two sub-tasks are common to all.
struct CommonSubTasks {
  std::vector<int> labels;
  std::vector<Eigen::VectorXd> boundaries;
  std::vector<int> merged;
};
CommonSubTasks common_sub_tasks(const std::vector<SubTaskCut>& cuts);

// p_k = mean_i b_ik / tau_i. UsageError when the boundary counts differ, or a
// boundary is not strictly inside (0, tau_i) and increasing.
Eigen::VectorXd common_phases(const std::vector<Eigen::VectorXd>& boundaries, const std::vector<double>& durations);

}  // namespace tsm
