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

// metric-init's record inside a metric's (refined or segmented ones keep it under
// "initial" or "input"), or null.
const Json* metric_init_record(const RecordedMetric& metric) {
  const Json* record = &metric.record;
  for (int depth = 0; depth < 64 && record->is_object(); ++depth) {
    if (record->value("made_by", "") == "metric-init") return record;
    const char* inner = record->contains("initial") ? "initial" : record->contains("input") ? "input" : nullptr;
    if (!inner) break;
    record = &(*record)[inner];
  }
  return nullptr;
}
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

std::optional<std::pair<BandwidthRule, double>> bandwidth_rule_of(const RecordedMetric& metric) {
  const Json* record = metric_init_record(metric);
  if (!record || !record->contains("bandwidth") || !(*record)["bandwidth"].is_string()) return std::nullopt;
  const std::optional<BandwidthRule> rule = bandwidth_rule_from_name((*record)["bandwidth"].get<std::string>());
  if (!rule) return std::nullopt;
  if (*rule != BandwidthRule::fixed) return std::make_pair(*rule, 1.0);
  if (record->contains("alpha") && (*record)["alpha"].is_number())
    return std::make_pair(BandwidthRule::fixed, (*record)["alpha"].get<double>());
  return std::nullopt;
}

std::optional<Kernel> kernel_rule_of(const RecordedMetric& metric) {
  const Json* record = metric_init_record(metric);
  if (!record) return std::nullopt;
  // Records from before the kernel choice name none: they were Gaussian.
  const std::string kernel =
      record->contains("kernel") && (*record)["kernel"].is_string() ? (*record)["kernel"].get<std::string>() : "gaussian";
  if (kernel == "local-linear") return Kernel::local_linear;
  if (kernel == "gaussian") return Kernel::gaussian;
  return std::nullopt;
}

bool kernels_chosen(const RecordedMetric& metric) {
  const Json* record = metric_init_record(metric);
  return record && record->contains("kernel") && (*record)["kernel"].is_string() &&
         (*record)["kernel"].get<std::string>() == "loo";
}

std::optional<MetricShape> matrix_rule_of(const RecordedMetric& metric) {
  const Json* record = metric_init_record(metric);
  if (!record || record->contains("matrix_choice")) return std::nullopt;
  if (!record->contains("matrix") || !(*record)["matrix"].is_array()) return MetricShape::mds;
  for (const Json& m : (*record)["matrix"])
    if (m != "standardized") return MetricShape::mds;
  return (*record)["matrix"].empty() ? MetricShape::mds : MetricShape::standardized;
}

std::vector<bool> standardized_by_choice(const RecordedMetric& metric) {
  const Json* record = metric_init_record(metric);
  if (!record || !record->contains("matrix_choice") || !record->contains("matrix")) return {};
  const Json& matrix = (*record)["matrix"];
  if (!matrix.is_array() || matrix.size() != metric.pieces.size()) return {};
  std::vector<bool> out;
  for (const Json& m : matrix) out.push_back(m == "standardized");
  return out;
}

}  // namespace tsm
