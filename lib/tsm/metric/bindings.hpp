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
#include <optional>
#include <string>
#include <vector>

#include "tsm/dmp/dmp.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/metric.hpp"

namespace tsm {

// The similarity transport (metric.hpp). With c the mean goal and u_i = y0_i - c each
// demonstration's start offset from it, S(a -> b) the scaled rotation taking a to b
// (|b| / |a| times the rotation by the angle between them in their plane; a 2-D one
// is a complex multiplication) and e a unit reference direction, the samples are
// each demonstration in the reference frame,
//
//   z_i(s) = S(u_i -> e) (y_i(s) - c),
//
// and the blend at a query with start q is y(s) = c + S(e -> q - c) sum_i w_i z_i(s):
// each demonstration rotated and scaled about c so that its start lands on q (as the
// DMP's transformation system is linear and the same in every DOF, that is the
// rollout of its forcing term and goal rotated and scaled). It starts at q because
// z_i(0) = e for every i and the weights sum to one. A held-out demonstration j is
// then blended as c + S(e -> u_j) sum_i w_i z_i, and its squared error is
// |u_j|^2 ||sum_i w_i z_i - z_j||^2: a leave-one-out on the z_i with error weights
// |u_j|^2. In 2-D, S(e -> u) S(u_i -> e) = S(u_i -> u) whatever e; in more
// dimensions e is the mean direction of the u_i.
struct SimilarityFrame {
  Eigen::VectorXd centre;     // c, per DOF
  Eigen::VectorXd reference;  // e, unit
};
// The scaled rotation taking `from` to `to` (both nonzero, else UsageError; in 3 or
// more dimensions not opposite). The second form writes it into `out` (n x n) and
// allocates nothing (the Blender's reset).
Eigen::MatrixXd scaled_rotation(const Eigen::VectorXd& from, const Eigen::VectorXd& to);
void scaled_rotation(const Eigen::Ref<const Eigen::VectorXd>& from, const Eigen::Ref<const Eigen::VectorXd>& to,
                     Eigen::Ref<Eigen::MatrixXd> out);
// The frame of `set`'s demonstrations, or unset with the reason in `why` when the
// transport does not apply: fewer than two demonstrations, a start within 5 % of the
// largest start offset from the mean goal (a start at the goal cannot be rotated
// onto another), or, in 3 or more dimensions, offsets whose mean direction is shorter
// than 0.1 (spread all around the goal) or a start opposite to it.
std::optional<SimilarityFrame> similarity_frame(const DmpSet& set, std::string* why = nullptr);
// Whether the similarity transport could carry `bindings`' starts: every DOF's start
// bound, no goal, and the frame exists (the reason in `why` when not); metric-init's
// default transport where it applies.
bool similarity_applies(const DmpSet& set, const std::vector<QueryBinding>& bindings, std::string* why = nullptr);
// The frame when `bindings` ask for the similarity transport (unset when they do not);
// UsageError when they ask for it on some start bindings only or where it does not
// apply (similarity_applies, with its reason).
std::optional<SimilarityFrame> similarity_transport(const DmpSet& set, const std::vector<QueryBinding>& bindings);

// The set's rollouts turned into `frame`: z_i(s) and its slopes, with the error
// weights |u_i|^2 (remove_bound_parts under the similarity transport; the Blender).
void turn_into_frame(const DmpSet& set, const SimilarityFrame& frame, NormalizedRollouts& rollouts);

// Appends `binding` to `bindings`; UsageError when it names a degree of freedom or a
// query variable the set does not have, or binds one DOF's start (or goal) twice. A
// binding to an orientation group's name without its axis gets the one the data show
// (fit_axis_binding), or a UsageError that says why there is none; one to a row of a
// group (NAME.rx) is refused.
void add_binding(const DmpSet& set, const QueryBinding& binding, std::vector<QueryBinding>& bindings);

// The bindings the data show: query variable k is bound to the start (goal) of DOF d
// when, in every demonstration, it equals that DOF's start (goal) to within 1 % of
// the DOF's scale (the largest extent of one demonstration's motion in it, or the
// spread of the starts if larger), and it varies across them by more than that (a
// constant one, or one that differs by rounding, tells the blend nothing). The fitted start is the smoothed first sample: on LASA's
// WShape it lies 0.06 mm from the recorded one, against a motion of 20 mm. Each DOF
// is bound at most once per end, each query variable at most once (the first match
// in DOF order, starts before goals). LASA's query, the start point, is found this
// way; reach's target is the goal; the paper task's (h, v) binds nothing. Then each
// orientation group's start and goal, to a query variable not bound yet, by
// fit_axis_binding (place's yaw is the tool's goal), or to four consecutive ones by
// quaternion_binding_fits. `rollouts`
// are the set's (normalized_rollouts). Needs two demonstrations.
std::vector<QueryBinding> detect_bindings(const DmpSet& set, const NormalizedRollouts& rollouts);

// The samples a leave-one-out compares under `bindings`: for a start-bound DOF,
// y_i(s) - y0_i h(s), for a goal-bound one y_i(s) - g_i (1 - h(s)), positions and
// slopes; under the similarity transport z_i(s) and its slopes, with the error
// weights |u_i|^2. `rollouts` must be the set's (normalized_rollouts(set, nodes)).
void remove_bound_parts(const DmpSet& set, const std::vector<QueryBinding>& bindings, NormalizedRollouts& rollouts);

// Angle bindings (metric.hpp's AxisBinding) on orientation groups.
//
// With o_i the demonstrations' goals (starts: Exp(e_i(0)) g_i) and r the rollouts'
// reference orientation at the last (first) node, c_i = Log(o_i r^-1) are the ends'
// chart coordinates. To first order in the spread, the bound blend's chart coordinates
// are sum_i w_i (c_i(s) - c_i f(s)) + c_bound f(s), with f = 1 - h for a goal and h for
// a start: the position offset's formula with c_i for the DOF's goal (start). So a
// leave-one-out under an angle binding compares c_i(s) - c_i f(s), and the Blender
// turns its blend by the exact fade (metric.hpp).
//
// The index of the orientation group `name` among set.layout().groups, or -1.
Eigen::Index layout_group(const DmpSet& set, const std::string& name);
// The bound orientation at angle `angle`: Exp(angle a) o_0.
Eigen::Vector4d bound_orientation(const AxisBinding& binding, double angle);
// The ends' chart coordinates c_i, 3 x n, of layout group `group` (rollouts: the
// set's normalized_rollouts).
Eigen::Matrix3Xd orientation_ends(const DmpSet& set, const NormalizedRollouts& rollouts, Eigen::Index group,
                                  QueryBinding::To to);
// The angle binding that the data show for the orientation group `group` and the
// query variable `query`, or unset with the reason in `why`: every demonstration's
// end o_i = Exp(theta_i a) o_0 for one unit axis a, with theta_i the query in radians,
// to within 1 % of the angles' span (each o_i o_m^-1 against Exp((theta_i - theta_m) a),
// m the demonstration of the median angle, whose angles must lie within 0.9 pi of
// it). a by least squares, o_0 as Markley's mean of Exp(-theta_i a) o_i.
std::optional<AxisBinding> fit_axis_binding(const DmpSet& set, const std::string& group, const std::string& query,
                                            QueryBinding::To to, std::string* why = nullptr);

// Whether the four query variables `queries` (w, x, y, z) are the end itself of the
// orientation group `group` in every demonstration: unit to 0.01, within 0.01 rad of
// it whatever their signs, and the ends not all the same; the reason in `why` when not.
bool quaternion_binding_fits(const DmpSet& set, const std::string& group, const std::array<std::string, 4>& queries,
                             QueryBinding::To to, std::string* why = nullptr);

// "query Q bound to the goal of D", and for an angle binding " as an angle about
// (ax, ay, az)", for messages.
std::string describe_binding(const QueryBinding& binding);

// normalized_rollouts(set, nodes) with remove_bound_parts applied.
NormalizedRollouts loo_rollouts(const DmpSet& set, std::size_t nodes, const std::vector<QueryBinding>& bindings);

}  // namespace tsm
