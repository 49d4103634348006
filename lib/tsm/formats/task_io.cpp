// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/task_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "tsm/base/errors.hpp"
#include "tsm/formats/task_fields.hpp"
#include "tsm/sim/obstacle_reach.hpp"
#include "tsm/sim/paper_synthetic.hpp"
#include "tsm/sim/place.hpp"
#include "tsm/sim/pour.hpp"
#include "tsm/sim/reach.hpp"

namespace tsm {

namespace {

// A task of type T: the fields every task has (timing and grid) and T's own, `own`
// reading those; `shortest` and `why` as read_timing's, `positive_grid` as read_grid's.
template <class T, class Own>
std::unique_ptr<SimulatedTask> read_task(const Node& root, std::vector<std::string> fields, Own own,
                                         double shortest = 0, const std::string& why = "", bool positive_grid = false) {
  auto task = std::make_unique<T>();
  fields.insert(fields.begin(), {"format", "version", "task", "duration", "sampling_step"});
  fields.push_back("grid");
  require_known_fields(root, fields, "task " + task->type());
  read_timing(root, *task, shortest, why);
  own(*task);
  read_grid(root, *task, positive_grid);
  return task;
}

std::unique_ptr<SimulatedTask> read_paper_synthetic(const Node& root) {
  return read_task<PaperSyntheticTask>(root, {}, [](PaperSyntheticTask&) {});
}

std::unique_ptr<SimulatedTask> read_reach(const Node& root) {
  return read_task<ReachTask>(root, {"tolerance"}, [&](ReachTask& task) {
    if (root.has("tolerance")) task.tolerance = positive_number(root.at("tolerance"));
  });
}

std::unique_ptr<SimulatedTask> read_obstacle_reach(const Node& root) {
  auto noise = [&](ObstacleReachTask& task) {
    if (!root.has("noise")) return;
    task.noise = root.at("noise").number();
    if (task.noise < 0) root.at("noise").fail("expected a standard deviation >= 0 (m)");
  };
  return read_task<ObstacleReachTask>(root, {"noise"}, noise, 3.5, ": the reach starts at t = 3", true);
}

std::unique_ptr<SimulatedTask> read_pour(const Node& root) {
  auto cups = [&](PourTask& task) {
    if (root.has("cup_radius")) task.cup_radius = positive_number(root.at("cup_radius"));
    if (root.has("cup_height")) task.cup_height = positive_number(root.at("cup_height"));
    if (root.has("fill")) task.fill = positive_number(root.at("fill"));
    if (task.fill >= task.cup_height) root.at("fill").fail("expected less than cup_height");
    if (root.has("target_radius")) task.target_radius = positive_number(root.at("target_radius"));
    if (root.has("target_height")) task.target_height = positive_number(root.at("target_height"));
    if (root.has("amount")) {
      task.amount = positive_number(root.at("amount"));
      if (task.amount > 1) root.at("amount").fail("expected a fraction of the contents in (0, 1]");
    }
  };
  return read_task<PourTask>(root, {"cup_radius", "cup_height", "fill", "target_radius", "target_height", "amount"}, cups,
                             3, " (approach 2 s, then the pour)");
}

std::unique_ptr<SimulatedTask> read_place(const Node& root) {
  auto own = [&](PlaceTask& task) {
    if (root.has("z_high")) task.z_high = positive_number(root.at("z_high"));
    if (root.has("z_place")) task.z_place = positive_number(root.at("z_place"));
    if (root.has("tilt")) {
      task.tilt = root.at("tilt").number();
      if (!(std::fabs(task.tilt) <= 1.5)) root.at("tilt").fail("expected a tilt in [-1.5, 1.5] rad");
    }
    if (root.has("position_tolerance")) task.position_tolerance = positive_number(root.at("position_tolerance"));
    if (root.has("orientation_tolerance")) task.orientation_tolerance = positive_number(root.at("orientation_tolerance"));
    if (root.has("orientation_scale")) task.orientation_scale = positive_number(root.at("orientation_scale"));
  };
  return read_task<PlaceTask>(root, {"z_high", "z_place", "tilt", "position_tolerance", "orientation_tolerance",
                                     "orientation_scale"}, own);
}

}  // namespace

namespace {
std::vector<TaskType>& registry() {
  static std::vector<TaskType> types{
      {"paper-synthetic", read_paper_synthetic},
      {"reach", read_reach},
      {"obstacle-reach", read_obstacle_reach},
      {"pour", read_pour},
      {"place", read_place},
  };
  return types;
}
}  // namespace

const std::vector<TaskType>& task_types() { return registry(); }

void register_task_type(const TaskType& type) {
  for (const TaskType& known : registry())
    if (std::string(known.name) == type.name)
      throw UsageError("a task type named \"" + excerpt(type.name) + "\" exists already");
  if (!type.read) throw UsageError("a task type needs a reader");
  registry().push_back(type);
}

std::unique_ptr<SimulatedTask> task_from_document(const Document& doc) {
  const Node root = format_root(doc, "tsm-task", 1);
  const Node type = root.at("task");
  const std::string name = type.string();
  std::string known;
  const std::vector<TaskType>& types = task_types();
  for (std::size_t k = 0; k < types.size(); ++k) {
    if (name == types[k].name) return types[k].read(root);
    known += std::string(k == 0 ? "" : k + 1 == types.size() ? " or " : ", ") + types[k].name;
  }
  type.fail("unknown task type \"" + excerpt(name) + "\", expected " + known);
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
  return task_from_document(load_document(file));
}

}  // namespace tsm
