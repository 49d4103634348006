// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Query bindings (metric.hpp's QueryBinding): a query variable that is a degree of
// freedom's start or goal. The blend then rolls out from, or to, the bound value by
// the DMP's own start and goal adaptation (blender.hpp): with h(s) the
// transformation system's response to a unit start offset (unit_start_response),
//
//   y(s) = sum_i w_i y_i(s) + (q_k - sum_i w_i y0_i) h(s)            (start bound)
//   y(s) = sum_i w_i y_i(s) + (q_k - sum_i w_i g_i) (1 - h(s))        (goal bound).
//
// Both are the blend of z_i(s) = y_i(s) - y0_i h(s) (or y_i(s) - g_i (1 - h(s))) plus
// the bound value's own term, so a leave-one-out that holds out a demonstration whose
// query is its own start or goal compares exactly the part the weights blend: the
// z_i. `remove_bound_parts` makes those samples; every leave-one-out of a metric with
// bindings uses them, so the metric is learned for the blend that `blend` will run.
#include <cstddef>
#include <vector>

#include "tsm/dmp/dmp.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/metric.hpp"

namespace tsm {

// Appends `binding` to `bindings`; UsageError when it names a degree of freedom or a
// query variable the set does not have, or binds one DOF's start (or goal) twice.
void add_binding(const DmpSet& set, const QueryBinding& binding, std::vector<QueryBinding>& bindings);

// The bindings the data show: query variable k is bound to the start (goal) of DOF d
// when, in every demonstration, it equals that DOF's start (goal) to within 1 % of
// the DOF's scale (the largest extent of one demonstration's motion in it, or the
// spread of the starts if larger), and it varies across them (a constant one tells
// the blend nothing). The fitted start is the smoothed first sample: on LASA's
// WShape it lies 0.06 mm from the recorded one, against a motion of 20 mm. Each DOF
// is bound at most once per end, each query variable at most once (the first match
// in DOF order, starts before goals). LASA's query, the start point, is found this
// way; reach's target is the goal; the paper task's (h, v) binds nothing. `rollouts`
// are the set's (normalized_rollouts). Needs two demonstrations.
std::vector<QueryBinding> detect_bindings(const DmpSet& set, const NormalizedRollouts& rollouts);

// The samples a leave-one-out compares under `bindings`: for a start-bound DOF,
// y_i(s) - y0_i h(s), for a goal-bound one y_i(s) - g_i (1 - h(s)), positions and
// slopes. `rollouts` must be the set's (normalized_rollouts(set, nodes)).
void remove_bound_parts(const DmpSet& set, const std::vector<QueryBinding>& bindings, NormalizedRollouts& rollouts);

// normalized_rollouts(set, nodes) with remove_bound_parts applied.
NormalizedRollouts loo_rollouts(const DmpSet& set, std::size_t nodes, const std::vector<QueryBinding>& bindings);

}  // namespace tsm
