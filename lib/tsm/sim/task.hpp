// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Simulated tasks that simulate-lwr serves: each generates demonstrations on a grid
// of queries and the ground-truth trajectory for any query. Task files are YAML or
// JSON (`format: tsm-task`, `version: 1`, `task: TYPE`, then the type's fields;
// schema: schemas/task.schema.json). The robot tasks (KUKA LWR 4+) add execution
// and scoring through this same interface.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/query_schedule.hpp"
#include "tsm/base/trajectory.hpp"
#include "tsm/io/dataset.hpp"
#include "tsm/io/document.hpp"
#include "tsm/sim/report.hpp"

namespace tsm {

struct GeneratedDemo {
  ManifestEntry entry;     // id, query, CSV file name
  Trajectory trajectory;
};

class SimulatedTask {
 public:
  virtual ~SimulatedTask() = default;
  virtual std::string type() const = 0;
  virtual std::vector<std::string> query_names() const = 0;
  virtual std::vector<std::string> dof_names() const = 0;
  // The demonstrations of the task file's grid; `seed` drives any teaching noise.
  virtual std::vector<GeneratedDemo> demonstrations(std::uint64_t seed) const = 0;
  // The box of situations held-out test queries are drawn from: [low, high] per query variable.
  virtual std::vector<std::pair<double, double>> query_range() const = 0;
  // The oracle's trajectory for `query` (UsageError for a query of the wrong length).
  virtual Trajectory truth(const Eigen::VectorXd& query) const = 0;
  // Executes `trajectory` in the situation `query` and scores it: its report; with
  // `joints`, the robot's joint trajectory too (UsageError for a task without a
  // robot). With `schedule`, the situation changes during execution (the tasks that
  // allow it; UsageError otherwise). InputError naming `file` for a trajectory that
  // does not fit the task.
  virtual TaskReport run(const Trajectory& trajectory, const Eigen::VectorXd& query, const std::string& file,
                         Trajectory* joints = nullptr, const QuerySchedule* schedule = nullptr) const = 0;

  // The oracle's demonstration at `query`: id from the query names and values
  // ("h3-v1"), CSV file "ID.csv", trajectory truth(query).
  GeneratedDemo demonstration_at(const Eigen::VectorXd& query) const;
};

// `count` queries drawn uniformly from the task's query range with std::mt19937_64
// seeded by `seed` (libstdc++'s uniform_real_distribution: the same bytes on every
// run of the same build).
std::vector<Eigen::VectorXd> draw_queries(const SimulatedTask& task, int count, std::uint64_t seed);

// simulate-lwr demos --log: one CSV row per demonstration generated, in order. Columns:
// demo (from 1), id, the query variables, samples, duration (s), path_length (the
// summed length of the trajectory's steps over its degrees of freedom, in their units)
// and displacement (|y(T) - y(0)|, the same units).
std::string format_demos_log(const std::vector<std::string>& query_names, const std::vector<GeneratedDemo>& demos);

// The file of a task: `path` itself when it is a file, or for a bare name (no '/',
// such as `paper-synthetic`) NAME.yaml, NAME.yml or NAME.json in the first of: the
// folders of $TSM_TASKS (':'-separated), the installed share/tsm/tasks, the source
// tree's data/tasks. Otherwise `path` as it is (its reader then says it cannot open it).
std::string task_file(const std::string& path);
// The folders task_file searches for a bare name, in order.
std::vector<std::string> task_folders();

// Reads and checks a task file (or a task by name: task_file); an unknown `task` type
// is an InputError.
std::unique_ptr<SimulatedTask> load_task(const std::string& path);

}  // namespace tsm
