// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/bindings.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "tsm/base/errors.hpp"
#include "tsm/base/quaternion.hpp"

namespace tsm {

namespace {
std::string short_number(double value) {  // four significant digits, for messages
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

Eigen::Index index_of(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : it - names.begin();
}
}  // namespace

void scaled_rotation(const Eigen::Ref<const Eigen::VectorXd>& from, const Eigen::Ref<const Eigen::VectorXd>& to,
                     Eigen::Ref<Eigen::MatrixXd> out) {
  const Eigen::Index n = from.size();
  const double a = from.norm(), b = to.norm();
  if (!(a > 0) || !(b > 0)) throw UsageError("the similarity transport cannot rotate a start at the goal");
  if (n == 1) {
    out(0, 0) = to(0) / from(0);
    return;
  }
  if (n == 2) {
    // (to_x + i to_y) / (from_x + i from_y) as a 2 x 2 matrix.
    const double re = (to(0) * from(0) + to(1) * from(1)) / (a * a);
    const double im = (to(1) * from(0) - to(0) * from(1)) / (a * a);
    out(0, 0) = re;
    out(0, 1) = -im;
    out(1, 0) = im;
    out(1, 1) = re;
    return;
  }
  // The rotation in the plane of the unit vectors u = from / a and v = to / b:
  // I + K + K^2 / (1 + c) with K = v u^T - u v^T, c = u.v, and
  // K^2 = c (v u^T + u v^T) - v v^T - u u^T; entry by entry, allocating nothing.
  const double c = from.dot(to) / (a * b);
  if (!(1 + c > 1e-6))
    throw UsageError("the similarity transport cannot rotate a start onto the opposite side of the goal");
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      const double ui = from(i) / a, uj = from(j) / a, vi = to(i) / b, vj = to(j) / b;
      const double k = vi * uj - ui * vj, k2 = c * (vi * uj + ui * vj) - vi * vj - ui * uj;
      out(i, j) = (b / a) * ((i == j ? 1.0 : 0.0) + k + k2 / (1 + c));
    }
}

Eigen::MatrixXd scaled_rotation(const Eigen::VectorXd& from, const Eigen::VectorXd& to) {
  Eigen::MatrixXd out(from.size(), from.size());
  scaled_rotation(from, to, out);
  return out;
}

std::optional<SimilarityFrame> similarity_frame(const DmpSet& set, std::string* why) {
  auto fail = [&](const std::string& reason) -> std::optional<SimilarityFrame> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const std::size_t n = set.dmps.size();
  const auto dofs = static_cast<Eigen::Index>(set.dof_names.size());
  if (n < 2 || dofs == 0) return fail("it needs two demonstrations");
  SimilarityFrame frame;
  frame.centre = Eigen::VectorXd::Zero(dofs);
  for (const Dmp& dmp : set.dmps) frame.centre += dmp.goal;
  frame.centre /= static_cast<double>(n);
  double largest = 0, smallest = INFINITY;
  Eigen::VectorXd direction = Eigen::VectorXd::Zero(dofs);
  for (const Dmp& dmp : set.dmps) {
    const Eigen::VectorXd u = dmp.start - frame.centre;
    largest = std::max(largest, u.norm());
    smallest = std::min(smallest, u.norm());
    if (u.norm() > 0) direction += u / u.norm();
  }
  if (!(smallest > 0.05 * largest)) return fail("a demonstration starts at the goal (within 5 % of the largest start offset)");
  direction /= static_cast<double>(n);
  if (dofs >= 3) {
    if (!(direction.norm() >= 0.1)) return fail("the starts lie all around the goal (no mean direction)");
    frame.reference = direction.normalized();
    for (const Dmp& dmp : set.dmps)
      if (!((dmp.start - frame.centre).normalized().dot(frame.reference) > -0.9))
        return fail("a start lies opposite the starts' mean direction from the goal");
  } else {
    const Eigen::VectorXd first = set.dmps.front().start - frame.centre;
    frame.reference = direction.norm() > 1e-9 ? direction.normalized() : Eigen::VectorXd(first.normalized());
  }
  return frame;
}

bool similarity_applies(const DmpSet& set, const std::vector<QueryBinding>& bindings, std::string* why) {
  for (const std::string& dof : set.dof_names) {
    bool start = false;
    for (const QueryBinding& b : bindings)
      if (b.dof == dof) {
        if (b.to == QueryBinding::To::goal) {
          if (why) *why = "the goal of \"" + dof + "\" is bound";
          return false;
        }
        start = true;
      }
    if (!start) {
      if (why) *why = "the start of \"" + dof + "\" is not bound";
      return false;
    }
  }
  return similarity_frame(set, why).has_value();
}

std::optional<SimilarityFrame> similarity_transport(const DmpSet& set, const std::vector<QueryBinding>& bindings) {
  bool asked = false, all = true;
  for (const QueryBinding& b : bindings)
    if (b.to == QueryBinding::To::start && !b.orientation()) {
      asked = asked || b.transport == QueryBinding::Transport::similarity;
      all = all && b.transport == QueryBinding::Transport::similarity;
    }
  if (!asked) return std::nullopt;
  if (!all) throw UsageError("the similarity transport needs it on every start binding");
  std::string why;
  if (!similarity_applies(set, bindings, &why)) throw UsageError("the similarity transport does not apply: " + why);
  return similarity_frame(set);
}

Eigen::Index layout_group(const DmpSet& set, const std::string& name) {
  if (set.orientations.empty()) return -1;
  const PoseLayout layout = set.layout();
  for (std::size_t g = 0; g < layout.groups.size(); ++g)
    if (layout.rows[static_cast<std::size_t>(layout.groups[g].row)] == name + ".rx") return static_cast<Eigen::Index>(g);
  return -1;
}

std::string describe_binding(const QueryBinding& b) {
  std::string out = "query " + b.query + " bound to the " + QueryBinding::to_names.name(b.to) + " of " + b.dof;
  if (b.axis) {
    char axis[96];
    std::snprintf(axis, sizeof axis, " as an angle about (%.4g, %.4g, %.4g)", b.axis->axis(0), b.axis->axis(1),
                  b.axis->axis(2));
    out += axis;
  }
  if (b.quaternion)
    out += " as the quaternion (" + (*b.quaternion)[0] + ", " + (*b.quaternion)[1] + ", " + (*b.quaternion)[2] + ", " +
           (*b.quaternion)[3] + ")";
  return out;
}

Eigen::Vector4d bound_orientation(const AxisBinding& binding, double angle) {
  return quaternion::multiply(quaternion::exp_map(Eigen::Vector3d(angle * binding.axis)), binding.at_zero);
}

namespace {
// Each demonstration's goal (start) orientation of layout group g, 4 x n.
Eigen::Matrix4Xd orientation_end_points(const DmpSet& set, Eigen::Index g, QueryBinding::To to) {
  const PoseLayout layout = set.layout();
  const Eigen::Index row = layout.groups[static_cast<std::size_t>(g)].row;
  Eigen::Matrix4Xd out(4, static_cast<Eigen::Index>(set.dmps.size()));
  for (std::size_t i = 0; i < set.dmps.size(); ++i) {
    const Dmp& dmp = set.dmps[i];
    const quaternion::Quat goal = dmp.orientation_goals.col(g);
    out.col(static_cast<Eigen::Index>(i)) =
        to == QueryBinding::To::goal ? goal
                                     : quaternion::multiply(quaternion::exp_map(dmp.start.segment<3>(row)), goal);
  }
  return out;
}
}  // namespace

Eigen::Matrix3Xd orientation_ends(const DmpSet& set, const NormalizedRollouts& rollouts, Eigen::Index group,
                                  QueryBinding::To to) {
  using namespace quaternion;
  const Eigen::Matrix4Xd o = orientation_end_points(set, group, to);
  const Eigen::Matrix4Xd& reference = rollouts.references[static_cast<std::size_t>(group)];
  const Quat r = to == QueryBinding::To::goal ? Quat(reference.col(reference.cols() - 1)) : Quat(reference.col(0));
  Eigen::Matrix3Xd out(3, o.cols());
  for (Eigen::Index i = 0; i < o.cols(); ++i) out.col(i) = log_map(hemisphere(multiply(o.col(i), conjugate(r)), identity()));
  return out;
}

std::optional<AxisBinding> fit_axis_binding(const DmpSet& set, const std::string& group, const std::string& query,
                                            QueryBinding::To to, std::string* why) {
  using namespace quaternion;
  auto fail = [&](const std::string& reason) -> std::optional<AxisBinding> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const Eigen::Index g = layout_group(set, group), k = index_of(set.query_names, query);
  if (g < 0) return fail("\"" + group + "\" is not an orientation group of the DMP set");
  if (k < 0) return fail("\"" + query + "\" is not a query variable of the DMP set");
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  if (n < 2) return fail("it needs two demonstrations");
  const Eigen::Matrix4Xd o = orientation_end_points(set, g, to);
  Eigen::VectorXd theta(n);
  for (Eigen::Index i = 0; i < n; ++i) theta(i) = set.dmps[static_cast<std::size_t>(i)].query(k);
  const double span = theta.maxCoeff() - theta.minCoeff();
  if (!(span > 0)) return fail("\"" + query + "\" is the same in every demonstration");
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return theta(a) < theta(b); });
  const Eigen::Index m = order[static_cast<std::size_t>(n / 2)];
  const double pi = 3.14159265358979323846;
  if (!((theta.array() - theta(m)).abs().maxCoeff() < 0.9 * pi))
    return fail("its values lie more than 0.9 pi from their median: an angle binding needs the query in radians, "
                "within 0.9 pi of its median");
  Eigen::Matrix3Xd r(3, n);
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  double dd = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    r.col(i) = log_map(hemisphere(multiply(o.col(i), conjugate(o.col(m))), identity()));
    a += r.col(i) * (theta(i) - theta(m));
    dd += (theta(i) - theta(m)) * (theta(i) - theta(m));
  }
  a /= dd;
  if (!(std::fabs(a.norm() - 1) <= 1e-2))
    return fail("the " + std::string(QueryBinding::to_names.name(to)) + "s turn by " + short_number(a.norm()) +
                " rad per unit of \"" + query + "\", not 1: not an angle in radians about one axis");
  AxisBinding out;
  for (Eigen::Index c = 0; c < 3; ++c)
    if (std::fabs(a(c)) < 1e-12) a(c) = 0;  // rounding off a coordinate axis
  out.axis = a.normalized();
  double residual = 0;
  for (Eigen::Index i = 0; i < n; ++i) residual = std::max(residual, (r.col(i) - (theta(i) - theta(m)) * out.axis).norm());
  if (!(residual <= 1e-2 * span))
    return fail("the " + std::string(QueryBinding::to_names.name(to)) + "s are " + short_number(residual) +
                " rad from turns about one axis by \"" + query + "\"");
  Eigen::Matrix4Xd zero(4, n);
  for (Eigen::Index i = 0; i < n; ++i) zero.col(i) = multiply(exp_map(Eigen::Vector3d(-theta(i) * out.axis)), o.col(i));
  out.at_zero = markley_mean(zero, Eigen::VectorXd::Ones(n), zero.col(0));
  if (out.at_zero(0) < 0) out.at_zero = -out.at_zero;  // w >= 0: one sign for the file
  return out;
}

bool quaternion_binding_fits(const DmpSet& set, const std::string& group, const std::array<std::string, 4>& queries,
                             QueryBinding::To to, std::string* why) {
  using namespace quaternion;
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  const Eigen::Index g = layout_group(set, group);
  if (g < 0) return fail("\"" + group + "\" is not an orientation group of the DMP set");
  std::array<Eigen::Index, 4> k{};
  for (std::size_t c = 0; c < 4; ++c) {
    k[c] = index_of(set.query_names, queries[c]);
    if (k[c] < 0) return fail("\"" + queries[c] + "\" is not a query variable of the DMP set");
  }
  if (set.dmps.size() < 2) return fail("it needs two demonstrations");
  const Eigen::Matrix4Xd o = orientation_end_points(set, g, to);
  double spread = 0, gap = 0;
  for (std::size_t i = 0; i < set.dmps.size(); ++i) {
    const Eigen::VectorXd& query = set.dmps[i].query;
    const Quat q(query(k[0]), query(k[1]), query(k[2]), query(k[3]));
    if (!(std::fabs(q.norm() - 1) <= kUnitTolerance))
      return fail("demonstration " + set.dmps[i].id + "'s query has |q| = " + short_number(q.norm()) +
                  ", not a unit quaternion");
    gap = std::max(gap, geodesic_angle(q / q.norm(), o.col(static_cast<Eigen::Index>(i))));
    spread = std::max(spread, geodesic_angle(o.col(0), o.col(static_cast<Eigen::Index>(i))));
  }
  if (!(spread > 0)) return fail("the " + std::string(QueryBinding::to_names.name(to)) + "s are the same in every demonstration");
  if (!(gap <= 1e-2))
    return fail("the query's quaternion is up to " + short_number(gap) + " rad from the " +
                QueryBinding::to_names.name(to) + " (expected within 0.01 rad)");
  return true;
}

void add_binding(const DmpSet& set, const QueryBinding& given, std::vector<QueryBinding>& bindings) {
  QueryBinding binding = given;
  if (binding.quaternion && binding.query.empty()) binding.query = (*binding.quaternion)[0];
  if (index_of(set.query_names, binding.query) < 0)
    throw UsageError("\"" + binding.query + "\" is not a query variable of the DMP set");
  if (binding.quaternion) {
    std::string why;
    if (binding.axis) throw UsageError("a binding is an angle about an axis or a quaternion, not both");
    if (!quaternion_binding_fits(set, binding.dof, *binding.quaternion, binding.to, &why))
      throw UsageError("the " + std::string(QueryBinding::to_names.name(binding.to)) + " of \"" + binding.dof +
                       "\" cannot be bound to the quaternion " + (*binding.quaternion)[0] + "/" + (*binding.quaternion)[1] +
                       "/" + (*binding.quaternion)[2] + "/" + (*binding.quaternion)[3] + ": " + why);
  } else if (layout_group(set, binding.dof) >= 0) {
    if (!binding.axis) {
      std::string why;
      binding.axis = fit_axis_binding(set, binding.dof, binding.query, binding.to, &why);
      if (!binding.axis)
        throw UsageError("the " + std::string(QueryBinding::to_names.name(binding.to)) + " of the orientation group \"" +
                         binding.dof + "\" cannot be bound to \"" + binding.query + "\": " + why);
    }
  } else if (binding.axis) {
    throw UsageError("\"" + binding.dof + "\" is not an orientation group of the DMP set: an angle binding needs one");
  } else if (index_of(set.dof_names, binding.dof) < 0) {
    throw UsageError("\"" + binding.dof + "\" is not a degree of freedom of the DMP set");
  } else {
    for (const OrientationGroup& g : set.orientations)
      if (binding.dof.rfind(g.name + ".r", 0) == 0)
        throw UsageError("\"" + binding.dof + "\" is a row of the orientation group \"" + g.name +
                         "\": bind the group itself (" + g.name + "=" + binding.query + "), with its query in radians");
  }
  for (const QueryBinding& other : bindings)
    if (other.dof == binding.dof && other.to == binding.to)
      throw UsageError("the " + std::string(QueryBinding::to_names.name(binding.to)) + " of \"" +
                       binding.dof + "\" is bound twice");
  bindings.push_back(std::move(binding));
}

std::vector<QueryBinding> detect_bindings(const DmpSet& set, const NormalizedRollouts& rollouts) {
  std::vector<QueryBinding> out;
  const std::size_t n = set.dmps.size();
  if (n < 2 || rollouts.demos != static_cast<Eigen::Index>(n)) return out;
  const Eigen::Index dofs = static_cast<Eigen::Index>(set.dof_names.size());
  const Eigen::Index q = static_cast<Eigen::Index>(set.query_names.size());
  // Each DOF's scale: the largest extent of one demonstration's motion in it, or the
  // spread of the starts, whichever is larger.
  Eigen::VectorXd scale = Eigen::VectorXd::Zero(dofs);
  for (Eigen::Index i = 0; i < rollouts.demos; ++i) {
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(dofs, INFINITY), hi = -lo;
    for (std::size_t j = 0; j < rollouts.nodes; ++j) {
      lo = lo.cwiseMin(rollouts.node_positions(j).col(i));
      hi = hi.cwiseMax(rollouts.node_positions(j).col(i));
    }
    scale = scale.cwiseMax(hi - lo);
  }
  std::vector<bool> query_used(static_cast<std::size_t>(q), false);
  const PoseLayout layout = set.layout();
  std::vector<bool> orientation_row(static_cast<std::size_t>(dofs), false);
  for (const PoseLayout::Group& g : layout.groups)
    for (Eigen::Index r = 0; r < 3; ++r) orientation_row[static_cast<std::size_t>(g.row + r)] = true;
  for (const QueryBinding::To to : {QueryBinding::To::start, QueryBinding::To::goal})
    for (Eigen::Index d = 0; d < dofs; ++d) {
      if (orientation_row[static_cast<std::size_t>(d)]) continue;  // bound as groups, below
      double lo = INFINITY, hi = -INFINITY;
      for (const Dmp& dmp : set.dmps) {
        lo = std::min(lo, dmp.start(d));
        hi = std::max(hi, dmp.start(d));
      }
      const double tolerance = 1e-2 * std::max(scale(d), hi - lo);
      if (!(tolerance > 0)) continue;
      for (Eigen::Index k = 0; k < q; ++k) {
        if (query_used[static_cast<std::size_t>(k)]) continue;
        double qlo = INFINITY, qhi = -INFINITY, gap = 0;
        for (const Dmp& dmp : set.dmps) {
          const double end = to == QueryBinding::To::start ? dmp.start(d) : dmp.goal(d);
          qlo = std::min(qlo, dmp.query(k));
          qhi = std::max(qhi, dmp.query(k));
          gap = std::max(gap, std::fabs(dmp.query(k) - end));
        }
        if (qhi - qlo > tolerance && gap <= tolerance) {  // a query that varies by less tells the blend nothing
          out.push_back({set.query_names[static_cast<std::size_t>(k)], set.dof_names[static_cast<std::size_t>(d)], to});
          query_used[static_cast<std::size_t>(k)] = true;
          break;
        }
      }
    }
  for (const QueryBinding::To to : {QueryBinding::To::start, QueryBinding::To::goal})
    for (const PoseLayout::Group& g : layout.groups) {
      const std::string& row = layout.rows[static_cast<std::size_t>(g.row)];
      const std::string name = row.substr(0, row.size() - 3);  // NAME.rx
      for (Eigen::Index k = 0; k < q; ++k) {
        if (query_used[static_cast<std::size_t>(k)]) continue;
        const std::string& query = set.query_names[static_cast<std::size_t>(k)];
        if (const auto axis = fit_axis_binding(set, name, query, to)) {
          QueryBinding b{query, name, to};
          b.axis = axis;
          out.push_back(b);
          query_used[static_cast<std::size_t>(k)] = true;
          break;
        }
        // four consecutive query variables, w to z, that are the end itself
        if (k + 4 > q) continue;
        bool free = true;
        std::array<std::string, 4> four;
        for (Eigen::Index c = 0; c < 4; ++c) {
          free = free && !query_used[static_cast<std::size_t>(k + c)];
          four[static_cast<std::size_t>(c)] = set.query_names[static_cast<std::size_t>(k + c)];
        }
        if (free && quaternion_binding_fits(set, name, four, to)) {
          QueryBinding b{query, name, to};
          b.quaternion = four;
          out.push_back(b);
          for (Eigen::Index c = 0; c < 4; ++c) query_used[static_cast<std::size_t>(k + c)] = true;
          break;
        }
      }
    }
  return out;
}

void turn_into_frame(const DmpSet& set, const SimilarityFrame& frame, NormalizedRollouts& rollouts) {
  rollouts.error_weights.resize(rollouts.demos);
  for (Eigen::Index i = 0; i < rollouts.demos; ++i) {
    const Eigen::VectorXd u = set.dmps[static_cast<std::size_t>(i)].start - frame.centre;
    const Eigen::MatrixXd to_frame = scaled_rotation(u, frame.reference);
    rollouts.error_weights(i) = u.squaredNorm();
    for (std::size_t j = 0; j < rollouts.nodes; ++j) {
      const Eigen::Index col = static_cast<Eigen::Index>(j) * rollouts.demos + i;
      rollouts.positions.col(col) = to_frame * (rollouts.positions.col(col) - frame.centre);
      rollouts.slopes.col(col) = to_frame * rollouts.slopes.col(col);
    }
  }
}

namespace {
// The fade of a bound end at normalized time s and its slope: f = h(s) for a start,
// 1 - h(s) for a goal, h the transformation system's response to a unit start offset,
// df/ds by central differences (one-sided at the ends, where h is clamped).
std::pair<double, double> bound_fade(const Formulation& formulation, double s, bool start) {
  const double h = unit_start_response(formulation, s);
  const double e = 1e-6, lo = std::max(0.0, s - e), hi = std::min(1.0, s + e);
  const double dh = (unit_start_response(formulation, hi) - unit_start_response(formulation, lo)) / (hi - lo);
  return start ? std::pair{h, dh} : std::pair{1 - h, -dh};
}
}  // namespace

void remove_bound_parts(const DmpSet& set, const std::vector<QueryBinding>& bindings, NormalizedRollouts& rollouts) {
  if (bindings.empty() || rollouts.nodes < 2) return;
  if (const auto frame = similarity_transport(set, bindings)) {
    turn_into_frame(set, *frame, rollouts);
    return;
  }
  // Every bound end e_i (a DOF's start or goal; an orientation group's ends' chart
  // coordinates c_i, three rows) leaves y_i(s) - e_i f(s), and its slope less e_i f'(s).
  const double step = 1.0 / static_cast<double>(rollouts.nodes - 1);
  for (const QueryBinding& b : bindings) {
    const bool start = b.to == QueryBinding::To::start;
    Eigen::Index row = 0, rows = 1;
    Eigen::MatrixXd ends;  // rows x demos
    if (b.orientation()) {
      const Eigen::Index g = layout_group(set, b.dof);
      if (g < 0) throw UsageError("\"" + b.dof + "\" is not an orientation group of the DMP set");
      row = set.layout().groups[static_cast<std::size_t>(g)].row;
      rows = 3;
      ends = orientation_ends(set, rollouts, g, b.to);
    } else {
      row = index_of(set.dof_names, b.dof);
      if (row < 0) throw UsageError("\"" + b.dof + "\" is not a degree of freedom of the DMP set");
      ends.resize(1, rollouts.demos);
      for (Eigen::Index i = 0; i < rollouts.demos; ++i) {
        const Dmp& dmp = set.dmps[static_cast<std::size_t>(i)];
        ends(0, i) = start ? dmp.start(row) : dmp.goal(row);
      }
    }
    for (std::size_t j = 0; j < rollouts.nodes; ++j) {
      const auto [f, df] = bound_fade(set.formulation, static_cast<double>(j) * step, start);
      for (Eigen::Index i = 0; i < rollouts.demos; ++i) {
        const Eigen::Index col = static_cast<Eigen::Index>(j) * rollouts.demos + i;
        rollouts.positions.block(row, col, rows, 1) -= f * ends.col(i);
        rollouts.slopes.block(row, col, rows, 1) -= df * ends.col(i);
      }
    }
  }
}

NormalizedRollouts loo_rollouts(const DmpSet& set, std::size_t nodes, const std::vector<QueryBinding>& bindings) {
  NormalizedRollouts r = normalized_rollouts(set, nodes);
  remove_bound_parts(set, bindings, r);
  return r;
}

}  // namespace tsm
