// SPDX-License-Identifier: BSD-3-Clause
// blend/stream: the lines of `blend --stream`, `t q1 q2 ...`.
#include <catch2/catch.hpp>

#include <algorithm>
#include <sstream>

#include "support/paper_fixture.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/blend/stream.hpp"

namespace {
std::string error_of(const std::string& text, Eigen::Index queries = 2) {
  double t = 0;
  Eigen::VectorXd q(queries);
  try {
    tsm::parse_stream_line(text, 7, t, q);
  } catch (const tsm::InputError& e) {
    CHECK(e.file() == "stdin");
    CHECK(e.line() == 7);
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("a stream line is t and the query, by spaces, tabs or commas", "[io][stream]") {
  double t = -1;
  Eigen::VectorXd q(2);
  REQUIRE(tsm::parse_stream_line("0.25 6 2.5", 1, t, q));
  CHECK(t == 0.25);
  CHECK(q == Eigen::Vector2d(6, 2.5));
  REQUIRE(tsm::parse_stream_line("\t1e-3,\t+7 ,-1.5\r", 2, t, q));
  CHECK(t == 0.001);
  CHECK(q == Eigen::Vector2d(7, -1.5));
  // Blank lines and comments are no update, and leave t and q alone.
  CHECK_FALSE(tsm::parse_stream_line("", 3, t, q));
  CHECK_FALSE(tsm::parse_stream_line("   \t", 4, t, q));
  CHECK_FALSE(tsm::parse_stream_line("# t h v", 5, t, q));
  CHECK(t == 0.001);
}

TEST_CASE("a bad stream line names its line and says what was expected", "[io][stream]") {
  CHECK_THAT(error_of("0.1 6"), Catch::Contains("expected 3 numbers (t and the query), found 2"));
  CHECK_THAT(error_of("0.1 6 2 9"), Catch::Contains("more than 3 numbers"));
  CHECK_THAT(error_of("0.1 six 2"), Catch::Contains("\"six\" is not a finite number"));
  CHECK_THAT(error_of("0.1 nan 2"), Catch::Contains("is not a finite number"));
  CHECK_THAT(error_of("0.1 inf 2"), Catch::Contains("is not a finite number"));
  CHECK_THAT(error_of("0.1 1e999 2"), Catch::Contains("is not a finite number"));
  CHECK_THAT(error_of("0.1 2x 2"), Catch::Contains("\"2x\" is not a finite number"));
  CHECK_THAT(error_of("0.1 6 2 # late comment"), Catch::Contains("more than 3 numbers"));
}

TEST_CASE("stream_blend with no update after the first gives the offline blend's trajectory, setpoint by setpoint",
          "[blend][stream]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::Metric& metric = tsm::test::paper_metric(3);
  const double dt = 0.01;
  std::istringstream in("# t h v\n0 6 2.5\n");
  std::ostringstream out;
  tsm::stream_blend(set, metric, std::nullopt, dt, {}, in, out);
  const tsm::Trajectory offline = tsm::blend(set, metric, Eigen::Vector2d(6, 2.5), dt).trajectory;
  std::istringstream lines(out.str());
  std::string text;
  Eigen::Index k = 0;
  while (std::getline(lines, text)) {
    std::istringstream fields(text);
    double t = 0, y = 0;
    fields >> t >> y;
    REQUIRE(k < offline.samples());
    CHECK(t == Approx(offline.t(k)).margin(1e-12));
    CHECK(y == Approx(offline.y(k, 0)).margin(1e-12));
    ++k;
  }
  CHECK(k == offline.samples());
}

TEST_CASE("stream_blend follows a query change from its time on, and refuses time going backwards", "[blend][stream]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::Metric& metric = tsm::test::paper_metric(1);
  std::istringstream in("0 6 2.5\n2 8 1.5\n");
  std::ostringstream out;
  tsm::stream_blend(set, metric, std::nullopt, 0.5, {}, in, out);
  // 0, 0.5, ..., 5: eleven setpoints, each once (the update at 2 emits none twice).
  const std::string text = out.str();
  CHECK(std::count(text.begin(), text.end(), '\n') == 11);
  std::istringstream back("0 6 2.5\n2 8 1.5\n1 6 2.5\n");
  std::ostringstream ignored;
  try {
    tsm::stream_blend(set, metric, std::nullopt, 0.5, {}, back, ignored, "updates.txt");
    FAIL("no error");
  } catch (const tsm::InputError& e) {
    CHECK(e.file() == "updates.txt");
    CHECK(e.line() == 3);
  }
  std::istringstream empty("# nothing\n");
  CHECK_THROWS_AS(tsm::stream_blend(set, metric, std::nullopt, 0.5, {}, empty, ignored), tsm::InputError);
}
