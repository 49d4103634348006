// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/blend/blender.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/model_selector.hpp"
#include "tsm/base/stats.hpp"
#include "tsm/base/text.hpp"
#include "tsm/dmp/time_warp.hpp"
#include "tsm/metric/band.hpp"
#include "tsm/metric/bindings.hpp"

namespace tsm {

namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Whether no rollout of the set can leave the range of a double: its transformation
// system is stable and linear, so with weights, starts, goals, start velocities and
// the formulation's gains all below 1e100 in magnitude its states stay far below 1e300.
bool rollouts_bounded(const DmpSet& set) {
  const double limit = 1e100;
  const Formulation& f = set.formulation;
  if (!(std::fabs(f.alpha_z) < limit && std::fabs(f.beta_z) < limit)) return false;
  for (const Dmp& d : set.dmps) {
    auto small = [&](const Eigen::MatrixXd& m) { return m.size() == 0 || m.cwiseAbs().maxCoeff() < limit; };
    if (!(small(d.weights) && small(d.start) && small(d.goal) && small(d.start_velocity) && d.duration < limit &&
          d.duration > 1 / limit))
      return false;
  }
  return true;
}

std::string four_digits(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}
}

Blender::Blender(const DmpSet& set, const Metric& metric, const Eigen::VectorXd& initial_query,
                 const BlendOptions& options, std::shared_ptr<const NormalizedRollouts> rollouts)
    : metric_(metric),
      dofs_(static_cast<Eigen::Index>(set.dof_names.size())),
      demos_(static_cast<Eigen::Index>(set.dmps.size())),
      layout_(set.layout()),
      columns_(static_cast<Eigen::Index>(layout_.columns.size())),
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
  const auto sub_tasks = static_cast<Eigen::Index>(std::max<std::size_t>(1, set.sub_tasks.labels.size()));
  sub_task_durations_.resize(sub_tasks, demos_);
  phase_knots_.resize(sub_tasks + 1);
  time_knots_.resize(sub_tasks + 1);
  timing_weights_.resize(demos_);
  phase_knots_(0) = 0;
  phase_knots_(sub_tasks) = 1;
  for (Eigen::Index k = 1; k < sub_tasks; ++k) phase_knots_(k) = set.sub_tasks.phases(k - 1);
  for (Eigen::Index i = 0; i < demos_; ++i) {
    const Dmp& dmp = set.dmps[static_cast<std::size_t>(i)];
    if (sub_tasks > 1 && dmp.boundaries.size() != sub_tasks - 1)
      throw UsageError("demonstration " + dmp.id + " has no sub-task boundaries, though the set has sub-tasks");
    for (Eigen::Index k = 0; k < sub_tasks; ++k)
      sub_task_durations_(k, i) = (k + 1 < sub_tasks ? dmp.boundaries(k) : dmp.duration) - (k ? dmp.boundaries(k - 1) : 0.0);
  }
  query_ = initial_query;
  weights_.resize(demos_);
  target_.resize(demos_);
  gap_a_.resize(dofs_);
  gap_b_.resize(dofs_);
  gap_.resize(dofs_);
  speed_.resize(dofs_);

  // The duration at the initial query fixes the grid's resolution in blended time.
  query_low_ = queries_.rowwise().minCoeff();
  query_high_ = queries_.rowwise().maxCoeff();
  require_within_reach(initial_query);
  query_ = initial_query;
  if (sub_tasks > 1) choose_timing_pieces();
  blend_timing();
  const double initial_duration = duration_;
  // The same count as the offline blend grid, so that its samples fall on the nodes.
  const double intervals = std::round(initial_duration / std::max(options.grid_step, options.finest_node_step));
  if (intervals > 1e7) throw UsageError("the blend grid step is too small for the duration (over 1e7 nodes)");
  if (rollouts) {
    if (rollouts->demos != demos_ || rollouts->positions.rows() != dofs_ ||
        rollouts->references.size() != layout_.groups.size())
      throw UsageError("the precomputed rollouts do not belong to this DMP set");
    rollouts_ = std::move(rollouts);
  } else if (const auto nodes = static_cast<std::size_t>(std::max(1.0, intervals)) + 1;  // >= 2
             options.streamed_rollouts && set.orientations.empty() && !options.uncertainty &&
             options.participants.empty() && !similarity_transport(set, metric.bindings) && rollouts_bounded(set)) {
    feed_ = std::make_shared<StreamedRollouts>(set, nodes, options.threads);
    rollouts_ = std::shared_ptr<const NormalizedRollouts>(feed_, &feed_->rollouts());
  } else {
    rollouts_ = std::make_shared<const NormalizedRollouts>(
        normalized_rollouts(set, nodes, options.uncertainty ? std::vector<bool>{} : options.participants,
                            options.threads));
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
    if (b.orientation()) {
      const Eigen::Index g = layout_group(set, b.dof);
      if (g < 0)
        throw UsageError("the metric binds \"" + b.query + "\" to the orientation of \"" + b.dof +
                         "\", which is not an orientation group of the DMP set");
      OrientationBound o;
      o.query = q - metric.query_names.begin();
      o.group = g;
      o.start = b.to == QueryBinding::To::start;
      o.axis = b.axis;
      if (b.quaternion)
        for (std::size_t c = 0; c < 4; ++c) {
          const auto k = std::find(metric.query_names.begin(), metric.query_names.end(), (*b.quaternion)[c]);
          if (k == metric.query_names.end())
            throw UsageError("a binding names the unknown query \"" + (*b.quaternion)[c] + "\"");
          o.quaternion[c] = k - metric.query_names.begin();
        }
      o.ends = orientation_ends(set, *rollouts_, g, b.to);
      o.moments.resize(6, demos_);
      for (Eigen::Index i = 0; i < demos_; ++i) {
        const Eigen::Vector3d c = o.ends.col(i);
        o.moments.col(i) << c(0) * c(0), c(1) * c(1), c(2) * c(2), c(0) * c(1), c(0) * c(2), c(1) * c(2);
      }
      const Eigen::Matrix4Xd& r = rollouts_->references[static_cast<std::size_t>(g)];
      o.reference = o.start ? Eigen::Vector4d(r.col(0)) : Eigen::Vector4d(r.col(r.cols() - 1));
      oriented_.push_back(std::move(o));
      continue;
    }
    if (d == set.dof_names.end())
      throw UsageError("the metric binds \"" + b.query + "\" to \"" + b.dof +
                       "\", which is not a degree of freedom of the DMP set");
    for (const PoseLayout::Group& g : layout_.groups)
      if (d - set.dof_names.begin() >= g.row && d - set.dof_names.begin() < g.row + 3)
        throw UsageError("the metric binds \"" + b.query + "\" to \"" + b.dof +
                         "\", a row of an orientation group: bind the group, by an angle about an axis");
    bound_.push_back({q - metric.query_names.begin(), d - set.dof_names.begin(), b.to == QueryBinding::To::start});
  }
  if (!layout_.empty()) {
    rows_out_.resize(dofs_);
    moments_out_.resize(6 * static_cast<Eigen::Index>(layout_.groups.size()));
    frames_.resize(4, static_cast<Eigen::Index>(layout_.groups.size()));
  }
  start_offset_ = Eigen::VectorXd::Zero(dofs_);
  goal_value_ = Eigen::VectorXd::Zero(dofs_);
  goal_target_ = Eigen::VectorXd::Zero(dofs_);
  const auto nodes = static_cast<Eigen::Index>(nodes_);
  node_speed_.setZero(dofs_, nodes);
  for (Eigen::Index j = 0; j < (feed_ ? 0 : nodes); ++j)  // streamed: StreamedRollouts::speed
    for (Eigen::Index i = 0; i < demos_; ++i)
      if (options.participants.empty() || options.participants[static_cast<std::size_t>(i)])
        node_speed_.col(j) = node_speed_.col(j).cwiseMax(rollouts_->slopes.col(j * demos_ + i).cwiseAbs() / durations_(i));
  if (options.uncertainty) prepare_band(set);
  if (const auto frame = similarity_transport(set, metric.bindings)) {
    if (!layout_.empty()) throw UsageError("the similarity transport does not apply to a set with orientation groups");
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

void Blender::choose_timing_pieces() {
  // Candidates per sub-task: its shape's piece (the metric piece at its middle phase),
  // and local-linear fits in standardized query units (M = diag 1 / var, unit trace) at
  // alpha = c / median pairwise squared distance, c in {0 (least squares, linear in the
  // query), 0.25, 1, 4}, compared on the leave-one-out prediction of the
  // demonstrations' durations: the shape's metric may ignore a variable that the
  // timing depends on.
  const Eigen::Index q = queries_.rows(), n = demos_, sub_tasks = sub_task_durations_.rows();
  Eigen::VectorXd var = Eigen::VectorXd::Ones(q);
  if (n > 1)
    for (Eigen::Index j = 0; j < q; ++j) {
      const double mean = queries_.row(j).mean();
      const double v = (queries_.row(j).array() - mean).square().sum() / static_cast<double>(n - 1);
      if (v > 0) var(j) = v;
    }
  const Eigen::MatrixXd standardized = var.cwiseInverse().asDiagonal();
  std::vector<double> d2;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index k = i + 1; k < n; ++k)
      d2.push_back((queries_.col(i) - queries_.col(k)).cwiseQuotient(var).dot(queries_.col(i) - queries_.col(k)) /
                   var.cwiseInverse().sum());
  double median_d2 = 1;
  if (!d2.empty()) {
    std::nth_element(d2.begin(), d2.begin() + static_cast<long>(d2.size() / 2), d2.end());
    if (d2[d2.size() / 2] > 0) median_d2 = d2[d2.size() / 2];
  }
  std::vector<std::vector<MetricPiece>> candidates(static_cast<std::size_t>(sub_tasks));
  std::vector<std::vector<std::string>> names(static_cast<std::size_t>(sub_tasks));
  for (Eigen::Index k = 0; k < sub_tasks; ++k) {
    const double middle = 0.5 * (phase_knots_(k) + phase_knots_(k + 1));
    candidates[static_cast<std::size_t>(k)].push_back(metric_.pieces[metric_.piece_at(middle * metric_.duration)]);
    names[static_cast<std::size_t>(k)].push_back("shape");
    for (double c : {0.0, 0.25, 1.0, 4.0}) {
      MetricPiece p;
      normalize_piece(standardized, c / median_d2, p);
      p.kernel = Kernel::local_linear;
      p.ridge = 1e-6;
      candidates[static_cast<std::size_t>(k)].push_back(p);
      names[static_cast<std::size_t>(k)].push_back("standardized local-linear, alpha " + four_digits(p.alpha));
    }
  }
  // Squared leave-one-out errors per sub-task, candidate and held-out demonstration.
  const std::size_t count = candidates[0].size();
  std::vector<std::vector<std::vector<double>>> error(
      static_cast<std::size_t>(sub_tasks), std::vector<std::vector<double>>(count, std::vector<double>(static_cast<std::size_t>(n), 0.0)));
  if (n > 2) {
    Eigen::MatrixXd others(q, n - 1);
    Eigen::VectorXd w(n - 1), d(n - 1);
    for (Eigen::Index i = 0; i < n; ++i) {
      others << queries_.leftCols(i), queries_.rightCols(n - 1 - i);
      KernelWeights kernel(others);
      for (Eigen::Index k = 0; k < sub_tasks; ++k) {
        const auto row = sub_task_durations_.row(k);
        d << row.head(i).transpose(), row.tail(n - 1 - i).transpose();
        for (std::size_t c = 0; c < count; ++c) {
          kernel.compute(candidates[static_cast<std::size_t>(k)][c], queries_.col(i), w);
          const double e = w.dot(d) - row(i);
          error[static_cast<std::size_t>(k)][c][static_cast<std::size_t>(i)] = e * e;
        }
      }
    }
  }
  // The project's rule (ModelSelector): the shape's piece, the simplest, unless the
  // lowest-error fit is significantly better on the paired held-out errors.
  std::vector<int> simplicity(count, 1);
  simplicity[0] = 0;
  for (Eigen::Index k = 0; k < sub_tasks; ++k) {
    const auto& e = error[static_cast<std::size_t>(k)];
    std::vector<double> means;
    for (const auto& fold : e) means.push_back(mean(fold));
    const double negligible = 1e-12 * std::max(1.0, sub_task_durations_.row(k).cwiseAbs().maxCoeff());
    const std::size_t best = ModelSelector::simplest_within(e, means, simplicity, negligible * negligible).pick;
    timing_pieces_.push_back(candidates[static_cast<std::size_t>(k)][best]);
    timing_choices_.push_back(names[static_cast<std::size_t>(k)][best] + " (leave-one-out RMSE " +
                              four_digits(std::sqrt(means[best])) + " s)");
  }
}

void Blender::blend_timing() {
  const Eigen::Index sub_tasks = sub_task_durations_.rows();
  time_knots_(0) = 0;
  for (Eigen::Index k = 0; k < sub_tasks; ++k) {
    // One sub-task: the first piece's weights, where the movement starts.
    kernel_.compute(sub_tasks > 1 ? timing_pieces_[static_cast<std::size_t>(k)] : metric_.pieces[0], query_,
                    timing_weights_);
    // min + sum_i w_i (d_i - min): exactly d when every demonstration's is d.
    const auto d = sub_task_durations_.row(k);
    const double shortest = d.minCoeff();
    double blended = shortest + (d.array() - shortest).matrix().dot(timing_weights_);
    if (sub_tasks > 1) blended = std::max(blended, 0.5 * shortest);
    time_knots_(k + 1) = time_knots_(k) + blended;
  }
  duration_ = time_knots_(sub_tasks);
}

double Blender::phase(double t) const {
  if (time_knots_.size() == 2) return t / duration_;
  return piecewise_linear(t, time_knots_, phase_knots_);
}

void Blender::set_target(std::size_t piece, const Eigen::Ref<const Eigen::VectorXd>& query) {
  kernel_.compute(metric_.pieces[piece], query, target_);
  if (options_.uncertainty) {
    band_kernel(metric_.pieces[piece], kernel_.squared_distances(), band_mask_, band_kernel_);
    band_phi_ = band_nearness(metric_.pieces[piece], band_nearest_median_(static_cast<Eigen::Index>(piece)),
                              kernel_.squared_distances());
    band_node_ = -1;
  }
}

void Blender::prepare_band(const DmpSet& set) {
  for (std::size_t p = 0; p < metric_.pieces.size(); ++p)
    if (!metric_.pieces[p].band)
      throw UsageError("the metric's piece " + std::to_string(p + 1) +
                       " has no calibrated band, which the uncertainty needs: metric-init, metric-refine and "
                       "segment write one");
  NormalizedRollouts samples = *rollouts_;
  remove_bound_parts(set, metric_.bindings, samples);
  BandResiduals residuals = band_residuals(samples, metric_, queries_);
  band_residuals_ = std::move(residuals.normalized);
  band_nearest_median_ = residuals.nearest_median;
  band_mask_ = residuals.mask;
  band_fit_ = fit_variance(set);
  band_kernel_.setOnes(demos_);
  band_rows_.resize(dofs_);
  band_scratch_.resize(dofs_);
  band_a_.resize(dofs_);
  band_b_.resize(dofs_);
  band_parts_ = tsm::band_parts(set);
  band_names_ = tsm::band_names(set);
  band_.setZero(static_cast<Eigen::Index>(band_parts_.size()));  // until the first step
}

void Blender::update_band(double s) {
  const auto last = static_cast<Eigen::Index>(nodes_ - 1);
  const double x = std::clamp(s, 0.0, 1.0) * static_cast<double>(last);
  const Eigen::Index j = std::min(static_cast<Eigen::Index>(x), last - 1);
  const double u = x - static_cast<double>(j);
  if (j != band_node_) {  // the pooled residuals at the two nodes around s, once per node and kernel
    band_a_.noalias() = band_residuals_.middleCols(j * demos_, demos_) * band_kernel_;
    band_b_.noalias() = band_residuals_.middleCols((j + 1) * demos_, demos_) * band_kernel_;
    band_node_ = j;
  }
  const double c = metric_.pieces[piece_].band ? metric_.pieces[piece_].band->scale : 1.0;
  const double factor = c * c * (1 + weights_.squaredNorm()) * band_phi_ / band_kernel_.sum();
  band_rows_ = ((1 - u) * band_a_ + u * band_b_) * factor;
  if (similarity_) {
    for (Eigen::Index d = 0; d < dofs_; ++d) {
      double v = 0;
      for (Eigen::Index e = 0; e < dofs_; ++e) v += to_query_(d, e) * to_query_(d, e) * band_rows_(e);
      band_scratch_(d) = v;
    }
    band_rows_ = band_scratch_;
  }
  band_rows_ += band_fit_;
  for (std::size_t k = 0; k < band_parts_.size(); ++k)
    band_(static_cast<Eigen::Index>(k)) = std::sqrt(band_rows_.segment(band_parts_[k].first, band_parts_[k].second).sum());
}

void Blender::require_within_reach(const Eigen::Ref<const Eigen::VectorXd>& query) const {
  for (Eigen::Index j = 0; j < query.size(); ++j) {
    const double lo = query_low_(j), hi = query_high_(j);
    const double span = hi > lo ? hi - lo : std::max(1.0, std::fabs(lo));
    const double outside = std::max({0.0, lo - query(j), query(j) - hi});
    if (!(outside <= kFarOutside * span))  // NaN too
      throw RunError("the query's " + metric_.query_names[static_cast<std::size_t>(j)] + " = " +
                     format_number(query(j)) + " lies " + format_number(outside / span) + " times " +
                     (hi > lo ? "the demonstrations' span (" + format_number(lo) + " to " + format_number(hi) + ")"
                              : "the value all demonstrations share (" + format_number(lo) + ")") +
                     " outside them: a blend that far out says nothing, and is refused (the limit is " +
                     format_number(kFarOutside) + " times)");
  }
}

void Blender::reset(const Eigen::Ref<const Eigen::VectorXd>& query) {
  if (query.size() != queries_.rows()) throw UsageError("the query has the wrong number of values");
  require_within_reach(query);
  query_ = query;
  piece_ = 0;
  set_target(0, query_);
  weights_ = target_;
  blend_timing();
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
  for (OrientationBound& b : oriented_) {
    b.value = b.target = bound_target(b, query_);
    if (b.start)
      b.delta = quaternion::log_map(quaternion::hemisphere(
          quaternion::multiply(b.value, quaternion::conjugate(blended_end(b))), quaternion::identity()));
  }
  time_ = 0;
  rate_ = kInfinity;
  event_ = TransitionEvent{};
}

Blender::Hermite Blender::hermite(double s) const {
  // Cubic Hermite interpolation in s between the nodes j and j + 1 (exact at nodes).
  const auto last = static_cast<Eigen::Index>(nodes_ - 1);
  const double x = std::clamp(s, 0.0, 1.0) * static_cast<double>(last);
  const Eigen::Index j = std::min(static_cast<Eigen::Index>(x), last - 1);
  const double u = x - static_cast<double>(j);
  const double h = 1.0 / static_cast<double>(last);
  const double u2 = u * u, u3 = u2 * u;
  return {static_cast<std::size_t>(j), u,         2 * u3 - 3 * u2 + 1, -2 * u3 + 3 * u2,
          (u3 - 2 * u2 + u) * h,       (u3 - u2) * h};
}

void Blender::blend_at(double s, const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> out) const {
  const Hermite c = hermite(s);
  if (feed_) feed_->wait(c.u == 0.0 ? c.node : c.node + 1);
  out.noalias() = c.h00 * (rollouts_->node_positions(c.node) * w);
  if (c.u == 0.0) return;
  out.noalias() += c.h01 * (rollouts_->node_positions(c.node + 1) * w);
  out.noalias() += c.h10 * (rollouts_->node_slopes(c.node) * w);
  out.noalias() += c.h11 * (rollouts_->node_slopes(c.node + 1) * w);
}

double Blender::adaptive_rate(double t) {
  const double s = phase(t);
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
  if (feed_) {
    feed_->wait(static_cast<std::size_t>(hi));
    for (Eigen::Index j = lo; j <= hi; ++j) feed_->speed(static_cast<std::size_t>(j), node_speed_.col(j));
  }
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
    for (OrientationBound& b : oriented_) {
      const Eigen::Vector3d gap = quaternion::log_map(
          quaternion::hemisphere(quaternion::multiply(b.value, quaternion::conjugate(b.target)), quaternion::identity()));
      b.value = quaternion::multiply(quaternion::exp_map(Eigen::Vector3d(decay * gap)), b.target);
    }
  } else {
    weights_ = target_;
    goal_value_ = goal_target_;
    for (OrientationBound& b : oriented_) b.value = b.target;
  }
  time_ = t;
  event_.kind = TransitionKind::none;

  const double s = phase(t);
  const double metric_time = s * metric_.duration;
  const std::size_t piece = metric_.piece_at(metric_time);
  const bool query_changed = query.size() != query_.size() || query != query_;
  if (piece != piece_ || query_changed) {
    if (query.size() != query_.size()) throw UsageError("the query has the wrong number of values");
    if (query_changed) require_within_reach(query);
    query_ = query;
    piece_ = piece;
    set_target(piece_, query_);
    for (const Bound& b : bound_)
      if (!b.start) goal_target_(b.dof) = query_(b.query);
    for (OrientationBound& b : oriented_) b.target = bound_target(b, query_);
    rate_ = options_.alpha_s ? *options_.alpha_s : adaptive_rate(t);
    event_.kind = query_changed ? TransitionKind::query : TransitionKind::boundary;
    event_.time = t;
    event_.rate = rate_;
    event_.piece = piece_;
  }
  setpoint(s, y);
  if (options_.uncertainty) update_band(s);
}

void Blender::setpoint(double s, Eigen::Ref<Eigen::VectorXd> y) {
  if (!layout_.empty()) {
    if (y.size() != columns_) throw UsageError("the setpoint has the wrong number of values");
    blend_at(s, weights_, rows_out_);
    if (!bound_.empty()) bound_offsets(s, rows_out_);
    karcher_correction(s);
    orientation_frames(s);
    to_columns(layout_, rows_out_, frames_, y);
    if (!oriented_.empty()) turn_onto_bound(s, y);
    return;
  }
  blend_at(s, weights_, y);
  if (similarity_) {
    frame_out_.noalias() = to_query_ * y;
    y = frame_centre_ + frame_out_;
  }
  if (!bound_.empty()) bound_offsets(s, y);
}

namespace {
// The Karcher term d = -(S m - tr(S) m) / 12 of a blended chart mean m, S the blended
// second moments (entries xx, yy, zz, xy, xz, yz).
Eigen::Vector3d karcher_term(const Eigen::Ref<const Eigen::Matrix<double, 6, 1>>& v, const Eigen::Vector3d& m) {
  Eigen::Matrix3d S;
  S << v(0), v(3), v(4), v(3), v(1), v(5), v(4), v(5), v(2);
  return -(S * m - S.trace() * m) / 12;
}
}  // namespace

Eigen::Vector4d Blender::bound_target(const OrientationBound& b, const Eigen::Ref<const Eigen::VectorXd>& query) const {
  if (b.axis) return bound_orientation(*b.axis, query(b.query));
  const Eigen::Vector4d q(query(b.quaternion[0]), query(b.quaternion[1]), query(b.quaternion[2]), query(b.quaternion[3]));
  const double norm = q.norm();
  if (!(norm > 1e-6) || !std::isfinite(norm))
    throw UsageError("the query's quaternion (" + metric_.query_names[static_cast<std::size_t>(b.quaternion[0])] +
                     ", ...) has |q| = " + format_number(norm) + ": expected a unit quaternion");
  return q / norm;
}

Eigen::Vector4d Blender::blended_end(const OrientationBound& b) const {
  Eigen::Vector3d m;
  m.noalias() = b.ends * weights_;
  Eigen::Matrix<double, 6, 1> v;
  v.noalias() = b.moments * weights_;
  m += karcher_term(v, m);
  return quaternion::multiply(quaternion::exp_map(m), b.reference);
}

void Blender::turn_onto_bound(double s, Eigen::Ref<Eigen::VectorXd> y) const {
  using namespace quaternion;
  const double h = unit_start_response(formulation_, s);
  for (const OrientationBound& b : oriented_) {
    Eigen::Vector3d delta = b.delta;
    if (!b.start)
      delta = log_map(hemisphere(multiply(b.value, conjugate(blended_end(b))), identity()));
    const std::array<Eigen::Index, 4>& c = layout_.groups[static_cast<std::size_t>(b.group)].column;
    const Quat q(y(c[0]), y(c[1]), y(c[2]), y(c[3]));
    const Quat turned = multiply(exp_map(Eigen::Vector3d((b.start ? h : 1 - h) * delta)), q);
    for (std::size_t k = 0; k < 4; ++k) y(c[k]) = turned(static_cast<Eigen::Index>(k));
  }
}

void Blender::karcher_correction(double s) {
  // The second moments' cubic Hermite blend, as blend_at's.
  const Hermite c = hermite(s);
  moments_out_.noalias() = c.h00 * (rollouts_->node_moments(c.node) * weights_);
  if (c.u != 0.0) {
    moments_out_.noalias() += c.h01 * (rollouts_->node_moments(c.node + 1) * weights_);
    moments_out_.noalias() += c.h10 * (rollouts_->node_moment_slopes(c.node) * weights_);
    moments_out_.noalias() += c.h11 * (rollouts_->node_moment_slopes(c.node + 1) * weights_);
  }
  for (std::size_t g = 0; g < layout_.groups.size(); ++g) {
    auto m = rows_out_.segment<3>(layout_.groups[g].row);
    m += karcher_term(moments_out_.segment<6>(6 * static_cast<Eigen::Index>(g)), m);
  }
}

void Blender::orientation_frames(double s) {
  const Hermite c = hermite(s);
  const auto j = static_cast<Eigen::Index>(c.node);
  for (std::size_t g = 0; g < rollouts_->references.size(); ++g) {
    const Eigen::Matrix4Xd& r = rollouts_->references[g];
    frames_.col(static_cast<Eigen::Index>(g)) =
        c.u == 0.0 ? quaternion::Quat(r.col(j)) : quaternion::slerp(r.col(j), r.col(j + 1), c.u);
  }
}

void Blender::bound_offsets(double s, Eigen::Ref<Eigen::VectorXd> y) {
  const double h = unit_start_response(formulation_, s);
  for (const Bound& b : bound_) {
    if (b.start) y(b.dof) += start_offset_(b.dof) * h;
    else y(b.dof) += (goal_value_(b.dof) - goals_.row(b.dof).dot(weights_)) * (1 - h);
  }
}

}  // namespace tsm
