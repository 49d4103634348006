// SPDX-License-Identifier: BSD-3-Clause
// segment/recordings: a synthetic recording whose rests and speed minima are known.
#include <catch2/catch.hpp>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/segment/recordings.hpp"

namespace {
constexpr double dt = 0.01;  // 100 Hz

// The speed of the synthetic hand (m/s): at rest on [0, 1), [3, 4) and [6.5, 8]; at
// 1 m/s in between, but for two symmetric dips, to 0.2 m/s at t = 2 and to 0.1 m/s
// at t = 5.25 (each 0.3 s either side).
double speed_at(double t) {
  if (t < 1 || (t >= 3 && t < 4) || t >= 6.5) return 0;
  auto dip = [&](double centre, double low) {
    const double d = std::fabs(t - centre);
    return d < 0.3 ? low + (1 - low) * d / 0.3 : 1.0;
  };
  return std::min(dip(2.0, 0.2), dip(5.25, 0.1));
}

// The path: along x in the first movement, along y in the second, 2 DOFs more at 0.
tsm::Trajectory synthetic(double time_scale = 1) {
  tsm::Trajectory tr;
  tr.dof_names = {"x", "y", "z"};
  const auto n = static_cast<Eigen::Index>(std::lround(8 / dt)) + 1;
  tr.t.resize(n);
  tr.y = Eigen::MatrixXd::Zero(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    tr.t(k) = time_scale * t;
    if (k == 0) continue;
    const double step = 0.5 * (speed_at(t - dt) + speed_at(t)) * dt;  // trapezoid rule
    tr.y.row(k) = tr.y.row(k - 1);
    tr.y(k, t < 3.5 ? 0 : 1) += step;
  }
  return tr;
}

// z with Phi(z) = p, by bisection on the normal CDF Phi(z) = erfc(-z / sqrt 2) / 2.
double normal_quantile(double p) {
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

TEST_CASE("rests and speed minima of a synthetic recording, to one sample period", "[segment][recordings]") {
  const tsm::Trajectory tr = synthetic();
  SECTION("without smoothing: at the rests' own ends and at the dips' centres") {
    tsm::CutOptions o;
    o.smoothing = 0;
    const tsm::RecordingCut cut = tsm::cut_recording("synthetic", tr, o);
    CHECK(cut.high_speed == Approx(1).margin(1e-9));
    REQUIRE(cut.boundaries.size() == 6);
    const double expected[] = {1, 2, 3, 4, 5.25, 6.5};
    const tsm::BoundaryKind kinds[] = {tsm::BoundaryKind::rest_end,  tsm::BoundaryKind::speed_minimum,
                                       tsm::BoundaryKind::rest_start, tsm::BoundaryKind::rest_end,
                                       tsm::BoundaryKind::speed_minimum, tsm::BoundaryKind::rest_start};
    for (int k = 0; k < 6; ++k) {
      INFO("boundary " << k << " at " << cut.boundaries[static_cast<std::size_t>(k)].t);
      CHECK(std::fabs(cut.boundaries[static_cast<std::size_t>(k)].t - expected[k]) <= dt * (1 + 1e-9));
      CHECK(cut.boundaries[static_cast<std::size_t>(k)].kind == kinds[k]);
    }
    CHECK(cut.rest == std::vector<bool>{true, false, false, true, false, false, true});
    CHECK(cut.boundaries[1].speed == Approx(0.2).margin(0.02));
    CHECK(cut.boundaries[1].measure == Approx(0.8).margin(0.02));  // the rise to 1 m/s, of v_high
    CHECK(cut.boundaries[2].measure == Approx(1).margin(2 * dt));  // the rest's duration: its samples at speed 0
  }
  SECTION("with the default smoothing: where the smoothed speed v Phi((t - t_e) / sigma) crosses the rest fraction") {
    const tsm::CutOptions o;
    const tsm::RecordingCut cut = tsm::cut_recording("synthetic", tr, o);
    REQUIRE(cut.boundaries.size() == 6);
    const double shift = -o.smoothing * normal_quantile(o.rest_fraction);  // 1.55 sigma
    const double expected[] = {1 - shift, 2, 3 + shift, 4 - shift, 5.25, 6.5 + shift};
    for (int k = 0; k < 6; ++k) CHECK(std::fabs(cut.boundaries[static_cast<std::size_t>(k)].t - expected[k]) <= dt * (1 + 1e-9));
  }
}

TEST_CASE("labels: the same sub-task alike in a slower recording; bad settings and inputs", "[segment][recordings]") {
  tsm::Dataset data;
  data.dof_names = {"x", "y", "z"};
  data.demos.push_back({"normal", {}, "", synthetic()});
  data.demos.push_back({"slower", {}, "", synthetic(1.3)});
  const tsm::RecordingSegmentation s = tsm::segment_recordings(data);
  REQUIRE(s.demos.size() == 2);
  CHECK(s.demos[0].labels == std::vector<int>{0, 1, 2, 3, 4, 5, 6});
  CHECK(s.demos[1].labels == s.demos[0].labels);
  REQUIRE(s.demos[1].boundaries.size() == 6);
  CHECK(std::fabs(s.demos[1].boundaries[1].t - 1.3 * 2) <= 1.3 * dt);  // times are the recording's own
  tsm::CutOptions bad;
  bad.rest_fraction = 1.5;
  CHECK_THROWS_AS(tsm::cut_recording("x", synthetic(), bad), tsm::UsageError);
  CHECK_THROWS_AS(tsm::segment_recordings(tsm::Dataset{}), tsm::UsageError);
  tsm::Trajectory two = synthetic();
  two.t.conservativeResize(2);
  two.y.conservativeResize(2, 3);
  CHECK_THROWS_WITH(tsm::cut_recording("x", two, {}), Catch::Contains("expected at least 3"));
}
