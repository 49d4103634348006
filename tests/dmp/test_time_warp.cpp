// SPDX-License-Identifier: BSD-3-Clause
// Sub-task registration: the piecewise-linear maps against their closed forms, and a
// set whose two demonstrations are one movement g(u) run with different sub-task
// timing, so that in registered time they are the same and a blend at the midpoint
// query is g at the mean timing.
#include <catch2/catch.hpp>
#include <cmath>

#include "support/metrics.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/blend/blend.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/dmp/time_warp.hpp"
#include "tsm/metric/metric.hpp"

namespace {
double g(double u) {
  auto bump = [](double u, double m) { return std::exp(-(u - m) * (u - m) / 0.05); };
  return bump(u, 0.5) - bump(u, 1.5) + 0.5 * bump(u, 2.5);
}

// y(r) = g(u(r)), u through (0, 0), (b1, 1), (b2, 2), (3, 3): sub-task k is g on [k, k + 1].
tsm::Demonstration warped(const std::string& id, double query, double b1, double b2) {
  tsm::Demonstration d;
  d.id = id;
  d.query = Eigen::VectorXd::Constant(1, query);
  d.trajectory.dof_names = {"y"};
  d.trajectory.t = Eigen::VectorXd::LinSpaced(301, 0, 3);
  d.trajectory.y.resize(301, 1);
  Eigen::VectorXd own(4), reg(4);
  own << 0, b1, b2, 3;
  reg << 0, 1, 2, 3;
  for (Eigen::Index k = 0; k < 301; ++k) d.trajectory.y(k, 0) = g(tsm::piecewise_linear(d.trajectory.t(k), own, reg));
  return d;
}
}  // namespace

TEST_CASE("the piecewise-linear map and the common phases are their closed forms", "[dmp][time_warp]") {
  Eigen::VectorXd xs(3), ys(3);
  xs << 0, 1, 3;
  ys << 0, 2, 3;
  CHECK(tsm::piecewise_linear(0.5, xs, ys) == Approx(1.0));
  CHECK(tsm::piecewise_linear(2.0, xs, ys) == Approx(2.5));
  CHECK(tsm::piecewise_linear(-1.0, xs, ys) == 0.0);
  CHECK(tsm::piecewise_linear(5.0, xs, ys) == 3.0);
  Eigen::VectorXd a(2), b(2);
  a << 1, 2;  // tau 4: phases 0.25, 0.5
  b << 3, 4;  // tau 8: phases 0.375, 0.5
  const Eigen::VectorXd p = tsm::common_phases({a, b}, {4.0, 8.0});
  CHECK(p(0) == Approx(0.3125));
  CHECK(p(1) == Approx(0.5));
  CHECK_THROWS_AS(tsm::common_phases({a, Eigen::VectorXd::Ones(1)}, {4.0, 8.0}), tsm::UsageError);
  CHECK_THROWS_AS(tsm::common_phases({a, b}, {4.0, 3.5}), tsm::UsageError);  // 4 s is past 3.5 s
}

TEST_CASE("registered sub-tasks: one movement at two timings fits as one, and blends at the mean timing",
          "[dmp][time_warp][blend]") {
  tsm::Dataset data;
  data.query_names = {"q"};
  data.dof_names = {"y"};
  data.demos = {warped("early", 0.0, 0.8, 2.0), warped("late", 1.0, 1.2, 2.0)};
  tsm::Formulation f;
  const tsm::DmpSet set = tsm::fit_registered_dmp_set(f, 1e-9, data, {Eigen::Vector2d(0.8, 2.0), Eigen::Vector2d(1.2, 2.0)}, {0, 1, 2});
  REQUIRE(set.sub_tasks.phases.size() == 2);
  CHECK(set.sub_tasks.phases(0) == Approx(1.0 / 3));  // (0.8 / 3 + 1.2 / 3) / 2
  CHECK(set.sub_tasks.phases(1) == Approx(2.0 / 3));
  // In registered time both are g (sampled at other times): the same movement there.
  const Eigen::VectorXd uniform = Eigen::VectorXd::LinSpaced(301, 0, 3);
  const Eigen::MatrixXd a = tsm::rollout_positions(set.formulation, set.dmps[0], {}, uniform);
  const Eigen::MatrixXd b = tsm::rollout_positions(set.formulation, set.dmps[1], {}, uniform);
  CHECK((a - b).cwiseAbs().maxCoeff() < 0.02);
  for (Eigen::Index k = 0; k < 301; ++k) CHECK(std::fabs(a(k, 0) - g(uniform(k))) < 0.02);
  // The rollout on its own grid comes back at the demonstration's own sample times.
  for (std::size_t i = 0; i < 2; ++i) {
    const tsm::Trajectory r = tsm::rollout(set, set.dmps[i]);
    REQUIRE(r.t.size() == 301);
    CHECK((r.t - data.demos[i].trajectory.t).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((r.y - data.demos[i].trajectory.y).cwiseAbs().maxCoeff() < 0.02);
    CHECK(set.dmps[i].rmse < 0.005);
  }
  // Equal weights at q = 0.5 (a Gaussian piece, the queries symmetric about it): each
  // sub-task lasts the mean of the two, so the ends are 1, 2, 3 s and y(t) = g(t).
  const tsm::Metric metric = tsm::test::one_piece_metric({"q"}, 3, Eigen::MatrixXd::Identity(1, 1), 1.0);
  const tsm::BlendResult out = tsm::blend(set, metric, Eigen::VectorXd::Constant(1, 0.5), 0.01);
  REQUIRE(out.sub_task_times.size() == 4);
  CHECK(out.sub_task_times(1) == Approx(1.0));
  CHECK(out.sub_task_times(2) == Approx(2.0));
  CHECK(out.sub_task_times(3) == Approx(3.0));
  double registered = 0, own = 0;
  for (Eigen::Index k = 0; k < out.trajectory.t.size(); ++k) {
    const double t = out.trajectory.t(k);
    registered = std::max(registered, std::fabs(out.trajectory.y(k, 0) - g(t)));
    // What blending in each one's own normalized time would give instead.
    own = std::max(own, std::fabs(0.5 * (data.demos[0].trajectory.y(k, 0) + data.demos[1].trajectory.y(k, 0)) - g(t)));
  }
  CHECK(registered < 0.02);
  CHECK(own > 0.2);
}

TEST_CASE("a sub-task's duration that depends on a variable its shape ignores is regressed on that variable",
          "[dmp][time_warp][blend]") {
  // Durations d_1 = 1 + 0.5 b, the shape's metric sees only a: the leave-one-out picks a
  // standardized local-linear fit, which reproduces the linear law exactly.
  tsm::DmpSet set;
  set.formulation.basis_count = 5;
  set.dof_names = {"y"};
  set.query_names = {"a", "b"};
  set.sub_tasks.labels = {0, 1};
  set.sub_tasks.phases = Eigen::VectorXd::Constant(1, 0.5);
  int k = 0;
  for (double a : {0.0, 0.5, 1.0})
    for (double b : {0.0, 0.4, 1.0, 1.6}) {
      tsm::Dmp dmp;
      dmp.id = "d" + std::to_string(k++);
      dmp.query = Eigen::Vector2d(a, b);
      const double first = 1 + 0.5 * b;
      dmp.boundaries = Eigen::VectorXd::Constant(1, first);
      dmp.duration = first + 1;
      dmp.start = Eigen::VectorXd::Zero(1);
      dmp.goal = Eigen::VectorXd::Constant(1, a);
      dmp.start_velocity = Eigen::VectorXd::Zero(1);
      dmp.weights = Eigen::MatrixXd::Zero(1, 5);
      dmp.grid.t = Eigen::VectorXd::LinSpaced(20, 0, dmp.duration);
      set.dmps.push_back(dmp);
    }
  Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
  m(0, 0) = 1;
  const tsm::Metric metric = tsm::test::one_piece_metric({"a", "b"}, 2.9, m, 4.0);
  tsm::Blender blender(set, metric, Eigen::Vector2d(0.3, 0.7));
  REQUIRE(blender.timing_choices().size() == 2);
  CHECK(blender.timing_choices()[0].rfind("standardized local-linear", 0) == 0);
  CHECK(blender.sub_task_times()(1) == Approx(1.35).margin(1e-9));  // 1 + 0.5 * 0.7
  CHECK(blender.duration() == Approx(2.35).margin(1e-9));
}
