// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Autonomous segmentation by learned time-dependent metrics (paper section III).
//
// The distance between adjacent pieces is the Frobenius norm of the difference of
// their normalized (unit-trace) matrices, d_k = ||M_k - M_{k+1}||_F (paper eq. 5).
// Adjacent pieces closer than the threshold belong to the same skill: the closest
// pair is merged first, and merging goes on while the closest distance is below the
// threshold. With relearning (the default) a merged piece gets its metric learned
// again over its whole time range (metric-init, then the chosen refinement of the
// whole metric, the others starting where they are) before the next comparison;
// without it, the merged matrix is the duration-weighted mean of the two.
//
// After the merges (with relearning and the leave-one-out cost), each boundary, which
// lies on the input's grid, is moved to where the two pieces beside it explain the
// demonstrations best (searched_boundaries) and the two pieces are learned again; the
// searched layout is kept when its held-out RMSE is significantly lower (ModelSelector,
// over the demonstrations' leave-one-out RMSE). Off (--no-boundary-search), boundaries
// stay on the grid, the paper's rule.
//
// The threshold: given (--threshold), the widest gap (--widest-gap: the adjacent
// distances of the input, sorted, are split at their widest gap on a log scale, and the
// threshold is the geometric mean of the two distances on either side of it; when the
// widest gap is less than a factor 3 there are no two kinds of distance, and the
// threshold is 0.1), or by default 1: two unit-trace matrices are at distance 1 when
// the query directions that matter turn by 45 degrees (rank-one matrices u u^T and
// v v^T are sqrt(2) sin(angle) apart; the maximum, sqrt 2, is a turn to a direction
// that did not matter at all).
//
// A piece whose metric means nothing states no preference: when its kernel's exponent
// at the median pair of demonstrations, alpha times the median squared distance under
// M, is below 0.01, every kernel value lies within 1 % of every other and M does not
// change the blend (meaningless_pieces). Its distance to either neighbour counts as 0,
// so it merges first, and the record lists it.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/metric/metric_init.hpp"

namespace tsm {

struct SegmentOptions {
  std::optional<double> threshold;   // given; unset: default_threshold, or the widest gap
  bool widest_gap = false;           // the automatic threshold of automatic_threshold
  static constexpr double default_threshold = 1.0;
  bool relearn = true;
  // After the merges, with relearning and the leave-one-out cost: each boundary moved to
  // where the two pieces beside it explain the demonstrations best, node by node, and
  // the pieces whose range changed learned again (off: the paper's uniform grid).
  bool boundary_search = true;
  // After the threshold's merges, with relearning and the leave-one-out cost: merge
  // adjacent pieces while the merged layout's held-out RMSE is not significantly
  // higher (segment.cpp); the segments then stand for what generalizes.
  bool heldout_merge = false;
  // Called with what segment is doing (a merge, a held-out round, the boundary search).
  std::function<void(const std::string&)> progress;
  MetricInitOptions init;            // for relearning (its pieces and times are ignored)
  RefineOptions refine;              // for relearning
  CostSpec cost;                     // for relearning
};

// segment's relearning follows the rules the input metric was made with (its
// provenance: bandwidth_rule_of, kernel_rule_of, matrix_rule_of) into `init`; a rule
// it does not name stays as `init` has it.
void relearn_as_made(const RecordedMetric& metric, MetricInitOptions& init);

struct Merge {
  std::size_t left = 0;              // index of the left segment at the time of merging
  double distance = 0;
  double t_boundary = 0;             // the boundary that went away
  bool meaningless = false;          // a piece beside it had no preference (its distance counted as 0)
  bool heldout = false;              // a held-out merge (SegmentOptions::heldout_merge)
};

// One candidate of a held-out merge round: the boundary it would remove, the mean
// increase of the demonstrations' leave-one-out RMSE, the signed-rank p-value of that
// increase, and whether it was the merge made.
struct HeldoutTrial {
  double boundary = 0, rmse_increase = 0, p = 1;
  bool merged = false;
};

// What segment found and did (SegmentResult's, and its step's for the record).
struct SegmentAccount {
  double threshold = 0;
  std::string threshold_rule;        // "given", "default", "widest gap", "fallback 0.1"
  std::vector<double> input_distances;  // eq. 5 as it is, before any flag
  std::vector<std::size_t> meaningless;  // the input pieces whose metric means nothing
  std::vector<double> final_distances;
  std::vector<std::vector<std::size_t>> groups;  // the input pieces of each segment
  std::vector<Merge> merges;
  std::vector<double> merged_boundaries;  // before the boundary search (empty without it)
  std::vector<double> searched_boundaries;  // where the search put them (kept or not)
  // Set when the search moved a boundary: the leave-one-out cost of the merged and of
  // the searched layout, each learned, and the mean and standard error over the
  // demonstrations of the RMSE the searched one gains; it is kept when significant.
  std::optional<double> search_cost_merged, search_cost_searched, search_gain, search_gain_error;
  bool search_kept = false;
  std::vector<std::vector<HeldoutTrial>> heldout_rounds;  // one per round of held-out merges
  // With relearning and the loo cost: per final boundary, what merging it (learned
  // again) would do to the held-out RMSE (the evidence the record reports; never merged).
  std::vector<HeldoutTrial> boundary_evidence;
};

// segment's account of a segmentation (the metric file's record: made_by segment).
struct SegmentStep : ProvenanceStep, SegmentAccount {
  std::vector<double> boundaries;    // the result's interior boundaries (metric time, s)
  bool relearn = false;
  MetricProvenance input;            // how the input metric was made
};

struct SegmentResult : SegmentAccount {
  RecordedMetric metric;             // one piece per segment, with its provenance (a SegmentStep)
};

// The automatic threshold for these adjacent distances, and the name of the rule used.
std::pair<double, std::string> automatic_threshold(const std::vector<double>& distances);

std::vector<double> adjacent_distances(const Metric& metric);

// Per piece: whether its metric means nothing (alpha times the median squared distance
// of the set's queries under its M below 0.01).
std::vector<bool> meaningless_pieces(const DmpSet& set, const Metric& metric);

// The boundary search (SegmentOptions::boundary_search): each boundary between two
// pieces moved to the node time (of the leave-one-out's 10 ms grid) that minimizes the
// left piece's per-node leave-one-out error up to it plus the right piece's after it,
// each under its own metric, kernel and ridge (LeaveOneOut::node_errors), searched
// at most a third of either piece away. Returns the boundaries (one per pair of pieces).
std::vector<double> searched_boundaries(const LeaveOneOut& loo, const Metric& metric);

// segment's work, one operation a method, on explicit state: the current pieces, what
// each is compared by (its M, or the scaling's matrix where metric-init chose the
// standardized one), the pieces the refinements keep, and the result so far. segment()
// runs merge_below_threshold, heldout_merges (with SegmentOptions::heldout_merge),
// boundary_search (with SegmentOptions::boundary_search), boundary_evidence, finish.
// The leave-one-out operations need relearning and the loo cost, and do nothing
// without them.
class Segmenter {
 public:
  // Checks the options and the metric against the set, takes the threshold and the
  // input's distances (eq. 5). It keeps references to all three, which must outlive it.
  Segmenter(const DmpSet& set, const RecordedMetric& input, const SegmentOptions& options);

  // eq. 5 between the current pieces; with `flags`, 0 beside a piece whose metric means
  // nothing (no preference).
  std::vector<double> distances(bool flags) const;
  // Merges pieces k and k + 1 (at eq. 5 distance `distance`), learned again with
  // relearning on (a trial says so in its progress).
  void merge_at(std::size_t k, double distance, bool trying = false);
  // The pieces learned again over their current ranges (PieceLearner), then the
  // chosen refinement: of those pieces on the loo cost (a sum over pieces, so the
  // others stay at their optimum), of every piece, each starting where it is, on a
  // task cost.
  void relearn(const std::vector<std::size_t>& pieces);
  // Merges pieces k and k + 1 and scores it against the demonstrations' held-out RMSE
  // `now`: the mean increase and its one-sided signed-rank p (the merge stays made).
  HeldoutTrial try_merge(const std::vector<double>& now, std::size_t k, double distance);

  // The closest pair merged while its distance is below the threshold.
  void merge_below_threshold();
  // Held-out merges (SegmentOptions::heldout_merge), round by round.
  void heldout_merges();
  // Each boundary moved where the pieces beside it explain the demonstrations best,
  // kept when the searched layout is significantly and materially better.
  void boundary_search();
  // The final distances, and each boundary's held-out evidence.
  void boundary_evidence();
  // The result: the current pieces with their provenance (a SegmentStep).
  SegmentResult finish();

  const Metric& current() const { return current_; }
  const SegmentResult& result() const { return result_; }

 private:
  struct State {
    Metric metric;
    std::vector<std::optional<Eigen::MatrixXd>> scaling;
    std::vector<bool> keep;
    std::vector<std::vector<std::size_t>> groups;
    std::vector<Merge> merges;
  };
  State save() const;
  void restore(const State& state);
  // One leave-one-out for the relearning's costs, the held-out merges, the boundary
  // search and its test (its rollouts do not depend on the layout), made when first
  // needed.
  const std::shared_ptr<const LeaveOneOut>& shared_loo();
  const LeaveOneOut& loo() { return *shared_loo(); }
  bool judged_on_loo() const;
  void say(const std::string& what) const;

  const DmpSet& set_;
  const RecordedMetric& input_;
  const SegmentOptions& options_;
  MetricInitOptions init_;
  // metric-init's stages for the relearned pieces, made at the first relearning.
  MetricInitReport learner_report_;
  std::unique_ptr<PieceLearner> learner_;
  double learner_end_ = 0;
  SegmentResult result_;
  Metric current_;
  std::vector<std::optional<Eigen::MatrixXd>> scaling_;
  std::vector<bool> keep_;
  bool keep_chosen_ = false;
  std::shared_ptr<const LeaveOneOut> loo_;
  // A cost of any other kind (a task, a command: they score whole metrics, whatever
  // their pieces), made at the first relearning.
  std::unique_ptr<MetricCost> layout_free_cost_;
};

SegmentResult segment(const DmpSet& set, const RecordedMetric& metric, const SegmentOptions& options);

}  // namespace tsm
