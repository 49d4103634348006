// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/normalized_rollouts.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/dmp/rollout.hpp"
#include "tsm/base/errors.hpp"

namespace tsm {

NormalizedRollouts normalized_rollouts(const DmpSet& set, std::size_t nodes, const std::vector<bool>& only) {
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
  Eigen::VectorXd velocity(dofs);
  if (!only.empty()) {
    out.positions.setZero();
    out.slopes.setZero();
  }
  for (Eigen::Index i = 0; i < out.demos; ++i) {
    if (!only.empty() && !only[static_cast<std::size_t>(i)]) continue;
    const Dmp& dmp = set.dmps[static_cast<std::size_t>(i)];
    DmpIntegrator integrator(set.formulation, dmp);
    const double max_step = dmp.duration * std::min(0.25 / set.formulation.alpha_z, 0.25 * set.formulation.sigma());
    const double interval = dmp.duration / static_cast<double>(n - 1);
    const int substeps = std::max(1, static_cast<int>(std::ceil(interval / max_step)));
    for (Eigen::Index j = 0; j < n; ++j) {
      if (j > 0)
        for (int k = 0; k < substeps; ++k) integrator.step(interval / substeps);
      integrator.velocity(velocity);
      out.positions.col(j * out.demos + i) = integrator.position();
      out.slopes.col(j * out.demos + i) = velocity * dmp.duration;
      require_finite_rollout(dmp, out.positions.col(j * out.demos + i));
      require_finite_rollout(dmp, out.slopes.col(j * out.demos + i));
    }
  }
  return out;
}

}  // namespace tsm
