// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// metric-init: the first estimate of each piece's metric by multidimensional
// scaling (paper II.C), using distances between the demonstrations' trajectories
// as stand-ins for the unknown distances between their queries.
//
// For each piece, over the normalized times s whose metric time s * duration lies in
// [t_begin, t_end]:
//  1. D_ij = mean over s of ||y_i(s) - y_j(s)||^2 (squared Euclidean over the DOFs);
//  2. classical (Torgerson) scaling: B = -1/2 J D J, J = I - 1 1^T / n; its eigenvectors
//     with positive eigenvalues give the embedding X = V diag(sqrt(lambda)) (n x k);
//  3. the least-squares linear map from the centred queries Qc (n x q) to X:
//     A = (Qc^T Qc + eps I)^{-1} Qc^T X (eps = 1e-9 trace(Qc^T Qc) / q, which only matters
//     when queries are collinear), Z = A^T, and M = Z^T Z;
//  4. the fit residual ||Qc A - X||_F^2 / ||X||_F^2 says how much of the trajectory
//     distances a metric on the queries cannot explain;
//  5. M is stored with unit trace and the bandwidth alpha set by the rule chosen
//     (default: the alpha that minimizes the leave-one-out cost over the piece).
// Above LeaveOneOut::gram_form_limit demonstrations, steps 1-2 take the embedding
// from the leave-one-out's factor of the piece's centred samples (B = F^T F / nodes,
// X = F^T / sqrt(nodes)), with no n x n matrix.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tsm/base/model_selector.hpp"
#include "tsm/dmp/dmp.hpp"
#include "tsm/metric/bandwidth.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/metric/metric.hpp"
#include "tsm/metric/provenance.hpp"

namespace tsm {

// Up to this many demonstrations (and in the Gram form), metric-init chooses each
// piece's kernel, ridge and matrix by nested leave-one-out; above, by leave-one-out.
constexpr std::size_t nested_choice_limit = 64;

struct MetricInitOptions {
  std::optional<int> pieces;          // N uniform pieces over [0, duration]
  std::vector<double> times;          // or pieces centred at these times (boundaries at midpoints)
  BandwidthRule bandwidth = BandwidthRule::loo;
  double alpha = 1;                   // for BandwidthRule::fixed
  std::optional<double> rho;          // cutoff written into every piece
  // The kernel written into every piece. Unset (the default): with the loo bandwidth
  // rule, each piece takes whichever of the Gaussian and local-linear (with each
  // candidate ridge) has the lowest leave-one-out cost; with the other rules, gaussian.
  // Up to nested_choice_limit demonstrations the choice (of kernel, ridge and, when
  // unset, matrix) is by nested leave-one-out: the simplest candidate (the
  // standardized matrix before the learned one, the Gaussian before local-linear, a
  // larger ridge before a smaller one) that is not significantly worse than the one of
  // lowest nested cost, by a one-sided Wilcoxon signed-rank test at the 5 % level on
  // the folds' paired held-out RMSE (wilcoxon_greater_p, stats.hpp); each fold learns
  // its own matrices without its held-out demonstration.
  std::optional<Kernel> kernel;
  // local-linear: the ridge; unset: chosen with alpha by the leave-one-out (loo rule)
  // from ridge_candidates, or the smallest candidate for the other rules.
  std::optional<double> ridge;
  std::vector<double> ridge_candidates = default_ridge_candidates;
  // The matrix of every piece: the one multidimensional scaling learns (mds), or the
  // isotropic one in standardized query units, M = diag(1 / var(q_j)) (standardized).
  // Unset (the default): with the loo bandwidth rule, whichever the choice above
  // prefers (nested, up to nested_choice_limit demonstrations; above, and for the
  // factor form, the lower leave-one-out cost among the mds ones); otherwise mds. A
  // piece whose matrix the nested choice made standardized is recorded so
  // (its provenance's InitRules::matrix), and metric-refine keeps it (refine.hpp).
  std::optional<MetricShape> shape;
  // The query bindings written into the metric, and under which every leave-one-out
  // compares the demonstrations (bindings.hpp). Unset (the default): the ones the data
  // show (detect_bindings); empty: none.
  std::optional<std::vector<QueryBinding>> bindings;
  // How the start bindings carry the demonstrations (metric.hpp). Unset (the default):
  // similarity where it applies (similarity_applies: every DOF's start bound, as on
  // LASA), else offset.
  std::optional<QueryBinding::Transport> transport;
  // The leave-one-out's form (tests force one; by default it follows the set's size).
  LeaveOneOut::Form loo_form = LeaveOneOut::Form::automatic;
  // Threads for the nested choice's folds (the result does not depend on it).
  int threads = 1;
  // Called with a line on what is being done (piece, bandwidth evaluations); unset: silent.
  std::function<void(const std::string&)> progress;
};

// One candidate of a piece's choice among kernels, ridges and matrices (the loo rule
// with something left to choose): its bandwidth, its leave-one-out cost there and,
// with the nested choice, its mean held-out squared error over the folds and the
// signed-rank p-value that the lowest of them beats it (simpler candidates only).
struct CandidateReport {
  Kernel kernel = Kernel::gaussian;
  double ridge = 0;
  MetricShape shape = MetricShape::mds;
  double alpha = 0, loo_cost = 0;
  std::optional<double> nested_error, p;
  bool chosen = false;
};

// One evaluation of a bandwidth search on the whole set (metric-init --log): the
// piece, the candidate (an index into PieceReport::candidates; 0 when there is no
// choice), and the evaluation. The nested choice's inner folds are not logged.
struct BandwidthLogRow {
  std::size_t piece = 0, candidate = 0;
  BandwidthEvaluation evaluation;
};

// Why a piece has its kernel, matrix and alpha (metric-init --verbose says it in words).
enum class PieceChoice {
  identical,        // alpha 0: every trajectory is identical over the piece
  rule,             // alpha by the fixed, paper or nearest rule; kernel and matrix as given
  given,            // the loo rule's alpha; nothing else left to choose
  only,             // one candidate
  lowest_cost,      // the lowest leave-one-out cost (no nested choice)
  lowest_nested,    // the lowest nested error, no simpler candidate within it
  simplest_within,  // the simplest candidate not significantly worse than the lowest (`lowest`)
};

struct PieceReport {
  std::vector<CandidateReport> candidates;  // the loo rule's (one when nothing was left to choose)
  PieceChoice choice = PieceChoice::rule;
  std::size_t lowest = 0;                   // the candidate of the lowest score
  MetricShape shape = MetricShape::mds;  // the matrix the piece kept
  bool shape_chosen = false;             // by the nested leave-one-out (options.shape unset)
  double residual = 0;                // relative, in [0, 1]
  Eigen::Index embedding_dims = 0;
  Eigen::MatrixXd raw_M;              // before normalization (units of trajectory^2 per query^2)
};

struct MetricInitReport {
  std::vector<PieceReport> pieces;
  // The decisions made for the whole set, in words (metric-init --verbose): the
  // bandwidth rule, whether the choice is nested and why not, bindings and transport.
  std::vector<std::string> decisions;
  std::vector<BandwidthLogRow> evaluations;
  bool bindings_detected = false;     // the metric's bindings are detect_bindings' (none were given)
  std::vector<std::string> warnings;
};

// The demonstrations' mean duration: the time axis of metric-init's pieces.
double mean_duration(const DmpSet& set);

// The piece boundaries metric-init uses: one piece, N uniform, or centred on `times`.
std::vector<double> piece_boundaries(double duration, const MetricInitOptions& options);

// Throws InputError (naming `file`) for fewer demonstrations than query dimensions + 1
// or queries that are all identical; degenerate but usable input (duplicate or
// collinear queries, identical trajectories) gives a regularized result and a warning.
// Pieces: options.pieces or options.times when given; otherwise one piece, or, for a
// set with registered sub-tasks (DmpSet::sub_tasks), one piece per sub-task.
RecordedMetric init_metric(const DmpSet& set, const MetricInitOptions& options, MetricInitReport* report = nullptr,
                           const std::string& file = "");

// The same for explicit piece boundaries [b_0 = 0, b_1, ..., b_P = duration].
RecordedMetric init_metric_on(const DmpSet& set, const std::vector<double>& boundaries, const MetricInitOptions& options,
                              MetricInitReport* report = nullptr, const std::string& file = "");

// metric-init's stages, in the order init_metric_on runs them; each takes what the ones
// before it made. Decisions and warnings go into the report.
namespace init_stages {

// validate: the queries (one row per demonstration), centred, and the isotropic
// metric in standardized units, diag(1 / var(q_j)) with unit trace. InputError (naming
// `file`) for fewer demonstrations than query dimensions + 1 or identical queries;
// warnings for collinear queries and demonstrations that share a query.
struct Queries {
  Eigen::MatrixXd rows, centred, standardized;
};
Queries validate_queries(const DmpSet& set, const std::string& file, MetricInitReport& out);

// bind: the query bindings (given, or those the data show) with their start transport,
// and the leave-one-out over loo_nodes(duration) nodes under them.
struct Bound {
  std::vector<QueryBinding> bindings;
  LeaveOneOut loo;
};
Bound bind_queries(const DmpSet& set, double duration, const MetricInitOptions& options, MetricInitReport& out);

// plan: whether the kernel, ridge or matrix is left to choose (the loo rule), whether
// by nested leave-one-out (4 to nested_choice_limit demonstrations, Gram form), and the
// nested folds' leave-one-outs (fold j without demonstration j).
struct Plan {
  bool choosing = false, nested = false;
  std::vector<LeaveOneOut> folds;
};
Plan plan_choice(const DmpSet& set, const LeaveOneOut& loo, const std::vector<QueryBinding>& bindings, double duration,
                 const MetricInitOptions& options, MetricInitReport& out);

// embed: steps 1 to 4 above over [a, b]: the embedding x (n x k), the raw metric M =
// Z^T Z and the relative fit residual; in the factor form also the piece's samples.
struct Embedding {
  Eigen::MatrixXd x, raw;
  double residual = 0;
  std::optional<LeaveOneOut::Piece> samples;
};
Embedding embed_piece(const LeaveOneOut& loo, const Queries& queries, double a, double b);

// What a piece's choice needs from the stages before it, and how to tune a candidate's
// bandwidth on the whole set (`tune`, logging it as candidate `k`) and say progress.
struct PieceTask {
  const LeaveOneOut& loo;
  const Plan& plan;
  const Queries& queries;
  const MetricInitOptions& options;
  MetricInitReport& out;
  std::function<void(const std::string&)> say;
  std::function<double(MetricPiece& piece, std::size_t k)> tune;
  const std::optional<LeaveOneOut::Piece>* samples = nullptr;
};

// candidates: the loo rule's candidates for `piece` (kernels, ridges, matrices), each
// with its bandwidth tuned, its leave-one-out cost and, nested, its held-out
// demonstration's squared error per sample in each fold (the fold's own matrices).
// Simplicity: the standardized matrix before the learned one, then the Gaussian before
// local-linear, a larger ridge before a smaller one.
struct Candidate {
  MetricPiece piece;
  MetricShape shape = MetricShape::mds;
  int simplicity = 0;          // lower: fewer effective parameters
  std::vector<double> errors;  // nested: per fold
  double mean = 0;             // nested: of `errors`; else the leave-one-out cost
  double loo_cost = 0;         // at its tuned alpha, on the whole set
};
std::vector<Candidate> score_candidates(const PieceTask& task, MetricPiece piece);

// select: the lowest mean; nested, the simplest candidate not significantly worse than
// it on the folds' held-out RMSE (ModelSelector::simplest_within, rounding-level
// differences as ties).
ModelSelector::Choice select_candidate(const std::vector<Candidate>& scored, bool nested);

// record: the metric's provenance, metric-init's rules and step.
MetricProvenance record_provenance(const MetricInitOptions& options, const MetricInitReport& report, bool nested);

}  // namespace init_stages

// metric-init's set-wide stages (validate, bind, plan) made once for one time axis
// [0, duration], and its pieces learned from them one at a time: learn(t0, t1) is the
// piece [t0, t1] exactly as init_metric_on learns it in any layout of that axis (each
// piece is learned on its own time range). segment's relearning learns its merged
// pieces so, without the rollouts and nested folds again. `report` gets the stages'
// decisions and warnings, and the bandwidth evaluations when `log` is set; it and
// `set` must outlive the learner. Learning is not thread-safe.
class PieceLearner {
 public:
  PieceLearner(const DmpSet& set, double duration, const MetricInitOptions& options, MetricInitReport& report,
               const std::string& file = "", bool log = false);
  // `index` numbers the piece in progress messages and the evaluation log.
  std::pair<MetricPiece, PieceReport> learn(double t0, double t1, std::size_t index = 0, std::size_t of = 1);
  const std::vector<QueryBinding>& bindings() const { return bound_.bindings; }
  bool nested() const { return plan_.nested; }

 private:
  const DmpSet& set_;
  MetricInitOptions options_;
  MetricInitReport& out_;
  std::string file_;
  bool log_;
  init_stages::Queries queries_;
  init_stages::Bound bound_;
  init_stages::Plan plan_;
};

// The piece [t0, t1] of a metric time axis ending at `end`, as metric-init learns it:
// from the layout [0, t0], [t0, t1], [t1, end] (each piece is learned on its own time
// range, so it is the same piece in any layout, at a third of the work of a long one).
// Returns that layout's metric (with its record) and sets `at` to the piece's index.
RecordedMetric init_metric_around(const DmpSet& set, double t0, double t1, double end, const MetricInitOptions& options,
                                  std::size_t& at);

// The matrix multidimensional scaling learns over [t0, t1] of a metric time axis
// ending at `end` (unit trace, under `bindings`).
Eigen::MatrixXd scaling_matrix(const DmpSet& set, double t0, double t1, double end,
                               const std::vector<QueryBinding>& bindings);

// What adjacent pieces are compared by (segmentation's eq. 5, and metric-init's
// report of the distances): each piece's M, except that a piece whose standardized
// matrix metric-init chose (standardized_by_choice) is represented by its scaling's
// matrix (scaling_matrix over its time range). The standardized matrix says only that
// no learned one generalizes better there; the scaling's says which query variables
// the trajectories depend on, which is what tells sub-tasks apart.
std::vector<Eigen::MatrixXd> comparison_matrices(const DmpSet& set, const RecordedMetric& metric);

}  // namespace tsm
