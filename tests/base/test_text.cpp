// SPDX-License-Identifier: BSD-3-Clause
// base/text and formats/text_file: reading whole files, paths, trimming, and the shortest round-trip numbers
// every file is written with.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>

#include "support/temp_dir.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/text_file.hpp"

TEST_CASE("format_number is the shortest text that reads back to the same double", "[io][text]") {
  CHECK(tsm::format_number(0.1) == "0.1");
  CHECK(tsm::format_number(1.5) == "1.5");
  CHECK(tsm::format_number(-3) == "-3");
  CHECK(tsm::format_number(1e-9) == "1e-09");
  CHECK(tsm::format_number(0.1 + 0.2) == "0.30000000000000004");  // not 0.3: that is another double
  // Random doubles over many magnitudes: strtod of the text gives the same bits.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> mantissa(-1, 1);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int k = 0; k < 2000; ++k) {
    const double v = std::ldexp(mantissa(rng), exponent(rng));
    const std::string text = tsm::format_number(v);
    INFO(text);
    CHECK(std::strtod(text.c_str(), nullptr) == v);
    // Shortest: with one significant digit fewer (printf's rounding) it is another double.
    // (A whole number is written in full when that is the shorter text: 1.2e17 as
    // 126155591835899248, more digits than the double needs; only the other texts count digits.)
    std::string digits = text.substr(0, text.find('e'));
    digits.erase(std::remove_if(digits.begin(), digits.end(), [](char c) { return c == '-' || c == '.'; }),
                 digits.end());
    digits.erase(0, digits.find_first_not_of('0'));
    digits.erase(digits.find_last_not_of('0') + 1);
    const int significant = static_cast<int>(digits.size());
    if (significant > 1 && text.find_first_of(".e") != std::string::npos) {
      char fewer[64];
      std::snprintf(fewer, sizeof fewer, "%.*g", significant - 1, v);
      CHECK(std::strtod(fewer, nullptr) != v);
    }
  }
  std::string out = "x=";
  tsm::append_number(out, 2.25);
  CHECK(out == "x=2.25");
}

TEST_CASE("format_number refuses what no tsm file may contain", "[io][text]") {
  CHECK_THROWS_AS(tsm::format_number(std::numeric_limits<double>::quiet_NaN()), tsm::RunError);
  CHECK_THROWS_AS(tsm::format_number(std::numeric_limits<double>::infinity()), tsm::RunError);
  CHECK_THROWS_AS(tsm::format_number(-std::numeric_limits<double>::infinity()), tsm::RunError);
}

TEST_CASE("trim drops spaces and tabs at both ends only", "[io][text]") {
  CHECK(tsm::trim("  a b\t") == "a b");
  CHECK(tsm::trim("\t\t") == "");
  CHECK(tsm::trim("") == "");
  CHECK(tsm::trim("x") == "x");
  CHECK(tsm::trim(" \nx\n ") == "\nx\n");  // line breaks are not trimmed
}

TEST_CASE("paths: the folder of a file and a path relative to it", "[io][text]") {
  CHECK(tsm::parent_folder("a/b/c.json") == "a/b");
  CHECK(tsm::parent_folder("c.json") == "");
  CHECK(tsm::resolve_relative("demos/dataset.json", "h3.csv") == "demos/h3.csv");
  CHECK(tsm::resolve_relative("dataset.json", "h3.csv") == "h3.csv");
  CHECK(tsm::resolve_relative("demos/dataset.json", "/abs/h3.csv") == "/abs/h3.csv");
  CHECK(tsm::resolve_relative("demos/dataset.json", "../x/h3.csv") == "x/h3.csv");
  CHECK(tsm::resolve_relative("-", "h3.csv") == "h3.csv");  // a manifest on stdin: relative to the working folder
}

TEST_CASE("read_text_file reads the bytes whole and names a missing file", "[io][text]") {
  const tsm::test::TempDir dir;
  const std::string path = dir.path() + "/t.txt";
  const std::string bytes = std::string("line 1\r\nline 2\n\0tail", 20);
  {
    std::ofstream f(path, std::ios::binary);
    f << bytes;
  }
  CHECK(tsm::read_text_file(path) == bytes);
  try {
    tsm::read_text_file(dir.path() + "/missing.txt");
    FAIL("no error");
  } catch (const tsm::InputError& e) {
    CHECK(e.file() == dir.path() + "/missing.txt");
  }
}
