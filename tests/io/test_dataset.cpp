// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>

#include "support/temp_dir.hpp"
#include "tsm/io/dataset.hpp"
#include "tsm/io/document.hpp"
#include "tsm/io/errors.hpp"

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
  try {
    tsm::load_dataset(path);
  } catch (const tsm::InputError& e) {
    *message = e.what();
    return e.line();
  }
  return -1;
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

TEST_CASE("a manifest written by dataset_manifest reads back", "[io][dataset]") {
  Fixture f;
  std::vector<tsm::ManifestEntry> entries{{"a", Eigen::Vector2d(1, 2), "a.csv"}, {"b", Eigen::Vector2d(0.1, 3), "b.csv"}};
  const std::string path = f.dir.write("w.json", tsm::to_json_text(tsm::dataset_manifest({"h", "v"}, entries)));
  const tsm::Dataset d = tsm::load_dataset(path);
  REQUIRE(d.demos.size() == 2);
  CHECK(d.demos[1].query(0) == 0.1);
  CHECK(d.demos[1].id == "b");
}
