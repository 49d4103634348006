// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// How a metric was made, as typed values: the rules metric-init made it with, which
// the learners that come after it (metric-refine, segment's relearning) follow again,
// and each program's account of what it did, for people. Only formats/metric_io.hpp
// turns a provenance into the metric file's `record` and back; no algorithm reads a
// record.
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "tsm/metric/metric.hpp"

namespace tsm {

enum class BandwidthRule {
  loo,      // alpha minimizing the leave-one-out reproduction cost over the piece
  nearest,  // alpha = 1 / median over demonstrations of the squared distance to the nearest
            // other at a distinct distance (above 1e-6 of the median pairwise distance)
  paper,    // the seed authors': M / M[0][0] with alpha 1
  fixed     // alpha given
};

inline constexpr NameTable<BandwidthRule, 4> bandwidth_rule_names{{{{BandwidthRule::loo, "loo"},
                                                                    {BandwidthRule::nearest, "nearest"},
                                                                    {BandwidthRule::paper, "paper"},
                                                                    {BandwidthRule::fixed, "fixed"}}}};

// The matrix of a piece: the one multidimensional scaling learns, or the isotropic
// one in standardized query units (metric_init.hpp).
enum class MetricShape { mds, standardized };
inline constexpr NameTable<MetricShape, 2> matrix_names{
    {{{MetricShape::mds, "mds"}, {MetricShape::standardized, "standardized"}}}};

// The rules metric-init made a metric with. A metric read from a file has them when its
// record holds metric-init's (at any depth: a refined or segmented metric keeps it).
struct InitRules {
  // The bandwidth rule and, for the fixed rule, alpha; unset when the record names none.
  std::optional<BandwidthRule> bandwidth;
  double alpha = 1;
  // The kernel every piece was given; unset with kernels_chosen (each piece's chosen by
  // the leave-one-out) or a kernel the record names that this version does not know.
  std::optional<Kernel> kernel = Kernel::gaussian;
  bool kernels_chosen = false;
  // The matrix each of metric-init's pieces kept (matrix_listed: the record lists them),
  // and whether the nested leave-one-out chose them (matrix_chosen).
  std::vector<MetricShape> matrix;
  bool matrix_listed = true;
  bool matrix_chosen = false;
};

// One program's account of how it made a metric. The steps of the core are InitStep
// (below), RefineStep (refine/refine.hpp) and SegmentStep (segment/segment.hpp); a
// reader may add its own (formats/metric_io.hpp keeps a record it read as it was).
struct ProvenanceStep {
  virtual ~ProvenanceStep() = default;
};

struct MetricProvenance {
  std::optional<InitRules> init;               // what the learners read
  std::shared_ptr<const ProvenanceStep> made;  // the last step (null: nothing recorded)
  bool empty() const { return !made; }
};

// metric-init's step: its rules, whether the choice was nested, and each piece's
// scaling fit residual (metric_init.hpp, step 4).
struct InitStep : ProvenanceStep {
  InitRules rules;
  bool nested = false;
  std::vector<double> fit_residual;
};

// A metric with how it was made. Blending takes the Metric and never reads the
// provenance.
struct RecordedMetric : Metric {
  MetricProvenance provenance;

  RecordedMetric() = default;
  // Explicit, so that a function that reads the provenance is never handed a metric
  // without one unnoticed.
  explicit RecordedMetric(Metric metric, MetricProvenance made = {})
      : Metric(std::move(metric)), provenance(std::move(made)) {}
};

// The rules that made `metric`, as its provenance says (each unset when it does not):
// the bandwidth rule with the fixed alpha (1 for the other rules); the kernel when one
// was named for every piece; whether the kernels were chosen by the leave-one-out; the
// matrix rule, mds or standardized when metric-init was given it (or, for records from
// before the choice, mds), unset when its nested leave-one-out chose it.
std::optional<std::pair<BandwidthRule, double>> bandwidth_rule_of(const RecordedMetric& metric);
std::optional<Kernel> kernel_rule_of(const RecordedMetric& metric);
bool kernels_chosen(const RecordedMetric& metric);
std::optional<MetricShape> matrix_rule_of(const RecordedMetric& metric);

// Per piece of `metric`: whether metric-init's nested leave-one-out chose the
// standardized matrix for it. Empty when the provenance does not say so for these
// pieces (metric-init's pieces are not this metric's: a segmented one with merges).
std::vector<bool> standardized_by_choice(const RecordedMetric& metric);

}  // namespace tsm
