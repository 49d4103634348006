// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>

#include "tsm/base/errors.hpp"
#include "tsm/formats/recording_import.hpp"

namespace {
int import_error_line(const std::string& text, const tsm::ImportOptions& options, std::string* message) {
  try {
    tsm::import_recording(text, "rec.tsv", options);
  } catch (const tsm::InputError& e) {
    *message = e.what();
    return e.line();
  }
  return -1;
}
}  // namespace

TEST_CASE("glob_match: * is any run, ? any one character", "[io][import]") {
  CHECK(tsm::glob_match("Hand top *", "Hand top X"));
  CHECK_FALSE(tsm::glob_match("Hand top *", "Hand right X"));
  CHECK(tsm::glob_match("*", ""));
  CHECK(tsm::glob_match("a*b*c", "a__b__b__c"));  // backtracking past the first b
  CHECK_FALSE(tsm::glob_match("a*b*c", "a__b__b__"));
  CHECK(tsm::glob_match("?X", "QX"));
  CHECK_FALSE(tsm::glob_match("?X", "X"));
}

TEST_CASE("time units: the four names and their spellings", "[io][import]") {
  CHECK(tsm::seconds_per_time_unit("s") == 1.0);
  CHECK(tsm::seconds_per_time_unit("ms") == 1e-3);
  CHECK(tsm::seconds_per_time_unit("usec") == 1e-6);
  CHECK(tsm::seconds_per_time_unit("NS") == 1e-9);
  CHECK_FALSE(tsm::seconds_per_time_unit("min"));
}

TEST_CASE("a Qualisys-like export: the preamble, tabs and the trailing tab are found", "[io][import]") {
  const std::string text =
      "NO_OF_FRAMES\t3\nFREQUENCY\t60\nTIME_STAMP\t2015-11-12, 11:51:16\t6281.3\nMARKER_NAMES\tA\t\n"
      "Frame\tTime\tA X\tA Y\t\n1\t0.5\t10\t20\t\n2\t0.6\tnull\t21\t\n3\t0.8\t30\t22\t\n";
  tsm::ImportOptions options;
  options.interpolate_missing = true;
  options.scale = 0.001;
  const tsm::ImportedRecording r = tsm::import_recording(text, "rec.tsv", options);
  CHECK(r.header_line == 5);
  CHECK(r.delimiter == '\t');
  CHECK(r.time_column == "Time");
  CHECK(r.trajectory.dof_names == std::vector<std::string>{"A X", "A Y"});  // not the frame counter
  REQUIRE(r.trajectory.samples() == 3);
  CHECK(r.trajectory.t(2) == 0.8);
  // The null at t = 0.6 lies a third of the way from 10 (t = 0.5) to 30 (t = 0.8).
  CHECK(r.trajectory.y(1, 0) == Approx(0.001 * (10 + 20.0 / 3)));
  CHECK(r.trajectory.y(2, 1) == Approx(0.022));
  CHECK(r.interpolated == 1);
  // Refused by default, at its line and column.
  std::string m;
  CHECK(import_error_line(text, {}, &m) == 7);
  CHECK(m.find("column `A X`: a missing value (\"null\")") != std::string::npos);
  // The same with the preamble given.
  tsm::ImportOptions skip;
  skip.skip_rows = 4;
  skip.interpolate_missing = true;
  CHECK(tsm::import_recording(text, "rec.tsv", skip).header_line == 5);
}

TEST_CASE("a CSV with a unit in the time column's name, a text column and an empty last cell", "[io][import]") {
  const std::string text = "\xEF\xBB\xBFtimestamp [ms];status;x\n1000;ok;1\n1010;moving;\n1020;ok;3\n";
  tsm::ImportOptions options;
  options.interpolate_missing = true;
  const tsm::ImportedRecording r = tsm::import_recording(text, "log.csv", options);
  CHECK(r.delimiter == ';');
  CHECK(r.seconds_per_unit == 1e-3);
  CHECK(r.time_unit_source == "the column's name");
  CHECK(r.skipped_columns == std::vector<std::string>{"status"});
  CHECK(r.trajectory.dof_names == std::vector<std::string>{"x"});
  CHECK(r.trajectory.t(1) == Approx(1.01));
  CHECK(r.trajectory.y(1, 0) == Approx(2));  // the empty last cell is a missing value, not a shorter row
  // Trimmed to [1.005, 1.02] s.
  options.start = 1.005;
  const tsm::ImportedRecording trimmed = tsm::import_recording(text, "log.csv", options);
  CHECK(trimmed.trajectory.samples() == 2);
  CHECK(trimmed.rows_trimmed == 1);
}

TEST_CASE("import errors: no header, ragged rows, times that do not increase, options that fit nothing", "[io][import]") {
  std::string m;
  CHECK(import_error_line("1,2\n3,4\n", {}, &m) == 0);
  CHECK(m.find("no header found") != std::string::npos);
  CHECK(import_error_line("t,x\n0,1\n1,2,3\n", {}, &m) == 3);
  CHECK(m.find("expected 2 fields as in the header (line 1), found 3") != std::string::npos);
  CHECK(import_error_line("t,x\n0,1\n0,2\n", {}, &m) == 3);
  CHECK(m.find("expected increasing times") != std::string::npos);
  CHECK(import_error_line("t,x\n0,1\n1,abc\n", {}, &m) == 3);
  CHECK(m.find("\"abc\" is not a number") != std::string::npos);
  tsm::ImportOptions wrong;
  wrong.columns = {"y"};
  CHECK_THROWS_AS(tsm::import_recording("t,x\n0,1\n1,2\n", "r.csv", wrong), tsm::UsageError);
  tsm::ImportOptions unit;
  unit.seconds_per_unit = 1.0;
  CHECK_THROWS_WITH(tsm::import_recording("time (ms),x\n0,1\n1,2\n", "r.csv", unit),
                    Catch::Contains("says its unit is ms, but another unit was given"));
  CHECK_THROWS_WITH(tsm::import_recording("when,x\n0,1\n1,2\n", "r.csv", {}), Catch::Contains("no time column found"));
}
