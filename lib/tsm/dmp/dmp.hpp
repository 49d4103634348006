// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// One demonstration encoded as a multi-DOF discrete DMP (see formulation.hpp for
// the equations), and the set of them that dmp-fit writes.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/orientation.hpp"
#include "tsm/dmp/formulation.hpp"

namespace tsm {

// The sample times of the demonstration, kept so that a rollout with no options
// reproduces it on its own grid. Uniform grids are stored as (t0, dt, samples).
struct TimeGrid {
  Eigen::VectorXd t;
  bool uniform() const;
};

struct Dmp {
  std::string id;
  Eigen::VectorXd query;
  double t0 = 0;                    // time of the first sample
  double duration = 1;              // tau: last sample time - t0
  Eigen::VectorXd start;            // y0
  Eigen::VectorXd start_velocity;   // y'(t0): the rollout starts with z = tau y'(t0)
  Eigen::VectorXd goal;             // g: the last sample
  Eigen::MatrixXd weights;          // dofs x basis_count
  TimeGrid grid;
  double rmse = 0;                  // reproduction RMSE over samples and DOFs
  Eigen::VectorXd rmse_per_dof;
  // With sub-tasks (DmpSet::sub_tasks): the interior boundaries in seconds from t0, in
  // the demonstration's own time; `grid` and the DMP are then in registered time
  // (time_warp.hpp). Empty otherwise.
  Eigen::VectorXd boundaries;
  // Per orientation group of the set (DmpSet::orientations): its goal quaternion g,
  // the frame its rows' rotation vectors e = Log(q g^-1) are relative to. 4 x groups.
  Eigen::Matrix4Xd orientation_goals;

  Eigen::Index dofs() const { return start.size(); }
};

// The sub-tasks every demonstration of a set goes through (dmp-fit --segments): their
// labels in order, and the common phases p_k of the interior boundaries in
// registered time (time_warp.hpp). Empty: a set fitted on its own time.
struct SubTasks {
  std::vector<int> labels;
  Eigen::VectorXd phases;  // labels.size() - 1, strictly increasing in (0, 1)
  bool empty() const { return labels.empty(); }
};

struct DmpSet {
  Formulation formulation;
  double regularization = 1e-9;
  // The DMPs' rows: a position per row, and three rotation-vector rows per
  // orientation group (base/orientation.hpp; layout() turns them into the output's
  // columns).
  std::vector<std::string> dof_names;
  std::vector<OrientationGroup> orientations;
  std::vector<std::string> query_names;
  std::vector<Dmp> dmps;
  SubTasks sub_tasks;

  // The DMP with this id; UsageError naming the known ids when there is none.
  const Dmp& find(const std::string& id) const;
  PoseLayout layout() const { return pose_layout(dof_names, orientations); }
  // The columns a rollout or a blend writes: dof_names, with each group's three rows
  // turned into its four quaternion columns.
  std::vector<std::string> output_names() const { return orientations.empty() ? dof_names : layout().columns; }
};

// For what needs a query per demonstration (a metric, a blend): InputError naming `file`
// when the set has no query variables (a dataset imported without --queries), saying
// how to give them.
void require_queries(const DmpSet& set, const std::string& file);

}  // namespace tsm
