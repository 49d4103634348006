// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/bindings.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/io/errors.hpp"

namespace tsm {

namespace {
Eigen::Index index_of(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : it - names.begin();
}
}  // namespace

void add_binding(const DmpSet& set, const QueryBinding& binding, std::vector<QueryBinding>& bindings) {
  if (index_of(set.dof_names, binding.dof) < 0)
    throw UsageError("\"" + binding.dof + "\" is not a degree of freedom of the DMP set");
  if (index_of(set.query_names, binding.query) < 0)
    throw UsageError("\"" + binding.query + "\" is not a query variable of the DMP set");
  for (const QueryBinding& other : bindings)
    if (other.dof == binding.dof && other.to == binding.to)
      throw UsageError("the " + std::string(binding.to == QueryBinding::To::start ? "start" : "goal") + " of \"" +
                       binding.dof + "\" is bound twice");
  bindings.push_back(binding);
}

std::vector<QueryBinding> detect_bindings(const DmpSet& set, const NormalizedRollouts& rollouts) {
  std::vector<QueryBinding> out;
  const std::size_t n = set.dmps.size();
  if (n < 2 || rollouts.demos != static_cast<Eigen::Index>(n)) return out;
  const Eigen::Index dofs = static_cast<Eigen::Index>(set.dof_names.size());
  const Eigen::Index q = static_cast<Eigen::Index>(set.query_names.size());
  // Each DOF's scale: the largest extent of one demonstration's motion in it, or the
  // spread of the starts, whichever is larger.
  Eigen::VectorXd scale = Eigen::VectorXd::Zero(dofs);
  for (Eigen::Index i = 0; i < rollouts.demos; ++i) {
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(dofs, INFINITY), hi = -lo;
    for (std::size_t j = 0; j < rollouts.nodes; ++j) {
      lo = lo.cwiseMin(rollouts.node_positions(j).col(i));
      hi = hi.cwiseMax(rollouts.node_positions(j).col(i));
    }
    scale = scale.cwiseMax(hi - lo);
  }
  std::vector<bool> query_used(static_cast<std::size_t>(q), false);
  for (const QueryBinding::To to : {QueryBinding::To::start, QueryBinding::To::goal})
    for (Eigen::Index d = 0; d < dofs; ++d) {
      double lo = INFINITY, hi = -INFINITY;
      for (const Dmp& dmp : set.dmps) {
        lo = std::min(lo, dmp.start(d));
        hi = std::max(hi, dmp.start(d));
      }
      const double tolerance = 1e-2 * std::max(scale(d), hi - lo);
      if (!(tolerance > 0)) continue;
      for (Eigen::Index k = 0; k < q; ++k) {
        if (query_used[static_cast<std::size_t>(k)]) continue;
        double qlo = INFINITY, qhi = -INFINITY, gap = 0;
        for (const Dmp& dmp : set.dmps) {
          const double end = to == QueryBinding::To::start ? dmp.start(d) : dmp.goal(d);
          qlo = std::min(qlo, dmp.query(k));
          qhi = std::max(qhi, dmp.query(k));
          gap = std::max(gap, std::fabs(dmp.query(k) - end));
        }
        if (qhi > qlo && gap <= tolerance) {
          out.push_back({set.query_names[static_cast<std::size_t>(k)], set.dof_names[static_cast<std::size_t>(d)], to});
          query_used[static_cast<std::size_t>(k)] = true;
          break;
        }
      }
    }
  return out;
}

void remove_bound_parts(const DmpSet& set, const std::vector<QueryBinding>& bindings, NormalizedRollouts& rollouts) {
  if (bindings.empty() || rollouts.nodes < 2) return;
  const double step = 1.0 / static_cast<double>(rollouts.nodes - 1);
  for (const QueryBinding& b : bindings) {
    const Eigen::Index d = index_of(set.dof_names, b.dof);
    if (d < 0) throw UsageError("\"" + b.dof + "\" is not a degree of freedom of the DMP set");
    const bool start = b.to == QueryBinding::To::start;
    for (std::size_t j = 0; j < rollouts.nodes; ++j) {
      const double s = static_cast<double>(j) * step;
      const double h = unit_start_response(set.formulation, s);
      // dh/ds by central differences (one-sided at the ends, where h is clamped).
      const double e = 1e-6, a = std::max(0.0, s - e), c = std::min(1.0, s + e);
      const double dh = (unit_start_response(set.formulation, c) - unit_start_response(set.formulation, a)) / (c - a);
      for (Eigen::Index i = 0; i < rollouts.demos; ++i) {
        const Dmp& dmp = set.dmps[static_cast<std::size_t>(i)];
        const Eigen::Index col = static_cast<Eigen::Index>(j) * rollouts.demos + i;
        if (start) {
          rollouts.positions(d, col) -= dmp.start(d) * h;
          rollouts.slopes(d, col) -= dmp.start(d) * dh;
        } else {
          rollouts.positions(d, col) -= dmp.goal(d) * (1 - h);
          rollouts.slopes(d, col) += dmp.goal(d) * dh;
        }
      }
    }
  }
}

NormalizedRollouts loo_rollouts(const DmpSet& set, std::size_t nodes, const std::vector<QueryBinding>& bindings) {
  NormalizedRollouts r = normalized_rollouts(set, nodes);
  remove_bound_parts(set, bindings, r);
  return r;
}

}  // namespace tsm
