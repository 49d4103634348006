// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A task report as JSON (`format: tsm-report`, `version: 1`; schemas/report.schema.json):
// format, version, task, query, cost, success, then `measures` in the report's order
// (a measure with no value is null).
#include "tsm/formats/document.hpp"
#include "tsm/sim/report.hpp"

namespace tsm {

Json report_to_json(const TaskReport& report);

}  // namespace tsm
