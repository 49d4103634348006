// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What every tsm executable shares: the CLI11 set-up, the one place that turns a
// library error into `TOOL: error: ...` and an exit code (0 success, 1 bad data or
// a failed run, 2 bad usage), and parsing of comma-separated number lists.
#include <functional>
#include <string>

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include "tsm/os/output.hpp"
#include "tsm/metric/band.hpp"
#include "tsm/metric/metric_init.hpp"

namespace tsm::tool {

// Sets the description, the example footer and --version.
void describe(CLI::App& app, const std::string& description, const std::string& example);

// A tool's command line: its name, what it does and an example (describe).
class App : public CLI::App {
 public:
  App(const std::string& name, const std::string& description, const std::string& example) : CLI::App("", name) {
    describe(*this, description, example);
  }
};

// Parses the command line, then runs `body`, mapping errors to messages and exit codes.
int run(CLI::App& app, int argc, char** argv, const std::function<void()>& body);

// "6,2.5" -> (6, 2.5); a UsageError naming `option` for anything else, or for a
// count other than `expected` (when expected >= 0).
Eigen::VectorXd parse_numbers(const std::string& text, const std::string& option, Eigen::Index expected = -1);

// metric-init's --alpha: loo, nearest, paper, or a number (fixed, >= 0) into `options`.
void parse_bandwidth(const std::string& text, MetricInitOptions& options);

// Option checks at parse time (exit 2): a finite number (no nan, inf or overflow), and
// a seed (a whole number from 0 to 2^64 - 1, never clamped).
const CLI::Validator& finite_number();
const CLI::Validator& seed_number();

// Prints to stderr (the library never prints).
void note(const std::string& line);

// metric-init, metric-refine and segment: the band of every piece of the metric they
// write, calibrated on the set (tsm::calibrate_bands); unless `quiet`, one line per
// piece, "TOOL: band of piece K: scale C, pooling B, distance exponent G; held-out
// coverage A % (68 %), B % (95 %)".
void calibrate_band(const std::string& tool, const DmpSet& set, Metric& metric, bool quiet);

// Standard input read by at most one of the inputs (option name, path): a UsageError
// before anything is read when two of them are "-".
void require_one_stdin(const std::vector<std::pair<std::string, std::string>>& inputs);

// The one precision rule for what a tool prints for a person (its report on stderr,
// --verbose, progress): every number to 4 significant digits, percentages included;
// what it writes into a file (JSON, YAML, CSV, --log) carries every double exactly
// (format_number: the shortest text that reads back to the same double). A test
// (tests/cli/test_tools.py) keeps printf conversions of doubles out of the tools.
std::string num(double value);         // 4 significant digits: 0.002253, 1.5, 1.235e+04
std::string signed_num(double value);  // the same with its sign: +0.01, -3
std::string percent(double fraction);  // 100 fraction to 4 significant digits, then " %"

// Progress on stderr for long runs: `--progress` forces it on (a log file, `2>log`,
// then gets it too), `--no-progress` off; by default it is on when stderr is a
// terminal and the tool is not quiet. On a terminal it is one line rewritten in
// place; elsewhere one line per update, at most one a second, and the last.
class Progress {
 public:
  void add_to(CLI::App& app);
  // After parsing: whether updates are shown, for `tool` (its name starts each line).
  void start(const std::string& tool, bool quiet);
  bool on() const { return on_; }
  void operator()(const std::string& what);  // "TOOL: 1.2 s: what"
  void done();                               // ends the line (terminal) or prints the last
 private:
  bool forced_on_ = false, forced_off_ = false, on_ = false, terminal_ = false, open_ = false;
  std::string tool_, pending_;
  double started_ = 0, printed_ = -1;
};

}  // namespace tsm::tool
