// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Hand-made metrics for tests that need a known one rather than a learned one.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"

namespace tsm::test {

// One piece over [0, duration] s on `query_names`: the raw matrix `raw` stored as
// tsm::normalize_piece stores it (M = raw / trace(raw), alpha * trace(raw)).
inline Metric one_piece_metric(std::vector<std::string> query_names, double duration, const Eigen::MatrixXd& raw,
                               double alpha, Kernel kernel = Kernel::gaussian) {
  Metric metric;
  metric.query_names = std::move(query_names);
  metric.duration = duration;
  MetricPiece piece;
  piece.t_begin = 0;
  piece.t_end = duration;
  normalize_piece(raw, alpha, piece);
  piece.kernel = kernel;
  metric.pieces = {piece};
  return metric;
}

}  // namespace tsm::test
