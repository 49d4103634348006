// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/base/orientation.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"

namespace tsm {

namespace {
const std::array<const char*, 3> kAxes = {".rx", ".ry", ".rz"};

const OrientationGroup* group_of(const std::string& column, const std::vector<OrientationGroup>& groups) {
  for (const OrientationGroup& g : groups)
    if (std::find(g.columns.begin(), g.columns.end(), column) != g.columns.end()) return &g;
  return nullptr;
}
}  // namespace

std::vector<std::string> pose_rows(const std::vector<std::string>& columns, const std::vector<OrientationGroup>& groups) {
  std::vector<std::string> rows;
  std::vector<const OrientationGroup*> placed;
  for (const std::string& c : columns) {
    const OrientationGroup* g = group_of(c, groups);
    if (!g) {
      rows.push_back(c);
    } else if (std::find(placed.begin(), placed.end(), g) == placed.end()) {
      placed.push_back(g);
      for (const char* axis : kAxes) rows.push_back(g->name + axis);
    }
  }
  return rows;
}

PoseLayout pose_layout(const std::vector<std::string>& rows, const std::vector<OrientationGroup>& groups) {
  PoseLayout out;
  out.rows = rows;
  for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(rows.size()); ++r) {
    const OrientationGroup* g = nullptr;
    for (const OrientationGroup& candidate : groups)
      if (rows[static_cast<std::size_t>(r)] == candidate.name + kAxes[0]) g = &candidate;
    if (!g) {
      out.positions.emplace_back(r, static_cast<Eigen::Index>(out.columns.size()));
      out.columns.push_back(rows[static_cast<std::size_t>(r)]);
      continue;
    }
    if (r + 2 >= static_cast<Eigen::Index>(rows.size()) || rows[static_cast<std::size_t>(r + 1)] != g->name + kAxes[1] ||
        rows[static_cast<std::size_t>(r + 2)] != g->name + kAxes[2])
      throw UsageError("orientation group \"" + g->name + "\" needs the rows " + g->name + ".rx, " + g->name + ".ry, " +
                       g->name + ".rz in that order");
    PoseLayout::Group group{r, {}};
    for (std::size_t k = 0; k < 4; ++k) {
      group.column[k] = static_cast<Eigen::Index>(out.columns.size());
      out.columns.push_back(g->columns[k]);
    }
    out.groups.push_back(group);
    r += 2;
  }
  if (out.groups.size() != groups.size())
    throw UsageError("an orientation group has no rotation-vector rows among the degrees of freedom");
  return out;
}

Trajectory to_rows(const Trajectory& demo, const PoseLayout& layout, Eigen::Matrix4Xd& goals) {
  using namespace quaternion;
  auto column = [&](const std::string& name) {
    const auto it = std::find(demo.dof_names.begin(), demo.dof_names.end(), name);
    if (it == demo.dof_names.end()) throw UsageError("the trajectory has no column \"" + name + "\"");
    return static_cast<Eigen::Index>(it - demo.dof_names.begin());
  };
  Trajectory out;
  out.dof_names = layout.rows;
  out.t = demo.t;
  out.lines = demo.lines;
  const Eigen::Index n = demo.samples();
  out.y.resize(n, static_cast<Eigen::Index>(layout.rows.size()));
  for (const auto& [row, col] : layout.positions) out.y.col(row) = demo.y.col(column(layout.columns[static_cast<std::size_t>(col)]));
  goals.resize(4, static_cast<Eigen::Index>(layout.groups.size()));
  for (std::size_t g = 0; g < layout.groups.size(); ++g) {
    std::array<Eigen::Index, 4> c;
    for (std::size_t k = 0; k < 4; ++k) c[k] = column(layout.columns[static_cast<std::size_t>(layout.groups[g].column[k])]);
    auto sample = [&](Eigen::Index i) { return Quat(demo.y(i, c[0]), demo.y(i, c[1]), demo.y(i, c[2]), demo.y(i, c[3])); };
    const Quat goal = sample(n - 1);
    goals.col(static_cast<Eigen::Index>(g)) = goal;
    const Quat inverse = conjugate(goal);
    for (Eigen::Index i = 0; i < n; ++i)
      out.y.row(i).segment<3>(layout.groups[g].row) = log_map(multiply(sample(i), inverse)).transpose();
  }
  return out;
}

void to_columns(const PoseLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& rows,
                const Eigen::Ref<const Eigen::Matrix4Xd>& frames, Eigen::Ref<Eigen::VectorXd> columns) {
  using namespace quaternion;
  for (const auto& [row, col] : layout.positions) columns(col) = rows(row);
  for (std::size_t g = 0; g < layout.groups.size(); ++g) {
    const PoseLayout::Group& group = layout.groups[g];
    const Quat q = multiply(exp_map(rows.segment<3>(group.row)), frames.col(static_cast<Eigen::Index>(g)));
    for (std::size_t k = 0; k < 4; ++k) columns(group.column[k]) = q(static_cast<Eigen::Index>(k));
  }
}

Trajectory to_columns(const PoseLayout& layout, const Trajectory& rows, const Eigen::Matrix4Xd& frames) {
  Trajectory out;
  out.dof_names = layout.columns;
  out.t = rows.t;
  out.y.resize(rows.samples(), static_cast<Eigen::Index>(layout.columns.size()));
  Eigen::VectorXd in(rows.dofs()), column(out.y.cols());
  for (Eigen::Index i = 0; i < rows.samples(); ++i) {
    in = rows.y.row(i).transpose();
    to_columns(layout, in, frames, column);
    out.y.row(i) = column.transpose();
  }
  return out;
}

Eigen::Index repair_quaternions(Trajectory& demo, const std::array<Eigen::Index, 4>& columns, QuaternionRepair& repair) {
  Eigen::Index first_bad = -1;
  Eigen::Vector4d previous = Eigen::Vector4d::Zero();
  for (Eigen::Index i = 0; i < demo.samples(); ++i) {
    Eigen::Vector4d q;
    for (std::size_t k = 0; k < 4; ++k) q(static_cast<Eigen::Index>(k)) = demo.y(i, columns[k]);
    const double norm = q.norm();
    const double drift = std::fabs(norm - 1);
    if (!(drift <= kUnitTolerance)) {
      if (first_bad < 0) first_bad = i;
      continue;
    }
    if (drift > 1e-12) {
      ++repair.normalized;
      repair.largest_drift = std::max(repair.largest_drift, drift);
      q /= norm;
    }
    if (i > 0 && q.dot(previous) < 0) {
      q = -q;
      ++repair.flipped;
    }
    previous = q;
    for (std::size_t k = 0; k < 4; ++k) demo.y(i, columns[k]) = q(static_cast<Eigen::Index>(k));
  }
  return first_bad;
}

}  // namespace tsm
