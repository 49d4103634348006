// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>

#include <Eigen/Geometry>

#include "tsm/formats/metric_io.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/metric/metric_init.hpp"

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

// Each demonstration blended from the others at its own query by the Blender (which
// applies the metric's bindings itself), against its own rollout at `nodes` nodes of
// normalized time over 1 s: the mean squared error over nodes, DOFs and demonstrations.
double blended_from_the_others(const tsm::DmpSet& set, const tsm::Metric& metric, std::size_t nodes) {
  const tsm::NormalizedRollouts truth = tsm::normalized_rollouts(set, nodes);
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  const auto dofs = static_cast<Eigen::Index>(set.dof_names.size());
  double sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    tsm::DmpSet others = set;
    others.dmps.erase(others.dmps.begin() + i);
    const Eigen::VectorXd& query = set.dmps[static_cast<std::size_t>(i)].query;
    tsm::Blender blender(others, metric, query);
    Eigen::VectorXd y(dofs);
    for (std::size_t j = 0; j < nodes; ++j) {
      blender.step(static_cast<double>(j) / static_cast<double>(nodes - 1), query, y);
      sum += (y - truth.node_positions(j).col(i)).squaredNorm();
    }
  }
  return sum / static_cast<double>(n * static_cast<Eigen::Index>(nodes) * dofs);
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
  // Written out: each held-out stroke blended from the others by the Blender, which
  // applies the bindings itself, against its own rollout at the grid nodes.
  const double written_out = blended_from_the_others(set, metric, nodes);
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
  const tsm::RecordedMetric m = tsm::init_metric(set, o, &report);
  CHECK(m.bindings.size() == 2);
  CHECK(report.bindings_detected);
  o.bindings.emplace();
  const tsm::RecordedMetric none = tsm::init_metric(set, o, &report);
  CHECK(none.bindings.empty());
  CHECK_FALSE(report.bindings_detected);
}

namespace {
// One planar stroke to (0, 0), rotated and scaled about the goal onto each start:
// the similarity transport's own model, which it must reproduce exactly.
tsm::DmpSet turned_strokes() {
  tsm::Dataset data;
  data.query_names = {"x0", "y0"};
  data.dof_names = {"x", "y"};
  for (int i = 0; i < 6; ++i) {
    const double angle = 0.35 * i - 0.6, scale = 30 + 4.0 * (i % 3);
    const Eigen::Matrix2d turn = scale * Eigen::Rotation2Dd(angle).toRotationMatrix();
    tsm::Demonstration d;
    d.id = "d" + std::to_string(i);
    d.trajectory.dof_names = data.dof_names;
    d.trajectory.t = Eigen::VectorXd::LinSpaced(301, 0, 1);
    d.trajectory.y.resize(301, 2);
    for (int k = 0; k < 301; ++k) {
      const double s = d.trajectory.t(k), u = s * s * (3 - 2 * s);
      const Eigen::Vector2d base(1 - u, 0.4 * std::sin(M_PI * u));  // from (1, 0) to the goal
      d.trajectory.y.row(k) = (turn * base).transpose();
    }
    d.query = d.trajectory.y.row(0).transpose();
    data.demos.push_back(d);
  }
  return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
}

tsm::Metric gaussian_metric(const tsm::DmpSet& set, double alpha) {
  tsm::Metric metric;
  metric.query_names = set.query_names;
  metric.duration = 1;
  tsm::MetricPiece piece;
  piece.M = Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(set.query_names.size()),
                                      static_cast<Eigen::Index>(set.query_names.size()));
  piece.M(piece.M.rows() - 1, piece.M.rows() - 1) = set.query_names.size() > 2 ? 0 : 1;
  piece.M /= piece.M.trace();
  piece.alpha = alpha;
  metric.pieces = {piece};
  metric.bindings = tsm::detect_bindings(set, tsm::normalized_rollouts(set, 101));
  return metric;
}

void use_similarity(tsm::Metric& metric) {
  for (tsm::QueryBinding& b : metric.bindings) b.transport = tsm::QueryBinding::Transport::similarity;
}
}  // namespace

TEST_CASE("scaled_rotation takes one vector onto another in 1, 2 and 3 dimensions", "[metric][bindings]") {
  for (const auto& [from, to] : std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>{
           {Eigen::VectorXd::Constant(1, -2.0), Eigen::VectorXd::Constant(1, 3.0)},
           {Eigen::Vector2d(1, 2), Eigen::Vector2d(-3, 0.5)},
           {Eigen::Vector2d(1, 0), Eigen::Vector2d(-2, 0)},  // half a turn: fine in the plane
           {Eigen::Vector3d(1, 2, -1), Eigen::Vector3d(0.3, -1, 2)}}) {
    const Eigen::MatrixXd s = tsm::scaled_rotation(from, to);
    CHECK((s * from - to).norm() < 1e-12 * to.norm());
    // A rotation times |to| / |from|: S^T S = (|to| / |from|)^2 I, det > 0.
    const double k = to.norm() / from.norm();
    const auto n = from.size();
    CHECK((s.transpose() * s - k * k * Eigen::MatrixXd::Identity(n, n)).norm() < 1e-12 * k * k);
    if (n > 1) CHECK(s.determinant() > 0);  // (in 1-D a sign change is the only turn)
  }
  // In the plane: (to) / (from) as complex numbers, applied to any vector.
  const Eigen::Vector2d a(1, 2), b(-3, 0.5), x(0.7, -1.1);
  const std::complex<double> z = std::complex<double>(b(0), b(1)) / std::complex<double>(a(0), a(1)) *
                                 std::complex<double>(x(0), x(1));
  const Eigen::Vector2d sx = tsm::scaled_rotation(a, b) * x;
  CHECK(sx(0) == Approx(z.real()));
  CHECK(sx(1) == Approx(z.imag()));
  // In 3-D a vector normal to the plane of the two is only scaled.
  const Eigen::Vector3d p(1, 0, 0), q(0, 2, 0);
  CHECK((tsm::scaled_rotation(p, q) * Eigen::Vector3d(0, 0, 1) - Eigen::Vector3d(0, 0, 2)).norm() < 1e-12);
  CHECK_THROWS_AS(tsm::scaled_rotation(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0)), tsm::UsageError);
  CHECK_THROWS_AS(tsm::scaled_rotation(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)), tsm::UsageError);
}

TEST_CASE("the similarity transport reproduces a stroke turned and scaled onto a new start", "[metric][bindings]") {
  const tsm::DmpSet set = turned_strokes();
  tsm::Metric metric = gaussian_metric(set, 0.5);
  REQUIRE(metric.bindings.size() == 2);
  REQUIRE(tsm::similarity_applies(set, metric.bindings));
  use_similarity(metric);
  // A start between the demonstrations' and one outside them: the blend is the stroke
  // turned onto it, whatever the weights (written out from the stroke's formula: the
  // DMPs' rollouts are the fitted trajectories to 1e-4 of the motion).
  for (const Eigen::Vector2d& start : {Eigen::Vector2d(25, 10), Eigen::Vector2d(-5, -40)}) {
    const Eigen::Matrix2d turn = tsm::scaled_rotation(Eigen::Vector2d(1, 0), start);
    tsm::Blender blender(set, metric, start);
    Eigen::VectorXd y(2);
    double worst = 0;
    for (int k = 0; k <= 100; ++k) {
      const double s = k / 100.0, u = s * s * (3 - 2 * s);
      blender.step(s * blender.duration(), start, y);
      worst = std::max(worst, (y - turn * Eigen::Vector2d(1 - u, 0.4 * std::sin(M_PI * u))).norm());
    }
    CHECK(worst < 1e-3 * start.norm());
  }
  // Its leave-one-out sees that: every stroke is its neighbours' turned, and the
  // offset transport's leave-one-out is far from it.
  const tsm::LeaveOneOut similar(set, tsm::loo_rollouts(set, 101, metric.bindings), 1.0);
  tsm::Metric offset = metric;
  for (tsm::QueryBinding& b : offset.bindings) b.transport = tsm::QueryBinding::Transport::offset;
  const tsm::LeaveOneOut offsets(set, tsm::loo_rollouts(set, 101, offset.bindings), 1.0);
  CHECK(similar.cost(metric) < 1e-6 * offsets.cost(offset));
}

TEST_CASE("with the similarity transport the leave-one-out is the error of the turned blend of the others",
          "[metric][bindings]") {
  tsm::DmpSet set = strokes();
  // Start-bound in both DOFs only: the third query variable goes.
  set.query_names = {"x0", "y0"};
  for (tsm::Dmp& d : set.dmps) d.query = Eigen::VectorXd(d.query.head(2));
  tsm::Metric metric = gaussian_metric(set, 0.02);
  REQUIRE(metric.bindings.size() == 2);
  use_similarity(metric);
  const std::size_t nodes = 101;
  const tsm::LeaveOneOut loo(set, tsm::loo_rollouts(set, nodes, metric.bindings), 1.0);
  // The goals are all (0, 0), so the frame of the others is the set's.
  const double written_out = blended_from_the_others(set, metric, nodes);
  // The leave-one-out turns each held-out stroke's DMP start onto the frame, the
  // Blender its query, the recorded start: they differ by the fit's smoothing of the
  // first sample, which the turn scales with the whole stroke (6e-6 of the cost here;
  // with the DMP starts as queries 6e-7, the fitted goals' spread about the frame's
  // centre; under the offset transport, where only h(s) carries the start, 1e-6).
  CHECK(loo.cost(metric) == Approx(written_out).epsilon(2e-5));
  // Both forms, and the gradient by central differences in both.
  const tsm::LeaveOneOut factor(set, tsm::loo_rollouts(set, nodes, metric.bindings), 1.0, tsm::LeaveOneOut::Form::factor);
  CHECK(factor.cost(metric) == Approx(loo.cost(metric)).epsilon(1e-9));
  for (const tsm::LeaveOneOut* form : {&loo, &factor})
    for (const tsm::Kernel kernel : {tsm::Kernel::gaussian, tsm::Kernel::local_linear}) {
      const tsm::LeaveOneOut::Piece piece = form->prepare(0, 1);
      const tsm::LooWeighting weighting{kernel, 0.01, std::nullopt};
      const Eigen::MatrixXd A = metric.pieces[0].alpha * metric.pieces[0].M;
      Eigen::MatrixXd g = Eigen::MatrixXd::Zero(2, 2);
      form->squared_error(piece, A, &g, nullptr, false, weighting);
      for (Eigen::Index r = 0; r < 2; ++r)
        for (Eigen::Index c = 0; c <= r; ++c) {
          const double h = 1e-6 * A.norm();
          Eigen::MatrixXd e = Eigen::MatrixXd::Zero(2, 2);
          e(r, c) = e(c, r) = h;
          const double fd = (form->squared_error(piece, A + e, nullptr, nullptr, false, weighting) -
                             form->squared_error(piece, A - e, nullptr, nullptr, false, weighting)) /
                            (2 * h);
          CHECK((r == c ? g(r, c) : g(r, c) + g(c, r)) == Approx(fd).epsilon(1e-4));
        }
    }
}

TEST_CASE("metric-init takes the similarity transport where every start is bound, offset elsewhere",
          "[metric][bindings]") {
  tsm::MetricInitOptions o;
  o.kernel = tsm::Kernel::gaussian;
  const tsm::RecordedMetric turned = tsm::init_metric(turned_strokes(), o);
  REQUIRE(turned.bindings.size() == 2);
  for (const tsm::QueryBinding& b : turned.bindings) CHECK(b.transport == tsm::QueryBinding::Transport::similarity);
  // The metric file keeps it, and refuses it on a goal or on some starts only.
  const tsm::RecordedMetric again = tsm::metric_from_document(tsm::parse_json_document(tsm::to_json_text(tsm::metric_to_json(turned)), "m.json"));
  CHECK(again.bindings[1].transport == tsm::QueryBinding::Transport::similarity);
  tsm::Json goal = tsm::metric_to_json(turned);
  goal["bindings"][1]["to"] = "goal";
  CHECK_THROWS(tsm::metric_from_document(tsm::parse_json_document(tsm::to_json_text(goal), "m.json")));
  tsm::Json mixed = tsm::metric_to_json(turned);
  mixed["bindings"][1]["transport"] = "offset";
  CHECK_THROWS(tsm::metric_from_document(tsm::parse_json_document(tsm::to_json_text(mixed), "m.json")));
  o.transport = tsm::QueryBinding::Transport::offset;
  for (const tsm::QueryBinding& b : tsm::init_metric(turned_strokes(), o).bindings)
    CHECK(b.transport == tsm::QueryBinding::Transport::offset);
  // One DOF's start bound only (y0 is not bound): offset, and similarity is refused.
  const tsm::DmpSet set = turned_strokes();
  o.transport.reset();
  o.bindings = std::vector<tsm::QueryBinding>{{"x0", "x", tsm::QueryBinding::To::start}};
  std::string why;
  CHECK_FALSE(tsm::similarity_applies(set, *o.bindings, &why));
  CHECK(why == "the start of \"y\" is not bound");
  CHECK(tsm::init_metric(set, o).bindings[0].transport == tsm::QueryBinding::Transport::offset);
  o.transport = tsm::QueryBinding::Transport::similarity;
  CHECK_THROWS_AS(tsm::init_metric(set, o), tsm::UsageError);
}
