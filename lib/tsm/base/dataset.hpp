// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A set of demonstrations: each a trajectory and the query that describes its
// situation. The manifest that names them on disk is formats/dataset.hpp's; this type
// knows no file format.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/orientation.hpp"
#include "tsm/base/trajectory.hpp"

namespace tsm {

struct Demonstration {
  std::string id;
  Eigen::VectorXd query;
  std::string trajectory_path;  // where it was read from (the manifest's, resolved against its folder)
  Trajectory trajectory;
};

struct Dataset {
  std::vector<std::string> query_names;
  std::vector<std::string> dof_names;  // the same for every demonstration
  std::vector<Demonstration> demos;
  // Columns that hold unit quaternions (base/orientation.hpp), made unit and
  // sign-continuous by the reader, and what it did to them, one sentence each.
  std::vector<OrientationGroup> orientations;
  std::vector<std::string> notes;
};

// A demonstration as a manifest lists it: its id, its query and its trajectory's
// path relative to the manifest.
struct ManifestEntry {
  std::string id;
  Eigen::VectorXd query;
  std::string trajectory;
  std::string frames;  // optional: a CSV of t and the recording's frame numbers (demo-import), "" for none
};

}  // namespace tsm
