// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/rollout.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/dmp/time_warp.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

DmpIntegrator::DmpIntegrator(const Formulation& formulation, const Dmp& dmp)
    : formulation_(formulation), basis_(formulation), dmp_(dmp) {
  const Eigen::Index d = dmp.dofs();
  psi_.resize(formulation.basis_count);
  weights_by_dof_ = dmp.weights.transpose();
  forcing_start_.resize(d);
  forcing_mid_.resize(d);
  forcing_end_.resize(d);
  amplitude_.resize(d);
  reset();
}

void DmpIntegrator::reset() {
  forcing_start_valid_ = false;
  tau_ = dmp_.duration;
  y0_ = dmp_.start;
  goal_ = dmp_.goal;
  t_ = 0;
  y_ = y0_;
  z_ = tau_ * dmp_.start_velocity;
  for (Eigen::Index k = 0; k < amplitude_.size(); ++k) amplitude_(k) = formulation_.amplitude(y0_(k), goal_(k));
}

void DmpIntegrator::set_start(const Eigen::Ref<const Eigen::VectorXd>& start) {
  forcing_start_valid_ = false;
  if (start.size() != y0_.size()) throw UsageError("start has the wrong number of degrees of freedom");
  y0_ = start;
  y_ = start;
  for (Eigen::Index k = 0; k < amplitude_.size(); ++k) amplitude_(k) = formulation_.amplitude(y0_(k), goal_(k));
}

void DmpIntegrator::set_goal(const Eigen::Ref<const Eigen::VectorXd>& goal) {
  forcing_start_valid_ = false;
  if (goal.size() != goal_.size()) throw UsageError("goal has the wrong number of degrees of freedom");
  goal_ = goal;
  for (Eigen::Index k = 0; k < amplitude_.size(); ++k) amplitude_(k) = formulation_.amplitude(y0_(k), goal_(k));
}

void DmpIntegrator::set_duration(double tau) {
  forcing_start_valid_ = false;
  if (!(tau > 0) || !std::isfinite(tau)) throw UsageError("duration must be a positive number");
  // z = tau y' is what stays the same: the velocity scales with 1 / tau.
  tau_ = tau;
}

void DmpIntegrator::forcing_at(double t, Eigen::VectorXd& out) {
  const double s = t / tau_;
  basis_.evaluate(s, psi_.data());
  // weights * psi, a dot product per DOF in four partial sums (Eigen's general
  // product costs more than the work at a few DOFs).
  const Eigen::Index d = weights_by_dof_.cols(), nb = psi_.size();
  const double* p = psi_.data();
  const double gate = formulation_.gate(s);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double* w = weights_by_dof_.data() + j * nb;  // contiguous: the four sums pair into vector lanes
    double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
    Eigen::Index i = 0;
    for (; i + 4 <= nb; i += 4) {
      a0 += w[i] * p[i];
      a1 += w[i + 1] * p[i + 1];
      a2 += w[i + 2] * p[i + 2];
      a3 += w[i + 3] * p[i + 3];
    }
    for (; i < nb; ++i) a0 += w[i] * p[i];
    out[j] = gate * (amplitude_[j] * ((a0 + a1) + (a2 + a3)));
  }
}

void DmpIntegrator::step(double h) {
  if (!forcing_start_valid_ || forcing_start_time_ != t_) forcing_at(t_, forcing_start_);
  forcing_at(t_ + 0.5 * h, forcing_mid_);
  forcing_at(t_ + h, forcing_end_);
  // The DOFs are uncoupled once the forcing is known: the four stages per DOF in
  // registers, y' = z / tau, z' = (alpha_z (beta_z (g - y) - z) + f) / tau.
  const double inv_tau = 1.0 / tau_;
  const double az = formulation_.alpha_z, bz = formulation_.beta_z;
  const double half = 0.5 * h, sixth = h / 6.0;
  for (Eigen::Index j = 0; j < y_.size(); ++j) {
    const double y = y_[j], z = z_[j], g = goal_[j];
    auto dz = [&](double yy, double zz, double f) { return (az * (bz * (g - yy) - zz) + f) * inv_tau; };
    const double ky0 = z * inv_tau, kz0 = dz(y, z, forcing_start_[j]);
    const double y1 = y + half * ky0, z1 = z + half * kz0;
    const double ky1 = z1 * inv_tau, kz1 = dz(y1, z1, forcing_mid_[j]);
    const double y2 = y + half * ky1, z2 = z + half * kz1;
    const double ky2 = z2 * inv_tau, kz2 = dz(y2, z2, forcing_mid_[j]);
    const double y3 = y + h * ky2, z3 = z + h * kz2;
    const double ky3 = z3 * inv_tau, kz3 = dz(y3, z3, forcing_end_[j]);
    y_[j] = y + sixth * (ky0 + 2.0 * ky1 + 2.0 * ky2 + ky3);
    z_[j] = z + sixth * (kz0 + 2.0 * kz1 + 2.0 * kz2 + kz3);
  }
  t_ += h;
  forcing_start_.swap(forcing_end_);
  forcing_start_time_ = t_;
  forcing_start_valid_ = true;
}

void require_finite_rollout(const Dmp& dmp, const Eigen::Ref<const Eigen::MatrixXd>& positions) {
  if (positions.allFinite()) return;
  const double weight = dmp.weights.size() ? dmp.weights.cwiseAbs().maxCoeff() : 0.0;
  throw RunError("demonstration " + (dmp.id.empty() ? std::string("(unnamed)") : dmp.id) +
                 ": its rollout overflows a double (largest |weight| " + format_number(weight) + ", |start| " +
                 format_number(dmp.start.cwiseAbs().maxCoeff()) + ", |goal| " +
                 format_number(dmp.goal.cwiseAbs().maxCoeff()) + ")");
}

Eigen::VectorXd rollout_times(const Dmp& dmp, const RolloutOptions& options) {
  const double tau = options.duration.value_or(dmp.duration);
  if (!(tau > 0) || !std::isfinite(tau)) throw UsageError("the rollout's duration must be a positive number of seconds");
  if (!options.dt) return dmp.t0 + (dmp.grid.t.array() - dmp.t0) * (tau / dmp.duration);
  const double dt = *options.dt;
  if (!(dt > 0) || !std::isfinite(dt)) throw UsageError("the rollout's time step must be a positive number of seconds");
  const double steps = tau / dt;
  if (steps > 1e8) throw UsageError("the rollout's time step is so small that it would have over 1e8 samples");
  const auto whole = static_cast<Eigen::Index>(std::floor(steps + 1e-9));
  const bool exact = std::fabs(steps - static_cast<double>(whole)) <= 1e-9 * std::max(1.0, steps);
  Eigen::VectorXd times(whole + (exact ? 1 : 2));
  for (Eigen::Index k = 0; k <= whole; ++k) times(k) = dmp.t0 + static_cast<double>(k) * dt;
  times(times.size() - 1) = dmp.t0 + tau;
  return times;
}

Eigen::MatrixXd rollout_positions(const Formulation& formulation, const Dmp& dmp, const RolloutOptions& options,
                                  const Eigen::VectorXd& times) {
  DmpIntegrator integrator(formulation, dmp);
  if (options.start) integrator.set_start(*options.start);
  if (options.goal) integrator.set_goal(*options.goal);
  if (options.duration) integrator.set_duration(*options.duration);
  const double tau = integrator.duration();
  const double max_step = tau * std::min(0.25 / formulation.alpha_z, 0.25 * formulation.sigma());
  Eigen::MatrixXd out(times.size(), dmp.dofs());
  out.row(0) = integrator.position().transpose();
  for (Eigen::Index k = 1; k < times.size(); ++k) {
    const double interval = times(k) - times(k - 1);
    const int substeps = std::max(1, static_cast<int>(std::ceil(interval / max_step)));
    const double h = interval / substeps;
    for (int j = 0; j < substeps; ++j) integrator.step(h);
    out.row(k) = integrator.position().transpose();
  }
  require_finite_rollout(dmp, out);
  return out;
}

namespace {
// A rollout's options in the output's columns to the DMP's rows: a group's new goal
// quaternion becomes its frame (`frames`), and a new start quaternion its rotation
// vector relative to the frame.
RolloutOptions options_in_rows(const DmpSet& set, const PoseLayout& layout, const Dmp& dmp,
                               const RolloutOptions& options, Eigen::Matrix4Xd& frames) {
  using namespace quaternion;
  RolloutOptions out = options;
  frames = dmp.orientation_goals;
  auto quat = [](const Eigen::VectorXd& v, const PoseLayout::Group& g, const char* what) {
    Quat q(v(g.column[0]), v(g.column[1]), v(g.column[2]), v(g.column[3]));
    if (!(std::fabs(q.norm() - 1) <= kUnitTolerance))
      throw UsageError(std::string("the new ") + what + "'s quaternion has |q| = " + format_number(q.norm()) +
                       ", expected a unit quaternion");
    return Quat(q / q.norm());
  };
  const auto rows = static_cast<Eigen::Index>(set.dof_names.size());
  if (options.goal) {
    Eigen::VectorXd goal = dmp.goal;
    for (const auto& [row, col] : layout.positions) goal(row) = (*options.goal)(col);
    for (std::size_t g = 0; g < layout.groups.size(); ++g)
      frames.col(static_cast<Eigen::Index>(g)) = quat(*options.goal, layout.groups[g], "goal");
    out.goal = goal;
  }
  if (options.start) {
    Eigen::VectorXd start(rows);
    for (const auto& [row, col] : layout.positions) start(row) = (*options.start)(col);
    for (std::size_t g = 0; g < layout.groups.size(); ++g) {
      const Quat frame = frames.col(static_cast<Eigen::Index>(g));
      start.segment<3>(layout.groups[g].row) =
          log_map(hemisphere(multiply(quat(*options.start, layout.groups[g], "start"), conjugate(frame)), identity()));
    }
    out.start = start;
  }
  return out;
}
}  // namespace

namespace {
// The rollout in the DMP's rows (set.orientations not read): positions, and each
// orientation group's rotation vector.
Trajectory rollout_rows(const DmpSet& set, const Dmp& dmp, const RolloutOptions& options) {
  Trajectory out;
  out.dof_names = set.dof_names;
  out.t = rollout_times(dmp, options);
  for (Eigen::Index k = 1; k < out.t.size(); ++k)
    if (!(out.t(k) > out.t(k - 1)))
      throw RunError("demonstration " + dmp.id + ": its start time t0 = " + format_number(dmp.t0) +
                     " is too large for its steps: the time column would not increase");
  if (dmp.boundaries.size() == 0) {
    out.y = rollout_positions(set.formulation, dmp, options, out.t);
    return out;
  }
  // Registered sub-tasks: the DMP runs in registered time, the output is in the
  // demonstration's own (its own grid maps back to its sample times; --dt is uniform
  // in its own time). A new duration scales both times alike.
  const double tau = options.duration.value_or(dmp.duration);
  const Eigen::VectorXd own = own_knots(dmp.boundaries * (tau / dmp.duration), tau);
  const Eigen::VectorXd registered = registered_knots(set.sub_tasks.phases, tau);
  Eigen::VectorXd times = out.t;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    const double r = out.t(k) - dmp.t0;
    if (options.dt) times(k) = dmp.t0 + piecewise_linear(r, own, registered);
    else out.t(k) = dmp.t0 + piecewise_linear(r, registered, own);
  }
  out.y = rollout_positions(set.formulation, dmp, options, times);
  return out;
}
}  // namespace

Trajectory rollout(const DmpSet& set, const Dmp& dmp, const RolloutOptions& options) {
  if (set.orientations.empty()) return rollout_rows(set, dmp, options);
  const PoseLayout layout = set.layout();
  Eigen::Matrix4Xd frames;
  const Trajectory rows = rollout_rows(set, dmp, options_in_rows(set, layout, dmp, options, frames));
  return to_columns(layout, rows, frames);
}

}  // namespace tsm
