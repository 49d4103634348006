// SPDX-License-Identifier: BSD-3-Clause
// formats/query_csv: step changes of the query during execution.
#include <catch2/catch.hpp>

#include "support/temp_dir.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/formats/query_csv.hpp"

namespace {
const std::vector<std::string> kNames{"x", "y"};

std::string error_of(const std::string& csv) {
  const tsm::test::TempDir dir;
  const std::string path = dir.write("s.csv", csv);
  try {
    tsm::read_query_schedule(path, kNames);
  } catch (const tsm::InputError& e) {
    CHECK(e.file() == path);
    return std::string(e.what()) + " @" + std::to_string(e.line());
  }
  return "";
}
}  // namespace

TEST_CASE("a schedule's columns may come in any order, and at(t) is the last change at or before t",
          "[io][schedule]") {
  const tsm::test::TempDir dir;
  const tsm::QuerySchedule s = tsm::read_query_schedule(dir.write("s.csv", "t,y,x\n1.5,20,10\n3,40,30\n"), kNames);
  REQUIRE(s.times == std::vector<double>{1.5, 3});
  CHECK(s.queries[0] == Eigen::Vector2d(10, 20));
  CHECK(s.queries[1] == Eigen::Vector2d(30, 40));
  const Eigen::Vector2d initial(1, 2);
  CHECK(s.at(0, initial) == initial);
  CHECK(s.at(1.4999, initial) == initial);
  CHECK(s.at(1.5, initial) == Eigen::Vector2d(10, 20));  // at the change itself: the new query
  CHECK(s.at(2.9, initial) == Eigen::Vector2d(10, 20));
  CHECK(s.at(1e9, initial) == Eigen::Vector2d(30, 40));
}

TEST_CASE("a bad schedule names the file and the line", "[io][schedule]") {
  CHECK_THAT(error_of("x,t,y\n1,2,3\n"), Catch::Contains("the first column must be `t`"));
  CHECK_THAT(error_of("t,x\n1,2\n"), Catch::Contains("no column for the query variable `y`"));
  CHECK_THAT(error_of("t,x,y,z\n1,2,3,4\n"), Catch::Contains("expected exactly the columns t and the query names"));
  CHECK_THAT(error_of("t,x,y\n"), Catch::Contains("no rows"));
  // The third line of the file is the second change, which does not come later.
  CHECK_THAT(error_of("t,x,y\n2,1,1\n2,1,1\n"), Catch::Contains("strictly increasing `t` @3"));
  CHECK_THAT(error_of("t,x,y\n1,a,1\n"), Catch::Contains("@2"));
}
