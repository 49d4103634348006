// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The segmentation file (`format: tsm-segmentation`, `version: 1`;
// schemas/segmentation.schema.json): per demonstration its interior boundaries in
// seconds from its first sample, strictly increasing, and one sub-task label per
// segment (a label >= 0; the same label is the same sub-task in every demonstration);
// then a `record` of the settings and, per boundary, the evidence behind it.
#include <string>
#include <vector>

#include "tsm/formats/document.hpp"
#include "tsm/segment/recordings.hpp"

namespace tsm {

// One demonstration's cut as the file holds it.
struct DemoSegments {
  std::string id;
  std::vector<double> boundaries;
  std::vector<int> labels;  // boundaries.size() + 1
};

struct SegmentationFile {
  std::vector<DemoSegments> demos;
  Json record;  // as written, kept verbatim
};

Json segmentation_to_json(const RecordingSegmentation& segmentation);

// InputError with the line for a bad field: ids empty or repeated, boundaries not
// positive and increasing, a label count other than boundaries + 1.
SegmentationFile segmentation_from_document(const Document& doc);
SegmentationFile load_segmentation(const std::string& path);

}  // namespace tsm
