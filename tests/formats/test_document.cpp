// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <random>
#include <regex>

#include "support/temp_dir.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"

using tsm::Document;
using tsm::InputError;
using tsm::Node;

namespace {
// The line an InputError carries, or -1 when `f` does not throw one.
template <class F>
int error_line(F&& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const InputError& e) {
    if (message) *message = e.what();
    return e.line();
  }
  return -1;
}
}  // namespace

TEST_CASE("JSON values and the line each starts on", "[io][document]") {
  const std::string text = "{\n  \"a\": 1,\n  \"b\": [1.5, -2e3,\n        true],\n  \"c\": {\"d\": \"x\\u00e9\\n\"},\n  \"e\": null\n}";
  const Document doc = tsm::parse_json_document(text, "f.json");
  CHECK(doc.root["a"].get<int>() == 1);
  CHECK(doc.root["b"][1].get<double>() == -2000.0);
  CHECK(doc.root["b"][2].get<bool>());
  CHECK(doc.root["c"]["d"].get<std::string>() == "x\xc3\xa9\n");
  CHECK(doc.root["e"].is_null());
  CHECK(doc.line_of(doc.root) == 1);
  CHECK(doc.line_of(doc.root.at("a")) == 2);
  CHECK(doc.line_of(doc.root.at("b").at(2)) == 4);
  CHECK(doc.line_of(doc.root.at("c").at("d")) == 5);
  // Names, for messages, found by their address in the tree.
  CHECK(doc.name_of(doc.root).empty());
  CHECK(doc.name_of(doc.root.at("b").at(2)) == "b[2]");
  CHECK(doc.name_of(doc.root.at("c").at("d")) == "c.d");
  const tsm::Json elsewhere = 1;
  CHECK(doc.line_of(elsewhere) == 0);  // not a value of this document
  CHECK(doc.name_of(elsewhere).empty());
}

TEST_CASE("a document moved keeps its lines: they hang on the values, not on where the document is", "[io][document]") {
  Document doc = tsm::parse_yaml_document("a:\n  - 1\n  - {b: 2}\n", "m.yaml");
  const Document moved = std::move(doc);
  CHECK(moved.line_of(moved.root) == 1);
  CHECK(moved.line_of(moved.root.at("a").at(1).at("b")) == 3);
  CHECK(moved.name_of(moved.root.at("a").at(1).at("b")) == "a[1].b");
  CHECK(moved.line_of(moved.root.at("a").at(0)) == 2);
}

TEST_CASE("a list's scalars get their lines when first asked, and an error names the element's", "[io][document]") {
  // Parsing records containers and keyed values only; the first question about a
  // list scalar reads the text again recording everything.
  const std::string text = "{\"w\": [1,\n 2,\n 3,\n \"x\",\n 5],\n \"m\": [[1], [2,\n 3]]}";
  const Document doc = tsm::parse_json_document(text, "w.json");
  CHECK(doc.lines.count(&doc.root.at("w")) == 1);
  CHECK(doc.lines.count(&doc.root.at("m").at(1)) == 1);
  CHECK(doc.lines.count(&doc.root.at("w").at(3)) == 0);
  REQUIRE(doc.source);
  std::string message;
  CHECK(error_line([&] { Node::root(doc).at("w").numbers(); }, &message) == 4);
  CHECK(message.find("`w[3]`: expected a number, found a string") != std::string::npos);
  CHECK_FALSE(doc.source);  // read again once, now complete
  CHECK(doc.line_of(doc.root.at("w").at(4)) == 5);
  CHECK(doc.line_of(doc.root.at("m").at(1).at(1)) == 7);
  CHECK(Node::root(doc).at("m").at(1).numbers() == std::vector<double>{2, 3});
}

TEST_CASE("JSON surrogate pairs decode to UTF-8", "[io][document]") {
  const Document doc = tsm::parse_json_document(R"(["\ud83d\ude00"])", "f.json");
  CHECK(doc.root[0].get<std::string>() == "\xF0\x9F\x98\x80");
}

TEST_CASE("JSON syntax errors name the line", "[io][document]") {
  std::string message;
  CHECK(error_line([] { tsm::parse_json_document("{\n\"a\": 1,\n\"b\": ]\n}", "f.json"); }, &message) == 3);
  CHECK(message.rfind("f.json:3: JSON syntax error", 0) == 0);
  CHECK(error_line([] { tsm::parse_json_document("{\"a\": 1,\n \"a\": 2}", "f.json"); }) == 2);  // duplicate
  CHECK(error_line([] { tsm::parse_json_document("[1, 2", "f.json"); }) == 1);
  CHECK(error_line([] { tsm::parse_json_document("[01]", "f.json"); }) == 1);
  CHECK(error_line([] { tsm::parse_json_document("[1] x", "f.json"); }) == 1);
  CHECK(error_line([] { tsm::parse_json_document("[1e999]", "f.json"); }) == 1);
  CHECK(error_line([] { tsm::parse_json_document("[\"\\ud800\"]", "f.json"); }) == 1);
  CHECK(error_line([] { tsm::parse_json_document(std::string(600, '['), "f.json"); }) == 1);
}

TEST_CASE("JSON text must be UTF-8; an error quotes what it read safely", "[io][document]") {
  std::string message;
  // A byte that is no UTF-8 inside a string: refused, not read and written back out.
  CHECK(error_line([] { tsm::parse_json_document("{\"id\":\"a\xff\"}", "f.json"); }, &message) == 1);
  CHECK(message.find("ill-formed UTF-8") != std::string::npos);
  CHECK(message.find("\\xFF") != std::string::npos);  // shown escaped
  CHECK(message.find('\xff') == std::string::npos);     // never the raw byte
  // Overlong and truncated sequences, and a lone continuation byte, too.
  for (const char* bad : {"[\"\xc0\xaf\"]", "[\"\xe2\x82\"]", "[\"\x80\"]"})
    CHECK(error_line([&] { tsm::parse_json_document(bad, "f.json"); }) == 1);
  // Well-formed multi-byte text is kept as it is.
  CHECK(tsm::parse_json_document("[\"h\xc3\xa9 \xe2\x82\xac\"]", "f.json").root[0] == "h\xc3\xa9 \xe2\x82\xac");
  // The line of an error on a later line, and integers beyond int64 as doubles.
  CHECK(error_line([] { tsm::parse_json_document("[1,\n2,\n\"\xff\"]", "f.json"); }) == 3);
  CHECK(tsm::parse_json_document("[18446744073709551615]", "f.json").root[0].is_number_float());
  CHECK(tsm::parse_json_document("[9223372036854775807]", "f.json").root[0].get<std::int64_t>() ==
        9223372036854775807LL);
}

TEST_CASE("YAML scalars follow the core schema, with lines", "[io][document]") {
  const std::string text = "a: 1\nb: 2.5\nc: '3'\nd: true\ne: ~\nf: hello\ng:\n  - 1e3\n  - -4\nh: .inf\n";
  const Document doc = tsm::parse_yaml_document(text, "f.yaml");
  CHECK(doc.root["a"].is_number_integer());
  CHECK(doc.root["b"].get<double>() == 2.5);
  CHECK(doc.root["c"].is_string());
  CHECK(doc.root["d"].get<bool>());
  CHECK(doc.root["e"].is_null());
  CHECK(doc.root["f"].get<std::string>() == "hello");
  CHECK(doc.root["g"][0].get<double>() == 1000.0);
  CHECK(doc.root["g"][1].get<int>() == -4);
  CHECK(std::isinf(doc.root["h"].get<double>()));
  CHECK(doc.line_of(doc.root.at("g").at(1)) == 9);
  CHECK(doc.line_of(doc.root.at("f")) == 6);
}

namespace {
// Whether strtod reads `text` without overflow or underflow (ERANGE).
bool in_range(const std::string& text) {
  errno = 0;
  std::strtod(text.c_str(), nullptr);
  return errno != ERANGE;
}
}  // namespace

TEST_CASE("YAML scalars resolve as the core schema's regular expressions say", "[io][document]") {
  // The schema's own definitions (YAML 1.2, 10.3.2) as std::regex, the reference for
  // the plain scanner the reader uses, over random texts of the characters that matter.
  const std::regex int_re("[-+]?[0-9]+");
  const std::regex float_re("[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  std::mt19937_64 rng(21);
  const std::string alphabet = "0123456789..eE+-";
  std::uniform_int_distribution<std::size_t> pick(0, alphabet.size() - 1), length(1, 7);
  int numbers = 0;
  for (int k = 0; k < 3000; ++k) {
    std::string text;
    for (std::size_t n = length(rng); n > 0; --n) text += alphabet[pick(rng)];
    if (text[0] == '-' && text.size() == 1) continue;  // a block sequence, not a scalar
    tsm::Document doc;
    try {
      doc = tsm::parse_yaml_document("a: " + text + "\n", "f.yaml");
    } catch (const InputError&) {
      continue;  // not a YAML scalar at all
    }
    INFO("'" << text << "'");
    const tsm::Json& v = doc.root["a"];
    if (std::regex_match(text, int_re) && (text.size() < 19)) {
      CHECK(v.is_number_integer());
      CHECK(v.get<std::int64_t>() == std::stoll(text));
      ++numbers;
    } else if (std::regex_match(text, float_re) && in_range(text)) {
      REQUIRE(v.is_number_float());
      CHECK(v.get<double>() == std::strtod(text.c_str(), nullptr));
      ++numbers;
    } else {
      CHECK(v.is_string());  // (a float beyond a double's range, either way, stays text, as it always has)
      CHECK(v.get<std::string>() == text);
    }
  }
  CHECK(numbers > 300);  // the draw reaches both kinds
  // The special values and their spellings.
  const Document doc = tsm::parse_yaml_document("a: -.Inf\nb: +.inf\nc: .NaN\nd: Null\ne: FALSE\nf: .inf.\n", "f.yaml");
  CHECK(doc.root["a"].get<double>() == -HUGE_VAL);
  CHECK(doc.root["b"].get<double>() == HUGE_VAL);
  CHECK(std::isnan(doc.root["c"].get<double>()));
  CHECK(doc.root["d"].is_null());
  CHECK(doc.root["e"] == false);
  CHECK(doc.root["f"] == ".inf.");
}

TEST_CASE("YAML syntax errors and duplicate keys name the line", "[io][document]") {
  CHECK(error_line([] { tsm::parse_yaml_document("a: 1\nb: [1, 2\nc: 3\n", "f.yaml"); }) > 0);
  CHECK(error_line([] { tsm::parse_yaml_document("a: 1\nb:\n  c: 1\n   d: 2\n", "f.yaml"); }) == 4);
  CHECK(error_line([] { tsm::parse_yaml_document("a: 1\na: 2\n", "f.yaml"); }) == 2);
}

TEST_CASE("load_document picks the syntax by extension or first character", "[io][document]") {
  tsm::test::TempDir dir;
  CHECK(tsm::load_document(dir.write("a.json", "{\"x\": 1}")).root["x"] == 1);
  CHECK(tsm::load_document(dir.write("a.yaml", "x: 2\n")).root["x"] == 2);
  CHECK(tsm::load_document(dir.write("a.conf", "  {\"x\": 3}")).root["x"] == 3);
  CHECK(tsm::load_document(dir.write("b.conf", "x: 4")).root["x"] == 4);
  CHECK(error_line([&] { tsm::load_document(dir.write("e.yaml", "")); }) == 0);
  CHECK(error_line([&] { tsm::load_document(dir.path() + "/missing.json"); }) == 0);
}

TEST_CASE("Node accessors report the field, the file and the line", "[io][document]") {
  const Document doc = tsm::parse_yaml_document("format: x\nversion: 1\nlist: [1, 2, a]\nn: 1.5\n", "f.yaml");
  const Node root = Node::root(doc);
  std::string message;
  CHECK(error_line([&] { root.at("list").numbers(); }, &message) == 3);
  CHECK(message.find("`list[2]`: expected a number, found a string") != std::string::npos);
  CHECK(error_line([&] { root.at("n").integer(); }, &message) == 4);
  CHECK(error_line([&] { root.at("missing"); }, &message) == 1);
  CHECK(message.find("missing field `missing`") != std::string::npos);
  CHECK(root.at("list").size() == 3);
}

TEST_CASE("require_format refuses an unknown format and a newer version", "[io][document]") {
  std::string message;
  const Document other = tsm::parse_yaml_document("format: tsm-other\nversion: 1\n", "f.yaml");
  CHECK(error_line([&] { tsm::require_format(Node::root(other), "tsm-dataset", 1); }, &message) == 1);
  CHECK(message.find("unknown format \"tsm-other\", expected \"tsm-dataset\"") != std::string::npos);
  const Document newer = tsm::parse_yaml_document("format: tsm-dataset\nversion: 2\n", "f.yaml");
  CHECK(error_line([&] { tsm::require_format(Node::root(newer), "tsm-dataset", 1); }, &message) == 2);
  CHECK(message.find("newer") != std::string::npos);
  const Document ok = tsm::parse_yaml_document("format: tsm-dataset\nversion: 1\n", "f.yaml");
  CHECK_NOTHROW(tsm::require_format(Node::root(ok), "tsm-dataset", 1));
}

TEST_CASE("to_json_text writes shortest round-trip numbers and reads back the same", "[io][document]") {
  tsm::Json value = tsm::Json::object();
  value["a"] = 0.1;
  value["b"] = std::vector<double>{1.0 / 3.0, -2.5e-300, 1e21, 3.0};
  value["c"] = "quote \" and \\ and \x01";
  value["d"] = tsm::Json::array({tsm::Json::object({{"x", 1}}), 2});
  const std::string text = tsm::to_json_text(value);
  CHECK(text.find("\"a\": 0.1,") != std::string::npos);
  CHECK(text.find("[0.3333333333333333, -2.5e-300, 1e+21, 3]") != std::string::npos);
  const Document back = tsm::parse_json_document(text, "x.json");
  CHECK(back.root["b"][0].get<double>() == 1.0 / 3.0);
  CHECK(back.root["b"][1].get<double>() == -2.5e-300);
  CHECK(back.root["c"] == value["c"]);
  CHECK(back.root["d"] == value["d"]);
  CHECK(tsm::to_json_text(back.root) == text);
  tsm::Json bad = tsm::Json::array({std::nan("")});
  CHECK_THROWS_AS(tsm::to_json_text(bad), tsm::RunError);
}
