// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/segment/segment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "tsm/base/errors.hpp"
#include "tsm/base/model_selector.hpp"
#include "tsm/base/text.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

std::vector<double> adjacent_distances(const Metric& metric) {
  std::vector<double> d;
  for (std::size_t k = 0; k + 1 < metric.pieces.size(); ++k)
    d.push_back((metric.pieces[k].M - metric.pieces[k + 1].M).norm());
  return d;
}

std::vector<bool> meaningless_pieces(const DmpSet& set, const Metric& metric) {
  Eigen::MatrixXd queries(static_cast<Eigen::Index>(set.query_names.size()), static_cast<Eigen::Index>(set.dmps.size()));
  for (std::size_t i = 0; i < set.dmps.size(); ++i) queries.col(static_cast<Eigen::Index>(i)) = set.dmps[i].query;
  std::vector<bool> out;
  for (const MetricPiece& p : metric.pieces) out.push_back(!(p.alpha * median_squared_distance(queries, p.M) >= 0.01));
  return out;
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

// A boundary moves at most a third of either piece beside it, so the searches do not
// interact and every piece keeps a third of its length (at half, the two boundaries of
// a piece could meet in its middle: --widest-gap on the 7-joint reach of
// scripts/segment_eval.py left a piece of 10 ms between 1.04 and 1.05 s).
std::vector<double> searched_boundaries(const LeaveOneOut& loo, const Metric& metric) {
  std::vector<double> out;
  for (std::size_t k = 0; k + 1 < metric.pieces.size(); ++k) {
    const MetricPiece& left = metric.pieces[k];
    const MetricPiece& right = metric.pieces[k + 1];
    const double lo = left.t_end - (left.t_end - left.t_begin) / 3, hi = right.t_begin + (right.t_end - right.t_begin) / 3;
    const auto el = loo.node_errors(left, lo, hi), er = loo.node_errors(right, lo, hi);
    // cost(s) = sum_{j <= s} el_j + sum_{j > s} er_j: the node at a boundary belongs to
    // the piece before it, as in the leave-one-out (LeaveOneOut::prepare).
    double right_sum = 0;
    for (const auto& e : er) right_sum += e.second;
    double best = std::numeric_limits<double>::infinity(), left_sum = 0, at = left.t_end;
    for (std::size_t s = 0; s + 1 < el.size(); ++s) {
      left_sum += el[s].second;
      right_sum -= er[s].second;
      // Ties (an exactly flat stretch) keep the boundary nearest where it was.
      const double c = left_sum + right_sum;
      if (c < best || (c == best && std::abs(el[s].first - left.t_end) < std::abs(at - left.t_end))) {
        best = c;
        at = el[s].first;
      }
    }
    out.push_back(at);
  }
  return out;
}

SegmentResult segment(const DmpSet& set, const RecordedMetric& input, const SegmentOptions& options) {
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
  Metric current = input;  // the record is written at the end
  // eq. 5 between the current pieces; with `flags`, 0 beside a piece whose metric
  // means nothing (no preference).
  auto distances = [&](bool flags) {
    std::vector<double> d;
    const std::vector<bool> none = flags ? meaningless_pieces(set, current) : std::vector<bool>(current.pieces.size());
    auto of = [&](std::size_t k) -> const Eigen::MatrixXd& { return scaling[k] ? *scaling[k] : current.pieces[k].M; };
    for (std::size_t k = 0; k + 1 < current.pieces.size(); ++k)
      d.push_back(none[k] || none[k + 1] ? 0.0 : (of(k) - of(k + 1)).norm());
    return d;
  };
  result.input_distances = distances(false);
  const std::vector<bool> input_none = meaningless_pieces(set, input);
  for (std::size_t k = 0; k < input_none.size(); ++k)
    if (input_none[k]) result.meaningless.push_back(k);
  if (options.threshold && options.widest_gap) throw UsageError("give a threshold or the widest gap, not both");
  if (options.threshold) {
    if (!(*options.threshold >= 0)) throw UsageError("the merge threshold must be >= 0");
    result.threshold = *options.threshold;
    result.threshold_rule = "given";
  } else if (options.widest_gap) {
    // Over the pairs of meaningful pieces (a meaningless one's 0 is no distance).
    std::vector<double> meaningful;
    for (std::size_t k = 0; k < result.input_distances.size(); ++k)
      if (!input_none[k] && !input_none[k + 1]) meaningful.push_back(result.input_distances[k]);
    std::tie(result.threshold, result.threshold_rule) = automatic_threshold(meaningful);
  } else {
    result.threshold = SegmentOptions::default_threshold;
    result.threshold_rule = "default (the directions that matter 45 degrees apart)";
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

  // One leave-one-out for the relearning's costs, the held-out merges, the boundary
  // search and its test (its rollouts do not depend on the layout), made when one of
  // them runs; and one cost of any other kind (a task, a command: they score whole
  // metrics, whatever their pieces), made at the first relearning.
  std::shared_ptr<const LeaveOneOut> loo_store;
  auto shared_loo = [&]() -> const std::shared_ptr<const LeaveOneOut>& {
    if (!loo_store)
      loo_store = std::make_shared<const LeaveOneOut>(
          set, loo_rollouts(set, loo_nodes(current.duration), current.bindings), current.duration);
    return loo_store;
  };
  auto layout_loo = [&]() -> const LeaveOneOut& { return *shared_loo(); };
  std::unique_ptr<MetricCost> layout_free_cost;

  // Pieces learned again over their current ranges (metric-init, the piece alone; see
  // init_metric_around), then the chosen refinement of the whole metric, the others
  // starting where they are.
  auto relearn = [&](const std::vector<std::size_t>& pieces) {
    const double end = current.pieces.back().t_end;
    for (std::size_t k : pieces) {
      const double a = current.pieces[k].t_begin, b = current.pieces[k].t_end;
      std::size_t at = 0;
      const RecordedMetric fresh = init_metric_around(set, a, b, end, init, at);
      const auto rho = current.pieces[k].rho;
      current.pieces[k] = fresh.pieces[at];
      current.pieces[k].rho = rho;
      const std::vector<bool> chosen = standardized_by_choice(fresh);
      const bool chosen_standardized = !chosen.empty() && chosen[at];
      if (chosen_standardized)
        scaling[k] = scaling_matrix(set, a, b, end, input.bindings);
      else
        scaling[k].reset();
      if (keep_chosen) {
        if (keep.empty()) keep.assign(current.pieces.size(), false);
        keep[k] = chosen_standardized;
      }
    }
    // The leave-one-out cost is per piece: prepared again for the current layout, on
    // the one leave-one-out.
    std::optional<LooCost> loo_cost;
    if (options.cost.leave_one_out())
      loo_cost.emplace(shared_loo(), current);
    else if (!layout_free_cost)
      layout_free_cost = make_cost(options.cost, set, current);
    const MetricCost* cost = loo_cost ? static_cast<const MetricCost*>(&*loo_cost) : layout_free_cost.get();
    RefineOptions refine = options.refine;
    refine.keep = keep;
    refine.keep_chosen_standardized = false;  // the record no longer matches the pieces
    if (refine.keep.empty()) refine.keep.assign(current.pieces.size(), false);
    // (With the input's record: it says whether the kernels are chosen again after the search.)
    current = refine_metric(RecordedMetric(current, input.provenance), *cost, refine).metric;
  };

  // Merges pieces `closest` and `closest + 1` (at eq. 5 distance `distance`), learning
  // the merged one again with relearning on.
  auto say = [&](const std::string& what) {
    if (options.progress) options.progress(what);
  };
  // (A trial, undone after it is scored, says so: it leaves no fewer pieces.)
  bool trying = false;
  auto merge_at = [&](std::size_t closest, double distance) {
    say(trying ? "trying a merge at " + format_number(current.pieces[closest].t_end) + " s"
              : "merging at " + format_number(current.pieces[closest].t_end) + " s, " +
                    std::to_string(current.pieces.size() - 1) + " pieces left");
    MetricPiece& left = current.pieces[closest];
    const MetricPiece& right = current.pieces[closest + 1];
    const std::vector<bool> none = meaningless_pieces(set, current);
    result.merges.push_back({closest, distance, left.t_end, none[closest] || none[closest + 1]});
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

    if (options.relearn) relearn({closest});
  };
  // The state merges change, saved to try a merge and go back.
  struct State {
    Metric metric;
    std::vector<std::optional<Eigen::MatrixXd>> scaling;
    std::vector<bool> keep;
    std::vector<std::vector<std::size_t>> groups;
    std::vector<Merge> merges;
  };
  auto save = [&] { return State{current, scaling, keep, result.groups, result.merges}; };
  auto restore = [&](const State& state) {
    current = state.metric;
    scaling = state.scaling;
    keep = state.keep;
    result.groups = state.groups;
    result.merges = state.merges;
  };
  // Merges pieces k and k + 1 (learned again) and returns the held-out demonstrations'
  // leave-one-out RMSE increase over `now` as a trial (its p one-sided signed-rank).
  auto try_merge = [&](const LeaveOneOut& loo, const std::vector<double>& now, std::size_t k, double distance) {
    const double boundary = current.pieces[k].t_end;
    trying = true;
    merge_at(k, distance);
    trying = false;
    const std::vector<double> after = loo.demo_rmse(current);
    std::vector<double> increase(after.size());
    for (std::size_t i = 0; i < after.size(); ++i) increase[i] = after[i] - now[i];
    return HeldoutTrial{boundary, mean(increase), ModelSelector::p_higher(after, now), false};
  };
  while (current.pieces.size() > 1) {
    const std::vector<double> d = distances(true);
    const auto closest = static_cast<std::size_t>(std::min_element(d.begin(), d.end()) - d.begin());
    if (!(d[closest] < result.threshold)) break;
    merge_at(closest, d[closest]);
  }
  if (options.heldout_merge && options.relearn && options.cost.leave_one_out() && current.pieces.size() > 1) {
    // Held-out merges: each adjacent pair merged and learned again, and the merge
    // taken unless the merged layout's held-out RMSE is higher both significantly (a
    // one-sided Wilcoxon signed-rank test at 5 % over the demonstrations' leave-one-out
    // RMSE, as metric-init's choices) and materially (by more than 1 % of the mean
    // RMSE: where the blend is exact to rounding, every difference is significant and
    // none matters); of those, the one that costs least, then again.
    const LeaveOneOut& loo = layout_loo();
    while (current.pieces.size() > 1) {
      const std::vector<double> now = loo.demo_rmse(current);
      const std::vector<double> d = distances(true);
      say("held-out merge round " + std::to_string(result.heldout_rounds.size() + 1));
      const State before = save();
      std::optional<State> best;
      std::size_t best_trial = 0;
      double best_increase = std::numeric_limits<double>::infinity();
      std::vector<HeldoutTrial> trials;
      for (std::size_t k = 0; k + 1 < before.metric.pieces.size(); ++k) {
        HeldoutTrial trial = try_merge(loo, now, k, d[k]);
        result.merges.back().heldout = true;
        const bool worse = trial.p < ModelSelector::level && trial.rmse_increase > ModelSelector::material(now);
        if (!worse && trial.rmse_increase < best_increase) {
          best_increase = trial.rmse_increase;
          best_trial = trials.size();
          best = save();
        }
        trials.push_back(trial);
        restore(before);
      }
      if (best) trials[best_trial].merged = true;
      result.heldout_rounds.push_back(trials);
      if (!best) break;
      restore(*best);
    }
  }
  if (options.relearn && options.boundary_search && options.cost.leave_one_out() && current.pieces.size() > 1) {
    for (std::size_t k = 0; k + 1 < current.pieces.size(); ++k) result.merged_boundaries.push_back(current.pieces[k].t_end);
    const LeaveOneOut& loo = layout_loo();
    say("searching the boundaries");
    const std::vector<double> moved = searched_boundaries(loo, current);
    result.searched_boundaries = moved;
    const Metric merged = current;
    const auto merged_scaling = scaling;
    const std::vector<bool> merged_keep = keep;
    std::vector<std::size_t> changed;
    for (std::size_t k = 0; k + 1 < current.pieces.size(); ++k) {
      if (moved[k] == current.pieces[k].t_end) continue;
      current.pieces[k].t_end = current.pieces[k + 1].t_begin = moved[k];
      for (std::size_t c : {k, k + 1})
        if (changed.empty() || changed.back() != c) changed.push_back(c);
    }
    if (!changed.empty()) {
      // The searched layout stands only if, learned again, it explains the
      // demonstrations significantly better than the merged one (ModelSelector, on the
      // held-out demonstrations' leave-one-out RMSE: the leave-one-out means the same
      // for every layout). Where the pieces beside a
      // boundary do the same thing the search has nothing to find, and its pick is noise
      // (the paper task from pieces at 1, 2.5 and 4: 3.25 searched to 4.11, leave-one-out
      // 0.00245 -> 0.00226, RMSE gain 0.00073 +- 0.00076).
      relearn(changed);
      const std::vector<double> before = loo.demo_rmse(merged), after = loo.demo_rmse(current);
      std::vector<double> gain(before.size());
      // The cost is the mean of the demonstrations' squared RMSEs (every demonstration
      // held out once, all nodes): no evaluation beyond the RMSEs.
      double merged_cost = 0, searched_cost = 0;
      for (std::size_t i = 0; i < gain.size(); ++i) {
        gain[i] = before[i] - after[i];
        merged_cost += before[i] * before[i];
        searched_cost += after[i] * after[i];
      }
      result.search_cost_merged = merged_cost / static_cast<double>(gain.size());
      result.search_cost_searched = searched_cost / static_cast<double>(gain.size());
      result.search_gain = mean(gain);
      result.search_gain_error = standard_error(gain);
      result.search_kept = ModelSelector::higher(before, after, ModelSelector::material(before));
      if (!result.search_kept) {
        current = merged;
        scaling = merged_scaling;
        keep = merged_keep;
      }
    }
  }
  result.final_distances = distances(false);
  if (options.relearn && options.cost.leave_one_out() && current.pieces.size() > 1) {
    // The held-out evidence of each boundary left: what merging it (learned again) does
    // to the demonstrations' leave-one-out RMSE. Reported, not acted on.
    const LeaveOneOut& loo = layout_loo();
    const std::vector<double> now = loo.demo_rmse(current);
    const std::vector<double> d = distances(true);
    const State kept = save();
    say("the held-out evidence of each boundary");
    for (std::size_t k = 0; k + 1 < kept.metric.pieces.size(); ++k) {
      result.boundary_evidence.push_back(try_merge(loo, now, k, d[k]));
      restore(kept);
    }
  }

  auto step = std::make_shared<SegmentStep>();
  static_cast<SegmentAccount&>(*step) = result;
  for (std::size_t k = 0; k + 1 < current.pieces.size(); ++k) step->boundaries.push_back(current.pieces[k].t_end);
  step->relearn = options.relearn;
  step->input = input.provenance;
  MetricProvenance provenance;
  provenance.init = input.provenance.init;
  provenance.made = std::move(step);
  result.metric = RecordedMetric(current, std::move(provenance));
  return result;
}

void relearn_as_made(const RecordedMetric& metric, MetricInitOptions& init) {
  if (const auto rule = bandwidth_rule_of(metric)) {
    init.bandwidth = rule->first;
    init.alpha = rule->second;
  }
  init.kernel = kernel_rule_of(metric);
  init.shape = matrix_rule_of(metric);
}

}  // namespace tsm
