// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The bandwidth rules of metric-init: how a piece's alpha is set once its matrix M is
// known, their names (one table, for the tools' options and the metric's record), the
// nearest-neighbour rule, and reading back from a metric's record which rule (and
// kernel rule) made it. The loo rule's search is tune_bandwidth (leave_one_out.hpp).
#include <optional>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"

namespace tsm {

enum class BandwidthRule {
  loo,      // alpha minimizing the leave-one-out reproduction cost over the piece
  nearest,  // alpha = 1 / median over demonstrations of the squared distance to the nearest
            // other at a distinct distance (above 1e-6 of the median pairwise distance)
  paper,    // the seed authors': M / M[0][0] with alpha 1
  fixed     // alpha given
};

// "loo", "nearest", "paper", "fixed".
std::string bandwidth_rule_name(BandwidthRule rule);
// The rule with that name; unset for any other text (a number, for the fixed rule).
std::optional<BandwidthRule> bandwidth_rule_from_name(const std::string& name);

// The nearest rule: 1 / the median over demonstrations (rows of `queries`, n x q) of
// the squared distance (q_i - q_j)^T M (q_i - q_j) to the nearest other one farther
// than `distinct`; 0 when no demonstration has one.
double nearest_bandwidth(const Eigen::MatrixXd& queries, const Eigen::MatrixXd& M, double distinct);

// The bandwidth rule a metric was made with, from its record (metric-init's, or the
// one it was refined or segmented from), with the fixed alpha where there is one.
// Unset when the record does not say.
std::optional<std::pair<BandwidthRule, double>> bandwidth_rule_of(const Metric& metric);

// The kernel rule a metric was made with (from its record, as bandwidth_rule_of):
// gaussian or local-linear when it was named, unset when metric-init chose it by the
// leave-one-out or the record does not say.
std::optional<Kernel> kernel_rule_of(const Metric& metric);

}  // namespace tsm
