// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/os/command_cost.hpp"

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/trajectory_csv.hpp"
#include "tsm/os/cleanup.hpp"
#include "tsm/os/output.hpp"
#include "tsm/os/process.hpp"

namespace tsm {

double run_cost_command(const std::string& command, const std::vector<std::string>& args, double timeout) {
  const ShellResult run = run_shell(command, args, timeout);
  if (run.timed_out)
    throw RunError("cost command `" + command + "` timed out after " + format_number(timeout) + " s");
  if (run.signal)
    throw RunError("cost command `" + command + "` was killed by signal " + std::to_string(run.signal));
  if (run.exit_status != 0)
    throw RunError("cost command `" + command + "` failed with exit status " + std::to_string(run.exit_status));
  const std::string& output = run.output;
  // The last token on stdout that reads as a finite number.
  std::istringstream tokens(output);
  std::string word;
  double value = 0;
  bool found = false, overflow = false;
  while (tokens >> word) {
    double v = 0;
    const char* first = word.data() + (word[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(first, word.data() + word.size(), v);
    if (r.ptr == word.data() + word.size() && r.ec == std::errc::result_out_of_range) {
      overflow = true;
      found = false;
    } else if (r.ec == std::errc() && r.ptr == word.data() + word.size() && std::isfinite(v)) {
      value = v;
      found = true;
      overflow = false;
    }
  }
  if (overflow)
    throw RunError("cost command `" + command + "` printed a number beyond the range of a double");
  if (!found) throw RunError("cost command `" + command + "` printed no number on stdout (exit status 0)");
  // A cost so large that the mean of a few of them overflows is no cost to optimize.
  if (std::abs(value) > 1e300)
    throw RunError("cost command `" + command + "` printed " + format_number(value) +
                   ", beyond the usable range (|cost| <= 1e300)");
  return value;
}

CommandCost::CommandCost(const DmpSet& set, std::string command, std::vector<Eigen::VectorXd> queries, double timeout)
    : context_(set, std::move(queries)), command_(std::move(command)), timeout_(timeout) {
  if (!(timeout > 0)) throw UsageError("the cost command's timeout must be a positive number of seconds (inf: no limit)");
}

double CommandCost::evaluate(const Metric& metric) const {
  double sum = 0;
  for (const auto& q : context_.queries) {
    const Trajectory blended = context_.blend_at(metric, q);
    std::string path = (std::filesystem::temp_directory_path() / "tsm-cost-XXXXXX.csv").string();
    int fd = ::mkstemps(path.data(), 4);
    if (fd < 0) throw RunError(std::string("cannot create a temporary file: ") + std::strerror(errno));
    const TemporaryFileGuard guard(path);
    std::string query;
    for (Eigen::Index k = 0; k < q.size(); ++k) query += (k ? "," : "") + format_number(q(k));
    try {
      write_to_descriptor(fd, format_trajectory_csv(blended), path);
      ::close(fd);
      fd = -1;
      sum += run_cost_command(command_, {path, query}, timeout_);
    } catch (...) {
      if (fd >= 0) ::close(fd);
      ::unlink(path.c_str());
      throw;
    }
    ::unlink(path.c_str());
  }
  return sum / static_cast<double>(context_.queries.size());
}

std::function<std::unique_ptr<MetricCost>(const DmpSet&, const Metric&)> command_cost_factory(
    std::string command, std::vector<Eigen::VectorXd> queries, double timeout) {
  return [command = std::move(command), queries = std::move(queries), timeout](const DmpSet& set, const Metric&) {
    return std::unique_ptr<MetricCost>(std::make_unique<CommandCost>(set, command, queries, timeout));
  };
}

}  // namespace tsm
