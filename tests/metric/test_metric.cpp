// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>

#include "support/input_error.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/metric/metric.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/metric/weights.hpp"

namespace {
std::string metric_text(const std::string& pieces, const std::string& names = "[h, v]") {
  return "format: tsm-metric\nversion: 1\nquery_names: " + names + "\nduration: 5\npieces:\n" + pieces;
}
int error_line(const std::string& text, std::string* message) {
  return tsm::test::input_error_line([&] { tsm::metric_from_document(tsm::parse_yaml_document(text, "m.yaml")); }, message);
}
}  // namespace

TEST_CASE("normalize_piece moves the scale of M into alpha", "[metric]") {
  tsm::MetricPiece p;
  Eigen::Matrix2d raw;
  raw << 4, 1, 1, 2;
  tsm::normalize_piece(raw, 0.5, p);
  CHECK(p.M.trace() == Approx(1));
  CHECK(p.alpha == Approx(3));
  CHECK((p.alpha * p.M - 0.5 * raw).norm() < 1e-12);
  tsm::normalize_piece(Eigen::Matrix2d::Zero(), 1, p);
  CHECK(p.alpha == 0);
  CHECK(p.M.isApprox(Eigen::Matrix2d::Identity() / 2));
  p.M << 0.25, 0.1, 0.1, 0.75;
  CHECK(tsm::paper_form(p)(1, 1) == Approx(3));
  CHECK(tsm::paper_form(p)(0, 0) == 1);
}

TEST_CASE("a metric file reads, normalizes a hand-written M, and round-trips", "[metric]") {
  const tsm::RecordedMetric m = tsm::metric_from_document(tsm::parse_yaml_document(
      metric_text("  - {t_begin: 0, t_end: 2, M: [[2, 0], [0, 2]], alpha: 0.5}\n"
                  "  - {t_begin: 2, t_end: 5, M: [[1, 0.2], [0.2, 0.5]], rho: 3}\n"),
      "m.yaml"));
  REQUIRE(m.pieces.size() == 2);
  CHECK(m.pieces[0].alpha == Approx(2.0));
  CHECK(m.pieces[0].M(0, 0) == Approx(0.5));
  CHECK(!m.pieces[0].rho);
  CHECK(*m.pieces[1].rho == 3);
  CHECK(m.piece_at(1.99) == 0);
  CHECK(m.piece_at(2.0) == 1);
  CHECK(m.piece_at(99) == 1);
  const std::string text = tsm::to_json_text(tsm::metric_to_json(m));
  const tsm::RecordedMetric back = tsm::metric_from_document(tsm::parse_json_document(text, "b.json"));
  CHECK(tsm::to_json_text(tsm::metric_to_json(back)) == text);
  CHECK(back.pieces[1].M == m.pieces[1].M);
}

TEST_CASE("bad metrics are refused with the line", "[metric]") {
  std::string msg;
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1, 0], [0]]}\n"), &msg) == 6);
  CHECK(msg.find("must be square") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1]]}\n"), &msg) == 6);
  CHECK(msg.find("expected 2 (one per query name)") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1, 0.5], [0, 1]]}\n"), &msg) == 6);
  CHECK(msg.find("not symmetric") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1, 2], [2, 1]]}\n"), &msg) == 6);
  CHECK(msg.find("negative eigenvalue") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 3, M: [[1, 0], [0, 1]]}\n"
                               "  - {t_begin: 2.5, t_end: 5, M: [[1, 0], [0, 1]]}\n"),
                   &msg) == 7);
  CHECK(msg.find("overlaps") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 2, M: [[1, 0], [0, 1]]}\n"
                               "  - {t_begin: 2.5, t_end: 5, M: [[1, 0], [0, 1]]}\n"),
                   &msg) == 7);
  CHECK(msg.find("gap") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 4, M: [[1, 0], [0, 1]]}\n"), &msg) == 6);
  CHECK(msg.find("must end at the duration 5") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 1, t_end: 5, M: [[1, 0], [0, 1]]}\n"), &msg) == 6);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1, 0], [0, 1]], alpha: -1}\n"), &msg) == 6);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[0, 0], [0, 0]]}\n"), &msg) == 6);
}

TEST_CASE("query names must match the DMP set's", "[metric]") {
  tsm::Metric m;
  m.query_names = {"h", "v"};
  CHECK_NOTHROW(tsm::require_same_queries(m, {"h", "v"}, "m.json"));
  CHECK_THROWS_AS(tsm::require_same_queries(m, {"v", "h"}, "m.json"), tsm::InputError);
}

TEST_CASE("a piece's kernel and ridge read, round-trip, and are checked", "[metric]") {
  const tsm::RecordedMetric m = tsm::metric_from_document(tsm::parse_yaml_document(
      metric_text("  - {t_begin: 0, t_end: 2, M: [[1, 0], [0, 1]]}\n"
                  "  - {t_begin: 2, t_end: 5, M: [[1, 0], [0, 1]], kernel: local-linear, ridge: 0.01}\n"),
      "m.yaml"));
  REQUIRE(m.pieces.size() == 2);
  CHECK(m.pieces[0].kernel == tsm::Kernel::gaussian);
  CHECK(m.pieces[1].kernel == tsm::Kernel::local_linear);
  CHECK(m.pieces[1].ridge == 0.01);
  const tsm::RecordedMetric back =
      tsm::metric_from_document(tsm::parse_json_document(tsm::to_json_text(tsm::metric_to_json(m)), "b.json"));
  CHECK(back.pieces[1].kernel == tsm::Kernel::local_linear);
  CHECK(back.pieces[1].ridge == 0.01);
  CHECK_FALSE(tsm::metric_to_json(back)["pieces"][0].contains("kernel"));
  std::string msg;
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1, 0], [0, 1]], kernel: cubic}\n"), &msg) == 6);
  CHECK(msg.find("unknown kernel \"cubic\", expected gaussian, local-linear or local-quadratic") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1, 0], [0, 1]], ridge: 1}\n"), &msg) == 6);
  CHECK(msg.find("a ridge needs a kernel that takes one: local-linear or local-quadratic") != std::string::npos);
  CHECK(error_line(metric_text("  - {t_begin: 0, t_end: 5, M: [[1, 0], [0, 1]], kernel: local-linear, ridge: -1}\n"),
                   &msg) == 6);
  CHECK(msg.find("expected a ridge >= 0") != std::string::npos);
}
