// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/blend/blender.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/io/errors.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/metric/mds.hpp"

namespace {
// A LASA-like set: planar strokes of 1 s from a start point (the query, x0 y0) to
// (0, 0), each with its own bend; and a third query variable unrelated to the path.
tsm::DmpSet strokes(double query_noise = 0) {
  tsm::Dataset data;
  data.query_names = {"x0", "y0", "c"};
  data.dof_names = {"x", "y"};
  for (int i = 0; i < 9; ++i) {
    const double x0 = -40 + 7.0 * (i % 3) + 1.3 * i, y0 = -5 + 6.0 * (i / 3) - 0.7 * (i % 2), bend = 3 + 2.5 * std::sin(i);
    tsm::Demonstration d;
    d.id = "d" + std::to_string(i);
    d.query = Eigen::Vector3d(x0 + query_noise * (i % 2 ? 1 : -1), y0, 0.1 * i);
    d.trajectory.dof_names = data.dof_names;
    d.trajectory.t = Eigen::VectorXd::LinSpaced(301, 0, 1);
    d.trajectory.y.resize(301, 2);
    for (int k = 0; k < 301; ++k) {
      const double s = d.trajectory.t(k), u = s * s * (3 - 2 * s);  // smoothstep: at rest at both ends
      d.trajectory.y(k, 0) = x0 * (1 - u) + bend * std::sin(M_PI * u);
      d.trajectory.y(k, 1) = y0 * (1 - u) + 0.5 * bend * std::sin(2 * M_PI * u);
    }
    data.demos.push_back(d);
  }
  return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
}
}  // namespace

TEST_CASE("detect_bindings finds a query that is the start point, and nothing else", "[metric][bindings]") {
  const tsm::DmpSet set = strokes();
  const std::vector<tsm::QueryBinding> b = tsm::detect_bindings(set, tsm::normalized_rollouts(set, 101));
  REQUIRE(b.size() == 2);
  CHECK(b[0].query == "x0");
  CHECK(b[0].dof == "x");
  CHECK(b[0].to == tsm::QueryBinding::To::start);
  CHECK(b[1].query == "y0");
  CHECK(b[1].dof == "y");
  // 1 mm off in x0 against a motion of about 40 mm in x: 2.5 % of it, above 1 %.
  const tsm::DmpSet shifted = strokes(1.0);
  const std::vector<tsm::QueryBinding> off = tsm::detect_bindings(shifted, tsm::normalized_rollouts(shifted, 101));
  REQUIRE(off.size() == 1);
  CHECK(off[0].query == "y0");
  // The goals are all (0, 0), a constant: nothing binds to them.
  for (const tsm::QueryBinding& x : b) CHECK(x.to == tsm::QueryBinding::To::start);
}

TEST_CASE("add_binding refuses unknown names and a DOF bound twice", "[metric][bindings]") {
  const tsm::DmpSet set = strokes();
  std::vector<tsm::QueryBinding> b;
  tsm::add_binding(set, {"x0", "x", tsm::QueryBinding::To::start}, b);
  CHECK_THROWS_AS(tsm::add_binding(set, {"x0", "z", tsm::QueryBinding::To::start}, b), tsm::UsageError);
  CHECK_THROWS_AS(tsm::add_binding(set, {"q", "y", tsm::QueryBinding::To::start}, b), tsm::UsageError);
  CHECK_THROWS_AS(tsm::add_binding(set, {"y0", "x", tsm::QueryBinding::To::start}, b), tsm::UsageError);
  tsm::add_binding(set, {"y0", "x", tsm::QueryBinding::To::goal}, b);
  CHECK(b.size() == 2);
}

TEST_CASE("with bindings the leave-one-out cost is the error of the bound blend of the others", "[metric][bindings]") {
  const tsm::DmpSet set = strokes();
  tsm::Metric metric;
  metric.query_names = set.query_names;
  metric.duration = 1;
  tsm::MetricPiece piece;
  piece.t_begin = 0;
  piece.t_end = 1;
  piece.M = Eigen::Vector3d(1, 1, 0).asDiagonal();
  piece.M /= piece.M.trace();
  piece.alpha = 0.02;
  metric.pieces = {piece};
  metric.bindings = tsm::detect_bindings(set, tsm::normalized_rollouts(set, 101));
  REQUIRE(metric.bindings.size() == 2);

  const std::size_t nodes = 101;  // the blender's grid: 10 ms over 1 s
  const tsm::LeaveOneOut loo(set, tsm::loo_rollouts(set, nodes, metric.bindings), 1.0);
  const tsm::LeaveOneOut unbound(set, tsm::normalized_rollouts(set, nodes), 1.0);
  const tsm::NormalizedRollouts truth = tsm::normalized_rollouts(set, nodes);
  // Written out: each held-out stroke blended from the others by the Blender, which
  // applies the bindings itself, against its own rollout at the grid nodes.
  double sum = 0;
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    tsm::DmpSet others = set;
    others.dmps.erase(others.dmps.begin() + i);
    tsm::Blender blender(others, metric, set.dmps[static_cast<std::size_t>(i)].query);
    Eigen::VectorXd y(2);
    for (std::size_t j = 0; j < nodes; ++j) {
      blender.step(static_cast<double>(j) / static_cast<double>(nodes - 1), set.dmps[static_cast<std::size_t>(i)].query, y);
      sum += (y - truth.node_positions(j).col(i)).squaredNorm();
    }
  }
  const double written_out = sum / static_cast<double>(n * static_cast<Eigen::Index>(nodes) * 2);
  CHECK(loo.cost(metric) == Approx(written_out).epsilon(1e-6));
  // The bindings help here, though the DMP's start adaptation fades within the first
  // fifth of the movement and these strokes' start offsets over all of it (8.3 without, 4.6 with).
  tsm::Metric plain = metric;
  plain.bindings.clear();
  CHECK(unbound.cost(plain) > 1.5 * loo.cost(metric));
}

TEST_CASE("metric-init writes the detected bindings, and none when told so", "[metric][bindings]") {
  const tsm::DmpSet set = strokes();
  tsm::MetricInitOptions o;
  o.kernel = tsm::Kernel::gaussian;
  tsm::MetricInitReport report;
  const tsm::Metric m = tsm::init_metric(set, o, &report);
  CHECK(m.bindings.size() == 2);
  CHECK(report.bindings_detected);
  o.bindings.emplace();
  const tsm::Metric none = tsm::init_metric(set, o, &report);
  CHECK(none.bindings.empty());
  CHECK_FALSE(report.bindings_detected);
}
