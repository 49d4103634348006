// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/os/process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>

#include "tsm/base/errors.hpp"
#include "tsm/os/cleanup.hpp"

namespace tsm {

namespace {
int open_pidfd(pid_t pid) {
#ifdef SYS_pidfd_open
  return static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
#else
  (void)pid;
  return -1;
#endif
}
}  // namespace

ShellResult run_shell(const std::string& command, const std::vector<std::string>& args, double timeout) {
  // Everything the child needs is prepared before fork(): other threads may hold
  // the allocator's lock, so the child only calls async-signal-safe functions.
  std::vector<std::string> words{"/bin/sh", "-c", command + " \"$@\"", "sh"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  int out_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) throw RunError(std::string("cannot create a pipe: ") + std::strerror(errno));
  const int devnull = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    if (devnull >= 0) ::close(devnull);
    throw RunError(std::string("cannot fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::setpgid(0, 0);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::signal(SIGHUP, SIG_DFL);
    ::dup2(out_pipe[1], STDOUT_FILENO);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::execv("/bin/sh", argv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here, so that the group exists before anyone signals it
  const ProcessGroupGuard group(pid);
  if (devnull >= 0) ::close(devnull);
  ::close(out_pipe[1]);
  const int pidfd = open_pidfd(pid);
  std::string output;
  // A timeout beyond a year is no timeout (and keeps the clock arithmetic finite).
  const bool bounded = timeout < 3.2e7;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(bounded ? timeout : 0.0));
  bool timed_out = false, exited = false, pipe_open = true;
  int status = 0;
  char buffer[4096];
  auto read_some = [&] {
    const ssize_t n = ::read(out_pipe[0], buffer, sizeof buffer);
    if (n > 0) {
      output.append(buffer, static_cast<std::size_t>(n));
      if (output.size() > (16u << 20)) output.erase(0, output.size() - (1u << 20));
    } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
      pipe_open = false;
    }
  };
  // Wait for the command's exit, not for the end of its output: a background child
  // may keep the pipe open long after the command has printed its number.
  while (!exited) {
    int wait_ms = 1000;
    if (bounded) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        timed_out = true;
        break;
      }
      wait_ms = static_cast<int>(std::min<long long>(left.count(), 1000));
    }
    if (pidfd < 0) wait_ms = std::min(wait_ms, 5);
    pollfd fds[2];
    nfds_t count = 0;
    if (pipe_open) fds[count++] = {out_pipe[0], POLLIN, 0};
    if (pidfd >= 0) fds[count++] = {pidfd, POLLIN, 0};
    const int ready = ::poll(fds, count, wait_ms);
    if (ready < 0 && errno != EINTR) break;
    if (pipe_open && ready > 0 && (fds[0].revents & (POLLIN | POLLHUP | POLLERR))) read_some();
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) exited = true;
  }
  if (pidfd >= 0) ::close(pidfd);
  ::kill(-pid, SIGKILL);  // what the command left running in its group
  if (!exited) {
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
  } else if (pipe_open) {
    // The rest of what it wrote before it exited.
    ::fcntl(out_pipe[0], F_SETFL, O_NONBLOCK);
    while (pipe_open) {
      const ssize_t n = ::read(out_pipe[0], buffer, sizeof buffer);
      if (n > 0) output.append(buffer, static_cast<std::size_t>(n));
      else if (n < 0 && errno == EINTR) continue;
      else break;
    }
  }
  ::close(out_pipe[0]);
  ShellResult result;
  result.output = std::move(output);
  result.timed_out = timed_out;
  if (!timed_out) {
    if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
    else result.exit_status = WEXITSTATUS(status);
  }
  return result;
}

}  // namespace tsm
