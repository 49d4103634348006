// SPDX-License-Identifier: BSD-3-Clause
// os/process: a shell command run as make runs a recipe, and each way it ends.
#include <catch2/catch.hpp>
#include <chrono>

#include "tsm/os/process.hpp"

TEST_CASE("run_shell passes the arguments as $@ and captures stdout", "[io][process]") {
  const tsm::ShellResult r = tsm::run_shell("printf '%s|'", {"a b", "c"}, 10);
  CHECK(r.output == "a b|c|");
  CHECK_FALSE(r.timed_out);
  CHECK(r.signal == 0);
  CHECK(r.exit_status == 0);
  CHECK(tsm::run_shell("read x || echo no-stdin", {}, 10).output == "no-stdin\n");  // stdin is /dev/null
}

TEST_CASE("run_shell reports the exit status, the signal and the timeout", "[io][process]") {
  CHECK(tsm::run_shell("exit 3", {}, 10).exit_status == 3);
  CHECK(tsm::run_shell("kill -TERM $$", {}, 10).signal == 15);
  const auto start = std::chrono::steady_clock::now();
  const tsm::ShellResult slow = tsm::run_shell("sleep 30", {}, 0.3);
  CHECK(slow.timed_out);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(10));
}

TEST_CASE("run_shell returns at the command's exit, not when a background child closes the pipe", "[io][process]") {
  const auto start = std::chrono::steady_clock::now();
  const tsm::ShellResult r = tsm::run_shell("(sleep 30; echo late) & echo 7", {}, 60);
  CHECK(r.output == "7\n");
  CHECK(r.exit_status == 0);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(10));  // the child was killed with its group
}
