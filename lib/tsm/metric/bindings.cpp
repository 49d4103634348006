// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/bindings.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"

namespace tsm {

namespace {
Eigen::Index index_of(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : it - names.begin();
}
}  // namespace

void scaled_rotation(const Eigen::Ref<const Eigen::VectorXd>& from, const Eigen::Ref<const Eigen::VectorXd>& to,
                     Eigen::Ref<Eigen::MatrixXd> out) {
  const Eigen::Index n = from.size();
  const double a = from.norm(), b = to.norm();
  if (!(a > 0) || !(b > 0)) throw UsageError("the similarity transport cannot rotate a start at the goal");
  if (n == 1) {
    out(0, 0) = to(0) / from(0);
    return;
  }
  if (n == 2) {
    // (to_x + i to_y) / (from_x + i from_y) as a 2 x 2 matrix.
    const double re = (to(0) * from(0) + to(1) * from(1)) / (a * a);
    const double im = (to(1) * from(0) - to(0) * from(1)) / (a * a);
    out(0, 0) = re;
    out(0, 1) = -im;
    out(1, 0) = im;
    out(1, 1) = re;
    return;
  }
  // The rotation in the plane of the unit vectors u = from / a and v = to / b:
  // I + K + K^2 / (1 + c) with K = v u^T - u v^T, c = u.v, and
  // K^2 = c (v u^T + u v^T) - v v^T - u u^T; entry by entry, allocating nothing.
  const double c = from.dot(to) / (a * b);
  if (!(1 + c > 1e-6))
    throw UsageError("the similarity transport cannot rotate a start onto the opposite side of the goal");
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      const double ui = from(i) / a, uj = from(j) / a, vi = to(i) / b, vj = to(j) / b;
      const double k = vi * uj - ui * vj, k2 = c * (vi * uj + ui * vj) - vi * vj - ui * uj;
      out(i, j) = (b / a) * ((i == j ? 1.0 : 0.0) + k + k2 / (1 + c));
    }
}

Eigen::MatrixXd scaled_rotation(const Eigen::VectorXd& from, const Eigen::VectorXd& to) {
  Eigen::MatrixXd out(from.size(), from.size());
  scaled_rotation(from, to, out);
  return out;
}

std::optional<SimilarityFrame> similarity_frame(const DmpSet& set, std::string* why) {
  auto fail = [&](const std::string& reason) -> std::optional<SimilarityFrame> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const std::size_t n = set.dmps.size();
  const auto dofs = static_cast<Eigen::Index>(set.dof_names.size());
  if (n < 2 || dofs == 0) return fail("it needs two demonstrations");
  SimilarityFrame frame;
  frame.centre = Eigen::VectorXd::Zero(dofs);
  for (const Dmp& dmp : set.dmps) frame.centre += dmp.goal;
  frame.centre /= static_cast<double>(n);
  double largest = 0, smallest = INFINITY;
  Eigen::VectorXd direction = Eigen::VectorXd::Zero(dofs);
  for (const Dmp& dmp : set.dmps) {
    const Eigen::VectorXd u = dmp.start - frame.centre;
    largest = std::max(largest, u.norm());
    smallest = std::min(smallest, u.norm());
    if (u.norm() > 0) direction += u / u.norm();
  }
  if (!(smallest > 0.05 * largest)) return fail("a demonstration starts at the goal (within 5 % of the largest start offset)");
  direction /= static_cast<double>(n);
  if (dofs >= 3) {
    if (!(direction.norm() >= 0.1)) return fail("the starts lie all around the goal (no mean direction)");
    frame.reference = direction.normalized();
    for (const Dmp& dmp : set.dmps)
      if (!((dmp.start - frame.centre).normalized().dot(frame.reference) > -0.9))
        return fail("a start lies opposite the starts' mean direction from the goal");
  } else {
    const Eigen::VectorXd first = set.dmps.front().start - frame.centre;
    frame.reference = direction.norm() > 1e-9 ? direction.normalized() : Eigen::VectorXd(first.normalized());
  }
  return frame;
}

bool similarity_applies(const DmpSet& set, const std::vector<QueryBinding>& bindings, std::string* why) {
  for (const std::string& dof : set.dof_names) {
    bool start = false;
    for (const QueryBinding& b : bindings)
      if (b.dof == dof) {
        if (b.to == QueryBinding::To::goal) {
          if (why) *why = "the goal of \"" + dof + "\" is bound";
          return false;
        }
        start = true;
      }
    if (!start) {
      if (why) *why = "the start of \"" + dof + "\" is not bound";
      return false;
    }
  }
  return similarity_frame(set, why).has_value();
}

std::optional<SimilarityFrame> similarity_transport(const DmpSet& set, const std::vector<QueryBinding>& bindings) {
  bool asked = false, all = true;
  for (const QueryBinding& b : bindings)
    if (b.to == QueryBinding::To::start) {
      asked = asked || b.transport == QueryBinding::Transport::similarity;
      all = all && b.transport == QueryBinding::Transport::similarity;
    }
  if (!asked) return std::nullopt;
  if (!all) throw UsageError("the similarity transport needs it on every start binding");
  std::string why;
  if (!similarity_applies(set, bindings, &why)) throw UsageError("the similarity transport does not apply: " + why);
  return similarity_frame(set);
}

void add_binding(const DmpSet& set, const QueryBinding& binding, std::vector<QueryBinding>& bindings) {
  if (index_of(set.dof_names, binding.dof) < 0)
    throw UsageError("\"" + binding.dof + "\" is not a degree of freedom of the DMP set");
  if (index_of(set.query_names, binding.query) < 0)
    throw UsageError("\"" + binding.query + "\" is not a query variable of the DMP set");
  for (const QueryBinding& other : bindings)
    if (other.dof == binding.dof && other.to == binding.to)
      throw UsageError("the " + std::string(QueryBinding::to_names.name(binding.to)) + " of \"" +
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

void turn_into_frame(const DmpSet& set, const SimilarityFrame& frame, NormalizedRollouts& rollouts) {
  rollouts.error_weights.resize(rollouts.demos);
  for (Eigen::Index i = 0; i < rollouts.demos; ++i) {
    const Eigen::VectorXd u = set.dmps[static_cast<std::size_t>(i)].start - frame.centre;
    const Eigen::MatrixXd to_frame = scaled_rotation(u, frame.reference);
    rollouts.error_weights(i) = u.squaredNorm();
    for (std::size_t j = 0; j < rollouts.nodes; ++j) {
      const Eigen::Index col = static_cast<Eigen::Index>(j) * rollouts.demos + i;
      rollouts.positions.col(col) = to_frame * (rollouts.positions.col(col) - frame.centre);
      rollouts.slopes.col(col) = to_frame * rollouts.slopes.col(col);
    }
  }
}

void remove_bound_parts(const DmpSet& set, const std::vector<QueryBinding>& bindings, NormalizedRollouts& rollouts) {
  if (bindings.empty() || rollouts.nodes < 2) return;
  if (const auto frame = similarity_transport(set, bindings)) {
    turn_into_frame(set, *frame, rollouts);
    return;
  }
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
