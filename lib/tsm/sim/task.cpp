// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/task.hpp"

#include <random>

#include "tsm/io/document.hpp"
#include "tsm/io/errors.hpp"
#include "tsm/io/text.hpp"
#include "tsm/sim/paper_synthetic.hpp"
#include "tsm/sim/obstacle_reach.hpp"
#include "tsm/sim/pour.hpp"
#include "tsm/sim/reach.hpp"

namespace tsm {

GeneratedDemo SimulatedTask::demonstration_at(const Eigen::VectorXd& query) const {
  const std::vector<std::string> names = query_names();
  GeneratedDemo demo;
  for (std::size_t i = 0; i < names.size(); ++i)
    demo.entry.id += (i ? "-" : "") + names[i] + format_number(query(static_cast<Eigen::Index>(i)));
  demo.entry.query = query;
  demo.entry.trajectory = demo.entry.id + ".csv";
  demo.trajectory = truth(query);
  return demo;
}

std::vector<Eigen::VectorXd> draw_queries(const SimulatedTask& task, int count, std::uint64_t seed) {
  if (count < 1) throw UsageError("--count must be at least 1");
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

std::unique_ptr<SimulatedTask> load_task(const std::string& path) {
  const Document doc = load_document(path);
  const Node root = Node::root(doc);
  require_format(root, "tsm-task", 1);
  const Node type = root.at("task");
  const std::string name = type.string();
  if (name == "paper-synthetic") return std::make_unique<PaperSyntheticTask>(PaperSyntheticTask::from_node(root));
  if (name == "reach") return std::make_unique<ReachTask>(ReachTask::from_node(root));
  if (name == "obstacle-reach") return std::make_unique<ObstacleReachTask>(ObstacleReachTask::from_node(root));
  if (name == "pour") return std::make_unique<PourTask>(PourTask::from_node(root));
  type.fail("unknown task type \"" + excerpt(name) + "\", expected paper-synthetic, reach, obstacle-reach or pour");
}

}  // namespace tsm
