// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The metric file (`format: tsm-metric`, `version: 1`; schemas/metric.schema.json),
// and the metric's provenance as its `record`.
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

#include "tsm/formats/document.hpp"
#include "tsm/metric/metric.hpp"
#include "tsm/metric/provenance.hpp"

namespace tsm {

// A record read from a file, kept as it was: written back unchanged (a record by
// another version, or by hand, loses nothing on its way through a tool).
struct StoredRecord : ProvenanceStep {
  Json record;
  explicit StoredRecord(Json r) : record(std::move(r)) {}
};

// A metric's provenance as the file's `record` (an empty object when nothing is
// recorded): each step's account, the step it was made from inside it (`initial` for
// metric-refine, `input` for segment). RunError for a step of a kind this file has no
// form for.
Json record_json(const MetricProvenance& provenance);
// The provenance of a metric whose file has this record: the record kept as it is
// (StoredRecord), and the rules of metric-init's record inside it, at any depth of
// `initial` and `input`, read into InitRules.
MetricProvenance provenance_of_record(const Json& record);

Json metric_to_json(const RecordedMetric& metric);
// A matrix as JSON rows, and back (unset unless n rows of n numbers).
Json matrix_json(const Eigen::MatrixXd& m);
std::optional<Eigen::MatrixXd> matrix_of_json(const Json& rows, Eigen::Index n);
RecordedMetric metric_from_document(const Document& doc);
RecordedMetric load_metric(const std::string& path);

}  // namespace tsm
