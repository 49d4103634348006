// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Simulated tasks that simulate-lwr serves: each generates demonstrations on a grid
// of queries and the ground-truth trajectory for any query. The robot tasks (KUKA
// LWR 4+) add execution and scoring through this same interface. A task's file and the
// table of task types are formats/task_io.hpp's.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/query_schedule.hpp"
#include "tsm/base/trajectory.hpp"
#include "tsm/base/dataset.hpp"
#include "tsm/sim/report.hpp"

namespace tsm {

struct GeneratedDemo {
  ManifestEntry entry;     // id, query, CSV file name
  Trajectory trajectory;
};

// What names a task: its type (the task file's `task`), its query variables and its
// trajectory's DOFs.
struct TaskNames {
  std::string type;
  std::vector<std::string> queries, dofs;
};

class SimulatedTask {
 public:
  virtual ~SimulatedTask() = default;
  const std::string& type() const { return names_.type; }
  const std::vector<std::string>& query_names() const { return names_.queries; }
  const std::vector<std::string>& dof_names() const { return names_.dofs; }

  double duration;              // s, of every demonstration
  double sampling_step = 0.01;  // s, between the demonstrations' samples
  // The demonstrations' queries: every combination of one value per query variable
  // (grid[k] for query_names()[k]), the first variable outermost.
  std::vector<std::vector<double>> grid;

  // The trajectory's orientation groups (four of dof_names() holding a unit
  // quaternion, base/orientation.hpp): the manifest of the demonstrations declares
  // them. None by default.
  virtual std::vector<OrientationGroup> orientations() const { return {}; }
  // The demonstrations of the grid; `seed` drives any teaching noise. By default the
  // oracle's demonstration_at every grid query.
  virtual std::vector<GeneratedDemo> demonstrations(std::uint64_t seed) const;
  // The box of situations held-out test queries are drawn from: [low, high] per query
  // variable; by default the grid's span.
  virtual std::vector<std::pair<double, double>> query_range() const;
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
  // The grid's queries in the order of `grid`'s comment.
  std::vector<Eigen::VectorXd> grid_queries() const;

 protected:
  SimulatedTask(TaskNames names, double default_duration, std::vector<std::vector<double>> default_grid)
      : duration(default_duration), grid(std::move(default_grid)), names_(std::move(names)) {}

 private:
  TaskNames names_;
};

// `count` queries drawn uniformly from the task's query range with std::mt19937_64
// seeded by `seed` (libstdc++'s uniform_real_distribution: the same bytes on every
// run of the same build).
std::vector<Eigen::VectorXd> draw_queries(const SimulatedTask& task, int count, std::uint64_t seed);

// The smallest and largest of `values` (a grid's span: query_range).
std::pair<double, double> span(const std::vector<double>& values);

// The sample times of a task: 0, step, 2 step, ... and always `duration` last (a
// shorter final step when duration is not a whole number of steps).
Eigen::VectorXd sample_times(double duration, double step);

}  // namespace tsm
