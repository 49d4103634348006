// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Boundary proposals from the geometry of the motion, for an over-segmentation to
// merge (metric-init --split extrema: init_metric_on with extrema_boundaries) and for
// scoring segmentations against human marks (tests/segment/test_vmci.cpp).
#include <vector>

#include <Eigen/Core>

#include "tsm/dmp/dmp.hpp"

namespace tsm {

// Candidate boundaries of an over-segmentation from the geometry of the motion (the
// paper's suggestion for future work): the times of the extrema of each degree of
// freedom of the demonstrations' mean trajectory (in normalized time) and of the
// local minima of its speed, sorted, with candidates closer than 2 % of the duration
// to each other or to either end dropped. Only prominent ones count: within 5 % of the
// movement either side, an extremum moves away by 1 % of its DOF's range, a speed
// minimum is below half the fastest speed on each side. Returns [0, ..., duration].
std::vector<double> extrema_boundaries(const DmpSet& set, double duration);

// The two kinds of candidate of one trajectory: `positions` (DOFs x nodes, at least
// 21 nodes) sampled uniformly on [0, duration], by the rules above. Each list is sorted,
// not yet thinned; extrema_boundaries takes both from the mean trajectory, and the
// segmentation check scores the speed minima of single human recordings with it
// (tests/segment/test_vmci.cpp).
struct BoundaryCandidates {
  std::vector<double> extrema, speed_minima;
};
BoundaryCandidates boundary_candidates(const Eigen::MatrixXd& positions, double duration);

// Candidates sorted and thinned: one closer than 2 % of the duration to the one kept
// before it or to either end is dropped. Returns [0, ..., duration].
std::vector<double> thin_boundaries(std::vector<double> candidates, double duration);

}  // namespace tsm
