// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/segment/recordings.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tsm/base/errors.hpp"
#include "tsm/segment/dtw.hpp"

namespace tsm {

void check(const CutOptions& o) {
  auto fraction = [](double v, const char* what) {
    if (!(v > 0 && v < 1)) throw UsageError(std::string(what) + ": expected a fraction in (0, 1)");
  };
  if (!(o.smoothing >= 0) || !std::isfinite(o.smoothing)) throw UsageError("smoothing: expected seconds >= 0");
  if (!(o.rest_duration > 0) || !std::isfinite(o.rest_duration)) throw UsageError("rest duration: expected seconds > 0");
  fraction(o.high_quantile, "high-speed quantile");
  fraction(o.rest_fraction, "rest fraction");
  fraction(o.minimum_depth, "minimum depth");
  fraction(o.minimum_prominence, "minimum prominence");
}

namespace {

double median_step(const Eigen::VectorXd& t) {
  std::vector<double> steps;
  for (Eigen::Index k = 1; k < t.size(); ++k) steps.push_back(t(k) - t(k - 1));
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  return steps[steps.size() / 2];
}

// Each column of `y` convolved with a Gaussian of `sigma` samples, truncated at 4 sigma
// and renormalized where it runs past either end.
Eigen::MatrixXd gaussian_smooth(const Eigen::MatrixXd& y, double sigma) {
  if (!(sigma > 0)) return y;
  const auto half = static_cast<Eigen::Index>(std::ceil(4 * sigma));
  Eigen::VectorXd kernel(2 * half + 1);
  for (Eigen::Index j = -half; j <= half; ++j)
    kernel(j + half) = std::exp(-0.5 * static_cast<double>(j * j) / (sigma * sigma));
  const Eigen::Index n = y.rows();
  Eigen::MatrixXd out(n, y.cols());
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index lo = std::max<Eigen::Index>(0, k - half), hi = std::min<Eigen::Index>(n - 1, k + half);
    const auto w = kernel.segment(lo - k + half, hi - lo + 1);
    out.row(k) = (w.transpose() * y.middleRows(lo, hi - lo + 1)) / w.sum();
  }
  return out;
}

// The linear-interpolation quantile of `values` (numpy's default).
double quantile(Eigen::VectorXd values, double q) {
  std::sort(values.data(), values.data() + values.size());
  const double at = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<Eigen::Index>(std::floor(at));
  const Eigen::Index hi = std::min<Eigen::Index>(lo + 1, values.size() - 1);
  return values(lo) + (at - static_cast<double>(lo)) * (values(hi) - values(lo));
}

// The rise of v from the minimum at k towards `step` (-1 or +1): the highest v met
// before v falls below v(k), a rest begins or the recording ends.
double rise(const Eigen::VectorXd& v, const std::vector<bool>& moving, Eigen::Index k, int step) {
  double peak = v(k);
  for (Eigen::Index m = k + step; m >= 0 && m < v.size() && moving[static_cast<std::size_t>(m)] && v(m) >= v(k); m += step)
    peak = std::max(peak, v(m));
  return peak - v(k);
}

}  // namespace

Eigen::VectorXd smoothed_speed(const Trajectory& trajectory, double smoothing) {
  const Eigen::Index n = trajectory.samples();
  if (n < 3) throw UsageError("a recording of " + std::to_string(n) + " samples: expected at least 3 to find its speed");
  const Eigen::VectorXd& t = trajectory.t;
  const Eigen::MatrixXd p = gaussian_smooth(trajectory.y, smoothing / median_step(t));
  Eigen::VectorXd v(n);
  // The smaller of the speeds to the sample before and to the sample after: a sample
  // where the hand arrives or leaves counts as still, so that a rest's ends are its own
  // first and last samples.
  Eigen::VectorXd step(n - 1);
  for (Eigen::Index k = 0; k + 1 < n; ++k) step(k) = (p.row(k + 1) - p.row(k)).norm() / (t(k + 1) - t(k));
  for (Eigen::Index k = 0; k < n; ++k) v(k) = std::min(k > 0 ? step(k - 1) : step(0), k + 1 < n ? step(k) : step(n - 2));
  return v;
}

RecordingCut cut_recording(const std::string& id, const Trajectory& trajectory, const CutOptions& o) {
  check(o);
  RecordingCut cut;
  cut.id = id;
  const Eigen::VectorXd& t = trajectory.t;
  const Eigen::VectorXd v = smoothed_speed(trajectory, o.smoothing);
  const Eigen::Index n = v.size();
  const double t0 = t(0);
  cut.duration = t(n - 1) - t0;
  cut.high_speed = quantile(v, o.high_quantile);
  const double v_high = cut.high_speed;
  std::vector<bool> moving(static_cast<std::size_t>(n), true);
  for (Eigen::Index i = 0; i < n;) {
    if (!(v(i) < o.rest_fraction * v_high)) {
      ++i;
      continue;
    }
    Eigen::Index j = i;
    while (j < n && v(j) < o.rest_fraction * v_high) ++j;
    const double length = t(j - 1) - t(i);
    if (length >= o.rest_duration) {
      for (Eigen::Index m = i; m < j; ++m) moving[static_cast<std::size_t>(m)] = false;
      if (i > 0) cut.boundaries.push_back({t(i) - t0, BoundaryKind::rest_start, v(i), length});
      if (j - 1 < n - 1) cut.boundaries.push_back({t(j - 1) - t0, BoundaryKind::rest_end, v(j - 1), length});
    }
    i = j;
  }
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    if (!moving[static_cast<std::size_t>(k)] || !(v(k) <= v(k - 1) && v(k) < v(k + 1)) || !(v(k) < o.minimum_depth * v_high))
      continue;
    const double smaller = std::min(rise(v, moving, k, -1), rise(v, moving, k, +1)) / v_high;
    if (smaller >= o.minimum_prominence) cut.boundaries.push_back({t(k) - t0, BoundaryKind::speed_minimum, v(k), smaller});
  }
  std::sort(cut.boundaries.begin(), cut.boundaries.end(), [](const CutBoundary& a, const CutBoundary& b) { return a.t < b.t; });
  // A segment is a rest when it begins at a rest's start.
  cut.rest.assign(cut.boundaries.size() + 1, false);
  if (n > 0 && !moving[0]) cut.rest[0] = true;
  for (std::size_t b = 0; b < cut.boundaries.size(); ++b)
    cut.rest[b + 1] = cut.boundaries[b].kind == BoundaryKind::rest_start;
  return cut;
}

namespace {

// A segment as the labelling compares them: rest or not, its start and end positions.
struct SegmentFeature {
  bool rest = false;
  Eigen::VectorXd start, end;
};

std::vector<SegmentFeature> features(const RecordingCut& cut, const Trajectory& trajectory) {
  const Eigen::VectorXd& t = trajectory.t;
  auto position = [&](double at) {
    const double s = at + t(0);
    Eigen::Index k = 0;
    while (k + 2 < t.size() && t(k + 1) < s) ++k;
    const double u = std::clamp((s - t(k)) / (t(k + 1) - t(k)), 0.0, 1.0);
    return Eigen::VectorXd(((1 - u) * trajectory.y.row(k) + u * trajectory.y.row(k + 1)).transpose());
  };
  std::vector<SegmentFeature> out;
  for (std::size_t s = 0; s < cut.rest.size(); ++s) {
    const double a = s == 0 ? 0.0 : cut.boundaries[s - 1].t;
    const double b = s == cut.boundaries.size() ? cut.duration : cut.boundaries[s].t;
    out.push_back({cut.rest[s], position(a), position(b)});
  }
  return out;
}

// Dynamic time warping of `b` onto `a`: the total cost and, per segment of b, the
// segment of a it is aligned with at the least pair cost.
struct Alignment {
  double cost = 0;
  std::vector<int> to_a;
};

Alignment align(const std::vector<SegmentFeature>& a, const std::vector<SegmentFeature>& b, double kind_penalty) {
  auto pair_cost = [&](std::size_t i, std::size_t j) {
    return (a[i].start - b[j].start).norm() + (a[i].end - b[j].end).norm() + (a[i].rest != b[j].rest ? kind_penalty : 0);
  };
  const Warp warp = dynamic_time_warp(a.size(), b.size(), pair_cost);
  Alignment out;
  out.cost = warp.cost;
  out.to_a.assign(b.size(), -1);
  std::vector<double> best(b.size(), std::numeric_limits<double>::infinity());
  for (const auto& [i, j] : warp.path) {
    const double c = pair_cost(i, j);
    if (c < best[j]) {
      best[j] = c;
      out.to_a[j] = static_cast<int>(i);
    }
  }
  return out;
}

}  // namespace

RecordingSegmentation segment_recordings(const Dataset& data, const CutOptions& options) {
  check(options);
  if (data.demos.empty()) throw UsageError("no recordings to segment");
  RecordingSegmentation out;
  out.options = options;
  std::vector<std::vector<SegmentFeature>> feature;
  double path = 0;
  std::size_t moves = 0;
  for (const Demonstration& d : data.demos) {
    out.demos.push_back(cut_recording(d.id, d.trajectory, options));
    feature.push_back(features(out.demos.back(), d.trajectory));
    for (const SegmentFeature& f : feature.back())
      if (!f.rest) {
        path += (f.end - f.start).norm();
        ++moves;
      }
  }
  // Pairing a rest with a movement costs as much as the mean movement's displacement:
  // the scale of the task itself.
  const double kind_penalty = moves ? path / static_cast<double>(moves) : 1.0;
  const std::size_t r = out.demos.size();
  std::size_t reference = 0;
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < r; ++a) {
    double total = 0;
    for (std::size_t b = 0; b < r; ++b)
      if (b != a) total += align(feature[a], feature[b], kind_penalty).cost;
    if (total < least) {
      least = total;
      reference = a;
    }
  }
  out.reference = out.demos[reference].id;
  for (std::size_t b = 0; b < r; ++b) {
    const Alignment al = align(feature[reference], feature[b], kind_penalty);
    out.demos[b].labels = al.to_a;
  }
  return out;
}

}  // namespace tsm
