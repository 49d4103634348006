// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/dmp.hpp"

#include <cmath>

#include "tsm/base/errors.hpp"

namespace tsm {

bool TimeGrid::uniform() const {
  const Eigen::Index n = t.size();
  if (n < 2) return true;
  const double dt = (t(n - 1) - t(0)) / static_cast<double>(n - 1);
  const double tolerance = 1e-12 * std::max(1.0, std::fabs(t(n - 1)));
  for (Eigen::Index k = 0; k < n; ++k)
    if (std::fabs(t(k) - (t(0) + static_cast<double>(k) * dt)) > tolerance) return false;
  return true;
}

const Dmp& DmpSet::find(const std::string& id) const {
  for (const Dmp& dmp : dmps)
    if (dmp.id == id) return dmp;
  std::string known;
  for (std::size_t k = 0; k < dmps.size() && k < 20; ++k) known += (k ? ", " : "") + dmps[k].id;
  if (dmps.size() > 20) known += ", ...";
  throw UsageError("no demonstration \"" + id + "\" in the DMP set (it has " + known + ")");
}

void require_queries(const DmpSet& set, const std::string& file) {
  if (!set.query_names.empty()) return;
  throw InputError(file, 0,
                   "its demonstrations have no query variables, and a metric or a blend needs a query per "
                   "demonstration (the situation it solves): import them with `demo-import ... --queries FILE`, a CSV "
                   "of a recording column and one column per query variable, or write `query_names` and each "
                   "demonstration's `query` into the dataset manifest; `segment MANIFEST` cuts recordings without "
                   "queries");
}

}  // namespace tsm
