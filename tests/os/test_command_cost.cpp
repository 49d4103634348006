// SPDX-License-Identifier: BSD-3-Clause
// os/command_cost: an external command scores each blend.
#include <catch2/catch.hpp>

#include <string>

#include "tsm/base/errors.hpp"
#include "tsm/os/command_cost.hpp"

TEST_CASE("cost commands: the last number printed, and each way they fail", "[os][command]") {
  CHECK(tsm::run_cost_command("echo starting; echo 1 2.5", {}, 10) == 2.5);
  CHECK(tsm::run_cost_command("f() { echo \"$2\"; }; f", {"a", "7e-3"}, 10) == 7e-3);
  auto message = [](const std::string& cmd, double timeout) {
    try {
      tsm::run_cost_command(cmd, {}, timeout);
    } catch (const tsm::RunError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message("exit 3", 10).find("`exit 3` failed with exit status 3") != std::string::npos);
  CHECK(message("echo no numbers here", 10).find("printed no number") != std::string::npos);
  CHECK(message("sleep 5", 0.2).find("timed out after 0.2 s") != std::string::npos);
  CHECK(message("kill -9 $$", 10).find("killed by signal 9") != std::string::npos);
  CHECK(message("/nonexistent/cost-script", 10).find("exit status 127") != std::string::npos);
}

