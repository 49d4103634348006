// SPDX-License-Identifier: BSD-3-Clause
// Embeds the blender as a 1 kHz controller would: fit two demonstrations, blend.
#include <cstdio>

#include <tsm/blend/blender.hpp>
#include <tsm/dmp/fit.hpp>

int main() {
  tsm::Dataset dataset;
  dataset.query_names = {"q"};
  dataset.dof_names = {"y"};
  for (int i = 0; i < 2; ++i) {
    tsm::Demonstration d;
    d.id = "d" + std::to_string(i);
    d.query = Eigen::VectorXd::Constant(1, i);
    d.trajectory.dof_names = {"y"};
    d.trajectory.t = Eigen::VectorXd::LinSpaced(101, 0, 1);
    d.trajectory.y = (d.trajectory.t.array() * (i + 1.0)).matrix();
    dataset.demos.push_back(d);
  }
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, dataset);
  tsm::Metric metric;
  metric.query_names = {"q"};
  metric.duration = 1;
  tsm::MetricPiece piece;
  piece.t_begin = 0;
  piece.t_end = 1;
  piece.M = Eigen::MatrixXd::Identity(1, 1);
  piece.alpha = 0;  // equal weights: the blend ends at the mean of the goals, 1.5
  metric.pieces = {piece};
  tsm::Blender blender(set, metric, Eigen::VectorXd::Constant(1, 0.5));
  Eigen::VectorXd y(1);
  for (int k = 0; k <= 1000; ++k) blender.step(k * 1e-3, Eigen::VectorXd::Constant(1, 0.5), y);
  std::printf("%.6f\n", y(0));
  return std::abs(y(0) - 1.5) < 1e-3 ? 0 : 1;
}
