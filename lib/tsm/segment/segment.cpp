// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/segment/segment.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/io/errors.hpp"

namespace tsm {

std::vector<double> adjacent_distances(const Metric& metric) {
  std::vector<double> d;
  for (std::size_t k = 0; k + 1 < metric.pieces.size(); ++k)
    d.push_back((metric.pieces[k].M - metric.pieces[k + 1].M).norm());
  return d;
}

std::pair<double, std::string> automatic_threshold(const std::vector<double>& distances) {
  constexpr double fallback = 0.1;
  if (distances.size() < 2) return {fallback, "fallback 0.1 (fewer than two distances)"};
  std::vector<double> sorted = distances;
  std::sort(sorted.begin(), sorted.end());
  double widest = 0;
  std::size_t at = 0;
  for (std::size_t k = 0; k + 1 < sorted.size(); ++k) {
    const double ratio = sorted[k + 1] / std::max(sorted[k], 1e-12);
    if (ratio > widest) {
      widest = ratio;
      at = k;
    }
  }
  if (widest < 3) return {fallback, "fallback 0.1 (no gap of a factor 3 between the distances)"};
  return {std::sqrt(std::max(sorted[at], 1e-12) * sorted[at + 1]), "widest gap"};
}

SegmentResult segment(const DmpSet& set, const Metric& input, const SegmentOptions& options) {
  if (input.query_names != set.query_names) throw UsageError("the metric's query names differ from the DMP set's");
  SegmentResult result;
  // What the pieces are compared by (eq. 5, comparison_matrices): each current
  // piece's M (refined after every merge), or the scaling's matrix of a piece whose
  // standardized matrix was chosen, followed through the merges.
  std::vector<std::optional<Eigen::MatrixXd>> scaling(input.pieces.size());
  {
    const std::vector<bool> chosen = standardized_by_choice(input);
    for (std::size_t k = 0; k < chosen.size() && k < scaling.size(); ++k)
      if (chosen[k])
        scaling[k] = scaling_matrix(set, input.pieces[k].t_begin, input.pieces[k].t_end, input.duration, input.bindings);
  }
  Metric current = input;
  auto distances = [&] {
    std::vector<double> d;
    auto of = [&](std::size_t k) -> const Eigen::MatrixXd& { return scaling[k] ? *scaling[k] : current.pieces[k].M; };
    for (std::size_t k = 0; k + 1 < current.pieces.size(); ++k) d.push_back((of(k) - of(k + 1)).norm());
    return d;
  };
  result.input_distances = distances();
  if (options.threshold) {
    if (!(*options.threshold >= 0)) throw UsageError("--threshold must be >= 0");
    result.threshold = *options.threshold;
    result.threshold_rule = "given";
  } else {
    std::tie(result.threshold, result.threshold_rule) = automatic_threshold(result.input_distances);
  }
  MetricInitOptions init = options.init;
  init.bindings = input.bindings;  // relearned pieces are scored under the input's bindings
  for (std::size_t k = 0; k < input.pieces.size(); ++k) result.groups.push_back({k});
  // The pieces the refinements keep (RefineOptions::keep): given, or those whose
  // standardized matrix metric-init chose by nested leave-one-out, followed through the
  // merges (a merged piece takes its relearned metric-init's choice).
  const bool keep_chosen = options.refine.keep.empty() && options.refine.keep_chosen_standardized &&
                           options.relearn && options.cost.leave_one_out();
  std::vector<bool> keep = options.refine.keep;
  if (keep_chosen) keep = standardized_by_choice(input);
  check_keep_flags(keep, input.pieces.size());

  while (current.pieces.size() > 1) {
    const std::vector<double> d = distances();
    const auto closest = static_cast<std::size_t>(std::min_element(d.begin(), d.end()) - d.begin());
    if (!(d[closest] < result.threshold)) break;
    MetricPiece& left = current.pieces[closest];
    const MetricPiece& right = current.pieces[closest + 1];
    result.merges.push_back({closest, d[closest], left.t_end});
    const double wl = left.t_end - left.t_begin, wr = right.t_end - right.t_begin;
    // Without relearning: the duration-weighted mean of the two effective metrics.
    const Eigen::MatrixXd mean = (wl * left.alpha * left.M + wr * right.alpha * right.M) / (wl + wr);
    left.t_end = right.t_end;
    normalize_piece(mean, 1.0, left);
    if (!left.rho) left.rho = right.rho;
    {
      // Without relearning the merged piece is the mean of the two: compared by the
      // scaling's matrix over its range when both were compared by theirs, else by its M.
      if (scaling[closest] && scaling[closest + 1] && !options.relearn)
        scaling[closest] = scaling_matrix(set, left.t_begin, left.t_end, input.duration, input.bindings);
      else
        scaling[closest].reset();
      scaling.erase(scaling.begin() + static_cast<std::ptrdiff_t>(closest + 1));
    }
    current.pieces.erase(current.pieces.begin() + static_cast<std::ptrdiff_t>(closest + 1));
    if (!keep.empty()) keep.erase(keep.begin() + static_cast<std::ptrdiff_t>(closest + 1));
    auto& group = result.groups[closest];
    group.insert(group.end(), result.groups[closest + 1].begin(), result.groups[closest + 1].end());
    result.groups.erase(result.groups.begin() + static_cast<std::ptrdiff_t>(closest + 1));

    if (options.relearn) {
      // Only the merged piece is learned again: metric-init over [0, a], [a, b], [b, end]
      // gives [a, b] the piece it gives it in any layout (each piece is learned on its own
      // time range), at a third of the work of the whole layout.
      const double a = current.pieces[closest].t_begin, b = current.pieces[closest].t_end,
                   end = current.pieces.back().t_end;
      std::vector<double> around{0.0};
      if (a > 0) around.push_back(a);
      around.push_back(b);
      if (b < end) around.push_back(end);
      const std::size_t at = a > 0 ? 1 : 0;
      const Metric fresh = init_metric_on(set, around, init);
      const auto rho = current.pieces[closest].rho;
      current.pieces[closest] = fresh.pieces[at];
      current.pieces[closest].rho = rho;
      const std::unique_ptr<MetricCost> cost = make_cost(options.cost, set, current);
      const std::vector<bool> chosen = standardized_by_choice(fresh);
      const bool chosen_standardized = !chosen.empty() && chosen[at];
      if (chosen_standardized) scaling[closest] = scaling_matrix(set, a, b, end, input.bindings);
      if (keep_chosen) {
        if (keep.empty()) keep.assign(current.pieces.size(), false);
        keep[closest] = chosen_standardized;
      }
      RefineOptions refine = options.refine;
      refine.keep = keep;
      refine.keep_chosen_standardized = false;  // the record no longer matches the pieces
      if (refine.keep.empty()) refine.keep.assign(current.pieces.size(), false);
      const Json record = current.record;
      current = refine_metric(current, *cost, refine).metric;
      current.record = record;
    }
  }
  result.final_distances = distances();

  Json record = Json::object();
  record["made_by"] = "segment";
  record["threshold"] = result.threshold;
  record["threshold_rule"] = result.threshold_rule;
  record["adjacent_distances"] = result.input_distances;
  std::vector<double> boundaries;
  for (std::size_t k = 0; k + 1 < current.pieces.size(); ++k) boundaries.push_back(current.pieces[k].t_end);
  record["boundaries"] = boundaries;
  Json groups = Json::array();
  for (const auto& g : result.groups) groups.push_back(g);
  record["segments"] = groups;
  Json merges = Json::array();
  for (const Merge& m : result.merges)
    merges.push_back(Json{{"left", m.left}, {"distance", m.distance}, {"boundary_removed", m.t_boundary}});
  record["merges"] = merges;
  record["final_distances"] = result.final_distances;
  record["relearn"] = options.relearn;
  if (!input.record.empty()) record["input"] = input.record;
  current.record = record;
  result.metric = current;
  return result;
}

}  // namespace tsm
