// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The metric file (`format: tsm-metric`, `version: 1`; schemas/metric.schema.json),
// and the metric with its record.
//
// A piece may name its own `kernel` ("local-linear" with its `ridge`); without one it
// takes the file's (gaussian). The reader refuses: M not square or of the wrong size,
// M not symmetric, a negative eigenvalue beyond rounding, M zero (for uniform weights
// give any M with alpha 0: normalize_piece's I / n is for learned matrices that
// vanish), pieces that overlap or leave gaps or do not cover [0, duration]. A matrix
// without unit trace is accepted and normalized (its trace goes into alpha).
#include <optional>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "tsm/io/document.hpp"
#include "tsm/metric/metric.hpp"

namespace tsm {

// A metric with its record: how it was made, which the metric file carries as
// `record` (metric-init's method and rules, metric-refine's search with the initial
// record inside, segment's merges with the input's inside). Blending takes the
// Metric and never reads the record; the learners write it and read back from it the
// rules a metric was made with (bandwidth.hpp).
struct RecordedMetric : Metric {
  Json record = Json::object();

  RecordedMetric() = default;
  // Explicit, so that a function that reads the record is never handed a metric
  // without one unnoticed.
  explicit RecordedMetric(Metric metric, Json made = Json::object()) : Metric(std::move(metric)), record(std::move(made)) {}
};

Json metric_to_json(const RecordedMetric& metric);
// A matrix as JSON rows, and back (unset unless n rows of n numbers).
Json matrix_json(const Eigen::MatrixXd& m);
std::optional<Eigen::MatrixXd> matrix_of_json(const Json& rows, Eigen::Index n);
RecordedMetric metric_from_document(const Document& doc);
RecordedMetric load_metric(const std::string& path);

}  // namespace tsm
