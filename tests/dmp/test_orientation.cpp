// SPDX-License-Identifier: BSD-3-Clause
// Orientation groups through the DMP and the blend: a constant-velocity rotation fitted
// and rolled out (against a position DMP fitted on the same rotation vectors, the
// second implementation), unit outputs, and blends that do not depend on any
// demonstration's quaternion signs.
#include <catch2/catch.hpp>
#include <cmath>

#include "support/metrics.hpp"
#include "support/temp_dir.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/orientation.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/metric/metric.hpp"

using namespace tsm::quaternion;

namespace {
// A demonstration turning at constant angular velocity omega from q0 (and a position x
// moving linearly), sampled at 100 Hz over 1 s; w >= 0 unless `negated`.
tsm::Demonstration turning(const std::string& id, double query, const Eigen::Vector3d& omega, bool negated = false) {
  tsm::Demonstration d;
  d.id = id;
  d.query = Eigen::VectorXd::Constant(1, query);
  d.trajectory.dof_names = {"x", "qw", "qx", "qy", "qz"};
  d.trajectory.t = Eigen::VectorXd::LinSpaced(101, 0, 1);
  d.trajectory.y.resize(101, 5);
  const Quat q0 = exp_map(Eigen::Vector3d(0.2, -0.1, 0.3));
  for (Eigen::Index k = 0; k < 101; ++k) {
    const double t = d.trajectory.t(k);
    Quat q = multiply(exp_map(Eigen::Vector3d(omega * t)), q0);
    if (negated) q = -q;
    d.trajectory.y(k, 0) = query * t;
    d.trajectory.y.block<1, 4>(k, 1) = q.transpose();
  }
  return d;
}

tsm::Dataset with_group(std::vector<tsm::Demonstration> demos) {
  tsm::Dataset data;
  data.query_names = {"q"};
  data.dof_names = demos[0].trajectory.dof_names;
  data.demos = std::move(demos);
  data.orientations = {{"tool", {"qw", "qx", "qy", "qz"}}};
  return data;
}

Quat column_quat(const tsm::Trajectory& t, Eigen::Index k) { return t.y.block<1, 4>(k, 1).transpose(); }

// One piece over [0, 1] s on the query q, M = 1, bandwidth alpha.
tsm::Metric one_piece(double alpha, tsm::Kernel kernel = tsm::Kernel::gaussian) {
  return tsm::test::one_piece_metric({"q"}, 1, Eigen::MatrixXd::Identity(1, 1), alpha, kernel);
}
}  // namespace

TEST_CASE("a constant-velocity rotation is reproduced, unit, as the position DMP of its rotation vector",
          "[dmp][orientation]") {
  const Eigen::Vector3d omega(0.5, 2.0, -1.0);  // 2.3 rad/s: 132 degrees over the second
  const tsm::Dataset data = with_group({turning("a", 1, omega)});
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
  REQUIRE(set.dof_names == std::vector<std::string>{"x", "tool.rx", "tool.ry", "tool.rz"});
  REQUIRE(set.output_names() == data.dof_names);
  const tsm::Trajectory out = tsm::rollout(set, set.dmps[0]);
  REQUIRE(out.dof_names == data.dof_names);
  // The second implementation: e(t) = Log(q(t) g^-1) = (t - 1) omega in closed form,
  // fitted as three plain position DOFs; its rollout composed with g by hand.
  tsm::Demonstration plain;
  plain.trajectory.dof_names = {"x", "ex", "ey", "ez"};
  plain.trajectory.t = data.demos[0].trajectory.t;
  plain.trajectory.y.resize(101, 4);
  for (Eigen::Index k = 0; k < 101; ++k) {
    plain.trajectory.y(k, 0) = data.demos[0].trajectory.y(k, 0);
    plain.trajectory.y.block<1, 3>(k, 1) = ((plain.trajectory.t(k) - 1) * omega).transpose();
  }
  const tsm::Dmp position = tsm::fit_dmp(tsm::Formulation{}, 1e-9, plain.trajectory);
  tsm::DmpSet plain_set;
  plain_set.dof_names = plain.trajectory.dof_names;
  const tsm::Trajectory plain_out = tsm::rollout(plain_set, position);
  const Quat goal = column_quat(data.demos[0].trajectory, 100);
  double largest_error = 0, largest_drift = 0, against_plain = 0, plain_error = 0;
  for (Eigen::Index k = 0; k < 101; ++k) {
    plain_error = std::max(plain_error, (plain_out.y.block<1, 3>(k, 1) - plain.trajectory.y.block<1, 3>(k, 1)).norm());
    const Quat q = column_quat(out, k);
    largest_drift = std::max(largest_drift, std::fabs(q.norm() - 1));
    largest_error = std::max(largest_error, geodesic_angle(q, column_quat(data.demos[0].trajectory, k)));
    const Quat p = multiply(exp_map(Eigen::Vector3d(plain_out.y.block<1, 3>(k, 1).transpose())), goal);
    against_plain = std::max(against_plain, geodesic_angle(q, p));
  }
  CHECK(largest_drift < 1e-15);
  CHECK(against_plain < 1e-12);
  // The angle is at most the position DMP's own error on the rotation vector (Exp
  // shortens distances: SO(3) is positively curved), 0.08 degrees here.
  CHECK(largest_error <= plain_error + 1e-12);
  CHECK(largest_error < 2e-3);
  // A new goal turns the whole movement with it: the end is the new goal exactly.
  tsm::RolloutOptions options;
  Eigen::VectorXd goal_columns(5);
  const Quat new_goal = multiply(exp_map(Eigen::Vector3d(0, 0, 0.5)), goal);
  goal_columns << 2, new_goal(0), new_goal(1), new_goal(2), new_goal(3);
  options.goal = goal_columns;
  const tsm::Trajectory moved = tsm::rollout(set, set.dmps[0], options);
  CHECK(geodesic_angle(column_quat(moved, 100), new_goal) < 1e-3);
  CHECK(moved.y(100, 0) == Approx(2).margin(1e-3));
}

TEST_CASE("a blend of orientations is unit and does not depend on any demonstration's signs",
          "[dmp][orientation][blend]") {
  std::vector<tsm::Demonstration> demos, flipped;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector3d omega(0.3 * i, 1.5 - 0.2 * i, 0.4);
    demos.push_back(turning("d" + std::to_string(i), i, omega));
    flipped.push_back(turning("d" + std::to_string(i), i, omega, i % 2 == 1));
  }
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, with_group(demos));
  const tsm::DmpSet negated = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, with_group(flipped));
  const tsm::Metric metric = one_piece(2.0, tsm::Kernel::local_linear);
  for (double q : {0.0, 1.7, 2.5, 3.9}) {
    const tsm::BlendResult a = tsm::blend(set, metric, Eigen::VectorXd::Constant(1, q), 0.01);
    const tsm::BlendResult b = tsm::blend(negated, metric, Eigen::VectorXd::Constant(1, q), 0.01);
    REQUIRE(a.trajectory.dof_names == std::vector<std::string>{"x", "qw", "qx", "qy", "qz"});
    double drift = 0, sign = 0;
    for (Eigen::Index k = 0; k < a.trajectory.samples(); ++k) {
      drift = std::max(drift, std::fabs(column_quat(a.trajectory, k).norm() - 1));
      sign = std::max(sign, (a.trajectory.y.row(k) - b.trajectory.y.row(k)).cwiseAbs().maxCoeff());
    }
    CHECK(drift < 1e-14);
    CHECK(sign < 1e-12);
  }
  // At a demonstration's own query with a narrow Gaussian, the blend is its rollout.
  const tsm::Metric narrow = one_piece(200.0);
  const tsm::BlendResult at2 = tsm::blend(set, narrow, Eigen::VectorXd::Constant(1, 2.0), 0.01);
  const tsm::Trajectory own = tsm::rollout(set, set.dmps[2]);
  double largest = 0;
  for (Eigen::Index k = 0; k < own.samples(); ++k)
    largest = std::max(largest, geodesic_angle(column_quat(at2.trajectory, k), column_quat(own, k)));
  CHECK(largest < 1e-9);
}

TEST_CASE("a query is bound to an orientation group, not to its rows, and ijspeert2013 is refused",
          "[dmp][orientation]") {
  const tsm::Dataset data = with_group({turning("a", 0, Eigen::Vector3d(0, 1, 0)), turning("b", 1, Eigen::Vector3d(1, 0, 0))});
  tsm::Formulation ijspeert;
  ijspeert.kind = tsm::FormulationKind::ijspeert2013;
  CHECK_THROWS_AS(tsm::fit_dmp_set(ijspeert, 1e-9, data), tsm::UsageError);
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
  tsm::Metric metric = one_piece(1.0);
  metric.bindings.push_back({"q", "tool.rx", tsm::QueryBinding::To::goal});
  CHECK_THROWS_WITH(tsm::blend(set, metric, Eigen::VectorXd::Constant(1, 0.5), 0.01),
                    Catch::Contains("\"tool.rx\", a row of an orientation group: bind the group, by an angle about an axis"));
}

TEST_CASE("the blend is the weighted Karcher mean of the demonstrations' orientations to third order",
          "[dmp][orientation][blend]") {
  // Three turns 70 degrees apart at the end; the Karcher mean of their rollouts with the
  // blend's own weights, by Gauss-Newton to convergence, is the second implementation.
  std::vector<tsm::Demonstration> demos = {turning("a", 0, Eigen::Vector3d(1.2, 0, 0)),
                                           turning("b", 1, Eigen::Vector3d(0, 1.2, 0)),
                                           turning("c", 2, Eigen::Vector3d(0, 0, 1.2))};
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, with_group(demos));
  const tsm::Metric metric = one_piece(0.3);
  const tsm::BlendResult out = tsm::blend(set, metric, Eigen::VectorXd::Constant(1, 0.8), 0.01);
  std::vector<tsm::Trajectory> own;
  for (const tsm::Dmp& d : set.dmps) own.push_back(tsm::rollout(set, d));
  double largest = 0, spread = 0, first_order = 0;
  for (Eigen::Index k = 0; k < out.trajectory.samples(); ++k) {
    const Eigen::VectorXd w = out.weights.row(k).transpose();
    Quat mean = column_quat(out.trajectory, k);
    for (int it = 0; it < 50; ++it) {
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      for (std::size_t i = 0; i < 3; ++i)
        step += w(static_cast<Eigen::Index>(i)) *
                log_map(hemisphere(multiply(column_quat(own[i], k), conjugate(mean)), identity()));
      mean = multiply(exp_map(step), mean);
    }
    largest = std::max(largest, geodesic_angle(mean, column_quat(out.trajectory, k)));
    // The chart's first-order mean alone (no moments), for comparison.
    Eigen::Matrix4Xd q(4, 3);
    for (std::size_t i = 0; i < 3; ++i) q.col(static_cast<Eigen::Index>(i)) = column_quat(own[i], k);
    const Quat r = markley_mean(q, Eigen::Vector3d::Ones(), identity());
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (Eigen::Index i = 0; i < 3; ++i) m += w(i) * log_map(hemisphere(multiply(q.col(i), conjugate(r)), identity()));
    first_order = std::max(first_order, geodesic_angle(mean, multiply(exp_map(m), r)));
    spread = std::max(spread, geodesic_angle(column_quat(own[0], k), column_quat(own[2], k)));
  }
  CHECK(spread > 1.2);      // the demonstrations are 70 degrees apart at the end
  CHECK(largest < 3e-4);    // radians, there: the fifth-order remainder
  CHECK(first_order > 10 * largest);
}

TEST_CASE("an orientation group on registered sub-tasks rolls out in the demonstration's own time, unit",
          "[dmp][orientation][time_warp]") {
  const tsm::Dataset data = with_group({turning("a", 0, Eigen::Vector3d(0.4, 1.0, 0)),
                                        turning("b", 1, Eigen::Vector3d(0, 1.0, 0.4))});
  const std::vector<Eigen::VectorXd> boundaries = {Eigen::VectorXd::Constant(1, 0.4), Eigen::VectorXd::Constant(1, 0.6)};
  const tsm::DmpSet set = tsm::fit_registered_dmp_set(tsm::Formulation{}, 1e-9, data, boundaries, {0, 1});
  REQUIRE(set.orientations.size() == 1);
  for (std::size_t i = 0; i < 2; ++i) {
    const tsm::Trajectory out = tsm::rollout(set, set.dmps[i]);
    REQUIRE(out.dof_names == data.dof_names);
    CHECK((out.t - data.demos[i].trajectory.t).cwiseAbs().maxCoeff() < 1e-12);
    double largest = 0;
    for (Eigen::Index k = 0; k < out.samples(); ++k) {
      CHECK(std::fabs(column_quat(out, k).norm() - 1) < 1e-14);
      largest = std::max(largest, geodesic_angle(column_quat(out, k), column_quat(data.demos[i].trajectory, k)));
    }
    // radians: 0.0025 and 0.0029 when written, against 0.0015 unregistered (the warp puts
    // a kink into the rotation vector at the boundary, which the basis functions round)
    CHECK(largest < 5e-3);
  }
}
