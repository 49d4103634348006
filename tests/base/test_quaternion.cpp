// SPDX-License-Identifier: BSD-3-Clause
// The quaternion maps against their closed forms, and scipy's conventions: a rotation
// by theta about a unit axis u is (cos(theta / 2), sin(theta / 2) u), and its rotation
// vector is theta u (Rotation.as_rotvec).
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/base/quaternion.hpp"

using namespace tsm::quaternion;

namespace {
const double kPi = 3.14159265358979323846;
Quat about(const Eigen::Vector3d& axis, double theta) {
  const Eigen::Vector3d u = axis.normalized();
  return Quat(std::cos(theta / 2), std::sin(theta / 2) * u(0), std::sin(theta / 2) * u(1), std::sin(theta / 2) * u(2));
}
}  // namespace

TEST_CASE("Exp and Log are the closed forms, inverse to each other, on both sides of pi", "[base][quaternion]") {
  const Eigen::Vector3d axis(1, -2, 0.5);
  for (double theta : {0.0, 1e-9, 1e-5, 0.3, 2.0, kPi - 1e-6, 3.5, 6.0}) {
    const Eigen::Vector3d r = theta * axis.normalized();
    CHECK((exp_map(r) - about(axis, theta)).norm() < 1e-15);
    CHECK(std::fabs(exp_map(r).norm() - 1) < 1e-15);
    // Log(Exp(r)) = r for angles in [0, 2 pi): past pi, w < 0 and the angle stays > pi.
    CHECK((log_map(exp_map(r)) - r).norm() < 1e-13 * std::max(1.0, theta));
  }
  CHECK(log_map(identity()).norm() == 0.0);
  // The Taylor branch joins the direct one smoothly (theta = 1e-4 is where they meet).
  const Eigen::Vector3d below = 0.99999e-4 * axis.normalized(), above = 1.00001e-4 * axis.normalized();
  CHECK((exp_map(below) - about(axis, 0.99999e-4)).norm() < 1e-18);
  CHECK((exp_map(above) - about(axis, 1.00001e-4)).norm() < 1e-18);
}

TEST_CASE("products compose rotations, and the geodesic angle ignores signs", "[base][quaternion]") {
  const Eigen::Vector3d z(0, 0, 1);
  // Two turns about one axis add up.
  CHECK((multiply(about(z, 0.4), about(z, 0.7)) - about(z, 1.1)).norm() < 1e-15);
  // (a b) rotates by b first: a quarter turn about x, then about z, sends y to z... checked on a vector.
  const Quat a = about(z, kPi / 2), b = about(Eigen::Vector3d(1, 0, 0), kPi / 2);
  const Quat v(0, 0, 1, 0);  // the vector y
  const Quat moved = multiply(multiply(multiply(a, b), v), conjugate(multiply(a, b)));
  CHECK((moved.tail<3>() - Eigen::Vector3d(0, 0, 1)).norm() < 1e-15);  // b: y -> z; a leaves z
  const Quat p = about(Eigen::Vector3d(1, 1, 0), 0.8), q = about(Eigen::Vector3d(0, 1, 1), 2.1);
  const double angle = geodesic_angle(p, q);
  CHECK(geodesic_angle(Quat(-p), q) == Approx(angle).epsilon(1e-14));
  CHECK(geodesic_angle(p, Quat(-q)) == Approx(angle).epsilon(1e-14));
  CHECK(angle == Approx(log_map(hemisphere(multiply(q, conjugate(p)), identity())).norm()).epsilon(1e-13));
  CHECK(geodesic_angle(about(z, 0.2), about(z, 0.9)) == Approx(0.7).epsilon(1e-14));
}

TEST_CASE("slerp walks the geodesic at constant speed", "[base][quaternion]") {
  const Eigen::Vector3d axis(0.3, 1, -0.2);
  const Quat a = about(axis, 0.2), b = about(axis, 1.4);
  for (double u : {0.0, 0.25, 0.5, 1.0}) CHECK((slerp(a, b, u) - about(axis, 0.2 + 1.2 * u)).norm() < 1e-15);
  CHECK((slerp(a, Quat(-b), 0.5) - about(axis, 0.8)).norm() < 1e-15);  // the sign of b does not matter
}

TEST_CASE("Markley's mean: the mid rotation of two, whatever their signs", "[base][quaternion]") {
  const Eigen::Vector3d axis(1, 2, 3);
  Eigen::Matrix4Xd q(4, 2);
  q.col(0) = about(axis, 0.2);
  q.col(1) = -about(axis, 1.0);
  const Eigen::Vector2d w(1, 1);
  // Equal weights on one axis: the mean is the rotation by the mean angle.
  CHECK((markley_mean(q, w, identity()) - about(axis, 0.6)).norm() < 1e-12);
  // Weights 3:1 on one axis: the eigenvector of 3 q1 q1^T + q2 q2^T lies at the angle whose
  // tangent (of the half-angle offset) is the closed form of the 2-D case:
  // tan(2 phi) = sin(2 d) / (3 + cos(2 d)) with d the half-angle between them.
  const Eigen::Vector2d w31(3, 1);
  const double d = 0.4, phi = 0.5 * std::atan2(std::sin(2 * d), 3 + std::cos(2 * d));
  CHECK((markley_mean(q, w31, identity()) - about(axis, 0.2 + 2 * phi)).norm() < 1e-12);
}
