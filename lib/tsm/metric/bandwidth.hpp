// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The bandwidth rules of metric-init (BandwidthRule, provenance.hpp): how a piece's
// alpha is set once its matrix M is known, their names (one table, for the tools'
// options and the metric's record), and the nearest-neighbour rule. The loo rule's
// search is tune_bandwidth (leave_one_out.hpp).
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"
#include "tsm/metric/provenance.hpp"

namespace tsm {

// "loo", "nearest", "paper", "fixed".
std::string bandwidth_rule_name(BandwidthRule rule);
// The rule with that name; unset for any other text (a number, for the fixed rule).
std::optional<BandwidthRule> bandwidth_rule_from_name(const std::string& name);

// The nearest rule: 1 / the median over demonstrations (rows of `queries`, n x q) of
// the squared distance (q_i - q_j)^T M (q_i - q_j) to the nearest other one farther
// than `distinct`; 0 when no demonstration has one.
double nearest_bandwidth(const Eigen::MatrixXd& queries, const Eigen::MatrixXd& M, double distinct);

std::string matrix_name(MetricShape shape);  // "mds" or "standardized"

// The rule names metric-init, segment and the Python module take, in one place: a
// kernel rule is "loo" (chosen per piece: nullopt), "gaussian" or "local-linear"; a
// matrix rule "loo" (nullopt), "mds" or "standardized". Anything else is a
// UsageError naming `what` (the option or keyword it came from) and the names.
std::optional<Kernel> kernel_rule_from_name(const std::string& name, const std::string& what);
std::optional<MetricShape> matrix_rule_from_name(const std::string& name, const std::string& what);

}  // namespace tsm
