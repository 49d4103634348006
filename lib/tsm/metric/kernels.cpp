// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/kernels.hpp"

#include "tsm/base/errors.hpp"
#include "tsm/metric/local_quadratic.hpp"
#include "tsm/metric/local_linear.hpp"

namespace tsm {

namespace {
template <class Weighting>
std::unique_ptr<KernelWeighting> make(Eigen::Index q, Eigen::Index n) {
  return std::make_unique<Weighting>(q, n);
}
}  // namespace

const std::vector<KernelType>& kernel_types() {
  static const std::vector<KernelType> types{
      {Kernel::gaussian, false, true, true, nullptr},
      {Kernel::local_linear, true, true, true, make<LocalLinear>},
      // Its ridge shrinks the slopes and the curvatures together: at the larger
      // candidates (1, 100) the fit is near local-linear's and the Gaussian's at those
      // ridges, which are candidates of their own (docs/method.md, "The kernel table").
      {Kernel::local_quadratic, true, true, true, make<LocalQuadratic>, 0.01},
  };
  return types;
}

const KernelType& kernel_type(Kernel kernel) {
  for (const KernelType& t : kernel_types())
    if (t.kernel == kernel) return t;
  throw RunError("a kernel without a row in the kernel table");
}

std::string ridge_kernel_names() {
  std::vector<std::string> names;
  for (const KernelType& t : kernel_types())
    if (t.ridge) names.push_back(kernel_name(t.kernel));
  std::string out;
  for (std::size_t k = 0; k < names.size(); ++k)
    out += (k == 0 ? "" : k + 1 == names.size() ? " or " : ", ") + names[k];
  return out;
}

}  // namespace tsm
