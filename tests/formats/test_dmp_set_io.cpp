// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>

#include "support/input_error.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/base/errors.hpp"

namespace {
tsm::DmpSet small_set(bool uniform_grid) {
  tsm::Dataset dataset;
  dataset.query_names = {"h"};
  dataset.dof_names = {"x", "y"};
  for (int i = 0; i < 2; ++i) {
    tsm::Demonstration demo;
    demo.id = "d" + std::to_string(i);
    demo.query = Eigen::VectorXd::Constant(1, i + 0.5);
    demo.trajectory.dof_names = dataset.dof_names;
    const int n = 60;
    demo.trajectory.t.resize(n);
    demo.trajectory.y.resize(n, 2);
    for (int k = 0; k < n; ++k) {
      const double t = uniform_grid ? 0.05 * k : 0.05 * k + 0.01 * std::sin(k);
      demo.trajectory.t(k) = t;
      demo.trajectory.y(k, 0) = std::sin(t + i);
      demo.trajectory.y(k, 1) = t * t;
    }
    dataset.demos.push_back(demo);
  }
  tsm::Formulation f;
  f.basis_count = 20;
  return tsm::fit_dmp_set(f, 1e-9, dataset);
}

int error_line(const std::string& text, std::string* message) {
  return tsm::test::input_error_line([&] { tsm::dmp_set_from_document(tsm::parse_json_document(text, "s.json")); }, message);
}
}  // namespace

TEST_CASE("a DMP set survives writing and reading bit for bit", "[dmp][io]") {
  for (bool uniform : {true, false}) {
    const tsm::DmpSet set = small_set(uniform);
    const std::string text = tsm::to_json_text(tsm::dmp_set_to_json(set));
    CHECK((text.find("\"samples\"") != std::string::npos) == uniform);
    const tsm::DmpSet back = tsm::dmp_set_from_document(tsm::parse_json_document(text, "s.json"));
    REQUIRE(back.dmps.size() == 2);
    CHECK(back.formulation.name() == set.formulation.name());
    CHECK(back.formulation.basis_count == 20);
    CHECK(back.dof_names == set.dof_names);
    for (std::size_t i = 0; i < 2; ++i) {
      CHECK(back.dmps[i].weights == set.dmps[i].weights);
      CHECK(back.dmps[i].start == set.dmps[i].start);
      CHECK(back.dmps[i].start_velocity == set.dmps[i].start_velocity);
      CHECK(back.dmps[i].goal == set.dmps[i].goal);
      CHECK(back.dmps[i].query == set.dmps[i].query);
      CHECK((back.dmps[i].grid.t - set.dmps[i].grid.t).cwiseAbs().maxCoeff() < 1e-12);
    }
    CHECK(tsm::to_json_text(tsm::dmp_set_to_json(back)) == text);
  }
}

TEST_CASE("a DMP set with inconsistent sizes or names is refused with the line", "[dmp][io]") {
  const std::string text = tsm::to_json_text(tsm::dmp_set_to_json(small_set(true)));
  std::string m;
  std::string bad = text;
  bad.replace(bad.find("\"linear-phase\""), 14, "\"spline\"");
  CHECK(error_line(bad, &m) == 5);
  CHECK(m.find("unknown DMP formulation") != std::string::npos);
  bad = text;
  bad.replace(bad.find("\"count\": 20"), 11, "\"count\": 21");
  CHECK(error_line(bad, &m) > 0);
  CHECK(m.find("expected 21 (one per basis function)") != std::string::npos);
  bad = text;
  bad.replace(bad.find("\"query\": [0.5]"), 14, "\"query\": [0.5, 1]");
  CHECK(error_line(bad, &m) > 0);
  CHECK(m.find("`demos[0].query`: has 2 values, expected 1") != std::string::npos);
  bad = text;
  bad.replace(bad.find("\"version\": 1"), 12, "\"version\": 9");
  CHECK(error_line(bad, &m) == 3);
}

TEST_CASE("a set on registered sub-tasks keeps its phases and boundaries, and refuses a bad one with the line",
          "[dmp][io][time_warp]") {
  tsm::DmpSet set = small_set(true);
  set.sub_tasks.labels = {0, 1};
  set.sub_tasks.phases = Eigen::VectorXd::Constant(1, 0.5);
  for (tsm::Dmp& d : set.dmps) d.boundaries = Eigen::VectorXd::Constant(1, 1.25);
  const std::string text = tsm::to_json_text(tsm::dmp_set_to_json(set));
  const tsm::DmpSet back = tsm::dmp_set_from_document(tsm::parse_json_document(text, "s.json"));
  CHECK(back.sub_tasks.labels == set.sub_tasks.labels);
  CHECK(back.sub_tasks.phases == set.sub_tasks.phases);
  CHECK(back.dmps[1].boundaries == set.dmps[1].boundaries);
  CHECK(tsm::to_json_text(tsm::dmp_set_to_json(back)) == text);
  std::string m, bad = text;
  bad.replace(bad.find("\"boundaries\": [1.25]"), 20, "\"boundaries\": [9.5]");  // past the 2.95 s duration
  CHECK(error_line(bad, &m) > 0);
  CHECK(m.find("expected strictly increasing boundaries between 0 and the duration") != std::string::npos);
  bad = text;
  bad.replace(bad.find("\"phases\": [0.5]"), 15, "\"phases\": [1.5]");
  CHECK(error_line(bad, &m) > 0);
  CHECK(m.find("phases between 0 and 1") != std::string::npos);
}

TEST_CASE("a set with orientation groups keeps them and its goals bit for bit, and refuses a non-unit goal",
          "[dmp][io][orientation]") {
  tsm::Dataset dataset;
  dataset.query_names = {"h"};
  dataset.dof_names = {"qw", "qx", "qy", "qz", "x"};
  dataset.orientations = {{"tool", {"qw", "qx", "qy", "qz"}}};
  for (int i = 0; i < 2; ++i) {
    tsm::Demonstration demo;
    demo.id = "d" + std::to_string(i);
    demo.query = Eigen::VectorXd::Constant(1, i);
    demo.trajectory.dof_names = dataset.dof_names;
    demo.trajectory.t = Eigen::VectorXd::LinSpaced(60, 0, 1);
    demo.trajectory.y.resize(60, 5);
    for (int k = 0; k < 60; ++k) {
      const double a = 0.5 * (1 + i) * demo.trajectory.t(k);
      demo.trajectory.y.row(k) << std::cos(a), 0, std::sin(a), 0, a;
    }
    dataset.demos.push_back(demo);
  }
  tsm::Formulation f;
  f.basis_count = 20;
  const tsm::DmpSet set = tsm::fit_dmp_set(f, 1e-9, dataset);
  CHECK(set.dof_names == std::vector<std::string>{"tool.rx", "tool.ry", "tool.rz", "x"});
  const std::string text = tsm::to_json_text(tsm::dmp_set_to_json(set));
  const tsm::DmpSet back = tsm::dmp_set_from_document(tsm::parse_json_document(text, "s.json"));
  REQUIRE(back.orientations.size() == 1);
  CHECK(back.orientations[0].columns[2] == "qy");
  CHECK(back.dmps[1].orientation_goals == set.dmps[1].orientation_goals);
  CHECK(back.output_names() == dataset.dof_names);
  CHECK(tsm::to_json_text(tsm::dmp_set_to_json(back)) == text);
  std::string m;
  tsm::Json two = tsm::dmp_set_to_json(set);
  two["demos"][0]["orientation_goals"].push_back(std::vector<double>{1, 0, 0, 0});
  CHECK(error_line(tsm::to_json_text(two), &m) > 0);
  CHECK(m.find("expected one per orientation group (1)") != std::string::npos);
  tsm::Json long_goal = tsm::dmp_set_to_json(set);
  long_goal["demos"][1]["orientation_goals"][0] = std::vector<double>{2, 0, 0, 0};
  CHECK(error_line(tsm::to_json_text(long_goal), &m) > 0);
  CHECK(m.find("expected a unit quaternion") != std::string::npos);
}
