// SPDX-License-Identifier: BSD-3-Clause
#include "tool.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <iostream>

#include "tsm/os/cleanup.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"

#ifndef TSM_VERSION
#define TSM_VERSION "unknown"
#endif

namespace tsm::tool {

std::string num(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

std::string signed_num(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%+.4g", value);
  return text;
}

std::string percent(double fraction) { return num(100 * fraction) + " %"; }

void describe(CLI::App& app, const std::string& description, const std::string& example) {
  app.description(description);
  app.footer("Example:\n  " + example + "\n\ntsm " TSM_VERSION " - exit status 0 on success, 1 on bad data or a "
             "failed run, 2 on bad usage.\n");
  app.set_version_flag("--version", std::string(app.get_name()) + " (tsm) " TSM_VERSION);
}

namespace {
// Every long option of `app` and its subcommands, with the dashes.
void long_options(CLI::App& app, std::vector<std::string>& out) {
  for (const CLI::Option* option : app.get_options())
    for (const std::string& name : option->get_lnames()) out.push_back("--" + name);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) long_options(*sub, out);
}

// " (did you mean --query?)" for the first argument that looks like a long option,
// is none of the tool's, and is near one in spelling; "" otherwise.
std::string option_suggestion(CLI::App& app, int argc, char** argv) {
  std::vector<std::string> known;
  long_options(app, known);
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--") break;
    if (arg.rfind("--", 0) != 0) continue;
    arg = arg.substr(0, arg.find('='));
    if (std::find(known.begin(), known.end(), arg) != known.end()) continue;
    const std::string near = nearest_name(arg, known);
    if (!near.empty()) return " (did you mean " + near + "?)";
  }
  return "";
}
// For a required argument that is missing: an argument before `--` that looks like an
// option none of the app's (`-d.json`) was taken as one; say so, and how to pass it.
std::string option_like_file(CLI::App& app, int argc, char** argv) {
  std::vector<std::string> known;
  long_options(app, known);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--") break;
    if (arg.size() < 2 || arg[0] != '-' || arg == "-") continue;
    const std::string name = arg.substr(0, arg.find('='));
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    bool short_known = false;
    for (const CLI::Option* o : app.get_options())
      for (const std::string& s : o->get_snames())
        if (name == "-" + s) short_known = true;
    if (short_known) continue;
    return " (\"" + arg + "\" looks like an option; `-- " + arg + "` passes it as a file name)";
  }
  return "";
}
}  // namespace

int run(CLI::App& app, int argc, char** argv, const std::function<void()>& body) {
  const std::string name = app.get_name();
  install_interrupt_cleanup();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    const std::string hint = dynamic_cast<const CLI::ExtrasError*>(&e)     ? option_suggestion(app, argc, argv)
                             : dynamic_cast<const CLI::RequiredError*>(&e) ? option_like_file(app, argc, argv)
                                                                           : "";
    std::cerr << name << ": error: " << e.what() << hint << "\nRun with --help for more information.\n";
    return 2;
  }
  try {
    body();
    return 0;
  } catch (const UsageError& e) {
    std::cerr << name << ": error: " << e.what() << "\nRun with --help for more information.\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return 1;
  } catch (const RunError& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << name << ": error: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return 1;
  }
}

void require_one_stdin(const std::vector<std::pair<std::string, std::string>>& inputs) {
  const std::string* first = nullptr;
  for (const auto& [name, path] : inputs) {
    if (path != "-") continue;
    if (first)
      throw UsageError(*first + " and " + name + " both read standard input (-): it can be read once; give one "
                       "of them as a file");
    first = &name;
  }
}

Eigen::VectorXd parse_numbers(const std::string& text, const std::string& option, Eigen::Index expected) {
  std::vector<double> values;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = text.find(',', pos);
    std::string field = text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    const auto b = field.find_first_not_of(" \t");
    const auto e = field.find_last_not_of(" \t");
    field = b == std::string::npos ? "" : field.substr(b, e - b + 1);
    double v = 0;
    const char* first = field.data() + (!field.empty() && field[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(first, field.data() + field.size(), v);
    if (field.empty() || r.ec != std::errc() || r.ptr != field.data() + field.size() || !std::isfinite(v))
      throw UsageError(option + ": \"" + text + "\" is not a comma-separated list of finite numbers");
    values.push_back(v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (expected >= 0 && static_cast<Eigen::Index>(values.size()) != expected)
    throw UsageError(option + ": expected " + std::to_string(expected) + " values, got " +
                     std::to_string(values.size()));
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

void parse_bandwidth(const std::string& text, MetricInitOptions& options) {
  const std::optional<BandwidthRule> rule = bandwidth_rule_from_name(text);
  if (rule && *rule != BandwidthRule::fixed) {
    options.bandwidth = *rule;
  } else {
    options.bandwidth = BandwidthRule::fixed;
    options.alpha = parse_numbers(text, "--alpha", 1)(0);
    if (options.alpha < 0) throw UsageError("--alpha must be >= 0");
  }
}

const CLI::Validator& finite_number() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        double v = 0;
        const char* first = text.data() + (!text.empty() && text[0] == '+' ? 1 : 0);
        const auto r = std::from_chars(first, text.data() + text.size(), v);
        if (text.empty() || r.ptr != text.data() + text.size() || r.ec == std::errc::invalid_argument)
          return "\"" + text + "\" is not a number";
        if (r.ec == std::errc::result_out_of_range || !std::isfinite(v))
          return "\"" + text + "\" is not a finite number (no nan, inf, or values beyond 1.8e308)";
        return "";
      },
      "FINITE");
  return check;
}

const CLI::Validator& seed_number() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        std::uint64_t v = 0;
        const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
        if (text.empty() || r.ptr != text.data() + text.size() || r.ec != std::errc())
          return "\"" + text + "\" is not a seed: expected a whole number from 0 to 18446744073709551615";
        return "";
      },
      "SEED");
  return check;
}

void note(const std::string& line) { std::cerr << line << '\n'; }

namespace {
double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

void Progress::add_to(CLI::App& app) {
  auto* on = app.add_flag("--progress", forced_on_, "show progress on stderr even when it is not a terminal");
  app.add_flag("--no-progress", forced_off_, "show no progress (by default: when stderr is a terminal)")->excludes(on);
}

void Progress::start(const std::string& tool, bool quiet) {
  tool_ = tool;
  terminal_ = ::isatty(STDERR_FILENO) != 0;
  on_ = forced_on_ || (!forced_off_ && !quiet && terminal_);
  started_ = seconds_now();
}

void Progress::operator()(const std::string& what) {
  if (!on_) return;
  const double now = seconds_now();
  // (The clock to a tenth of a second, then the rule's 4 digits: 0, 1.2, 312.5.)
  const std::string text = tool_ + ": " + num(std::round((now - started_) * 10) / 10) + " s: ";
  const char* head = text.c_str();
  if (terminal_) {
    std::fprintf(stderr, "\r%s%s\033[K", head, what.c_str());
    open_ = true;
  } else if (printed_ < 0 || now - printed_ >= 1.0) {
    std::fprintf(stderr, "%s%s\n", head, what.c_str());
    printed_ = now;
    pending_.clear();
  } else {
    pending_ = head + what;
  }
  std::fflush(stderr);
}

void Progress::done() {
  if (!on_) return;
  if (open_) std::fprintf(stderr, "\n");
  if (!pending_.empty()) std::fprintf(stderr, "%s\n", pending_.c_str());
  open_ = false;
  pending_.clear();
  std::fflush(stderr);
}

void calibrate_band(const std::string& tool, const DmpSet& set, Metric& metric, bool quiet) {
  const std::vector<BandCalibration> found = calibrate_bands(set, metric);
  if (quiet) return;
  for (std::size_t p = 0; p < found.size(); ++p) {
    const BandCalibration& c = found[p];
    note(tool + ": band of piece " + std::to_string(p) + ": scale " + num(c.band.scale) + ", pooling " +
         num(c.band.pooling) + ", distance exponent " + num(c.band.distance) +
         (c.held_out > 0 ? "; held-out coverage " + percent(c.coverage68) + " (68 %), " + percent(c.coverage95) + " (95 %)"
                         : std::string("; nothing varies there (the band is the DMP fit's error)")));
  }
}

}  // namespace tsm::tool
