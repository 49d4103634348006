// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/lwr.hpp"

#include <cmath>

namespace tsm::lwr {

namespace {
constexpr double kDegree = 3.14159265358979323846 / 180.0;
}

const std::array<double, kJoints> kOffsets{0.11, 0.2005, 0.20, 0.20, 0.20, 0.19, 0.078};
const std::array<Eigen::Vector3d, kJoints> kAxes{Eigen::Vector3d(0, 0, 1),  Eigen::Vector3d(0, -1, 0),
                                                  Eigen::Vector3d(0, 0, 1),  Eigen::Vector3d(0, 1, 0),
                                                  Eigen::Vector3d(0, 0, 1),  Eigen::Vector3d(0, -1, 0),
                                                  Eigen::Vector3d(0, 0, 1)};

Joints position_limits() {
  Joints l;
  l << 170, 120, 170, 120, 170, 120, 170;
  return l * kDegree;
}

Joints velocity_limits() {
  Joints l;
  l << 110, 110, 128, 128, 204, 184, 184;
  return l * kDegree;
}

Joints home() {
  Joints q;
  q << 0, -30, 0, 60, 0, -90, 0;
  return q * kDegree;
}

Pose forward(const Joints& q, std::array<Eigen::Vector3d, kJoints + 1>* origins) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  if (origins) (*origins)[0] = p;
  for (int i = 0; i < kJoints; ++i) {
    p += r.col(2) * kOffsets[static_cast<std::size_t>(i)];
    if (origins) (*origins)[static_cast<std::size_t>(i) + 1] = p;  // [7]: joint 7's origin, the flange
    r = r * Eigen::AngleAxisd(q(i), kAxes[static_cast<std::size_t>(i)]).toRotationMatrix();
  }
  return {p, r};
}

Jacobian jacobian(const Joints& q) {
  std::array<Eigen::Vector3d, kJoints> axes, points;
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < kJoints; ++i) {
    p += r.col(2) * kOffsets[static_cast<std::size_t>(i)];
    axes[static_cast<std::size_t>(i)] = r * kAxes[static_cast<std::size_t>(i)];
    points[static_cast<std::size_t>(i)] = p;
    r = r * Eigen::AngleAxisd(q(i), kAxes[static_cast<std::size_t>(i)]).toRotationMatrix();
  }
  Jacobian j;
  for (int i = 0; i < kJoints; ++i) {
    j.block<3, 1>(0, i) = axes[static_cast<std::size_t>(i)].cross(p - points[static_cast<std::size_t>(i)]);
    j.block<3, 1>(3, i) = axes[static_cast<std::size_t>(i)];
  }
  return j;
}

namespace {
// Orientation error as a rotation vector: R_target R^T = exp([e]).
Eigen::Vector3d orientation_error(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd aa(target * current.transpose());
  return aa.axis() * aa.angle();
}
}  // namespace

IkResult inverse(const Eigen::Vector3d& position, const Joints& seed, const IkOptions& options,
                 const Eigen::Matrix3d* rotation) {
  const Joints limits = position_limits();
  IkResult result;
  result.q = seed.cwiseMax(-limits).cwiseMin(limits);
  // The task-space error at q, position (and orientation) stacked.
  auto error = [&](const Joints& q, Eigen::Matrix<double, 6, 1>& e) {
    const Pose pose = forward(q);
    e.head<3>() = position - pose.position;
    e.tail<3>() = rotation ? orientation_error(*rotation, pose.rotation) : Eigen::Vector3d::Zero();
    return e.norm();
  };
  Eigen::Matrix<double, 6, 1> e, trial_error;
  result.residual = error(result.q, e);
  // Levenberg-Marquardt damping: a step that lowers the error is taken and the damping
  // relaxed; one that does not (a limit, a singularity) is refused and damped harder.
  double lambda = options.damping;
  const int rows = rotation ? 6 : 3;
  for (int it = 0; it < options.max_iterations && result.residual >= options.tolerance; ++it) {
    result.iterations = it + 1;
    const Jacobian j = jacobian(result.q);
    Joints step;
    if (rows == 6) {
      const Eigen::Matrix<double, 6, 6> a = j * j.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
      step = j.transpose() * a.ldlt().solve(e);
    } else {
      const Eigen::Matrix<double, 3, kJoints> jv = j.topRows<3>();
      const Eigen::Matrix3d a = jv * jv.transpose() + lambda * lambda * Eigen::Matrix3d::Identity();
      step = jv.transpose() * a.ldlt().solve(e.head<3>());
    }
    const double norm = step.cwiseAbs().maxCoeff();
    if (norm > options.max_step) step *= options.max_step / norm;
    const Joints trial = (result.q + step).cwiseMax(-limits).cwiseMin(limits);
    const double trial_residual = error(trial, trial_error);
    if (trial_residual < result.residual) {
      result.q = trial;
      result.residual = trial_residual;
      e = trial_error;
      lambda = std::max(1e-4, lambda * 0.5);
    } else {
      lambda *= 4;
      if (lambda > 1e4) break;  // no step helps: stuck at a limit or out of reach
    }
  }
  result.success = result.residual < options.tolerance;
  return result;
}

}  // namespace tsm::lwr
