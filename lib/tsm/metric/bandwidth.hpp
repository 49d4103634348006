// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The bandwidth rules of metric-init: how a piece's alpha is set once its matrix M is
// known, their names (one table, for the tools' options and the metric's record), the
// nearest-neighbour rule, and reading back from a metric's record which rule (and
// kernel rule) made it. The loo rule's search is tune_bandwidth (leave_one_out.hpp).
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"
#include "tsm/metric/metric_io.hpp"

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

// The matrix of a piece: the one multidimensional scaling learns, or the isotropic
// one in standardized query units (metric_init.hpp).
enum class MetricShape { mds, standardized };
std::string matrix_name(MetricShape shape);  // "mds" or "standardized"

// The rule names metric-init, segment and the Python module take, in one place: a
// kernel rule is "loo" (chosen per piece: nullopt), "gaussian" or "local-linear"; a
// matrix rule "loo" (nullopt), "mds" or "standardized". Anything else is a
// UsageError naming `what` (the option or keyword it came from) and the names.
std::optional<Kernel> kernel_rule_from_name(const std::string& name, const std::string& what);
std::optional<MetricShape> matrix_rule_from_name(const std::string& name, const std::string& what);

// The matrix rule a metric was made with (from its record, as bandwidth_rule_of):
// mds or standardized when metric-init was given it (or, for records from before the
// choice, mds), unset when its nested leave-one-out chose it or the record does not say.
std::optional<MetricShape> matrix_rule_of(const RecordedMetric& metric);

// Per piece of `metric`: whether metric-init's nested leave-one-out chose the
// standardized matrix for it (record.matrix_choice, and record.matrix one entry per
// piece). Empty when the record does not say so for these pieces (a refined metric
// keeps metric-init's record; a segmented one with merges does not match it).
std::vector<bool> standardized_by_choice(const RecordedMetric& metric);

// The bandwidth rule a metric was made with, from its record (metric-init's, or the
// one it was refined or segmented from), with the fixed alpha where there is one.
// Unset when the record does not say.
std::optional<std::pair<BandwidthRule, double>> bandwidth_rule_of(const RecordedMetric& metric);

// The kernel rule a metric was made with (from its record, as bandwidth_rule_of):
// gaussian or local-linear when it was named, unset when metric-init chose it by the
// leave-one-out or the record does not say.
std::optional<Kernel> kernel_rule_of(const RecordedMetric& metric);
// Whether metric-init chose the kernels by the leave-one-out (its record says "loo").
bool kernels_chosen(const RecordedMetric& metric);

}  // namespace tsm
