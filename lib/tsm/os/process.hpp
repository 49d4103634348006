// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Running a shell command as make runs a recipe: `/bin/sh -c 'COMMAND "$@"' sh ARGS...`,
// stdin from /dev/null, stdout captured, stderr passed through, in a process group of
// its own that is killed when the command exits (what it left running), times out, or
// this process is interrupted (os/cleanup.hpp). It waits for the command's exit, not
// for the end of its output: a background child may keep the pipe open long after.
#include <string>
#include <vector>

namespace tsm {

struct ShellResult {
  std::string output;     // stdout (the last 1 MiB to 16 MiB of a flood)
  bool timed_out = false;
  int signal = 0;         // the signal that killed it, or 0
  int exit_status = 0;    // when it exited
};

// A timeout beyond a year (or infinite) is none. RunError when no process can be made (pipe, fork).
ShellResult run_shell(const std::string& command, const std::vector<std::string>& args, double timeout);

}  // namespace tsm
