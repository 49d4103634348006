// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/time_warp.hpp"

#include <algorithm>
#include <string>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

double piecewise_linear(double x, const Eigen::Ref<const Eigen::VectorXd>& xs,
                        const Eigen::Ref<const Eigen::VectorXd>& ys) {
  const Eigen::Index last = xs.size() - 1;
  if (x <= xs(0)) return ys(0);
  if (x >= xs(last)) return ys(last);
  Eigen::Index k = 0;
  while (k + 1 < last && x >= xs(k + 1)) ++k;  // a handful of knots: a scan beats a bisection
  const double f = (x - xs(k)) / (xs(k + 1) - xs(k));
  return ys(k) + f * (ys(k + 1) - ys(k));
}

Eigen::VectorXd own_knots(const Eigen::VectorXd& boundaries, double tau) {
  Eigen::VectorXd k(boundaries.size() + 2);
  k << 0.0, boundaries, tau;
  return k;
}

Eigen::VectorXd registered_knots(const Eigen::VectorXd& phases, double tau) {
  Eigen::VectorXd k(phases.size() + 2);
  k << 0.0, phases * tau, tau;
  return k;
}

CommonSubTasks common_sub_tasks(const std::vector<SubTaskCut>& cuts) {
  if (cuts.empty()) throw UsageError("registering sub-tasks needs at least one demonstration");
  auto has = [](const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); };
  for (const SubTaskCut& c : cuts)
    for (std::size_t k = 1; k < c.labels.size(); ++k)
      if (c.labels[k] < c.labels[k - 1])
        throw UsageError("demonstration " + c.id + ": its labels go back (" + std::to_string(c.labels[k - 1]) +
                         " then " + std::to_string(c.labels[k]) +
                         "); registering needs sub-tasks in one order in every demonstration");
  CommonSubTasks out;
  for (const SubTaskCut& c : cuts)
    for (int label : c.labels) {
      bool everywhere = true;
      for (const SubTaskCut& other : cuts) everywhere = everywhere && has(other.labels, label);
      std::vector<int>& into = everywhere ? out.labels : out.merged;
      if (!has(into, label)) into.push_back(label);
    }
  std::sort(out.labels.begin(), out.labels.end());  // labels do not go back: their order
  std::sort(out.merged.begin(), out.merged.end());
  if (out.labels.size() < 2)
    throw UsageError("its demonstrations have fewer than two sub-tasks in common: nothing to register");
  for (const SubTaskCut& c : cuts) {
    Eigen::VectorXd b(static_cast<Eigen::Index>(out.labels.size()) - 1);
    for (std::size_t k = 1; k < out.labels.size(); ++k) {
      const auto first = std::find(c.labels.begin(), c.labels.end(), out.labels[k]) - c.labels.begin();
      b(static_cast<Eigen::Index>(k) - 1) = c.boundaries[static_cast<std::size_t>(first) - 1];
    }
    out.boundaries.push_back(b);
  }
  return out;
}

Eigen::VectorXd common_phases(const std::vector<Eigen::VectorXd>& boundaries, const std::vector<double>& durations) {
  if (boundaries.empty()) throw UsageError("registering sub-tasks needs at least one demonstration");
  const Eigen::Index count = boundaries[0].size();
  Eigen::VectorXd phases = Eigen::VectorXd::Zero(count);
  for (std::size_t i = 0; i < boundaries.size(); ++i) {
    const Eigen::VectorXd& b = boundaries[i];
    if (b.size() != count)
      throw UsageError("demonstration " + std::to_string(i + 1) + " has " + std::to_string(b.size()) +
                       " sub-task boundaries, the first has " + std::to_string(count));
    for (Eigen::Index k = 0; k < count; ++k)
      if (!(b(k) > (k ? b(k - 1) : 0.0)) || !(b(k) < durations[i]))
        throw UsageError("demonstration " + std::to_string(i + 1) + ": boundary " + format_number(b(k)) +
                         " s is not strictly inside its duration (0, " + format_number(durations[i]) +
                         " s) after the previous one");
    phases += b / durations[i];
  }
  return phases / static_cast<double>(boundaries.size());
}

}  // namespace tsm
