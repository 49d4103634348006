// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/blend/blender.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/metric/bindings.hpp"

namespace tsm {

namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();
}

Blender::Blender(const DmpSet& set, const Metric& metric, const Eigen::VectorXd& initial_query,
                 const BlendOptions& options, std::shared_ptr<const NormalizedRollouts> rollouts)
    : metric_(metric),
      dofs_(static_cast<Eigen::Index>(set.dof_names.size())),
      demos_(static_cast<Eigen::Index>(set.dmps.size())),
      options_(options),
      queries_(static_cast<Eigen::Index>(set.query_names.size()), static_cast<Eigen::Index>(set.dmps.size())),
      durations_(static_cast<Eigen::Index>(set.dmps.size())),
      kernel_([&] {
        Eigen::MatrixXd q(static_cast<Eigen::Index>(set.query_names.size()),
                          static_cast<Eigen::Index>(set.dmps.size()));
        for (Eigen::Index i = 0; i < q.cols(); ++i) q.col(i) = set.dmps[static_cast<std::size_t>(i)].query;
        return q;
      }()) {
  if (demos_ == 0) throw UsageError("blending needs at least one demonstration");
  if (metric.query_names != set.query_names) throw UsageError("the metric's query names differ from the DMP set's");
  if (initial_query.size() != queries_.rows())
    throw UsageError("the query has " + std::to_string(initial_query.size()) + " values, expected " +
                     std::to_string(queries_.rows()));
  if (!(options.grid_step > 0)) throw UsageError("the blend grid step must be positive");
  if (options.alpha_s && !(*options.alpha_s > 0)) throw UsageError("the transition rate alpha_s must be positive");
  for (Eigen::Index i = 0; i < demos_; ++i) {
    queries_.col(i) = set.dmps[static_cast<std::size_t>(i)].query;
    durations_(i) = set.dmps[static_cast<std::size_t>(i)].duration;
  }
  query_ = initial_query;
  weights_.resize(demos_);
  target_.resize(demos_);
  gap_a_.resize(dofs_);
  gap_b_.resize(dofs_);
  gap_.resize(dofs_);
  speed_.resize(dofs_);

  // The duration at the initial query fixes the grid's resolution in blended time.
  kernel_.compute(metric.pieces[0], initial_query, weights_);
  const double initial_duration = weighted_duration(weights_);
  // The same count as the offline blend grid, so that its samples fall on the nodes.
  const double intervals = std::round(initial_duration / options.grid_step);
  if (intervals > 1e7) throw UsageError("the blend grid step is too small for the duration (over 1e7 nodes)");
  if (rollouts) {
    if (rollouts->demos != demos_ || rollouts->positions.rows() != dofs_)
      throw UsageError("the precomputed rollouts do not belong to this DMP set");
    rollouts_ = std::move(rollouts);
  } else {
    const auto nodes = static_cast<std::size_t>(std::max(1.0, intervals)) + 1;  // >= 2
    rollouts_ = std::make_shared<const NormalizedRollouts>(normalized_rollouts(set, nodes, options.participants));
  }
  nodes_ = rollouts_->nodes;
  formulation_ = set.formulation;
  starts_.resize(dofs_, demos_);
  goals_.resize(dofs_, demos_);
  for (Eigen::Index i = 0; i < demos_; ++i) {
    starts_.col(i) = set.dmps[static_cast<std::size_t>(i)].start;
    goals_.col(i) = set.dmps[static_cast<std::size_t>(i)].goal;
  }
  for (const QueryBinding& b : metric.bindings) {
    const auto q = std::find(metric.query_names.begin(), metric.query_names.end(), b.query);
    const auto d = std::find(set.dof_names.begin(), set.dof_names.end(), b.dof);
    if (q == metric.query_names.end()) throw UsageError("a binding names the unknown query \"" + b.query + "\"");
    if (d == set.dof_names.end())
      throw UsageError("the metric binds \"" + b.query + "\" to \"" + b.dof +
                       "\", which is not a degree of freedom of the DMP set");
    bound_.push_back({q - metric.query_names.begin(), d - set.dof_names.begin(), b.to == QueryBinding::To::start});
  }
  start_offset_ = Eigen::VectorXd::Zero(dofs_);
  goal_value_ = Eigen::VectorXd::Zero(dofs_);
  goal_target_ = Eigen::VectorXd::Zero(dofs_);
  const auto nodes = static_cast<Eigen::Index>(nodes_);
  node_speed_.setZero(dofs_, nodes);
  for (Eigen::Index j = 0; j < nodes; ++j)
    for (Eigen::Index i = 0; i < demos_; ++i)
      node_speed_.col(j) = node_speed_.col(j).cwiseMax(rollouts_->slopes.col(j * demos_ + i).cwiseAbs() / durations_(i));
  if (const auto frame = similarity_transport(set, metric.bindings)) {
    similarity_ = true;
    frame_centre_ = frame->centre;
    frame_reference_ = frame->reference;
    similarity_query_.assign(static_cast<std::size_t>(dofs_), 0);
    for (const Bound& b : bound_) similarity_query_[static_cast<std::size_t>(b.dof)] = b.query;
    bound_.clear();  // no offsets: the frame carries the start
    auto moved = std::make_shared<NormalizedRollouts>(*rollouts_);
    turn_into_frame(set, *frame, *moved);
    rollouts_ = std::move(moved);
    frame_start_.resize(dofs_);
    frame_out_.resize(dofs_);
    to_query_.resize(dofs_, dofs_);
  }
  reset(initial_query);
}

double Blender::weighted_duration(const Eigen::VectorXd& w) const {
  // min + sum_i w_i (tau_i - min): exactly tau when every duration is tau.
  const double shortest = durations_.minCoeff();
  return shortest + (durations_.array() - shortest).matrix().dot(w);
}

void Blender::set_target(std::size_t piece, const Eigen::Ref<const Eigen::VectorXd>& query) {
  kernel_.compute(metric_.pieces[piece], query, target_);
}

void Blender::reset(const Eigen::Ref<const Eigen::VectorXd>& query) {
  if (query.size() != queries_.rows()) throw UsageError("the query has the wrong number of values");
  query_ = query;
  piece_ = 0;
  set_target(0, query_);
  weights_ = target_;
  duration_ = weighted_duration(weights_);
  // Bound starts: the offset from the blended start, fixed for the run (the movement
  // starts there). Bound goals: the value to reach, moved by eq. 3 on query changes.
  start_offset_.setZero();
  if (similarity_) {
    for (Eigen::Index d = 0; d < dofs_; ++d) frame_start_(d) = query_(similarity_query_[static_cast<std::size_t>(d)]);
    frame_start_ -= frame_centre_;
    scaled_rotation(frame_reference_, frame_start_, to_query_);
  }
  for (const Bound& b : bound_) {
    if (b.start) start_offset_(b.dof) = query_(b.query) - starts_.row(b.dof).dot(weights_);
    else goal_value_(b.dof) = goal_target_(b.dof) = query_(b.query);
  }
  time_ = 0;
  rate_ = kInfinity;
  event_ = TransitionEvent{};
}

void Blender::blend_at(double s, const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> out) const {
  // Cubic Hermite interpolation in s between the nodes j and j + 1 (exact at nodes).
  const auto last = static_cast<Eigen::Index>(nodes_ - 1);
  const double x = std::clamp(s, 0.0, 1.0) * static_cast<double>(last);
  const Eigen::Index j = std::min(static_cast<Eigen::Index>(x), last - 1);
  const double u = x - static_cast<double>(j);
  const double h = 1.0 / static_cast<double>(last);
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2 * u3 - 3 * u2 + 1, h10 = (u3 - 2 * u2 + u) * h;
  const double h01 = -2 * u3 + 3 * u2, h11 = (u3 - u2) * h;
  const auto a = static_cast<std::size_t>(j), b = a + 1;
  out.noalias() = h00 * (rollouts_->node_positions(a) * w);
  if (u == 0.0) return;
  out.noalias() += h01 * (rollouts_->node_positions(b) * w);
  out.noalias() += h10 * (rollouts_->node_slopes(a) * w);
  out.noalias() += h11 * (rollouts_->node_slopes(b) * w);
}

double Blender::adaptive_rate(double t) {
  const double s = t / duration_;
  const double window = options_.speed_window / duration_;
  // The gap the transition has to close, at the change and one window later.
  // |blend under the new weights - under the old| at normalized time x, in the DOFs'
  // own units (the similarity frame's gap turned back), into gap_a_.
  auto gap_at = [&](double x) {
    blend_at(x, target_, gap_a_);
    blend_at(x, weights_, gap_b_);
    gap_a_ -= gap_b_;
    if (similarity_) {
      frame_out_.noalias() = to_query_ * gap_a_;
      gap_a_ = frame_out_;
    }
    gap_a_ = gap_a_.cwiseAbs();
  };
  gap_at(s);
  gap_ = gap_a_;
  gap_at(s + window);
  gap_ = gap_.cwiseMax(gap_a_);
  if (!(gap_.maxCoeff() > 0)) return kInfinity;
  // The fastest demonstration within the window, in its own time.
  const auto last = static_cast<Eigen::Index>(nodes_ - 1);
  const auto lo = std::min(last, static_cast<Eigen::Index>(std::floor(std::max(0.0, s - window) * last)));
  const auto hi = std::min(last, static_cast<Eigen::Index>(std::ceil(std::min(1.0, s + window) * last)));
  speed_ = node_speed_.middleCols(lo, hi - lo + 1).rowwise().maxCoeff();
  const double negligible = 1e-12 * gap_.maxCoeff();
  double rate = kInfinity;
  for (Eigen::Index d = 0; d < dofs_; ++d)
    if (gap_(d) > negligible) rate = std::min(rate, options_.speed_factor * speed_(d) / gap_(d));
  return std::max(rate, 3.0 / duration_);
}

void Blender::step(double t, const Eigen::Ref<const Eigen::VectorXd>& query, Eigen::Ref<Eigen::VectorXd> y) {
  if (t < time_) throw UsageError("blend time went backwards");
  // Eq. 3 from the previous step to this one, towards the current target.
  const double decay = std::exp(-rate_ * (t - time_));
  if (std::isfinite(rate_)) {
    weights_ = target_ + (weights_ - target_) * decay;
    goal_value_ = goal_target_ + (goal_value_ - goal_target_) * decay;
  } else {
    weights_ = target_;
    goal_value_ = goal_target_;
  }
  time_ = t;
  event_.kind = TransitionKind::none;

  const double metric_time = t * metric_.duration / duration_;
  const std::size_t piece = metric_.piece_at(metric_time);
  const bool query_changed = query.size() != query_.size() || query != query_;
  if (piece != piece_ || query_changed) {
    if (query.size() != query_.size()) throw UsageError("the query has the wrong number of values");
    query_ = query;
    piece_ = piece;
    set_target(piece_, query_);
    for (const Bound& b : bound_)
      if (!b.start) goal_target_(b.dof) = query_(b.query);
    rate_ = options_.alpha_s ? *options_.alpha_s : adaptive_rate(t);
    event_.kind = query_changed ? TransitionKind::query : TransitionKind::boundary;
    event_.time = t;
    event_.rate = rate_;
    event_.piece = piece_;
  }
  blend_at(t / duration_, weights_, y);
  if (similarity_) {
    frame_out_.noalias() = to_query_ * y;
    y = frame_centre_ + frame_out_;
  }
  if (!bound_.empty()) bound_offsets(t / duration_, y);
}

void Blender::bound_offsets(double s, Eigen::Ref<Eigen::VectorXd> y) {
  const double h = unit_start_response(formulation_, s);
  for (const Bound& b : bound_) {
    if (b.start) y(b.dof) += start_offset_(b.dof) * h;
    else y(b.dof) += (goal_value_(b.dof) - goals_.row(b.dof).dot(weights_)) * (1 - h);
  }
}

}  // namespace tsm
