// SPDX-License-Identifier: BSD-3-Clause
// Numerical edge cases of blending: a metric with a zero eigenvalue, a single
// demonstration, two demonstrations with the same query, demonstrations one sample
// longer or shorter than the others. (A constant trajectory's fit: dmp/test_fit.cpp.)
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/blend/blend.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/rollout.hpp"

namespace {
tsm::Demonstration demo(const std::string& id, double q, int samples, double scale) {
  tsm::Demonstration d;
  d.id = id;
  d.query = Eigen::VectorXd::Constant(1, q);
  d.trajectory.dof_names = {"y"};
  d.trajectory.t = Eigen::VectorXd::LinSpaced(samples, 0, 2);
  d.trajectory.y = (scale * (d.trajectory.t.array() * 1.5).sin()).matrix();
  return d;
}
tsm::DmpSet fit(const std::vector<tsm::Demonstration>& demos, int queries = 1) {
  tsm::Dataset ds;
  ds.dof_names = {"y"};
  for (int k = 0; k < queries; ++k) ds.query_names.push_back("q" + std::to_string(k));
  ds.demos = demos;
  tsm::Formulation f;
  f.basis_count = 30;
  return tsm::fit_dmp_set(f, 1e-9, ds);
}
tsm::Metric metric(const Eigen::MatrixXd& m, double alpha, std::size_t queries = 1) {
  tsm::Metric out;
  for (std::size_t k = 0; k < queries; ++k) out.query_names.push_back("q" + std::to_string(k));
  out.duration = 2;
  tsm::MetricPiece p;
  p.t_begin = 0;
  p.t_end = 2;
  p.M = m;
  p.alpha = alpha;
  out.pieces = {p};
  return out;
}
}  // namespace

TEST_CASE("a single demonstration blends to itself", "[blend][edge]") {
  const tsm::DmpSet set = fit({demo("a", 1, 201, 2)});
  const tsm::BlendResult r = tsm::blend(set, metric(Eigen::MatrixXd::Identity(1, 1), 1), Eigen::VectorXd::Constant(1, 7), 0.01);
  const Eigen::MatrixXd own = tsm::rollout_positions(set.formulation, set.dmps[0], {}, r.trajectory.t);
  CHECK((r.trajectory.y - own).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((r.weights.array() == 1.0).all());
}

TEST_CASE("two demonstrations with the same query share the weight", "[blend][edge]") {
  const tsm::DmpSet set = fit({demo("a", 1, 201, 2), demo("b", 1, 201, 3), demo("c", 4, 201, 1)});
  const tsm::BlendResult r = tsm::blend(set, metric(Eigen::MatrixXd::Identity(1, 1), 1), Eigen::VectorXd::Constant(1, 1), 0.01);
  CHECK(r.weights(0, 0) == Approx(r.weights(0, 1)));
  CHECK(r.trajectory.y.allFinite());
}

TEST_CASE("a metric with a zero eigenvalue ignores that query direction", "[blend][edge]") {
  tsm::Demonstration a = demo("a", 0, 201, 1), b = demo("b", 0, 201, 3);
  a.query = Eigen::Vector2d(0, 0);
  b.query = Eigen::Vector2d(1, 50);
  const tsm::DmpSet set = fit({a, b}, 2);
  Eigen::Matrix2d m;
  m << 1, 0, 0, 0;  // the second query variable does not matter
  const tsm::BlendResult r1 = tsm::blend(set, metric(m, 1, 2), Eigen::Vector2d(0.5, -300), 0.01);
  const tsm::BlendResult r2 = tsm::blend(set, metric(m, 1, 2), Eigen::Vector2d(0.5, 300), 0.01);
  CHECK(r1.weights(0, 0) == Approx(0.5));
  CHECK((r1.trajectory.y - r2.trajectory.y).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("demonstrations one sample longer or shorter blend in normalized time", "[blend][edge]") {
  const tsm::DmpSet set = fit({demo("a", 0, 200, 1), demo("b", 1, 201, 1), demo("c", 2, 202, 1)});
  const tsm::BlendResult r = tsm::blend(set, metric(Eigen::MatrixXd::Identity(1, 1), 1), Eigen::VectorXd::Constant(1, 1), 0.01);
  // The same shape sampled three ways: the blend is that shape.
  for (Eigen::Index k = 0; k < r.trajectory.samples(); ++k)
    REQUIRE(r.trajectory.y(k, 0) == Approx(std::sin(1.5 * r.trajectory.t(k))).margin(2e-3));
}

