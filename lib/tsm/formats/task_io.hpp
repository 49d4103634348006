// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Task files (`format: tsm-task`, `version: 1`, `task: TYPE`, then the type's fields;
// schema: schemas/task.schema.json), and the table of task types that reads them.
//
// A new task is its class in sim/ (a SimulatedTask), its reader in task_io.cpp with one
// row of the built-in table, and its branch of schemas/task.schema.json; a program
// (or a test) adds a task of its own with register_task_type, touching no tsm file.
#include <memory>
#include <string>
#include <vector>

#include "tsm/formats/document.hpp"
#include "tsm/sim/task.hpp"

namespace tsm {

// A task type: its name (the file's `task`) and the reader that makes it from the
// file's root, checking every field (InputError with the field's line).
struct TaskType {
  const char* name;
  std::unique_ptr<SimulatedTask> (*read)(const Node& root);
};

// Every task type, in the order their names are listed in messages: the built-in
// ones, then those registered.
const std::vector<TaskType>& task_types();
// Adds a task type (UsageError when its name is taken). Not safe to call while another
// thread reads a task file.
void register_task_type(const TaskType& type);

// The task a document describes (its `task` names a row of task_types()).
std::unique_ptr<SimulatedTask> task_from_document(const Document& doc);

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
