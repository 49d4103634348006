// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>

#include <cstdio>

#include "support/input_error.hpp"
#include "support/temp_dir.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"

namespace {
struct Fixture {
  tsm::test::TempDir dir;
  Fixture() {
    dir.write("a.csv", "t,x,y\n0,0,0\n1,1,1\n2,2,0\n");
    dir.write("b.csv", "t,x,y\n0,1,0\n1,2,1\n2,3,0\n");
    dir.write("other.csv", "t,x,z\n0,1,0\n1,2,1\n2,3,0\n");
  }
  std::string manifest(const std::string& demos, const std::string& head = "format: tsm-dataset\nversion: 1\n") {
    return dir.write("m.yaml", head + "query_names: [h, v]\ndemos:\n" + demos);
  }
};

int load_error_line(const std::string& path, std::string* message) {
  return tsm::test::input_error_line([&] { tsm::load_dataset(path); }, message);
}

const char* kDemoA = "  - id: a\n    query: [1, 2]\n    trajectory: a.csv\n";
}  // namespace

TEST_CASE("a dataset manifest loads its trajectories relative to itself", "[io][dataset]") {
  Fixture f;
  const tsm::Dataset d =
      tsm::load_dataset(f.manifest(std::string(kDemoA) + "  - id: b\n    query: [3, 4]\n    trajectory: b.csv\n"));
  REQUIRE(d.demos.size() == 2);
  CHECK(d.query_names == std::vector<std::string>{"h", "v"});
  CHECK(d.dof_names == std::vector<std::string>{"x", "y"});
  CHECK(d.demos[1].query(1) == 4.0);
  CHECK(d.demos[1].trajectory.y(2, 0) == 3.0);
}

TEST_CASE("dataset manifest errors name the manifest line", "[io][dataset]") {
  Fixture f;
  std::string m;
  CHECK(load_error_line(f.manifest(std::string(kDemoA) + "  - id: a\n    query: [3, 4]\n    trajectory: b.csv\n"), &m) == 8);
  CHECK(m.find("duplicate demonstration id \"a\"") != std::string::npos);
  CHECK(load_error_line(f.manifest("  - id: a\n    query: [1, 2, 3]\n    trajectory: a.csv\n"), &m) == 6);
  CHECK(m.find("has 3 values, expected 2") != std::string::npos);
  CHECK(load_error_line(f.manifest("  - id: a\n    query: [1, 2]\n    trajectory: none.csv\n"), &m) == 7);
  CHECK(m.find("does not exist") != std::string::npos);
  CHECK(load_error_line(f.manifest(std::string(kDemoA) + "  - id: o\n    query: [1, 2]\n    trajectory: other.csv\n"), &m) == 10);
  CHECK(m.find("degrees of freedom [x, z], expected [x, y]") != std::string::npos);
  CHECK(load_error_line(f.manifest(kDemoA, "format: tsm-dmps\nversion: 1\n"), &m) == 1);
  CHECK(load_error_line(f.manifest(kDemoA, "format: tsm-dataset\nversion: 3\n"), &m) == 2);
  CHECK(load_error_line(f.manifest("  - id: a\n    query: [1, 2]\n"), &m) == 5);
  CHECK(m.find("missing field `demos[0].trajectory`") != std::string::npos);
}

TEST_CASE("unknown manifest fields are refused at their line, with the nearest known name", "[io][dataset]") {
  Fixture f;
  std::string m;
  // A unit that the manifest has no field for (issue 14: `time_unit: ms` passed).
  CHECK(load_error_line(f.manifest(kDemoA, "format: tsm-dataset\nversion: 1\ntime_unit: ms\n"), &m) == 3);
  CHECK(m.find("`time_unit`: unknown field in a dataset manifest (expected query_names, demos, orientations)") != std::string::npos);
  CHECK(m.find("did you mean") == std::string::npos);
  // A misspelled one: the message names the field it probably is.
  CHECK(load_error_line(f.manifest("  - id: a\n    querys: [1, 2]\n    trajectory: a.csv\n"), &m) == 6);
  CHECK(m.find("`demos[0].querys`: unknown field in a demonstration; did you mean `query`? (expected id, query, "
               "trajectory, frames)") != std::string::npos);
  CHECK(load_error_line(f.manifest("  - id: a\n    query: [1, 2]\n    trajectroy: a.csv\n"), &m) == 7);
  CHECK(m.find("did you mean `trajectory`?") != std::string::npos);
}

namespace {
// A one-DOF recording of `samples` samples every `step` from `t0`.
std::string recording(double t0, double step, int samples) {
  std::string text = "t,x\n";
  char line[64];
  for (int k = 0; k < samples; ++k) {
    std::snprintf(line, sizeof line, "%.17g,%d\n", t0 + k * step, k % 7);
    text += line;
  }
  return text;
}
std::vector<std::string> warnings_of(Fixture& f, const std::string& a, const std::string& b) {
  f.dir.write("ta.csv", a);
  f.dir.write("tb.csv", b);
  return tsm::timing_warnings(tsm::load_dataset(
      f.manifest("  - id: a\n    query: [1, 2]\n    trajectory: ta.csv\n  - id: b\n    query: [3, 4]\n    trajectory: tb.csv\n")));
}
bool any_has(const std::vector<std::string>& lines, const std::string& text) {
  for (const std::string& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST_CASE("timing: duration, median-step rate, and warnings for times in the wrong unit", "[io][dataset]") {
  Fixture f;
  const tsm::Timing t = tsm::timing_of(tsm::parse_trajectory_csv("t,x\n1,0\n1.01,0\n1.02,0\n1.5,0\n", "x.csv"));
  CHECK(t.t0 == 1.0);
  CHECK(t.duration == Approx(0.5));
  CHECK(t.rate == Approx(100));  // the median of the steps 0.01, 0.01, 0.48
  // Two seconds at 100 Hz: nothing to say.
  CHECK(warnings_of(f, recording(0, 0.01, 201), recording(0, 0.01, 180)).empty());
  // The same logger's time column in milliseconds: a step of 10 "seconds".
  const auto ms = warnings_of(f, recording(0, 10, 201), recording(0, 10, 180));
  CHECK(ms.size() == 2);
  CHECK(any_has(ms, "demonstration \"a\""));
  CHECK(any_has(ms, "is sampled every 10 s (median step): is its time column in milliseconds?"));
  // Epoch milliseconds: t0 = 1.7e12, and a 2000 s "duration" too.
  const auto epoch = warnings_of(f, recording(1.7e12, 10, 201), recording(1.7e12, 10, 201));
  CHECK(any_has(epoch, "starts at t = 1.7e+12 s, far from 0"));
  // Over an hour.
  CHECK(any_has(warnings_of(f, recording(0, 0.5, 10001), recording(0, 0.5, 10001)), "lasts 5000 s, over an hour"));
  // A 100 Hz and a 50 Hz recording.
  const auto rates = warnings_of(f, recording(0, 0.01, 201), recording(0, 0.02, 101));
  REQUIRE(rates.size() == 1);
  CHECK(rates[0].find("sampling rates differ between demonstrations: 50 Hz (\"b\") to 100 Hz (\"a\")") !=
        std::string::npos);
}

TEST_CASE("nearest_name: edits, swaps and case count one each; far names suggest nothing", "[io][document]") {
  const std::vector<std::string> names{"format", "version", "query_names", "demos"};
  CHECK(tsm::nearest_name("query_name", names) == "query_names");   // one deletion
  CHECK(tsm::nearest_name("Demos", names) == "demos");              // case
  CHECK(tsm::nearest_name("demso", names) == "demos");              // one swap of neighbours
  CHECK(tsm::nearest_name("vresion", names) == "version");
  CHECK(tsm::nearest_name("dmeos_x", names).empty());               // 3 edits in 7 letters: more than a third
  CHECK(tsm::nearest_name("time_unit", names).empty());
  CHECK(tsm::nearest_name("x", {}).empty());
}

TEST_CASE("a manifest written by dataset_manifest reads back", "[io][dataset]") {
  Fixture f;
  std::vector<tsm::ManifestEntry> entries{{"a", Eigen::Vector2d(1, 2), "a.csv", ""}, {"b", Eigen::Vector2d(0.1, 3), "b.csv", "b.frames.csv"}};
  const std::string path = f.dir.write("w.json", tsm::to_json_text(tsm::dataset_manifest({"h", "v"}, entries)));
  const tsm::Dataset d = tsm::load_dataset(path);
  REQUIRE(d.demos.size() == 2);
  CHECK(d.demos[1].query(0) == 0.1);
  CHECK(d.demos[1].id == "b");
  const tsm::Json written = tsm::Json::parse(tsm::to_json_text(tsm::dataset_manifest({"h", "v"}, entries)));
  CHECK_FALSE(written["demos"][0].contains("frames"));  // none: no field
  CHECK(written["demos"][1]["frames"] == "b.frames.csv");
}

TEST_CASE("orientation groups: a non-unit quaternion is refused at its line, a small drift normalized, signs made continuous",
          "[io][dataset][orientation]") {
  tsm::test::TempDir dir;
  const std::string head = "format: tsm-dataset\nversion: 1\nquery_names: [h]\n";
  const std::string group = "orientations:\n  - name: tool\n    dofs: [qw, qx, qy, qz]\n";
  // Line 4 (after a comment line): |q| = 1.2.
  dir.write("bad.csv", "t,x,qw,qx,qy,qz\n0,0,1,0,0,0\n# a comment\n1,1,1.2,0,0,0\n2,2,1,0,0,0\n");
  std::string message;
  const std::string bad = dir.write("bad.yaml", head + "demos:\n  - {id: a, query: [0], trajectory: bad.csv}\n" + group);
  CHECK(load_error_line(bad, &message) == 4);
  CHECK(message.find("columns qw, qx, qy, qz (orientation group \"tool\"): |q| = 1.2, expected a unit quaternion") !=
        std::string::npos);
  // A drift of 1e-4 is normalized; a negated row in the middle is flipped back; both said.
  dir.write("ok.csv", "t,x,qw,qx,qy,qz\n0,0,1.0001,0,0,0\n1,1,-0.8,-0.6,0,0\n2,2,0.6,0.8,0,0\n");
  const tsm::Dataset d = tsm::load_dataset(dir.write("ok.yaml", head + "demos:\n  - {id: a, query: [0], trajectory: ok.csv}\n" + group));
  REQUIRE(d.orientations.size() == 1);
  CHECK(d.demos[0].trajectory.y(0, 1) == 1.0);
  CHECK(d.demos[0].trajectory.y(1, 1) == Approx(0.8));
  CHECK(d.demos[0].trajectory.y(1, 2) == Approx(0.6));
  REQUIRE(d.notes.size() == 2);
  CHECK(d.notes[0] == "orientation group \"tool\": 1 quaternions normalized (|q| was off 1 by up to 0.0001)");
  CHECK(d.notes[1] ==
        "orientation group \"tool\": 1 quaternions negated to make the signs continuous (q and -q are the same rotation)");
  // A group naming a column the trajectories lack, or one column twice.
  const std::string missing = dir.write(
      "m.yaml", head + "demos:\n  - {id: a, query: [0], trajectory: ok.csv}\norientations:\n  - {name: tool, dofs: [qw, qx, qy, qq]}\n");
  CHECK(load_error_line(missing, &message) == 7);
  CHECK(message.find("names the column \"qq\", which the trajectories do not have") != std::string::npos);
  const std::string twice = dir.write(
      "t.yaml", head + "demos:\n  - {id: a, query: [0], trajectory: ok.csv}\norientations:\n  - {name: tool, dofs: [qw, qx, qy, qx]}\n");
  CHECK(load_error_line(twice, &message) == 7);
  CHECK(message.find("the column \"qx\" is in two orientation groups") != std::string::npos);
}
