// SPDX-License-Identifier: BSD-3-Clause
// formats/segmentation_io: the segmentation file written and read back; its refusals
// stand at the offending line.
#include <catch2/catch.hpp>

#include "support/input_error.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/formats/segmentation_io.hpp"

namespace {
tsm::RecordingSegmentation two_demos() {
  tsm::RecordingSegmentation s;
  s.reference = "a";
  tsm::RecordingCut a;
  a.id = "a";
  a.duration = 3;
  a.high_speed = 0.5;
  a.boundaries = {{1.0, tsm::BoundaryKind::rest_start, 0.01, 0.6}, {1.6, tsm::BoundaryKind::rest_end, 0.02, 0.6},
                  {2.2, tsm::BoundaryKind::speed_minimum, 0.1, 0.4}};
  a.rest = {false, true, false, false};
  a.labels = {0, 1, 2, 3};
  tsm::RecordingCut b = a;
  b.id = "b";
  b.boundaries.pop_back();
  b.rest.pop_back();
  b.labels = {0, 1, 3};
  s.demos = {a, b};
  return s;
}

int line_of_error(const std::string& text) {
  return tsm::test::input_error_line([&] { tsm::segmentation_from_document(tsm::parse_json_document(text, "s.json")); });
}
}  // namespace

TEST_CASE("a segmentation file round-trips its boundaries and labels, its record verbatim", "[formats][segmentation]") {
  const tsm::Json json = tsm::segmentation_to_json(two_demos());
  CHECK(json["format"] == "tsm-segmentation");
  CHECK(json["record"]["demos"][0]["boundaries"][2]["kind"] == "speed-minimum");
  CHECK(json["record"]["demos"][0]["boundaries"][2]["prominence"] == 0.4);
  CHECK(json["record"]["demos"][0]["boundaries"][0]["rest_duration"] == 0.6);
  CHECK(json["record"]["settings"]["rest_fraction"] == tsm::CutOptions{}.rest_fraction);
  const tsm::SegmentationFile read = tsm::segmentation_from_document(tsm::parse_json_document(json.dump(), "s.json"));
  REQUIRE(read.demos.size() == 2);
  CHECK(read.demos[0].boundaries == std::vector<double>{1.0, 1.6, 2.2});
  CHECK(read.demos[1].labels == std::vector<int>{0, 1, 3});
  CHECK(read.record == json["record"]);
}

TEST_CASE("segmentation files: bad boundaries, labels and ids are refused at their line", "[formats][segmentation]") {
  const std::string head = "{\"format\": \"tsm-segmentation\", \"version\": 1,\n\"demos\": [\n";
  CHECK(line_of_error(head + "{\"id\": \"a\", \"boundaries\": [1, 0.5],\n\"labels\": [0, 1, 2]}]}") == 3);
  CHECK(line_of_error(head + "{\"id\": \"a\", \"boundaries\": [0],\n\"labels\": [0, 1]}]}") == 3);
  CHECK(line_of_error(head + "{\"id\": \"a\", \"boundaries\": [1],\n\"labels\": [0]}]}") == 4);
  CHECK(line_of_error(head + "{\"id\": \"a\", \"boundaries\": [1],\n\"labels\": [0, -1]}]}") == 4);
  CHECK(line_of_error(head + "{\"id\": \"a\", \"boundaries\": [], \"labels\": [0]},\n{\"id\": \"a\", \"boundaries\": [], \"labels\": [0]}]}") == 4);
  CHECK(line_of_error(head + "{\"id\": \"a\", \"boundaries\": [], \"labels\": [0], \"extra\": 1}]}") == 3);
  CHECK(line_of_error("{\"format\": \"tsm-segmentation\", \"version\": 2, \"demos\": []}") == 1);
  CHECK(line_of_error(head + "]}") == 2);
}
