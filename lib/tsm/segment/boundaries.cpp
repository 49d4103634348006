// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/segment/boundaries.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"

namespace tsm {

std::vector<double> extrema_boundaries(const DmpSet& set, double duration) {
  const std::size_t nodes = 1001;
  const NormalizedRollouts r = normalized_rollouts(set, nodes);
  Eigen::MatrixXd mean(r.positions.rows(), static_cast<Eigen::Index>(nodes));
  for (std::size_t j = 0; j < nodes; ++j) mean.col(static_cast<Eigen::Index>(j)) = r.node_positions(j).rowwise().mean();
  BoundaryCandidates c = boundary_candidates(mean, duration);
  c.extrema.insert(c.extrema.end(), c.speed_minima.begin(), c.speed_minima.end());
  return thin_boundaries(std::move(c.extrema), duration);
}

BoundaryCandidates boundary_candidates(const Eigen::MatrixXd& mean, double duration) {
  const auto nodes = static_cast<std::size_t>(mean.cols());
  if (nodes < 21) throw UsageError("boundary candidates need at least 21 samples");
  const auto dofs = mean.rows();
  BoundaryCandidates out;
  auto time_of = [&](std::size_t j) { return duration * static_cast<double>(j) / static_cast<double>(nodes - 1); };
  // Only prominent turns count, not the ripples of a nearly straight stretch: over a
  // window of 5 % of the movement either side, an extremum must move away by 1 % of
  // the range of its degree of freedom, and a speed minimum must be below half the
  // fastest speed on each side.
  const auto window = static_cast<std::size_t>(0.05 * static_cast<double>(nodes - 1));
  const Eigen::VectorXd range = mean.rowwise().maxCoeff() - mean.rowwise().minCoeff();
  Eigen::VectorXd speed(static_cast<Eigen::Index>(nodes));
  for (std::size_t j = 0; j < nodes; ++j) {
    const auto a = static_cast<Eigen::Index>(j == 0 ? 0 : j - 1), b = static_cast<Eigen::Index>(std::min(j + 1, nodes - 1));
    speed(static_cast<Eigen::Index>(j)) = (mean.col(b) - mean.col(a)).norm() / static_cast<double>(b - a);
  }
  for (std::size_t j = window; j + window < nodes; ++j) {
    const auto jj = static_cast<Eigen::Index>(j), w = static_cast<Eigen::Index>(window);
    for (Eigen::Index d = 0; d < dofs; ++d) {
      const auto left = mean.row(d).segment(jj - w, w), right = mean.row(d).segment(jj + 1, w);
      const double here = mean(d, jj), prominence = 0.01 * range(d);
      const bool maximum = here >= left.maxCoeff() && here >= right.maxCoeff() &&
                           here - left.minCoeff() > prominence && here - right.minCoeff() > prominence;
      const bool minimum = here <= left.minCoeff() && here <= right.minCoeff() &&
                           left.maxCoeff() - here > prominence && right.maxCoeff() - here > prominence;
      if (maximum || minimum) out.extrema.push_back(time_of(j));
    }
    const double s = speed(jj);
    const auto before = speed.segment(jj - w, w), after = speed.segment(jj + 1, w);
    if (s <= before.minCoeff() && s <= after.minCoeff() && before.maxCoeff() > 2 * s && after.maxCoeff() > 2 * s)
      out.speed_minima.push_back(time_of(j));
  }
  std::sort(out.extrema.begin(), out.extrema.end());
  return out;
}

std::vector<double> thin_boundaries(std::vector<double> candidates, double duration) {
  std::sort(candidates.begin(), candidates.end());
  std::vector<double> out{0.0};
  const double gap = 0.02 * duration;
  for (double t : candidates)
    if (t - out.back() >= gap && duration - t >= gap) out.push_back(t);
  out.push_back(duration);
  return out;
}

}  // namespace tsm
