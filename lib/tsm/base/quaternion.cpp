// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/base/quaternion.hpp"

#include <Eigen/Eigenvalues>

namespace tsm::quaternion {

Quat markley_mean(const Eigen::Ref<const Eigen::Matrix4Xd>& q, const Eigen::Ref<const Eigen::VectorXd>& weights,
                  const Quat& reference) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (Eigen::Index i = 0; i < q.cols(); ++i) m.noalias() += weights(i) * q.col(i) * q.col(i).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(m);
  const Quat mean = eigen.eigenvectors().col(3).normalized();  // eigenvalues ascend
  return hemisphere(mean, reference);
}

}  // namespace tsm::quaternion
