// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Dataset manifest (`format: tsm-dataset`, `version: 1`), JSON or YAML:
// `query_names`, and `demos`: a list of {id, query, trajectory} where `trajectory`
// is a CSV path, relative to the manifest's folder (`../` allowed) or absolute.
// Optionally `orientations`: a list of {name, dofs: [w, x, y, z]}, four of the
// trajectories' columns that hold a unit quaternion each (base/orientation.hpp).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/dataset.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/formats/trajectory_csv.hpp"

namespace tsm {

// Reads the manifest and every trajectory it names. Checks: format and version,
// unique non-empty ids, each query as long as `query_names`, each trajectory file
// present and valid, the same degree-of-freedom names in every trajectory. Each
// orientation group's quaternions: a row whose |q| is off 1 by more than 1e-2 is
// refused at its line, naming the columns; a smaller drift is normalized and the
// signs are made continuous along each recording (q and -q are the same rotation),
// both said in Dataset::notes.
Dataset load_dataset(const std::string& manifest_path);

// Those checks and repairs on every demonstration, for dataset.orientations: a
// quaternion off unit is an InputError at the demonstration's file and the sample's
// line (Trajectory::lines); a group whose name is empty, a column's or another
// group's, or whose columns are not among dataset.dof_names or in another group, a
// UsageError. Notes are appended to dataset.notes.
void repair_orientations(Dataset& dataset);

// A recording's timing as its file gives it: the first time, the duration and the
// rate (one over the median sampling step), in the file's unit, taken as seconds.
struct Timing {
  double t0 = 0, duration = 0, rate = 0;
};
Timing timing_of(const Trajectory& trajectory);

// What looks wrong with the times of a dataset, one sentence per finding (empty when
// nothing does): a recording over an hour long, one whose first time is far from 0
// (|t0| over a minute and over ten durations: an absolute timestamp), a median
// sampling step of a second or more (a time column in milliseconds reads as a 100 Hz
// logger at 0.1 Hz), and rates that differ by more than a factor 1.5 between
// recordings. The DMPs use t - t0, so none of these stops a fit; each is a unit that
// was probably not seconds.
std::vector<std::string> timing_warnings(const Dataset& dataset);

// A manifest document for demonstrations whose CSVs lie beside it (ManifestEntry:
// base/dataset.hpp).
Json dataset_manifest(const std::vector<std::string>& query_names, const std::vector<ManifestEntry>& entries,
                      const std::vector<OrientationGroup>& orientations = {});

}  // namespace tsm
