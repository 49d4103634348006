// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Recordings cut into sub-tasks from their own samples, without a metric or a query
// (`segment MANIFEST`): where a person's hand comes to rest and where it slows between
// two movements, and the same label for the same sub-task in every recording.
//
// Per recording, with v(t) the speed of the positions (every DOF, Gaussian-smoothed
// with standard deviation `smoothing` seconds, then central differences in time) and
// v_high its `high_quantile` quantile (the run's high speed, robust to a few fast
// samples):
//  - a rest is a stretch of samples with v < rest_fraction v_high lasting at least
//    `rest_duration` seconds; its first and its last sample are boundaries (not the
//    recording's own first or last sample), and the segment between them is a rest;
//  - a speed minimum outside the rests is a boundary when v < minimum_depth v_high
//    there and, on both sides, v rises by minimum_prominence v_high before it falls
//    below the minimum again, a rest begins or the recording ends.
// Every threshold is relative to the recording's own v_high and every duration is in
// seconds, so the rule does not depend on the units, the sample rate or the speed of
// the person.
//
// Labels: each recording's segments as a sequence of (kind, start and end position,
// as recorded: the recordings share one frame, as one setup's do) is aligned by
// dynamic time warping onto a reference recording's, the medoid (the least total
// alignment cost to the others). A pair's cost is the distance of the starts plus the
// distance of the ends, plus the mean movement's displacement when a rest meets a
// movement. A segment's label is the index of the reference segment it is aligned with
// at the least pair cost; the reference's segments are labelled 0, 1, 2, ... in order.
#include <string>
#include <vector>

#include "tsm/base/dataset.hpp"
#include "tsm/base/names.hpp"
#include "tsm/base/trajectory.hpp"

namespace tsm {

struct CutOptions {
  double smoothing = 1.0 / 15;     // s, the positions' Gaussian smoothing
  double high_quantile = 0.95;     // of the speed: v_high
  double rest_fraction = 0.06;     // of v_high: below it, the hand rests
  double rest_duration = 0.4;      // s, the shortest rest
  double minimum_depth = 0.5;      // of v_high: a speed minimum lies below it
  double minimum_prominence = 0.2; // of v_high: the rise on both sides of a speed minimum
};

// UsageError for a setting out of its range (positive durations, fractions in (0, 1)).
void check(const CutOptions& options);

enum class BoundaryKind { rest_start, rest_end, speed_minimum };
inline constexpr NameTable<BoundaryKind, 3> boundary_kind_names{{{{BoundaryKind::rest_start, "rest-start"},
                                                                 {BoundaryKind::rest_end, "rest-end"},
                                                                 {BoundaryKind::speed_minimum, "speed-minimum"}}}};

// One boundary and the evidence behind it.
struct CutBoundary {
  double t = 0;            // s from the recording's first sample
  BoundaryKind kind = BoundaryKind::speed_minimum;
  double speed = 0;        // v there
  double measure = 0;      // the rest's duration (s) for its ends, the smaller rise (of v_high) for a minimum
};

struct RecordingCut {
  std::string id;
  double duration = 0;     // s, last sample less first
  double high_speed = 0;   // v_high
  std::vector<CutBoundary> boundaries;  // sorted by t
  std::vector<bool> rest;                // per segment (boundaries + 1): a rest
  std::vector<int> labels;               // per segment: the sub-task
};

// The speed of `trajectory`'s positions as above, one value per sample. UsageError for
// fewer than 3 samples.
Eigen::VectorXd smoothed_speed(const Trajectory& trajectory, double smoothing);

// One recording cut by the rules above (no labels yet).
RecordingCut cut_recording(const std::string& id, const Trajectory& trajectory, const CutOptions& options);

struct RecordingSegmentation {
  CutOptions options;
  std::vector<RecordingCut> demos;   // in the dataset's order, labelled
  std::string reference;             // the id of the recording the labels come from
};

// Every demonstration of `data` cut and labelled. UsageError for an empty dataset.
RecordingSegmentation segment_recordings(const Dataset& data, const CutOptions& options = {});

}  // namespace tsm
