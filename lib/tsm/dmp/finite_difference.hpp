// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Velocities and accelerations of sampled trajectories by three-point finite
// differences on non-uniform time steps: the derivatives of the quadratic through
// each sample and its neighbours (second-order accurate for the first derivative,
// exact for quadratics on any grid). The LASA demonstrations are not uniformly
// sampled, so a formula that assumes a constant step would be wrong there.
#include <Eigen/Core>

namespace tsm {

// t: n sample times (strictly increasing, n >= 3); y: n x d samples.
// Writes dy and ddy (n x d each).
void differentiate(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, Eigen::MatrixXd& dy,
                   Eigen::MatrixXd& ddy);

}  // namespace tsm
