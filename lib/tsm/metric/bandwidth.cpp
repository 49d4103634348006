// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/bandwidth.hpp"

#include <array>
#include <vector>

#include "tsm/base/errors.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

namespace {
constexpr std::array<std::pair<BandwidthRule, const char*>, 4> names{{{BandwidthRule::loo, "loo"},
                                                                       {BandwidthRule::nearest, "nearest"},
                                                                       {BandwidthRule::paper, "paper"},
                                                                       {BandwidthRule::fixed, "fixed"}}};

}  // namespace

std::string bandwidth_rule_name(BandwidthRule rule) {
  for (const auto& [r, name] : names)
    if (r == rule) return name;
  return "fixed";
}

std::string matrix_name(MetricShape shape) { return shape == MetricShape::standardized ? "standardized" : "mds"; }

std::optional<Kernel> kernel_rule_from_name(const std::string& name, const std::string& what) {
  if (name == "loo") return std::nullopt;
  if (name == kernel_name(Kernel::gaussian)) return Kernel::gaussian;
  if (name == kernel_name(Kernel::local_linear)) return Kernel::local_linear;
  throw UsageError(what + ": expected loo, gaussian or local-linear, got \"" + name + "\"");
}

std::optional<MetricShape> matrix_rule_from_name(const std::string& name, const std::string& what) {
  if (name == "loo") return std::nullopt;
  if (name == matrix_name(MetricShape::mds)) return MetricShape::mds;
  if (name == matrix_name(MetricShape::standardized)) return MetricShape::standardized;
  throw UsageError(what + ": expected loo, mds or standardized, got \"" + name + "\"");
}

std::optional<BandwidthRule> bandwidth_rule_from_name(const std::string& name) {
  for (const auto& [r, n] : names)
    if (name == n) return r;
  return std::nullopt;
}

double nearest_bandwidth(const Eigen::MatrixXd& queries, const Eigen::MatrixXd& M, double distinct) {
  const Eigen::Index n = queries.rows();
  std::vector<double> nearest;
  for (Eigen::Index i = 0; i < n; ++i) {
    double best = 1e300;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;
      const Eigen::VectorXd diff = (queries.row(i) - queries.row(j)).transpose();
      const double d = diff.dot(M * diff);
      if (d > distinct) best = std::min(best, d);
    }
    if (best < 1e300) nearest.push_back(best);
  }
  return nearest.empty() ? 0.0 : 1.0 / median(nearest);
}

}  // namespace tsm
