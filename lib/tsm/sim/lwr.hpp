// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// KUKA LWR 4+ kinematics, as in the public URDF (CentroEPiaggio/kuka-lwr,
// lwr_description): seven revolute joints; frame i sits d_i along z of frame i-1 and
// turns about its axis a_i by q_i:
//
//   T_flange(q) = prod_i Trans(0, 0, d_i) Rot(a_i, q_i),
//   d = (0.11, 0.2005, 0.20, 0.20, 0.20, 0.19, 0.078) m,
//   a = (+z, -y, +z, +y, +z, -y, +z),
//
// so at q = 0 the flange is at (0, 0, 1.1785) m pointing straight up (a singular pose).
// Position limits +-170, +-120, +-170, +-120, +-170, +-120, +-170 degrees; velocity
// limits 110, 110, 128, 128, 204, 184, 184 degrees/s.
//
// Everything here works on fixed-size Eigen types and allocates nothing.
#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tsm {

namespace lwr {
constexpr int kJoints = 7;
using Joints = Eigen::Matrix<double, kJoints, 1>;
using Jacobian = Eigen::Matrix<double, 6, kJoints>;  // rows: linear velocity, then angular

extern const std::array<double, kJoints> kOffsets;          // d_i, m
extern const std::array<Eigen::Vector3d, kJoints> kAxes;    // a_i in frame i
Joints position_limits();   // rad, symmetric: |q_i| <= limit_i
Joints velocity_limits();   // rad/s
// The home pose of the robot tasks: elbow bent, flange in front of the robot, away
// from the singular upright pose, pointing down: (0, -30, 0, 60, 0, -90, 0) degrees.
Joints home();

struct Pose {
  Eigen::Vector3d position;
  Eigen::Matrix3d rotation;
};

// The flange pose, and optionally every joint's origin (for the link capsules:
// origins[0] is the base, origins[i] the origin of joint i; joint 7's origin is the
// flange).
Pose forward(const Joints& q, std::array<Eigen::Vector3d, kJoints + 1>* origins = nullptr);

// The geometric Jacobian of the flange: columns (a_i^w x (p - o_i), a_i^w).
Jacobian jacobian(const Joints& q);

struct IkOptions {
  int max_iterations = 200;
  double tolerance = 1e-6;     // m (and rad for orientation)
  double damping = 0.05;       // lambda of damped least squares
  double max_step = 0.2;       // rad per iteration
};

struct IkResult {
  Joints q;
  bool success = false;
  double residual = 0;         // norm of the final task-space error
  int iterations = 0;
};

// Damped least squares, q <- clamp(q + J^T (J J^T + lambda^2 I)^{-1} e), from `seed`
// (the previous sample's solution keeps a trajectory on one branch). Position only,
// or position and orientation when `rotation` is given. A pose it cannot reach within
// the limits is a failure with its residual, never an exception.
IkResult inverse(const Eigen::Vector3d& position, const Joints& seed, const IkOptions& options = {},
                 const Eigen::Matrix3d* rotation = nullptr);

}  // namespace lwr

}  // namespace tsm
