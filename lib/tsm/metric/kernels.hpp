// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The table of kernels: how a piece turns its Gaussian kernel values
// s_i = exp(-alpha d_i^2) into blend weights, and what metric-init and metric-refine
// may choose among. The Gaussian uses the normalized values themselves (paper eq. 1);
// every other kernel is a KernelWeighting, a locally weighted regression on the query
// whose weights reproduce its regressors exactly. The blend (weights.hpp) and the
// leave-one-out (leave_one_out.hpp) take every kernel's weights from here; the
// leave-one-out's gradient is analytic for the kernels that say so and by central
// differences over the effective metric's entries for the others.
//
// A new kernel is its KernelWeighting (one file, with its gradient if it has one), its
// value in Kernel and its name in kernel_names (metric.hpp), and one row of
// kernel_types() (kernels.cpp).
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"

namespace tsm {

class KernelWeighting {
 public:
  virtual ~KernelWeighting() = default;
  // The weights `out` (sum 1) from kernel values `k` (>= 0, any scale; zeros are left
  // out), the query differences `e` (q x n, e_j = q_j - q), the effective metric
  // A = alpha M and the piece's ridge. `k` and `out` must not overlap. Returns false
  // when the fit is singular (fewer demonstrations with weight than it needs; the
  // minimum-norm fit is used then). No allocation for up to the n it was made for.
  virtual bool weights(const Eigen::Ref<const Eigen::VectorXd>& k, const Eigen::Ref<const Eigen::MatrixXd>& e,
                       const Eigen::MatrixXd& A, double ridge, Eigen::Ref<Eigen::VectorXd> out) = 0;
  // weights() again for the `k`, `e` and `A` of the last call (the same `k`), with
  // another ridge: the normal equations' sums are reused, the numbers are those of a
  // call of weights(). metric-init tries several ridges at each bandwidth.
  virtual bool weights_with_ridge(const Eigen::Ref<const Eigen::VectorXd>& k, double ridge,
                                  Eigen::Ref<Eigen::VectorXd> out) = 0;
  // Right after weights() of the same `e`, `A` and `ridge`, with `s` the normalized
  // kernel values exp(-e_k^T A e_k) / sum_j exp(-e_j^T A e_j) it was given: adds to
  // `gradient` (q x q) the symmetric dE/dA of an error E of the weights, through the
  // kernel values and the fit, given g_k = dE/dw_k (the pseudo-inverse's own
  // derivative left out where S is singular). False, adding nothing, for a kernel
  // whose gradient is by differences (KernelType::analytic_gradient).
  virtual bool add_gradient(const Eigen::Ref<const Eigen::VectorXd>& s, const Eigen::Ref<const Eigen::MatrixXd>& e,
                            const Eigen::Ref<const Eigen::VectorXd>& g, double ridge, Eigen::MatrixXd& gradient) {
    (void)s, (void)e, (void)g, (void)ridge, (void)gradient;
    return false;
  }
};

struct KernelType {
  Kernel kernel;
  // Takes a ridge (chosen from the ridge candidates); and among the kernels that
  // metric-init's and metric-refine's choices try unless one is named.
  bool ridge = false;
  bool chosen_by_default = false;
  // The leave-one-out's gradient through its weights is analytic (else: central
  // differences, 2 q (q + 1) / 2 evaluations more per gradient).
  bool analytic_gradient = false;
  // Its workspace for q query variables and up to n demonstrations; null for the
  // Gaussian, whose weights are its kernel values.
  std::unique_ptr<KernelWeighting> (*make)(Eigen::Index q, Eigen::Index n) = nullptr;
  // The largest of the ridge candidates that the default choices try for it (every
  // candidate when the kernel is named).
  double largest_default_ridge = std::numeric_limits<double>::infinity();
};

// Every kernel, simplest first (the order the choices rank them in).
const std::vector<KernelType>& kernel_types();
const KernelType& kernel_type(Kernel kernel);
// The names of the kernels that take a ridge, "a or b" (for messages).
std::string ridge_kernel_names();

}  // namespace tsm
