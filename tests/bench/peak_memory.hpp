// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The peak resident memory of one piece of work, measured in a forked child whose
// resident-set high-water mark is reset (clear_refs) just before the work, so that
// it counts the work alone: Eigen's buffers come from malloc, which an operator-new
// counter would miss.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace tsm::bench {

inline long status_kib(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(in, line))
    if (line.compare(0, key.size(), key) == 0) return std::atol(line.c_str() + key.size());
  return -1;
}

// Peak resident memory of `work()` over the resident set before it, in KiB; -1 on failure.
template <class F>
long peak_kib_of(F&& work) {
  int pipe_fd[2];
  if (::pipe(pipe_fd) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipe_fd[0]);
    if (std::FILE* c = std::fopen("/proc/self/clear_refs", "w")) {
      std::fputs("5", c);  // resets the high-water mark to the current resident set
      std::fclose(c);
    }
    const long before = status_kib("VmRSS");
    work();
    const long peak = status_kib("VmHWM") - before;
    const ssize_t n = ::write(pipe_fd[1], &peak, sizeof peak);
    ::_exit(n == sizeof peak ? 0 : 1);
  }
  ::close(pipe_fd[1]);
  long peak = -1;
  if (::read(pipe_fd[0], &peak, sizeof peak) != sizeof peak) peak = -1;
  ::close(pipe_fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return peak;
}

}  // namespace tsm::bench
