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

Segmenter::Segmenter(const DmpSet& set, const RecordedMetric& input, const SegmentOptions& options)
    : set_(set), input_(input), options_(options), current_(input), scaling_(input.pieces.size()) {
  if (input.query_names != set.query_names) throw UsageError("the metric's query names differ from the DMP set's");
  {
    const std::vector<bool> chosen = standardized_by_choice(input);
    for (std::size_t k = 0; k < chosen.size() && k < scaling_.size(); ++k)
      if (chosen[k])
        scaling_[k] = scaling_matrix(set, input.pieces[k].t_begin, input.pieces[k].t_end, input.duration, input.bindings);
  }
  result_.input_distances = distances(false);
  const std::vector<bool> input_none = meaningless_pieces(set, input);
  for (std::size_t k = 0; k < input_none.size(); ++k)
    if (input_none[k]) result_.meaningless.push_back(k);
  if (options.threshold && options.widest_gap) throw UsageError("give a threshold or the widest gap, not both");
  if (options.threshold) {
    if (!(*options.threshold >= 0)) throw UsageError("the merge threshold must be >= 0");
    result_.threshold = *options.threshold;
    result_.threshold_rule = "given";
  } else if (options.widest_gap) {
    // Over the pairs of meaningful pieces (a meaningless one's 0 is no distance).
    std::vector<double> meaningful;
    for (std::size_t k = 0; k < result_.input_distances.size(); ++k)
      if (!input_none[k] && !input_none[k + 1]) meaningful.push_back(result_.input_distances[k]);
    std::tie(result_.threshold, result_.threshold_rule) = automatic_threshold(meaningful);
  } else {
    result_.threshold = SegmentOptions::default_threshold;
    result_.threshold_rule = "default (the directions that matter 45 degrees apart)";
  }
  init_ = options.init;
  init_.bindings = input.bindings;  // relearned pieces are scored under the input's bindings
  for (std::size_t k = 0; k < input.pieces.size(); ++k) result_.groups.push_back({k});
  keep_chosen_ = options.refine.keep.empty() && options.refine.keep_chosen_standardized && options.relearn &&
                 options.cost.leave_one_out();
  keep_ = options.refine.keep;
  if (keep_chosen_) keep_ = standardized_by_choice(input);
  check_keep_flags(keep_, input.pieces.size());
}

std::vector<double> Segmenter::distances(bool flags) const {
  std::vector<double> d;
  const std::vector<bool> none = flags ? meaningless_pieces(set_, current_) : std::vector<bool>(current_.pieces.size());
  auto of = [&](std::size_t k) -> const Eigen::MatrixXd& { return scaling_[k] ? *scaling_[k] : current_.pieces[k].M; };
  for (std::size_t k = 0; k + 1 < current_.pieces.size(); ++k)
    d.push_back(none[k] || none[k + 1] ? 0.0 : (of(k) - of(k + 1)).norm());
  return d;
}

const std::shared_ptr<const LeaveOneOut>& Segmenter::shared_loo() {
  if (!loo_)
    loo_ = std::make_shared<const LeaveOneOut>(set_, loo_rollouts(set_, loo_nodes(current_.duration), current_.bindings),
                                               current_.duration);
  return loo_;
}

void Segmenter::say(const std::string& what) const {
  if (options_.progress) options_.progress(what);
}

void Segmenter::relearn(const std::vector<std::size_t>& pieces) {
  const double end = current_.pieces.back().t_end;
  for (std::size_t k : pieces) {
    const double a = current_.pieces[k].t_begin, b = current_.pieces[k].t_end;
    if (!learner_ || learner_end_ != end) {
      learner_.reset();
      learner_report_ = MetricInitReport{};
      learner_ = std::make_unique<PieceLearner>(set_, end, init_, learner_report_);
      learner_end_ = end;
    }
    const auto [fresh, report] = learner_->learn(a, b);
    const auto rho = current_.pieces[k].rho;
    current_.pieces[k] = fresh;
    current_.pieces[k].rho = rho;
    // standardized_by_choice of the piece: metric-init's nested choice took the standardized matrix.
    const bool chosen_standardized = report.shape_chosen && report.shape == MetricShape::standardized;
    if (chosen_standardized)
      scaling_[k] = scaling_matrix(set_, a, b, end, input_.bindings);
    else
      scaling_[k].reset();
    if (keep_chosen_) {
      if (keep_.empty()) keep_.assign(current_.pieces.size(), false);
      keep_[k] = chosen_standardized;
    }
  }
  // The leave-one-out cost is per piece: prepared again for the current layout, on the
  // one leave-one-out.
  std::optional<LooCost> loo_cost;
  if (options_.cost.leave_one_out())
    loo_cost.emplace(shared_loo(), current_);
  else if (!layout_free_cost_)
    layout_free_cost_ = make_cost(options_.cost, set_, current_);
  const MetricCost* cost = loo_cost ? static_cast<const MetricCost*>(&*loo_cost) : layout_free_cost_.get();
  RefineOptions refine = options_.refine;
  refine.keep = keep_;
  refine.keep_chosen_standardized = false;  // metric-init's pieces are no longer these
  if (refine.keep.empty()) refine.keep.assign(current_.pieces.size(), false);
  // The leave-one-out cost is a sum over pieces: the others are at their optimum
  // already, and only the relearned ones are searched. A task cost couples the pieces:
  // every one is searched again.
  if (loo_cost)
    for (std::size_t k = 0; k < refine.keep.size(); ++k)
      if (std::find(pieces.begin(), pieces.end(), k) == pieces.end()) refine.keep[k] = true;
  // With the input's provenance: it says whether the kernels are chosen again after the search.
  current_ = refine_metric(RecordedMetric(current_, input_.provenance), *cost, refine).metric;
}

void Segmenter::merge_at(std::size_t closest, double distance, bool trying) {
  say(trying ? "trying a merge at " + format_number(current_.pieces[closest].t_end) + " s"
             : "merging at " + format_number(current_.pieces[closest].t_end) + " s, " +
                   std::to_string(current_.pieces.size() - 1) + " pieces left");
  MetricPiece& left = current_.pieces[closest];
  const MetricPiece& right = current_.pieces[closest + 1];
  const std::vector<bool> none = meaningless_pieces(set_, current_);
  result_.merges.push_back({closest, distance, left.t_end, none[closest] || none[closest + 1]});
  const double wl = left.t_end - left.t_begin, wr = right.t_end - right.t_begin;
  // Without relearning: the duration-weighted mean of the two effective metrics.
  const Eigen::MatrixXd mean = (wl * left.alpha * left.M + wr * right.alpha * right.M) / (wl + wr);
  left.t_end = right.t_end;
  normalize_piece(mean, 1.0, left);
  if (!left.rho) left.rho = right.rho;
  // Without relearning the merged piece is the mean of the two: compared by the
  // scaling's matrix over its range when both were compared by theirs, else by its M.
  if (scaling_[closest] && scaling_[closest + 1] && !options_.relearn)
    scaling_[closest] = scaling_matrix(set_, left.t_begin, left.t_end, input_.duration, input_.bindings);
  else
    scaling_[closest].reset();
  scaling_.erase(scaling_.begin() + static_cast<std::ptrdiff_t>(closest + 1));
  current_.pieces.erase(current_.pieces.begin() + static_cast<std::ptrdiff_t>(closest + 1));
  if (!keep_.empty()) keep_.erase(keep_.begin() + static_cast<std::ptrdiff_t>(closest + 1));
  auto& group = result_.groups[closest];
  group.insert(group.end(), result_.groups[closest + 1].begin(), result_.groups[closest + 1].end());
  result_.groups.erase(result_.groups.begin() + static_cast<std::ptrdiff_t>(closest + 1));
  if (options_.relearn) relearn({closest});
}

Segmenter::State Segmenter::save() const { return State{current_, scaling_, keep_, result_.groups, result_.merges}; }

void Segmenter::restore(const State& state) {
  current_ = state.metric;
  scaling_ = state.scaling;
  keep_ = state.keep;
  result_.groups = state.groups;
  result_.merges = state.merges;
}

HeldoutTrial Segmenter::try_merge(const std::vector<double>& now, std::size_t k, double distance) {
  const double boundary = current_.pieces[k].t_end;
  merge_at(k, distance, true);
  const std::vector<double> after = loo().demo_rmse(current_);
  std::vector<double> increase(after.size());
  for (std::size_t i = 0; i < after.size(); ++i) increase[i] = after[i] - now[i];
  return HeldoutTrial{boundary, mean(increase), ModelSelector::p_higher(after, now), false};
}

void Segmenter::merge_below_threshold() {
  while (current_.pieces.size() > 1) {
    const std::vector<double> d = distances(true);
    const auto closest = static_cast<std::size_t>(std::min_element(d.begin(), d.end()) - d.begin());
    if (!(d[closest] < result_.threshold)) break;
    merge_at(closest, d[closest]);
  }
}

bool Segmenter::judged_on_loo() const { return options_.relearn && options_.cost.leave_one_out(); }

void Segmenter::heldout_merges() {
  if (!judged_on_loo() || current_.pieces.size() < 2) return;
  while (current_.pieces.size() > 1) {
    const std::vector<double> now = loo().demo_rmse(current_);
    const std::vector<double> d = distances(true);
    say("held-out merge round " + std::to_string(result_.heldout_rounds.size() + 1));
    const State before = save();
    std::optional<State> best;
    std::size_t best_trial = 0;
    double best_increase = std::numeric_limits<double>::infinity();
    std::vector<HeldoutTrial> trials;
    for (std::size_t k = 0; k + 1 < before.metric.pieces.size(); ++k) {
      HeldoutTrial trial = try_merge(now, k, d[k]);
      result_.merges.back().heldout = true;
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
    result_.heldout_rounds.push_back(trials);
    if (!best) break;
    restore(*best);
  }
}

void Segmenter::boundary_search() {
  if (!judged_on_loo() || current_.pieces.size() < 2) return;
  for (std::size_t k = 0; k + 1 < current_.pieces.size(); ++k)
    result_.merged_boundaries.push_back(current_.pieces[k].t_end);
  say("searching the boundaries");
  const std::vector<double> moved = searched_boundaries(loo(), current_);
  result_.searched_boundaries = moved;
  const State merged = save();
  std::vector<std::size_t> changed;
  for (std::size_t k = 0; k + 1 < current_.pieces.size(); ++k) {
    if (moved[k] == current_.pieces[k].t_end) continue;
    current_.pieces[k].t_end = current_.pieces[k + 1].t_begin = moved[k];
    for (std::size_t c : {k, k + 1})
      if (changed.empty() || changed.back() != c) changed.push_back(c);
  }
  if (changed.empty()) return;
  // The searched layout stands only if, learned again, it explains the demonstrations
  // significantly and materially better than the merged one (ModelSelector, on the
  // held-out demonstrations' leave-one-out RMSE: the leave-one-out means the same for
  // every layout).
  relearn(changed);
  const std::vector<double> before = loo().demo_rmse(merged.metric), after = loo().demo_rmse(current_);
  std::vector<double> gain(before.size());
  // The cost is the mean of the demonstrations' squared RMSEs (every demonstration held
  // out once, all nodes): no evaluation beyond the RMSEs.
  double merged_cost = 0, searched_cost = 0;
  for (std::size_t i = 0; i < gain.size(); ++i) {
    gain[i] = before[i] - after[i];
    merged_cost += before[i] * before[i];
    searched_cost += after[i] * after[i];
  }
  result_.search_cost_merged = merged_cost / static_cast<double>(gain.size());
  result_.search_cost_searched = searched_cost / static_cast<double>(gain.size());
  result_.search_gain = mean(gain);
  result_.search_gain_error = standard_error(gain);
  result_.search_kept = ModelSelector::higher(before, after, ModelSelector::material(before));
  if (!result_.search_kept) restore(merged);
}

void Segmenter::boundary_evidence() {
  result_.final_distances = distances(false);
  if (!judged_on_loo() || current_.pieces.size() < 2) return;
  // The held-out evidence of each boundary left: what merging it (learned again) does
  // to the demonstrations' leave-one-out RMSE. Reported, not acted on.
  const std::vector<double> now = loo().demo_rmse(current_);
  const std::vector<double> d = distances(true);
  const State kept = save();
  say("the held-out evidence of each boundary");
  for (std::size_t k = 0; k + 1 < kept.metric.pieces.size(); ++k) {
    result_.boundary_evidence.push_back(try_merge(now, k, d[k]));
    restore(kept);
  }
}

SegmentResult Segmenter::finish() {
  auto step = std::make_shared<SegmentStep>();
  static_cast<SegmentAccount&>(*step) = result_;
  for (std::size_t k = 0; k + 1 < current_.pieces.size(); ++k) step->boundaries.push_back(current_.pieces[k].t_end);
  step->relearn = options_.relearn;
  step->input = input_.provenance;
  MetricProvenance provenance;
  provenance.init = input_.provenance.init;
  provenance.made = std::move(step);
  SegmentResult out = result_;
  out.metric = RecordedMetric(current_, std::move(provenance));
  return out;
}

SegmentResult segment(const DmpSet& set, const RecordedMetric& input, const SegmentOptions& options) {
  Segmenter segmenter(set, input, options);
  segmenter.merge_below_threshold();
  if (options.heldout_merge) segmenter.heldout_merges();
  if (options.boundary_search) segmenter.boundary_search();
  segmenter.boundary_evidence();
  return segmenter.finish();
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
