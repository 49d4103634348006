// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A task of two sub-tasks, each depending on one query variable, nonlinearly (the
// first two thirds of scripts/generalize.py's three-sub-task task): query (a, b) in
// [0, 1]^2, y(t) on [0, 4] s,
//   lift (0-2 s): (0.5 + a) bump(t; 1),  bump(t; m) = exp(-(t - m)^2 / (2 0.35^2)),
//   wave (2-4 s): (0.3 + b) sin(pi (1 + b) (t - 2)) sin^2(pi (t - 2) / 2),
// 16 noiseless demonstrations at seeded uniform random queries (50 Hz), fitted as DMPs.
#include <cmath>
#include <random>

#include "tsm/dmp/fit.hpp"

namespace tsm::test {

inline double two_phase(double t, double a, double b) {
  const double pi = 3.14159265358979323846;
  const double lift = (0.5 + a) * std::exp(-(t - 1) * (t - 1) / (2 * 0.35 * 0.35));
  const double window = t >= 2 && t <= 4 ? std::pow(std::sin(pi * (t - 2) / 2), 2) : 0.0;
  return lift + (0.3 + b) * std::sin(pi * (1 + b) * (t - 2)) * window;
}

inline const DmpSet& two_phase_dmps() {
  static const DmpSet set = [] {
    Dataset dataset;
    dataset.query_names = {"a", "b"};
    dataset.dof_names = {"y"};
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 16; ++i) {
      Demonstration d;
      d.id = "d" + std::to_string(i);
      d.query = Eigen::Vector2d(u(rng), u(rng));
      d.trajectory.dof_names = {"y"};
      const int samples = 201;
      d.trajectory.t.resize(samples);
      d.trajectory.y.resize(samples, 1);
      for (int k = 0; k < samples; ++k) {
        const double t = 0.02 * k;
        d.trajectory.t(k) = t;
        d.trajectory.y(k, 0) = two_phase(t, d.query(0), d.query(1));
      }
      dataset.demos.push_back(d);
    }
    return fit_dmp_set(Formulation{}, 1e-9, dataset);
  }();
  return set;
}

}  // namespace tsm::test
