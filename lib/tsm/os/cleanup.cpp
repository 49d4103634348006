// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/os/cleanup.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace tsm {

namespace {

constexpr int kSlots = 256;
constexpr std::size_t kPathMax = 4096;

// state: 0 free, 1 being filled or emptied, 2 valid.
struct PathSlot {
  std::atomic<int> state{0};
  char path[kPathMax];
};
PathSlot g_paths[kSlots];
std::atomic<pid_t> g_groups[kSlots];

int claim_path(const std::string& path) {
  if (path.size() >= kPathMax) return -1;
  for (int k = 0; k < kSlots; ++k) {
    int expected = 0;
    if (g_paths[k].state.compare_exchange_strong(expected, 1)) {
      std::memcpy(g_paths[k].path, path.c_str(), path.size() + 1);
      g_paths[k].state.store(2);
      return k;
    }
  }
  return -1;  // more temporaries at once than slots: that one is not cleaned on a signal
}

void handle(int sig) {
  run_interrupt_cleanup();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

TemporaryFileGuard::TemporaryFileGuard(const std::string& path) : slot_(claim_path(path)) {}

TemporaryFileGuard::~TemporaryFileGuard() {
  if (slot_ >= 0) g_paths[slot_].state.store(0);
}

ProcessGroupGuard::ProcessGroupGuard(pid_t group) : slot_(-1) {
  for (int k = 0; k < kSlots; ++k) {
    pid_t expected = 0;
    if (g_groups[k].compare_exchange_strong(expected, group)) {
      slot_ = k;
      return;
    }
  }
}

ProcessGroupGuard::~ProcessGroupGuard() {
  if (slot_ >= 0) g_groups[slot_].store(0);
}

void run_interrupt_cleanup() noexcept {
  const int saved = errno;
  for (auto& group : g_groups) {
    const pid_t g = group.exchange(0);
    if (g <= 0) continue;
    ::kill(-g, SIGKILL);
    ::waitpid(g, nullptr, 0);  // the group leader is our child; the rest go to init
  }
  for (auto& slot : g_paths) {
    int expected = 2;
    if (slot.state.compare_exchange_strong(expected, 1)) {
      ::unlink(slot.path);
      slot.state.store(0);
    }
  }
  errno = saved;
}

void install_interrupt_cleanup() {
  struct sigaction action {};
  action.sa_handler = handle;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction previous {};
    ::sigaction(sig, nullptr, &previous);
    if (previous.sa_handler == SIG_IGN) continue;  // nohup and friends: keep ignoring
    ::sigaction(sig, &action, nullptr);
  }
}

}  // namespace tsm
