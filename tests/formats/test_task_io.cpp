// SPDX-License-Identifier: BSD-3-Clause
// formats/task_io: the table of task types, extended by a task of the test's own.
#include <catch2/catch.hpp>

#include <algorithm>

#include "support/input_error.hpp"
#include "support/temp_dir.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/formats/task_fields.hpp"
#include "tsm/formats/task_io.hpp"

namespace {
// A test-only task: y(t) = c q over [0, 1] s for the query (q), demonstrated at the
// file's grid.
class ConstantTask : public tsm::SimulatedTask {
 public:
  double c = 1;
  ConstantTask() : tsm::SimulatedTask({"test-constant", {"q"}, {"y"}}, 1.0, {{0, 1}}) {}
  tsm::Trajectory truth(const Eigen::VectorXd& query) const override {
    tsm::Trajectory t;
    t.dof_names = {"y"};
    t.t = tsm::sample_times(1.0, 0.5);
    t.y = Eigen::MatrixXd::Constant(t.t.size(), 1, c * query(0));
    return t;
  }
  tsm::TaskReport run(const tsm::Trajectory&, const Eigen::VectorXd& query, const std::string&, tsm::Trajectory*,
                      const tsm::QuerySchedule*) const override {
    return tsm::TaskReport(type(), query);
  }
};

std::unique_ptr<tsm::SimulatedTask> read_constant(const tsm::Node& root) {
  auto task = std::make_unique<ConstantTask>();
  tsm::require_known_fields(root, {"format", "version", "task", "c", "grid"}, "task test-constant");
  if (root.has("c")) task->c = tsm::positive_number(root.at("c"));
  if (root.has("grid")) task->grid = {tsm::grid_values(root.at("grid"))};
  return task;
}
}  // namespace

TEST_CASE("a task type of one's own is one registration, read through the same task files", "[formats][task_io]") {
  tsm::test::TempDir dir;
  const std::string path = dir.write("constant.yaml", "format: tsm-task\nversion: 1\ntask: test-constant\nc: 2\ngrid: [1, 3]\n");
  // Before it is registered, the file names an unknown type, and the message lists the known ones.
  CHECK_THROWS_WITH(tsm::load_task(path),
                    Catch::Contains("unknown task type \"test-constant\", expected paper-synthetic, reach, "
                                    "obstacle-reach, pour or place"));
  if (std::none_of(tsm::task_types().begin(), tsm::task_types().end(),
                   [](const tsm::TaskType& t) { return std::string(t.name) == "test-constant"; }))
    tsm::register_task_type({"test-constant", read_constant});
  const std::unique_ptr<tsm::SimulatedTask> task = tsm::load_task(path);
  CHECK(task->type() == "test-constant");
  const std::vector<tsm::GeneratedDemo> demos = task->demonstrations(1);
  REQUIRE(demos.size() == 2);
  CHECK(demos[1].entry.id == "q3");
  CHECK(demos[1].trajectory.y(0, 0) == 6.0);  // c q = 2 * 3
  // The table's own checks: a name taken, a field the reader does not know.
  CHECK_THROWS_AS(tsm::register_task_type({"test-constant", read_constant}), tsm::UsageError);
  CHECK_THROWS_AS(tsm::register_task_type({"pour", read_constant}), tsm::UsageError);
  const std::string unknown = dir.write("unknown.yaml", "format: tsm-task\nversion: 1\ntask: test-constant\nd: 2\n");
  CHECK_THROWS_WITH(tsm::load_task(unknown), Catch::Contains("unknown.yaml:4"));
}

TEST_CASE("task files: unknown type, unknown field and bad values are errors with lines", "[formats][task_io]") {
  tsm::test::TempDir dir;
  auto line_of_error = [&](const std::string& text) {
    return tsm::test::input_error_line([&] { tsm::load_task(dir.write("t.yaml", text)); });
  };
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: juggle\n") == 3);
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: paper-synthetic\nspeed: 3\n") == 4);
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: paper-synthetic\nduration: -1\n") == 4);
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: paper-synthetic\ngrid:\n  h: [1]\n  w: [2]\n") == 6);
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: paper-synthetic\ngrid:\n  h: [1, 1]\n  v: [2]\n") == 5);
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: reach\ngrid:\n  x: [1]\n  y: [1]\n") == 5);  // no z
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: reach\ntolerance: 0\n") == 4);
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: reach\nspeed: 1\n") == 4);
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: obstacle-reach\nduration: 3\n") == 4);  // the reach starts at 3
  CHECK(line_of_error("format: tsm-task\nversion: 1\ntask: pour\nsampling_step: 1e-9\n") == 4);     // over 1e7 steps
}
