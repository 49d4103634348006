// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/bandwidth.hpp"

#include <vector>

#include "tsm/base/errors.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {


std::string bandwidth_rule_name(BandwidthRule rule) { return bandwidth_rule_names.name(rule); }

std::string matrix_name(MetricShape shape) { return matrix_names.name(shape); }

std::optional<Kernel> kernel_rule_from_name(const std::string& name, const std::string& what) {
  if (name == "loo") return std::nullopt;
  if (const std::optional<Kernel> kernel = kernel_names.find(name)) return kernel;
  throw UsageError(what + ": expected " + kernel_names.list("loo") + ", got \"" + excerpt(name) + "\"");
}

std::optional<MetricShape> matrix_rule_from_name(const std::string& name, const std::string& what) {
  if (name == "loo") return std::nullopt;
  if (const std::optional<MetricShape> shape = matrix_names.find(name)) return shape;
  throw UsageError(what + ": expected " + matrix_names.list("loo") + ", got \"" + excerpt(name) + "\"");
}

std::optional<BandwidthRule> bandwidth_rule_from_name(const std::string& name) {
  return bandwidth_rule_names.find(name);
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
