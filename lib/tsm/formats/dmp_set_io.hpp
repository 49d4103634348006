// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The DMP set file (`format: tsm-dmps`, `version: 1`): the formulation and its
// constants, the basis, `dof_names`, `query_names`, and for each demonstration its
// id, query, time grid, duration, start, start velocity, goal, weights and
// reproduction RMSE. Schema: schemas/dmps.schema.json.
#include <string>

#include "tsm/dmp/dmp.hpp"
#include "tsm/formats/document.hpp"

namespace tsm {

Json dmp_set_to_json(const DmpSet& set);
DmpSet dmp_set_from_document(const Document& doc);
DmpSet load_dmp_set(const std::string& path);

}  // namespace tsm
