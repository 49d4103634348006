// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The CSV logs the tools keep with --log: one row per step of the work, in the order
// made, for plotting (scripts/plot) and for reading back what a run decided.
#include <string>
#include <vector>

#include "tsm/metric/metric_init.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/segment/segment.hpp"
#include "tsm/sim/task.hpp"

namespace tsm {

// metric-init --log: one CSV row per bandwidth evaluation on the whole set, in the
// order made. Columns: piece, candidate (its index in the piece's choice), kernel,
// ridge, matrix (mds or standardized), evaluation (from 1 within the search), alpha,
// loo_cost (the leave-one-out cost there), chosen (1 for the candidate the piece kept).
std::string format_init_log(const MetricInitReport& report);

// The learning curve as CSV: iteration, evaluations, mean_cost, best_cost (the
// objective, penalty included), then the cost of each piece of the best metric.
std::string format_refine_log(const RefineResult& result);

// segment --log: one CSV row per decision, in the order made. Columns: step (the merge
// or round it belongs to, from 1), kind (threshold: merged below the threshold;
// meaningless: merged beside a meaningless piece; heldout: a held-out merge
// candidate; evidence: a final boundary's held-out evidence), boundary (s), distance
// (eq. 5; empty for held-out candidates), rmse_increase and p (the held-out kinds),
// merged (1 or 0).
std::string format_segment_log(const SegmentResult& result);

// simulate-lwr demos --log: one CSV row per demonstration generated, in order. Columns:
// demo (from 1), id, the query variables, samples, duration (s), path_length (the
// summed length of the trajectory's steps over its degrees of freedom, in their units)
// and displacement (|y(T) - y(0)|, the same units).
std::string format_demos_log(const std::vector<std::string>& query_names, const std::vector<GeneratedDemo>& demos);

}  // namespace tsm
