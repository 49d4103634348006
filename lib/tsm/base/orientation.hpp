// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Orientation groups: four of a trajectory's columns that hold one unit quaternion
// (w, x, y, z), and how the DMPs represent them.
//
// Columns and rows. A dataset's trajectories have *columns* (positions, and four per
// group). Its DMPs have *rows*: each position column is a row, and each group is three
// rows NAME.rx, NAME.ry, NAME.rz, in the place of its first column, holding the
// rotation vector
//
//   e(t) = Log(q(t) g^-1),  g = q(t_end),
//
// the orientation relative to the goal (Koutras and Doulgeri, CoRL 2019). A
// position DMP on e is then an orientation DMP: q(t) = Exp(e(t)) g is unit by
// construction, the goal is reached when e is, and a new goal g' turns the whole
// movement with it. Writing an output turns the rows back into columns, the group's
// four columns together where its first row was, in the order w, x, y, z.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/quaternion.hpp"
#include "tsm/base/trajectory.hpp"

namespace tsm {

struct OrientationGroup {
  std::string name;
  std::array<std::string, 4> columns;  // w, x, y, z
};

// Where each row and column is.
struct PoseLayout {
  std::vector<std::string> rows, columns;
  struct Group {
    Eigen::Index row;                    // the first of its three rows
    std::array<Eigen::Index, 4> column;  // its w, x, y, z columns in the output
  };
  std::vector<Group> groups;
  std::vector<std::pair<Eigen::Index, Eigen::Index>> positions;  // (row, column)
  bool empty() const { return groups.empty(); }
};

// The rows of a dataset whose trajectories have `columns`.
std::vector<std::string> pose_rows(const std::vector<std::string>& columns, const std::vector<OrientationGroup>& groups);
// The layout of rows that pose_rows made (a DMP set's dof_names); UsageError when a
// group's rows are missing.
PoseLayout pose_layout(const std::vector<std::string>& rows, const std::vector<OrientationGroup>& groups);

// A trajectory in columns (names as `columns`) to rows: each group's e(t) relative to
// its last sample, which goes to goals.col(g). The quaternions must be unit and
// sign-continuous (the dataset reader makes them so).
Trajectory to_rows(const Trajectory& demo, const PoseLayout& layout, Eigen::Matrix4Xd& goals);

// One sample in rows to columns: q = Exp(e) frames.col(g) (frames: the goals, or a
// blend's reference orientations). No allocation.
void to_columns(const PoseLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& rows,
                const Eigen::Ref<const Eigen::Matrix4Xd>& frames, Eigen::Ref<Eigen::VectorXd> columns);
// A whole trajectory in rows to columns, with fixed frames.
Trajectory to_columns(const PoseLayout& layout, const Trajectory& rows, const Eigen::Matrix4Xd& frames);

// What the dataset reader did to a group's quaternions.
struct QuaternionRepair {
  long normalized = 0;  // rows whose |q| was off 1 by more than 1e-12 (and at most kUnitTolerance)
  long flipped = 0;     // rows negated so that q . q_prev >= 0
  double largest_drift = 0;
};
constexpr double kUnitTolerance = 1e-2;  // | |q| - 1 | above: refused

// Normalizes every row of the group's columns and makes the signs continuous along
// the trajectory. Returns the row index of the first quaternion off unit by more than
// kUnitTolerance (or -1 when none): the reader names its line.
Eigen::Index repair_quaternions(Trajectory& demo, const std::array<Eigen::Index, 4>& columns, QuaternionRepair& repair);

}  // namespace tsm
