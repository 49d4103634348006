// SPDX-License-Identifier: BSD-3-Clause
// Angle bindings (metric.hpp's AxisBinding) on the place task's tool orientation: the
// target's yaw turns the demonstrations' goals about the vertical.
#include <catch2/catch.hpp>
#include <cmath>

#include "support/alloc_counter.hpp"
#include "support/metrics.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/quaternion.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/metric/band.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/sim/place.hpp"

namespace {
using tsm::quaternion::Quat;

// Six place demonstrations: x in {0.5, 0.6}, y = 0, yaw in {-1, 0, 1}; the yaw in
// radians, or scaled by `yaw_unit` (180 / pi: in degrees).
tsm::DmpSet place_set(double yaw_unit = 1) {
  tsm::PlaceTask task;
  task.grid = {{0.5, 0.6}, {0.0}, {-1.0, 0.0, 1.0}};
  tsm::Dataset data;
  data.query_names = task.query_names();
  data.dof_names = task.dof_names();
  data.orientations = task.orientations();
  for (const tsm::GeneratedDemo& g : task.demonstrations(1)) {
    tsm::Demonstration d;
    d.id = g.entry.id;
    d.query = g.entry.query;
    d.query(2) *= yaw_unit;
    d.trajectory = g.trajectory;
    data.demos.push_back(d);
  }
  return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
}

Quat last_orientation(const tsm::Trajectory& tr) {
  const Eigen::Index k = tr.samples() - 1;
  return Quat(tr.y(k, 3), tr.y(k, 4), tr.y(k, 5), tr.y(k, 6));
}
Quat quat(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return Quat(q.w(), q.x(), q.y(), q.z());
}
}  // namespace

TEST_CASE("the place task's yaw is found as an angle about the vertical bound to the tool's goal", "[metric][bindings][angle]") {
  const tsm::DmpSet set = place_set();
  const tsm::PlaceTask task;
  std::string why;
  const auto goal = tsm::fit_axis_binding(set, "tool", "yaw", tsm::QueryBinding::To::goal, &why);
  REQUIRE(goal);
  CHECK(std::fabs(goal->axis.z()) == Approx(1).margin(1e-9));
  // o(theta) = Exp(theta a) o_0 is the task's Rz(theta) R0, whichever sign a has.
  for (const double yaw : {-1.3, 0.0, 0.4})
    CHECK(tsm::quaternion::geodesic_angle(tsm::bound_orientation(*goal, yaw), quat(task.target_rotation(yaw))) < 1e-9);
  // The starts do not turn (the home pose), and a yaw in degrees is no angle in radians.
  CHECK(!tsm::fit_axis_binding(set, "tool", "yaw", tsm::QueryBinding::To::start, &why));
  CHECK(!tsm::fit_axis_binding(place_set(180 / 3.14159265358979323846), "tool", "yaw", tsm::QueryBinding::To::goal, &why));
  CHECK(why.find("needs the query in radians") != std::string::npos);
  // Turned by half the angle: an angle, but not in radians.
  CHECK(!tsm::fit_axis_binding(place_set(2), "tool", "yaw", tsm::QueryBinding::To::goal, &why));
  INFO(why);
  CHECK(why.find("turn by 0.5 rad per unit of \"yaw\", not 1") != std::string::npos);
  const std::vector<tsm::QueryBinding> found = tsm::detect_bindings(set, tsm::normalized_rollouts(set, 101));
  REQUIRE(found.size() == 2);  // x to x's goal (y is constant); yaw to the tool's
  CHECK(found[0].dof == "x");
  CHECK(found[1].query == "yaw");
  CHECK(found[1].dof == "tool");
  CHECK(found[1].to == tsm::QueryBinding::To::goal);
  REQUIRE(found[1].axis);
  CHECK(tsm::describe_binding(found[1]).rfind("query yaw bound to the goal of tool as an angle about", 0) == 0);
}

TEST_CASE("an angle-bound blend ends at the bound orientation whatever the weights, inside and outside the demonstrations",
          "[metric][bindings][angle]") {
  const tsm::DmpSet set = place_set();
  const tsm::PlaceTask task;
  std::vector<tsm::QueryBinding> bindings;
  tsm::add_binding(set, {"yaw", "tool", tsm::QueryBinding::To::goal}, bindings);  // the axis fitted from the data
  REQUIRE(bindings[0].axis);
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  for (const double alpha : {0.3, 300.0}) {  // wide and nearest-neighbour weights
    tsm::Metric metric = tsm::test::one_piece_metric(set.query_names, 3, m, alpha);
    metric.bindings = bindings;
    for (const double yaw : {0.37, -0.8, 1.3}) {
      const Eigen::Vector3d query(0.55, 0, yaw);
      const tsm::BlendResult bound = tsm::blend(set, metric, query, 0.01);
      const Quat end = last_orientation(bound.trajectory);
      // the DMP's start response h(1) is not exactly 0: the goal is reached to its size
      CHECK(tsm::quaternion::geodesic_angle(end, quat(task.target_rotation(yaw))) < 1e-4);
      for (Eigen::Index k = 0; k < bound.trajectory.samples(); ++k)
        CHECK(std::fabs(bound.trajectory.y.row(k).tail<4>().norm() - 1) < 1e-12);
      // The start is the blend's own: the home pose.
      const Quat start(bound.trajectory.y(0, 3), bound.trajectory.y(0, 4), bound.trajectory.y(0, 5), bound.trajectory.y(0, 6));
      CHECK(tsm::quaternion::geodesic_angle(start, quat(tsm::lwr::forward(tsm::lwr::home()).rotation)) < 1e-3);
    }
  }
  // Without the binding, nearest-neighbour weights end at a demonstration's yaw.
  const tsm::Metric unbound = tsm::test::one_piece_metric(set.query_names, 3, m, 300.0);
  const Quat end = last_orientation(tsm::blend(set, unbound, Eigen::Vector3d(0.55, 0, 0.8), 0.01).trajectory);
  CHECK(tsm::quaternion::geodesic_angle(end, quat(task.target_rotation(1.0))) < 1e-2);
}

TEST_CASE("the band of a pose blend: one angle for the tool, which closes at the bound goal and opens off it",
          "[metric][bindings][angle][band]") {
  // metric/band.hpp: an orientation group's band is sqrt(sd_rx^2 + sd_ry^2 + sd_rz^2)
  // in radians, on the samples the leave-one-out compares, where the bound goal's own
  // term is removed: at the end the band is the DMP fit's alone, and it is wider
  // midway, where the tool turns between the demonstrations' different yaws.
  const tsm::DmpSet set = place_set();
  tsm::Metric metric = tsm::test::one_piece_metric(set.query_names, 3, Eigen::Matrix3d::Identity(), 1.0);
  tsm::add_binding(set, {"yaw", "tool", tsm::QueryBinding::To::goal}, metric.bindings);
  tsm::calibrate_bands(set, metric);
  tsm::BlendOptions options;
  options.uncertainty = true;
  const tsm::BlendResult r = tsm::blend(set, metric, Eigen::Vector3d(0.55, 0, 0.4), 0.01, options);
  REQUIRE(r.band_names == std::vector<std::string>{"x_sd", "y_sd", "z_sd", "tool_sd"});
  REQUIRE(r.band.allFinite());
  const Eigen::Index last = r.band.rows() - 1;
  const double fit = std::sqrt(tsm::fit_variance(set).tail(3).sum());
  CHECK(r.band(last, 3) < 2 * fit + 1e-6);
  CHECK(r.band(last / 2, 3) > 2 * r.band(last, 3));
}

TEST_CASE("an angle binding is refused on a row, without the data's axis, or where the set has no such group",
          "[metric][bindings][angle]") {
  const tsm::DmpSet set = place_set();
  std::vector<tsm::QueryBinding> bindings;
  CHECK_THROWS_WITH(tsm::add_binding(set, {"yaw", "tool.rz", tsm::QueryBinding::To::goal}, bindings),
                    Catch::Contains("\"tool.rz\" is a row of the orientation group \"tool\": bind the group itself"));
  CHECK_THROWS_WITH(tsm::add_binding(set, {"x", "tool", tsm::QueryBinding::To::goal}, bindings),
                    Catch::Contains("the goal of the orientation group \"tool\" cannot be bound to \"x\""));
  tsm::QueryBinding b{"yaw", "x", tsm::QueryBinding::To::goal};
  b.axis = tsm::AxisBinding{};
  CHECK_THROWS_WITH(tsm::add_binding(set, b, bindings), Catch::Contains("is not an orientation group"));
  CHECK(bindings.empty());
}

TEST_CASE("a metric file carries an angle binding's axis and orientation at zero, and refuses them off unit",
          "[metric][bindings][angle][formats]") {
  const tsm::DmpSet set = place_set();
  tsm::RecordedMetric metric;
  static_cast<tsm::Metric&>(metric) = tsm::test::one_piece_metric(set.query_names, 3, Eigen::Matrix3d::Identity(), 1.0);
  tsm::add_binding(set, {"yaw", "tool", tsm::QueryBinding::To::goal}, metric.bindings);
  const std::string text = tsm::to_json_text(tsm::metric_to_json(metric));
  const tsm::RecordedMetric back = tsm::metric_from_document(tsm::parse_json_document(text, "m.json"));
  REQUIRE(back.bindings.size() == 1);
  REQUIRE(back.bindings[0].axis);
  CHECK((back.bindings[0].axis->axis - metric.bindings[0].axis->axis).norm() < 1e-15);
  CHECK((back.bindings[0].axis->at_zero - metric.bindings[0].axis->at_zero).norm() < 1e-15);
  std::string bad = text;
  bad.replace(bad.find("\"axis\": ["), 9, "\"axis\": [2, ");
  CHECK_THROWS_WITH(tsm::metric_from_document(tsm::parse_json_document(bad, "m.json")), Catch::Contains("m.json:25: `bindings[0].axis`: expected the axis as 3 numbers"));
}

TEST_CASE("under an angle binding, Blender::step allocates nothing, also when the yaw changes every step",
          "[metric][bindings][angle][alloc]") {
  TSM_REQUIRE_ALLOCATION_COUNTING();
  const tsm::DmpSet set = place_set();
  tsm::Metric metric = tsm::test::one_piece_metric(set.query_names, 3, Eigen::Matrix3d::Identity(), 1.0);
  tsm::add_binding(set, {"yaw", "tool", tsm::QueryBinding::To::goal}, metric.bindings);
  tsm::Blender blender(set, metric, Eigen::Vector3d(0.55, 0, 0.2), {});
  Eigen::VectorXd y(blender.dofs());
  Eigen::Vector3d q(0.55, 0, 0.2);
  const std::size_t allocations = tsm::test::allocations_during([&] {
    for (int k = 0; k <= 3000; ++k) {
      q(2) = 0.2 + 1e-4 * k;
      blender.step(k * 1e-3, q, y);
    }
  });
  CHECK(allocations == 0);
  CHECK(std::fabs(y.tail<4>().norm() - 1) < 1e-12);
}

namespace {
// The place demonstrations with the query (x, y, qw, qx, qy, qz): the target's
// orientation as a quaternion, negated in every other demonstration (as a tracker
// might write it).
tsm::DmpSet quaternion_set() {
  tsm::PlaceTask task;
  task.grid = {{0.5, 0.6}, {0.0}, {-1.0, 0.0, 1.0}};
  tsm::Dataset data;
  data.query_names = {"x", "y", "qw", "qx", "qy", "qz"};
  data.dof_names = task.dof_names();
  data.orientations = task.orientations();
  int k = 0;
  for (const tsm::GeneratedDemo& g : task.demonstrations(1)) {
    tsm::Demonstration d;
    d.id = g.entry.id;
    const Quat o = (k++ % 2 ? -1.0 : 1.0) * quat(task.target_rotation(g.entry.query(2)));
    d.query.resize(6);
    d.query << g.entry.query(0), g.entry.query(1), o(0), o(1), o(2), o(3);
    d.trajectory = g.trajectory;
    data.demos.push_back(d);
  }
  return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
}
}  // namespace

TEST_CASE("four query variables that are the goal's quaternion are bound to it, whatever their signs",
          "[metric][bindings][angle]") {
  const tsm::DmpSet set = quaternion_set();
  const tsm::PlaceTask task;
  const std::vector<tsm::QueryBinding> found = tsm::detect_bindings(set, tsm::normalized_rollouts(set, 101));
  REQUIRE(found.size() == 2);
  CHECK(found[1].dof == "tool");
  REQUIRE(found[1].quaternion);
  CHECK(*found[1].quaternion == std::array<std::string, 4>{"qw", "qx", "qy", "qz"});
  CHECK(tsm::describe_binding(found[1]) == "query qw bound to the goal of tool as the quaternion (qw, qx, qy, qz)");
  tsm::Metric metric = tsm::test::one_piece_metric(set.query_names, 3, Eigen::MatrixXd::Identity(6, 6), 300.0);
  metric.bindings = found;
  for (const double sign : {1.0, -1.0}) {
    const Quat o = sign * quat(task.target_rotation(0.45));
    Eigen::VectorXd query(6);
    query << 0.55, 0, o(0), o(1), o(2), o(3);
    const Quat end = last_orientation(tsm::blend(set, metric, query, 0.01).trajectory);
    CHECK(tsm::quaternion::geodesic_angle(end, o) < 1e-4);
  }
  // A quaternion query of the wrong size is refused when blending; a query that is not
  // the goal is refused when given.
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  CHECK_THROWS_WITH(tsm::blend(set, metric, zero, 0.01), Catch::Contains("|q| = 0: expected a unit quaternion"));
  std::vector<tsm::QueryBinding> given;
  tsm::QueryBinding wrong{"", "tool", tsm::QueryBinding::To::goal};
  wrong.quaternion = std::array<std::string, 4>{"qw", "qy", "qx", "qz"};
  CHECK_THROWS_WITH(tsm::add_binding(set, wrong, given), Catch::Contains("cannot be bound to the quaternion qw/qy/qx/qz"));
  // and a metric file carries it
  tsm::RecordedMetric recorded;
  static_cast<tsm::Metric&>(recorded) = metric;
  const tsm::RecordedMetric back =
      tsm::metric_from_document(tsm::parse_json_document(tsm::to_json_text(tsm::metric_to_json(recorded)), "m.json"));
  REQUIRE(back.bindings.size() == 2);
  CHECK(back.bindings[1].quaternion == found[1].quaternion);
}
