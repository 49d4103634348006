// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/provenance.hpp"

#include <algorithm>

namespace tsm {

std::optional<std::pair<BandwidthRule, double>> bandwidth_rule_of(const RecordedMetric& metric) {
  const std::optional<InitRules>& init = metric.provenance.init;
  if (!init || !init->bandwidth) return std::nullopt;
  return std::make_pair(*init->bandwidth, *init->bandwidth == BandwidthRule::fixed ? init->alpha : 1.0);
}

std::optional<Kernel> kernel_rule_of(const RecordedMetric& metric) {
  const std::optional<InitRules>& init = metric.provenance.init;
  if (!init || init->kernels_chosen) return std::nullopt;
  return init->kernel;
}

bool kernels_chosen(const RecordedMetric& metric) {
  return metric.provenance.init && metric.provenance.init->kernels_chosen;
}

std::optional<MetricShape> matrix_rule_of(const RecordedMetric& metric) {
  const std::optional<InitRules>& init = metric.provenance.init;
  if (!init || init->matrix_chosen) return std::nullopt;
  if (!init->matrix_listed || init->matrix.empty()) return MetricShape::mds;
  const bool all = std::all_of(init->matrix.begin(), init->matrix.end(),
                               [](MetricShape s) { return s == MetricShape::standardized; });
  return all ? MetricShape::standardized : MetricShape::mds;
}

std::vector<bool> standardized_by_choice(const RecordedMetric& metric) {
  const std::optional<InitRules>& init = metric.provenance.init;
  if (!init || !init->matrix_chosen || !init->matrix_listed || init->matrix.size() != metric.pieces.size()) return {};
  std::vector<bool> out;
  for (MetricShape s : init->matrix) out.push_back(s == MetricShape::standardized);
  return out;
}

}  // namespace tsm
