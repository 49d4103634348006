// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The blend of paper eq. 1 as a controller object: y(t) = sum_i s_i(t) y_i(t), the
// weights s_i from the metric piece that covers t and the current query (eq. 2), and
// every change of piece or query followed by the transition of eq. 3,
//
//   s(t0 + dt) = s_next (1 - exp(-alpha_s dt)) + s(t0) exp(-alpha_s dt),
//
// so the output never jumps. Demonstrations of different durations are blended in
// normalized time s = t / T, T the weighted mean of their durations at the query of
// the last reset. A set with registered sub-tasks (dmp-fit --segments) is blended in
// registered phase, and each sub-task's duration D_k is blended with the weights of
// its timing piece (time_warp.hpp, choose_timing_pieces): s(t) is then piecewise
// linear, through (sum_{j<=k} D_j, p_k). Each demonstration's DMP is rolled out once,
// at construction, on a grid of normalized time (the blend's step, but no finer than
// BlendOptions::finest_node_step) with positions and velocities; step() interpolates it (cubic
// Hermite, exact at the grid nodes) and allocates nothing, so a 1 kHz controller can
// call it every cycle.
//
// Orientation groups (DmpSet::orientations) are blended in the chart of
// normalized_rollouts.hpp: the rows hold m = sum_i s_i(t) c_i(s), and the output's
// quaternion columns Exp(m + d) r(s), r slerped between the nodes, with
//   d = -(1/12) (S - tr(S) I) m,  S = sum_i s_i c_i c_i^T,
// the weighted Karcher mean's correction to third order (BCH: sum_i s_i
// Log(Exp(c_i) Exp(-m)) = -(1/12) sum_i s_i c_i x (c_i x m) + O(c^5), as the weights sum
// to 1); the weights, eq. 3 and the rate are the positions' (the rate's gap in radians).
//
// Transition rate. With --alpha-s the rate is fixed. Otherwise it is chosen at each
// change from the gap g_d between the blend with the old and with the new weights
// (the larger of the gaps at the change and one speed window later) and the fastest
// demonstration speed v_d within the speed window (0.1 s) of the change:
//   alpha = max(3 / T, min_d 0.4 v_d / g_d),
// which keeps the transition's own contribution alpha g_d below 0.4 v_d, so the output
// moves at most about 1.4 times as fast as any demonstration there; 3 / T bounds the
// transition to the movement's length when the demonstrations are at rest.
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "tsm/dmp/dmp.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/metric.hpp"
#include "tsm/metric/weights.hpp"

namespace tsm {

struct BlendOptions {
  double grid_step = 0.01;              // seconds of blended time between rollout grid nodes
  // The nodes are no closer than this (seconds): a finer control step (blend --dt
  // 0.001) interpolates between them (cubic Hermite with the rollouts' own slopes), so
  // that memory and start-up do not grow as the step falls below it. 0: no floor.
  double finest_node_step = 0.01;
  std::optional<double> alpha_s;        // fixed eq. 3 rate (1/s); default: chosen per change
  // Threads that roll the demonstrations out (normalized_rollouts); the output does
  // not depend on the count.
  int threads = 1;
  // Roll the demonstrations out on `threads` worker threads while the Blender runs
  // (StreamedRollouts), node after node, so that construction and the first step do
  // not wait for the last node; a step that needs a node not yet rolled out waits for
  // it. The same output to the bit. Taken only where construction needs no node: no
  // orientation groups, similarity transport, band, `participants` or precomputed
  // rollouts, and DMPs whose rollouts cannot overflow (weights, starts and goals
  // below 1e100 in magnitude); otherwise everything is rolled out at construction.
  bool streamed_rollouts = false;
  double speed_window = 0.1;            // seconds either side of a change
  double speed_factor = 0.4;            // c in alpha = c v / g
  // The demonstrations that can take a weight (one flag each; empty: all). The others
  // are not rolled out, and the transition rate's fastest speed v_d is over these:
  // the offline blend, which knows its queries, passes the demonstrations with a
  // weight other than 0 in some piece at one of them.
  std::vector<bool> participants;
  // The offline blend only: keep the weights over time (BlendResult::weights, samples x
  // demonstrations: 20 MB for 5,000 demonstrations over 500 samples); false leaves it empty.
  bool keep_weights = true;
  // The predictive band (metric/band.hpp) beside every setpoint: Blender::band(). Needs
  // every piece's calibration (MetricPiece::band); the DMPs are then all rolled out
  // (the held-out residuals need every demonstration), whatever `participants` says.
  bool uncertainty = false;
};

enum class TransitionKind { none, boundary, query };

struct TransitionEvent {
  TransitionKind kind = TransitionKind::none;
  double time = 0;
  double rate = 0;        // alpha_s in 1/s (infinity: an instant switch, nothing to move)
  std::size_t piece = 0;  // the piece entered
};

class Blender {
 public:
  static constexpr double kFarOutside = 1000;

  // The Blender keeps what it needs (its own copy of the metric, the DMPs' rollouts,
  // starts, goals and formulation): `set` and `metric` may be temporaries.
  // With `rollouts`, the DMPs are not rolled out again (many blends of one DMP set:
  // metric-refine); their grid then sets the resolution.
  Blender(const DmpSet& set, const Metric& metric, const Eigen::VectorXd& initial_query,
          const BlendOptions& options = {}, std::shared_ptr<const NormalizedRollouts> rollouts = nullptr);

  // Back to t = 0 with query q: weights are set directly (no transition), and the
  // duration becomes the weighted mean duration at q. Allocates nothing. Here and in
  // step(), a query farther outside the demonstrations' queries than kFarOutside times
  // their span (per variable; for a variable all of them share, its value's
  // magnitude, at least 1) is refused with a RunError naming the variable: no kernel
  // says anything that far out (blend --query 1e200).
  void reset(const Eigen::Ref<const Eigen::VectorXd>& query);

  // Advances to time t (not before the previous one) under query q and writes the
  // setpoint y(t). Past the duration the last setpoint is held. No allocation.
  void step(double t, const Eigen::Ref<const Eigen::VectorXd>& query, Eigen::Ref<Eigen::VectorXd> y);

  double duration() const { return duration_; }
  // The blended ends of the sub-tasks, seconds from the start (0, D_1, D_1 + D_2, ...,
  // duration), or (0, duration) for a set without sub-tasks.
  const Eigen::VectorXd& sub_task_times() const { return time_knots_; }
  // The normalized (registered) time s at blended time t.
  double phase(double t) const;
  // Per sub-task, what its duration was regressed with ("shape": its metric piece's
  // weights; "standardized local-linear, alpha A": see choose_timing_pieces), and
  // the leave-one-out RMSE of that choice in seconds. Empty without sub-tasks.
  const std::vector<std::string>& timing_choices() const { return timing_choices_; }
  // The output's columns (step()'s y): dof_names, or with orientation groups
  // DmpSet::output_names().
  Eigen::Index dofs() const { return columns_; }
  Eigen::Index rows() const { return dofs_; }
  Eigen::Index demos() const { return demos_; }
  Eigen::Index query_size() const { return queries_.rows(); }
  const Eigen::VectorXd& weights() const { return weights_; }
  // The change handled by the last step() (kind none when there was none).
  const TransitionEvent& last_event() const { return event_; }
  // How many weight computations so far had a local-linear fit with too few
  // demonstrations with weight for its query dimensions (the minimum-norm fit was used).
  long weight_fallbacks() const { return kernel_.fallbacks(); }
  std::size_t grid_nodes() const { return nodes_; }

  // With BlendOptions::uncertainty, after each step(): the predictive standard
  // deviation of a new demonstration at the current query and time (metric/band.hpp),
  // one value per DOF of the set, in band_names()' order: a position row's own, and an
  // orientation group's as one angle, sqrt(sd_rx^2 + sd_ry^2 + sd_rz^2) in radians. Under
  // the similarity transport the rows' variances are carried out of the frame,
  // var_d = sum_e S_de^2 var_e. Empty without the option.
  const Eigen::VectorXd& band() const { return band_; }
  // NAME_sd per entry of band(): the position DOFs' and the orientation groups' names.
  const std::vector<std::string>& band_names() const { return band_names_; }
  // 1 / sum_i w_i^2 under the current weights: the effective number of demonstrations.
  double effective_demos() const { return 1.0 / weights_.squaredNorm(); }

  // sum_i w_i y_i(s) at normalized time s, for any weights w (under the similarity
  // transport, of the demonstrations in its frame), in rows (orientation groups:
  // their chart coordinates). No allocation.
  void blend_at(double s, const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> out) const;

 private:
  double adaptive_rate(double t);
  // The metric's query bindings: y += start_offset h(s) + goal_offset (1 - h(s)), with
  // h the transformation system's response to a unit start offset (exact for the
  // linear-phase formulation, whose rollout is linear in start, goal and forcing).
  void bound_offsets(double s, Eigen::Ref<Eigen::VectorXd> y);
  // Where normalized time s falls among the nodes (node, node + 1, fraction u) and the
  // cubic Hermite coefficients there (values h00, h01; slopes h10, h11, times the node spacing).
  struct Hermite {
    std::size_t node;
    double u, h00, h01, h10, h11;
  };
  Hermite hermite(double s) const;
  // frames_: each orientation group's reference r(s), slerped between the nodes.
  void orientation_frames(double s);
  // rows_out_'s orientation rows m to m + d (the class comment), from the blended moments.
  void karcher_correction(double s);
  // duration_ and time_knots_ at query_ (each sub-task's duration under its timing piece).
  void blend_timing();
  // Sets with sub-tasks: each sub-task's timing piece, chosen by leave-one-out.
  void choose_timing_pieces();
  void set_target(std::size_t piece, const Eigen::Ref<const Eigen::VectorXd>& query);
  void require_within_reach(const Eigen::Ref<const Eigen::VectorXd>& query) const;
  // The setpoint at normalized time s from the current weights (step()'s output).
  void setpoint(double s, Eigen::Ref<Eigen::VectorXd> y);
  // The band: its residuals at construction (before the similarity frame is applied to
  // the rollouts), its pooling kernel at each new target, its value at each step.
  void prepare_band(const DmpSet& set);
  void update_band(double s);

  Metric metric_;  // a copy: the Blender may outlive the metric it was made with
  Eigen::Index dofs_, demos_;
  PoseLayout layout_;
  Eigen::Index columns_;  // the output's: layout_.columns
  Eigen::VectorXd rows_out_, moments_out_;
  Eigen::Matrix4Xd frames_;
  std::size_t nodes_;
  BlendOptions options_;
  Eigen::MatrixXd queries_;          // query x demos
  Eigen::VectorXd query_low_, query_high_;
  Eigen::VectorXd durations_;
  Eigen::MatrixXd sub_task_durations_;  // sub-tasks x demos (one row without sub-tasks)
  Eigen::VectorXd phase_knots_, time_knots_, timing_weights_;
  std::vector<MetricPiece> timing_pieces_;  // one per sub-task
  std::vector<std::string> timing_choices_;
  std::shared_ptr<const NormalizedRollouts> rollouts_;
  std::shared_ptr<const StreamedRollouts> feed_;  // BlendOptions::streamed_rollouts: rollouts_ is its result
  Eigen::MatrixXd node_speed_;       // dofs x nodes: max_i |y_i'| in the demonstration's own time
  KernelWeights kernel_;

  double duration_ = 1, time_ = 0, rate_ = std::numeric_limits<double>::infinity();
  std::size_t piece_ = 0;
  Eigen::VectorXd query_, weights_, target_;
  Eigen::VectorXd gap_a_, gap_b_, gap_, speed_;
  TransitionEvent event_;
  struct Bound {
    Eigen::Index query, dof;
    bool start;
  };
  std::vector<Bound> bound_;
  // Angle bindings on orientation groups (metric.hpp's AxisBinding): the blended
  // orientation q of the group is turned, q <- Exp(f(s) delta) q, with
  // delta = Log(o o_hat^-1), o the bound orientation (Exp(theta a) o_0, or the query's
  // quaternion). For a goal, o_hat = Exp(m + d) r is the blend of the ends' chart
  // coordinates c_i at the last node's reference r under the current weights, with its
  // Karcher term d, o moves by eq. 3 on the sphere (Exp(decay Log(o o*^-1)) o*) as a
  // bound position goal does, and f = 1 - h; for a start, delta is fixed at reset
  // (first node) and f = h.
  struct OrientationBound {
    Eigen::Index query, group;  // group: its index in layout_.groups
    bool start;
    std::optional<AxisBinding> axis;                    // an angle about it, or
    std::array<Eigen::Index, 4> quaternion{};           // the four query variables w, x, y, z
    Eigen::Matrix3Xd ends;                              // c_i, 3 x demos
    Eigen::Matrix<double, 6, Eigen::Dynamic> moments;   // c_i c_i^T's six entries, 6 x demos
    Eigen::Vector4d reference;
    // the bound orientation: target from the query, value moving to it by eq. 3
    Eigen::Vector4d value = Eigen::Vector4d(1, 0, 0, 0), target = Eigen::Vector4d(1, 0, 0, 0);
    Eigen::Vector3d delta = Eigen::Vector3d::Zero();
  };
  // The bound orientation the query gives (UsageError for a zero quaternion).
  Eigen::Vector4d bound_target(const OrientationBound& b, const Eigen::Ref<const Eigen::VectorXd>& query) const;
  std::vector<OrientationBound> oriented_;
  Eigen::Vector4d blended_end(const OrientationBound& b) const;
  // y (output columns) turned onto the angle bindings' orientations.
  void turn_onto_bound(double s, Eigen::Ref<Eigen::VectorXd> y) const;
  // The similarity transport (metric/bindings.hpp): the rollouts hold each
  // demonstration in the frame, z_i = S(u_i -> e) (y_i - c), and the output is
  // c + S(e -> q - c) sum_i w_i z_i with q the bound start, fixed at reset.
  bool similarity_ = false;
  std::vector<Eigen::Index> similarity_query_;  // per DOF, the query variable bound to its start
  Eigen::VectorXd frame_centre_, frame_reference_, frame_start_, frame_out_;
  Eigen::MatrixXd to_query_;
  // The band (metric/band.hpp): r_i^2 per node (rows x (demos * nodes), the rollouts'
  // layout), f_d^2, the pooling kernel k_i, and per entry of band_ its first row and
  // how many rows it sums (1, or 3 for an orientation group).
  Eigen::MatrixXd band_residuals_;
  Eigen::VectorXd band_fit_, band_kernel_, band_rows_, band_scratch_, band_;
  Eigen::VectorXd band_a_, band_b_;  // sum_i k_i r_i^2 at nodes band_node_ and band_node_ + 1 (-1: none yet)
  Eigen::Index band_node_ = -1;
  Eigen::VectorXd band_nearest_median_;  // per piece (BandResiduals::nearest_median)
  Eigen::VectorXd band_mask_;            // BandResiduals::mask
  double band_phi_ = 1;                  // phi(q)^gamma at the current target
  std::vector<std::pair<Eigen::Index, Eigen::Index>> band_parts_;
  std::vector<std::string> band_names_;
  Eigen::MatrixXd starts_, goals_;             // dofs x demos
  Eigen::VectorXd start_offset_, goal_value_, goal_target_;  // per DOF (goal_*: the bound goal, moving by eq. 3)
  Formulation formulation_;
};

}  // namespace tsm
