// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <random>

#include "tsm/base/errors.hpp"
#include "tsm/formats/trajectory_csv.hpp"

namespace {
int csv_error_line(const std::string& text, std::string* message = nullptr) {
  try {
    tsm::parse_trajectory_csv(text, "demo.csv");
  } catch (const tsm::InputError& e) {
    if (message) *message = e.what();
    CHECK(e.file() == "demo.csv");
    return e.line();
  }
  return -1;
}
}  // namespace

TEST_CASE("trajectory CSV accepts CRLF, quoted headers, comments and no final newline", "[io][csv]") {
  const tsm::Trajectory tr =
      tsm::parse_trajectory_csv("# a comment\r\n\"t\", \"x, mm\" ,y\r\n\r\n0,1,2\r\n# mid\r\n0.5,+3,-4e-1", "d.csv");
  REQUIRE(tr.samples() == 2);
  REQUIRE(tr.dof_names == std::vector<std::string>{"x, mm", "y"});
  CHECK(tr.t(1) == 0.5);
  CHECK(tr.y(1, 0) == 3.0);
  CHECK(tr.y(1, 1) == -0.4);
}

TEST_CASE("trajectory CSV errors name the line and say what was expected", "[io][csv]") {
  std::string m;
  CHECK(csv_error_line("", &m) == 0);
  CHECK(m.find("empty file") != std::string::npos);
  CHECK(csv_error_line("t,x\n", &m) == 1);
  CHECK(m.find("header only") != std::string::npos);
  CHECK(csv_error_line("t,x\n0,1\n1,2,3\n", &m) == 3);
  CHECK(m.find("expected 2 fields") != std::string::npos);
  CHECK(csv_error_line("t,x\n0,1\n1,abc\n", &m) == 3);
  CHECK(m.find("\"abc\" is not a number") != std::string::npos);
  CHECK(csv_error_line("t,x\n0,nan\n", &m) == 2);
  CHECK(m.find("NaN or infinity") != std::string::npos);
  CHECK(csv_error_line("t,x\n0,1\n1,-inf\n") == 3);
  CHECK(csv_error_line("t,x\n0,1\n1,1e999\n") == 3);
  CHECK(csv_error_line("t,x\n0,1\n1,2\n1,3\n", &m) == 4);
  CHECK(m.find("strictly increasing") != std::string::npos);
  CHECK(csv_error_line("time,x\n0,1\n", &m) == 1);
  CHECK(csv_error_line("t\n0\n") == 1);
  CHECK(csv_error_line("t,x,x\n0,1,2\n") == 1);
  CHECK(csv_error_line("t,\"x\n0,1\n") == 1);
  CHECK(csv_error_line("t,x\n0,\n") == 2);
}

TEST_CASE("trajectory CSV: an Excel byte-order mark is skipped; semicolons and tabs are named", "[io][csv]") {
  // Excel's "CSV UTF-8" starts with EF BB BF.
  const tsm::Trajectory tr = tsm::parse_trajectory_csv("\xEF\xBB\xBFt,x\n0,1\n1,2\n", "d.csv");
  CHECK(tr.dof_names == std::vector<std::string>{"x"});
  std::string m;
  // A German-locale export: BOM, semicolons, decimal commas.
  CHECK(csv_error_line("\xEF\xBB\xBFt;x;y\n0;1,5;2\n", &m) == 1);
  CHECK(m.find("one column named `t;x;y`; the line is separated by semicolons, expected commas") != std::string::npos);
  CHECK(csv_error_line("t\tx\n0\t1\n", &m) == 1);
  CHECK(m.find("separated by tabs, expected commas") != std::string::npos);
  // A comma header, then a row with another separator.
  CHECK(csv_error_line("t,x\n0,1\n1;2\n", &m) == 3);
  CHECK(m.find("expected 2 fields as in the header, found 1; the line is separated by semicolons") != std::string::npos);
  // A header with commas and a semicolon inside a name is fine.
  CHECK(tsm::parse_trajectory_csv("t,\"x;mm\"\n0,1\n", "d.csv").dof_names == std::vector<std::string>{"x;mm"});
}

TEST_CASE("trajectory CSV round-trips every double exactly", "[io][csv]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  tsm::Trajectory tr;
  tr.dof_names = {"a", "b", "c"};
  tr.t.resize(50);
  tr.y.resize(50, 3);
  double t = 0;
  for (int k = 0; k < 50; ++k) {
    t += std::fabs(u(rng)) * 1e-3 + 1e-9;
    tr.t(k) = t;
    for (int j = 0; j < 3; ++j) tr.y(k, j) = u(rng) * std::pow(10.0, j * 7 - 7);
  }
  const tsm::Trajectory back = tsm::parse_trajectory_csv(tsm::format_trajectory_csv(tr), "x.csv");
  CHECK(back.dof_names == tr.dof_names);
  CHECK(back.t == tr.t);
  CHECK(back.y == tr.y);
}
