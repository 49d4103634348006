// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What a run must undo when it is interrupted: the temporary files it has created and
// the process groups of the cost commands it has started. The registry is a fixed set
// of slots that a signal handler can walk with async-signal-safe calls only, so a tool
// that installs the handlers (install_interrupt_cleanup) removes its temporaries and
// kills its children on SIGINT, SIGTERM and SIGHUP, then dies of that signal as usual.
#include <sys/types.h>

#include <string>

namespace tsm {

// A temporary file, registered for as long as the object lives; the destructor only
// forgets it (the owner removes or renames the file). Copying is not allowed.
class TemporaryFileGuard {
 public:
  explicit TemporaryFileGuard(const std::string& path);
  ~TemporaryFileGuard();
  TemporaryFileGuard(const TemporaryFileGuard&) = delete;
  TemporaryFileGuard& operator=(const TemporaryFileGuard&) = delete;

 private:
  int slot_;
};

// A child's process group, registered while it runs.
class ProcessGroupGuard {
 public:
  explicit ProcessGroupGuard(pid_t group);
  ~ProcessGroupGuard();
  ProcessGroupGuard(const ProcessGroupGuard&) = delete;
  ProcessGroupGuard& operator=(const ProcessGroupGuard&) = delete;

 private:
  int slot_;
};

// Installs the handlers for SIGINT, SIGTERM and SIGHUP: remove every registered
// temporary file, SIGKILL and reap every registered process group, then re-raise.
void install_interrupt_cleanup();

// What the handler does, callable directly (tests).
void run_interrupt_cleanup() noexcept;

}  // namespace tsm
