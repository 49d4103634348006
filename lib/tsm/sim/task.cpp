// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/task.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "tsm/io/document.hpp"
#include "tsm/base/errors.hpp"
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

namespace {
// A CSV cell: quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string csv_cell(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}
}  // namespace

std::string format_demos_log(const std::vector<std::string>& query_names, const std::vector<GeneratedDemo>& demos) {
  std::string out = "demo,id";
  for (const std::string& q : query_names) out += "," + q;
  out += ",samples,duration,path_length,displacement\n";
  for (std::size_t k = 0; k < demos.size(); ++k) {
    const GeneratedDemo& d = demos[k];
    const Trajectory& tr = d.trajectory;
    double path = 0;
    for (Eigen::Index i = 1; i < tr.samples(); ++i) path += (tr.y.row(i) - tr.y.row(i - 1)).norm();
    const double duration = tr.samples() ? tr.t(tr.samples() - 1) - tr.t(0) : 0.0;
    const double displacement = tr.samples() ? (tr.y.row(tr.samples() - 1) - tr.y.row(0)).norm() : 0.0;
    out += std::to_string(k + 1) + "," + csv_cell(d.entry.id);
    for (Eigen::Index j = 0; j < d.entry.query.size(); ++j) out += "," + format_number(d.entry.query(j));
    out += "," + std::to_string(tr.samples()) + "," + format_number(duration) + "," + format_number(path) + "," +
           format_number(displacement) + "\n";
  }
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

std::vector<std::string> task_folders() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("TSM_TASKS")) {
    std::string list = env;
    for (std::size_t at = 0; at <= list.size();) {
      const std::size_t end = std::min(list.find(':', at), list.size());
      if (end > at) out.push_back(list.substr(at, end - at));
      at = end + 1;
    }
  }
  out.push_back(TSM_TASKS_INSTALL_DIR);
  out.push_back(TSM_TASKS_SOURCE_DIR);
  return out;
}

std::string task_file(const std::string& path) {
  std::error_code ec;
  if (path.empty() || path == "-" || path.find('/') != std::string::npos || std::filesystem::is_regular_file(path, ec))
    return path;
  for (const std::string& folder : task_folders())
    for (const char* ext : {".yaml", ".yml", ".json"}) {
      const std::filesystem::path candidate = std::filesystem::path(folder) / (path + ext);
      if (std::filesystem::is_regular_file(candidate, ec)) return candidate.string();
    }
  return path;
}

std::unique_ptr<SimulatedTask> load_task(const std::string& path) {
  const std::string file = task_file(path);
  std::error_code ec;
  if (file == path && path.find('/') == std::string::npos && path != "-" && !std::filesystem::exists(path, ec)) {
    // A bare name that is neither a file here nor a known task: say where it looked.
    std::vector<std::string> names;
    std::string folders;
    for (const std::string& folder : task_folders()) {
      folders += (folders.empty() ? "" : ", ") + folder;
      for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
        const std::string ext = entry.path().extension().string();
        if (ext == ".yaml" || ext == ".yml" || ext == ".json") names.push_back(entry.path().stem().string());
      }
    }
    std::sort(names.begin(), names.end());
    names.erase(std::unique(names.begin(), names.end()), names.end());
    std::string known;
    for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
    const std::string nearest = names.empty() ? "" : nearest_name(path, names);
    throw InputError(path, 0, "no such file, and no task of that name in " + folders +
                                  (known.empty() ? "" : " (tasks: " + known + ")") +
                                  (nearest.empty() ? "" : "; did you mean " + nearest + "?"));
  }
  const Document doc = load_document(file);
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
