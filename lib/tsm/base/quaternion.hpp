// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Unit quaternions q = (w, x, y, z), w first, as Eigen::Vector4d, and the maps between
// them and rotation vectors r = theta u (angle theta about the unit axis u, the
// convention of scipy's Rotation.as_rotvec):
//
//   Exp(r) = (cos(theta / 2), sin(theta / 2) u),
//   Log(q) = 2 atan2(|v|, w) v / |v|,  q = (w, v),
//
// Log returns an angle in [0, 2 pi]: for w < 0 the angle exceeds pi, so that Log is
// continuous along a sign-continuous path of quaternions (the goal-relative state of
// an orientation DMP). q and -q are the same rotation; `hemisphere` picks the one
// with w >= 0 relative to a reference, and `geodesic_angle` is sign-invariant. Near
// theta = 0 both maps use their Taylor series, so they are smooth and exact to
// rounding there. Products are Hamilton's: (a b) rotates by b, then by a.
#include <cmath>

#include <Eigen/Core>

namespace tsm::quaternion {

using Quat = Eigen::Vector4d;

inline Quat identity() { return Quat(1, 0, 0, 0); }

inline Quat conjugate(const Quat& q) { return Quat(q(0), -q(1), -q(2), -q(3)); }

inline Quat multiply(const Quat& a, const Quat& b) {
  return Quat(a(0) * b(0) - a(1) * b(1) - a(2) * b(2) - a(3) * b(3),
              a(0) * b(1) + a(1) * b(0) + a(2) * b(3) - a(3) * b(2),
              a(0) * b(2) - a(1) * b(3) + a(2) * b(0) + a(3) * b(1),
              a(0) * b(3) + a(1) * b(2) - a(2) * b(1) + a(3) * b(0));
}

template <class Vector3>
inline Quat exp_map(const Vector3& r) {
  const double theta = std::sqrt(r(0) * r(0) + r(1) * r(1) + r(2) * r(2));
  const double half = 0.5 * theta;
  // sin(theta / 2) / theta, by its series below 1e-4 (error under 1e-18)
  const double k = theta < 1e-4 ? 0.5 - theta * theta / 48 : std::sin(half) / theta;
  return Quat(std::cos(half), k * r(0), k * r(1), k * r(2));
}

inline Eigen::Vector3d log_map(const Quat& q) {
  const double s = std::sqrt(q(1) * q(1) + q(2) * q(2) + q(3) * q(3));
  if (s == 0) return Eigen::Vector3d::Zero();  // w < 0 with s = 0 is a turn by 2 pi: no axis
  // angle / s, by its series where w > 0 and s is small (2 atan(s / w) / s = 2 / w - ...)
  const double k = s < 1e-8 && q(0) > 0 ? 2 / q(0) : 2 * std::atan2(s, q(0)) / s;
  return Eigen::Vector3d(k * q(1), k * q(2), k * q(3));
}

// q or -q, whichever lies in the hemisphere of `reference` (q . reference >= 0).
inline Quat hemisphere(const Quat& q, const Quat& reference) { return q.dot(reference) < 0 ? Quat(-q) : q; }

// The rotation angle between a and b in [0, pi], whatever their signs.
inline double geodesic_angle(const Quat& a, const Quat& b) {
  const Quat d = multiply(conjugate(a), b);
  return 2 * std::atan2(std::sqrt(d(1) * d(1) + d(2) * d(2) + d(3) * d(3)), std::fabs(d(0)));
}

// Spherical linear interpolation from a to b (b taken in a's hemisphere), u in [0, 1].
inline Quat slerp(const Quat& a, const Quat& b_in, double u) {
  const Quat b = hemisphere(b_in, a);
  const Quat d = multiply(b, conjugate(a));
  const Eigen::Vector3d r = log_map(d);
  return multiply(exp_map(Eigen::Vector3d(u * r)), a);
}

// Markley's weighted mean (Markley et al., J. Guidance 30(4), 2007): the unit
// eigenvector of sum_i w_i q_i q_i^T with the largest eigenvalue (columns of `q`,
// weights >= 0, not all 0), signed to lie in the hemisphere of `reference`. It does not
// depend on any q_i's sign.
Quat markley_mean(const Eigen::Ref<const Eigen::Matrix4Xd>& q, const Eigen::Ref<const Eigen::VectorXd>& weights,
                  const Quat& reference);

}  // namespace tsm::quaternion
