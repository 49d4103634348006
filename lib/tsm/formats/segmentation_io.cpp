// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/segmentation_io.hpp"

#include <set>

#include "tsm/base/text.hpp"

namespace tsm {

Json segmentation_to_json(const RecordingSegmentation& s) {
  Json doc;
  doc["format"] = "tsm-segmentation";
  doc["version"] = 1;
  Json demos = Json::array(), evidence = Json::array();
  for (const RecordingCut& cut : s.demos) {
    Json d, e;
    d["id"] = cut.id;
    Json boundaries = Json::array(), items = Json::array(), rests = Json::array();
    for (const CutBoundary& b : cut.boundaries) {
      boundaries.push_back(b.t);
      Json item;
      item["t"] = b.t;
      item["kind"] = boundary_kind_names.name(b.kind);
      item["speed"] = b.speed;
      item[b.kind == BoundaryKind::speed_minimum ? "prominence" : "rest_duration"] = b.measure;
      items.push_back(std::move(item));
    }
    for (bool r : cut.rest) rests.push_back(r);
    d["boundaries"] = std::move(boundaries);
    d["labels"] = cut.labels;
    demos.push_back(std::move(d));
    e["id"] = cut.id;
    e["duration"] = cut.duration;
    e["high_speed"] = cut.high_speed;
    e["rest"] = std::move(rests);
    e["boundaries"] = std::move(items);
    evidence.push_back(std::move(e));
  }
  doc["demos"] = std::move(demos);
  Json record;
  record["made_by"] = "segment";
  record["mode"] = "recordings";
  const CutOptions& o = s.options;
  record["settings"] = Json{{"smoothing", o.smoothing},
                            {"high_quantile", o.high_quantile},
                            {"rest_fraction", o.rest_fraction},
                            {"rest_duration", o.rest_duration},
                            {"minimum_depth", o.minimum_depth},
                            {"minimum_prominence", o.minimum_prominence}};
  record["labels"] = Json{{"rule", "segments aligned by dynamic time warping onto the reference's"},
                          {"reference", s.reference}};
  record["demos"] = std::move(evidence);
  doc["record"] = std::move(record);
  return doc;
}

SegmentationFile segmentation_from_document(const Document& doc) {
  const Node root = format_root(doc, "tsm-segmentation", 1);
  require_known_fields(root, {"format", "version", "demos", "record"}, "a segmentation file");
  SegmentationFile out;
  const Node demos = root.at("demos");
  if (demos.size() == 0) demos.fail("expected at least one demonstration");
  std::set<std::string> ids;
  for (const Node& entry : demos.items()) {
    require_known_fields(entry, {"id", "boundaries", "labels"}, "a demonstration's segments");
    DemoSegments d;
    const Node id = entry.at("id");
    d.id = id.string();
    if (d.id.empty()) id.fail("expected a non-empty id");
    if (!ids.insert(d.id).second) id.fail("duplicate demonstration id \"" + excerpt(d.id) + "\"");
    const Node boundaries = entry.at("boundaries");
    d.boundaries = boundaries.numbers();
    for (std::size_t k = 0; k < d.boundaries.size(); ++k)
      if (!(d.boundaries[k] > (k ? d.boundaries[k - 1] : 0.0)))
        boundaries.fail("expected boundaries in seconds after the first sample, strictly increasing");
    const Node labels = entry.at("labels");
    for (const Node& label : labels.items()) {
      const std::int64_t l = label.integer();
      if (l < 0 || l > 1000000) label.fail("expected a label from 0 to 1000000");
      d.labels.push_back(static_cast<int>(l));
    }
    if (d.labels.size() != d.boundaries.size() + 1)
      labels.fail("has " + std::to_string(d.labels.size()) + " labels, expected " +
                  std::to_string(d.boundaries.size() + 1) + " (one per segment: the boundaries plus one)");
    out.demos.push_back(std::move(d));
  }
  if (root.has("record")) out.record = doc.root.at("record");
  return out;
}

SegmentationFile load_segmentation(const std::string& path) { return segmentation_from_document(load_document(path)); }

}  // namespace tsm
