// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Integrating a DMP: a preallocated RK4 integrator whose step allocates nothing
// (the real-time path), and the whole-trajectory rollout built on it.
#include <optional>

#include <Eigen/Core>

#include "tsm/dmp/dmp.hpp"
#include "tsm/base/trajectory.hpp"

namespace tsm {

class DmpIntegrator {
 public:
  // Allocates every buffer and keeps its own copies of the formulation and the DMP
  // (the integrator may outlive them).
  DmpIntegrator(const Formulation& formulation, const Dmp& dmp);

  // Back to t = t0, y = start, z = tau * start_velocity, with the DMP's own start,
  // goal and duration unless overridden (sizes must match the DMP's DOFs).
  void reset();
  void set_start(const Eigen::Ref<const Eigen::VectorXd>& start);
  void set_goal(const Eigen::Ref<const Eigen::VectorXd>& goal);
  void set_duration(double tau);  // temporal scaling: keeps z = tau y'

  // One classical Runge-Kutta step of length h. No heap allocation.
  void step(double h);

  const Dmp& dmp() const { return dmp_; }  // its own copy
  double time() const { return dmp_.t0 + t_; }
  double duration() const { return tau_; }
  const Eigen::VectorXd& position() const { return y_; }
  // y' = z / tau
  void velocity(Eigen::Ref<Eigen::VectorXd> out) const { out = z_ / tau_; }

 private:
  // The forcing term depends on time only, so a step evaluates it at t, t + h/2 and
  // t + h, and the value at t + h is kept for the next step's start.
  void forcing_at(double t, Eigen::VectorXd& out);

  Formulation formulation_;
  BasisFunctions basis_;
  Dmp dmp_;
  double t_ = 0, tau_ = 1;  // t_: time since t0 (a logger's t0 of 1e15 would swallow the steps)
  Eigen::VectorXd y0_, goal_, amplitude_;
  Eigen::VectorXd y_, z_;
  Eigen::VectorXd psi_;
  Eigen::MatrixXd weights_by_dof_;  // basis x DOFs: the DMP's weights, one DOF's contiguous
  Eigen::VectorXd forcing_start_, forcing_mid_, forcing_end_;
  double forcing_start_time_ = 0;
  bool forcing_start_valid_ = false;
};

struct RolloutOptions {
  std::optional<double> dt;                 // uniform output step (default: own grid)
  std::optional<double> duration;           // new tau
  std::optional<Eigen::VectorXd> start;     // new y0
  std::optional<Eigen::VectorXd> goal;      // new g
};

// RunError naming the demonstration when a rollout has left the range of a double.
void require_finite_rollout(const Dmp& dmp, const Eigen::Ref<const Eigen::MatrixXd>& positions);

// The output times of a rollout: the demonstration's own grid (scaled to a new
// duration), or t0, t0 + dt, ... up to t0 + tau, ending exactly at t0 + tau.
Eigen::VectorXd rollout_times(const Dmp& dmp, const RolloutOptions& options);

// Integrates the DMP over `times` (strictly increasing, times(0) = t0). Long output
// steps are split into RK4 sub-steps no longer than tau / (4 alpha_z) and sigma tau / 4.
Eigen::MatrixXd rollout_positions(const Formulation& formulation, const Dmp& dmp,
                                  const RolloutOptions& options, const Eigen::VectorXd& times);

// In the set's output columns (DmpSet::output_names): with orientation groups, the
// rows' rotation vectors are turned into quaternions, q = Exp(e) g, and a new start or
// goal is given in columns too (a group's new goal quaternion is its new frame g).
Trajectory rollout(const DmpSet& set, const Dmp& dmp, const RolloutOptions& options = {});

}  // namespace tsm
