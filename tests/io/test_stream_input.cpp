// SPDX-License-Identifier: BSD-3-Clause
// io/stream_input: the lines of `blend --stream`, `t q1 q2 ...`.
#include <catch2/catch.hpp>

#include "tsm/base/errors.hpp"
#include "tsm/io/stream_input.hpp"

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
