// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/task.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

GeneratedDemo SimulatedTask::demonstration_at(const Eigen::VectorXd& query) const {
  const std::vector<std::string>& names = query_names();
  GeneratedDemo demo;
  for (std::size_t i = 0; i < names.size(); ++i)
    demo.entry.id += (i ? "-" : "") + names[i] + format_number(query(static_cast<Eigen::Index>(i)));
  demo.entry.query = query;
  demo.entry.trajectory = demo.entry.id + ".csv";
  demo.trajectory = truth(query);
  return demo;
}

std::vector<Eigen::VectorXd> SimulatedTask::grid_queries() const {
  std::vector<Eigen::VectorXd> out{Eigen::VectorXd(0)};
  for (const std::vector<double>& values : grid) {
    std::vector<Eigen::VectorXd> longer;
    for (const Eigen::VectorXd& head : out)
      for (double v : values) {
        Eigen::VectorXd q(head.size() + 1);
        q << head, v;
        longer.push_back(q);
      }
    out = std::move(longer);
  }
  return out;
}

std::vector<GeneratedDemo> SimulatedTask::demonstrations(std::uint64_t /*seed: a noise-free oracle*/) const {
  std::vector<GeneratedDemo> out;
  for (const Eigen::VectorXd& q : grid_queries()) out.push_back(demonstration_at(q));
  return out;
}

std::vector<std::pair<double, double>> SimulatedTask::query_range() const {
  std::vector<std::pair<double, double>> out;
  for (const std::vector<double>& values : grid) out.push_back(span(values));
  return out;
}

std::vector<Eigen::VectorXd> draw_queries(const SimulatedTask& task, int count, std::uint64_t seed) {
  if (count < 1) throw UsageError("the number of queries to draw must be at least 1");
  const auto range = task.query_range();
  std::mt19937_64 rng(seed);
  std::vector<Eigen::VectorXd> out;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd q(static_cast<Eigen::Index>(range.size()));
    for (std::size_t d = 0; d < range.size(); ++d)
      q(static_cast<Eigen::Index>(d)) = std::uniform_real_distribution<double>(range[d].first, range[d].second)(rng);
    out.push_back(q);
  }
  return out;
}

std::pair<double, double> span(const std::vector<double>& values) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return {*lo, *hi};
}

Eigen::VectorXd sample_times(double duration, double step) {
  const auto steps = static_cast<Eigen::Index>(std::floor(duration / step + 1e-9));
  const bool exact = std::fabs(duration / step - static_cast<double>(steps)) < 1e-9;
  Eigen::VectorXd t(steps + (exact ? 1 : 2));
  for (Eigen::Index k = 0; k <= steps; ++k) t(k) = static_cast<double>(k) * step;
  t(t.size() - 1) = duration;
  return t;
}

}  // namespace tsm
