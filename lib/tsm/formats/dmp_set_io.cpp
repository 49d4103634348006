// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/dmp_set_io.hpp"

#include <cmath>
#include <set>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

namespace {

std::vector<double> to_vector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Eigen::VectorXd vector_of(const Node& node, Eigen::Index expected, const std::string& what) {
  const std::vector<double> values = node.numbers();
  if (expected >= 0 && static_cast<Eigen::Index>(values.size()) != expected)
    node.fail("has " + std::to_string(values.size()) + " values, expected " + std::to_string(expected) + " (" +
              what + ")");
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

double positive(const Node& node) {
  const double v = node.number();
  if (!(v > 0)) node.fail("expected a positive number");
  return v;
}

std::vector<std::string> unique_names(const Node& node, bool may_be_empty = false) {
  std::vector<std::string> names = node.strings();
  if (names.empty() && !may_be_empty) node.fail("expected at least one name");
  if (std::set<std::string>(names.begin(), names.end()).size() != names.size())
    node.fail("names must differ from each other");
  return names;
}

}  // namespace

Json dmp_set_to_json(const DmpSet& set) {
  const Formulation& f = set.formulation;
  Json doc = Json::object();
  doc["format"] = "tsm-dmps";
  doc["version"] = 1;
  Json formulation = Json::object();
  formulation["name"] = f.name();
  formulation["alpha_z"] = f.alpha_z;
  formulation["beta_z"] = f.beta_z;
  formulation["alpha_x"] = f.alpha_x;
  formulation["basis"] = Json{{"count", f.basis_count}, {"width", f.basis_width}};
  doc["formulation"] = formulation;
  doc["regularization"] = set.regularization;
  doc["dof_names"] = set.dof_names;
  doc["query_names"] = set.query_names;
  if (!set.sub_tasks.empty())
    doc["sub_tasks"] = Json{{"labels", set.sub_tasks.labels}, {"phases", to_vector(set.sub_tasks.phases)}};
  if (!set.orientations.empty()) {
    Json groups = Json::array();
    for (const OrientationGroup& g : set.orientations)
      groups.push_back(Json{{"name", g.name}, {"dofs", std::vector<std::string>(g.columns.begin(), g.columns.end())}});
    doc["orientations"] = std::move(groups);
  }
  Json demos = Json::array();
  for (const Dmp& dmp : set.dmps) {
    Json d = Json::object();
    d["id"] = dmp.id;
    d["query"] = to_vector(dmp.query);
    d["t0"] = dmp.t0;
    d["duration"] = dmp.duration;
    if (dmp.grid.uniform()) {
      d["time_grid"] = Json{{"samples", dmp.grid.t.size()}};
    } else {
      d["time_grid"] = Json{{"t", to_vector(dmp.grid.t)}};
    }
    d["start"] = to_vector(dmp.start);
    d["start_velocity"] = to_vector(dmp.start_velocity);
    d["goal"] = to_vector(dmp.goal);
    Json weights = Json::array();
    for (Eigen::Index j = 0; j < dmp.weights.rows(); ++j) weights.push_back(to_vector(dmp.weights.row(j).transpose()));
    d["weights"] = std::move(weights);
    d["rmse"] = dmp.rmse;
    d["rmse_per_dof"] = to_vector(dmp.rmse_per_dof);
    if (!set.sub_tasks.empty()) d["boundaries"] = to_vector(dmp.boundaries);
    if (!set.orientations.empty()) {
      Json goals = Json::array();
      for (Eigen::Index g = 0; g < dmp.orientation_goals.cols(); ++g)
        goals.push_back(to_vector(dmp.orientation_goals.col(g)));
      d["orientation_goals"] = std::move(goals);
    }
    demos.push_back(std::move(d));
  }
  doc["demos"] = std::move(demos);
  return doc;
}

DmpSet dmp_set_from_document(const Document& doc) {
  const Node root = format_root(doc, "tsm-dmps", 1);
  DmpSet set;
  const Node formulation = root.at("formulation");
  const Node name = formulation.at("name");
  try {
    set.formulation.kind = Formulation::kind_from_name(name.string());
  } catch (const UsageError& e) {
    name.fail(e.what());
  }
  set.formulation.alpha_z = positive(formulation.at("alpha_z"));
  set.formulation.beta_z = positive(formulation.at("beta_z"));
  set.formulation.alpha_x = positive(formulation.at("alpha_x"));
  const Node basis = formulation.at("basis");
  const Node count = basis.at("count");
  const std::int64_t n = count.integer();
  if (n < 1 || n > 100000) count.fail("expected a basis count from 1 to 100000");
  set.formulation.basis_count = static_cast<int>(n);
  set.formulation.basis_width = positive(basis.at("width"));
  const Node regularization = root.at("regularization");
  set.regularization = regularization.number();
  if (set.regularization < 0) regularization.fail("expected a number >= 0");
  set.dof_names = unique_names(root.at("dof_names"));
  set.query_names = unique_names(root.at("query_names"), true);  // none: a dataset without queries
  const auto dofs = static_cast<Eigen::Index>(set.dof_names.size());
  const auto queries = static_cast<Eigen::Index>(set.query_names.size());

  if (root.has("sub_tasks")) {
    const Node sub = root.at("sub_tasks");
    const Node labels = sub.at("labels");
    for (const Node& label : labels.items()) {
      const std::int64_t v = label.integer();
      if (v < 0 || v > 1000000) label.fail("expected a sub-task label from 0 to 1000000");
      set.sub_tasks.labels.push_back(static_cast<int>(v));
    }
    if (set.sub_tasks.labels.size() < 2) labels.fail("expected at least two sub-tasks");
    const Node phases = sub.at("phases");
    set.sub_tasks.phases = vector_of(phases, static_cast<Eigen::Index>(set.sub_tasks.labels.size()) - 1,
                                     "one per interior boundary: a label less than there are labels");
    for (Eigen::Index k = 0; k < set.sub_tasks.phases.size(); ++k)
      if (!(set.sub_tasks.phases(k) > (k ? set.sub_tasks.phases(k - 1) : 0.0)) || !(set.sub_tasks.phases(k) < 1))
        phases.fail("expected strictly increasing phases between 0 and 1");
  }
  if (root.has("orientations")) {
    const Node list = root.at("orientations");
    for (const Node& entry : list.items()) {
      OrientationGroup g;
      g.name = entry.at("name").string();
      const Node d = entry.at("dofs");
      const std::vector<std::string> columns = d.strings();
      if (columns.size() != 4) d.fail("expected 4 names: the quaternion's w, x, y, z columns");
      for (std::size_t k = 0; k < 4; ++k) g.columns[k] = columns[k];
      set.orientations.push_back(g);
    }
    try {
      (void)set.layout();
    } catch (const UsageError& e) {
      list.fail(e.what());
    }
  }
  const auto groups = static_cast<Eigen::Index>(set.orientations.size());
  std::set<std::string> ids;
  const Node demos = root.at("demos");
  if (demos.size() == 0) demos.fail("expected at least one demonstration");
  for (const Node& entry : demos.items()) {
    Dmp dmp;
    const Node id = entry.at("id");
    dmp.id = id.string();
    if (dmp.id.empty()) id.fail("expected a non-empty id");
    if (!ids.insert(dmp.id).second) id.fail("duplicate demonstration id \"" + excerpt(dmp.id) + "\"");
    dmp.query = vector_of(entry.at("query"), queries, "one per query name");
    dmp.t0 = entry.at("t0").number();
    dmp.duration = positive(entry.at("duration"));
    const Node grid = entry.at("time_grid");
    if (grid.has("t")) {
      const Node t = grid.at("t");
      dmp.grid.t = vector_of(t, -1, "");
      if (dmp.grid.t.size() < 2) t.fail("expected at least 2 sample times");
      for (Eigen::Index k = 1; k < dmp.grid.t.size(); ++k)
        if (!(dmp.grid.t(k) > dmp.grid.t(k - 1))) t.fail("expected strictly increasing times");
      if (std::fabs(dmp.grid.t(0) - dmp.t0) > 1e-9 * std::max(1.0, std::fabs(dmp.t0)) ||
          std::fabs(dmp.grid.t(dmp.grid.t.size() - 1) - dmp.t0 - dmp.duration) >
              1e-9 * std::max(1.0, dmp.duration + std::fabs(dmp.t0)))
        t.fail("expected times from t0 to t0 + duration");
    } else {
      const Node samples = grid.at("samples");
      const std::int64_t m = samples.integer();
      if (m < 2 || m > 100000000) samples.fail("expected from 2 to 1e8 samples");
      dmp.grid.t.resize(m);
      const double dt = dmp.duration / static_cast<double>(m - 1);
      for (Eigen::Index k = 0; k < m; ++k) dmp.grid.t(k) = dmp.t0 + static_cast<double>(k) * dt;
    }
    dmp.start = vector_of(entry.at("start"), dofs, "one per degree of freedom");
    dmp.start_velocity = vector_of(entry.at("start_velocity"), dofs, "one per degree of freedom");
    dmp.goal = vector_of(entry.at("goal"), dofs, "one per degree of freedom");
    const Node weights = entry.at("weights");
    if (static_cast<Eigen::Index>(weights.size()) != dofs)
      weights.fail("has " + std::to_string(weights.size()) + " rows, expected one per degree of freedom (" +
                   std::to_string(dofs) + ")");
    dmp.weights.resize(dofs, n);
    for (Eigen::Index j = 0; j < dofs; ++j)
      dmp.weights.row(j) = vector_of(weights.at(static_cast<std::size_t>(j)), n, "one per basis function").transpose();
    dmp.rmse = entry.at("rmse").number();
    dmp.rmse_per_dof = vector_of(entry.at("rmse_per_dof"), dofs, "one per degree of freedom");
    if (!set.sub_tasks.empty()) {
      const Node b = entry.at("boundaries");
      dmp.boundaries = vector_of(b, set.sub_tasks.phases.size(), "one per interior boundary of sub_tasks");
      for (Eigen::Index k = 0; k < dmp.boundaries.size(); ++k)
        if (!(dmp.boundaries(k) > (k ? dmp.boundaries(k - 1) : 0.0)) || !(dmp.boundaries(k) < dmp.duration))
          b.fail("expected strictly increasing boundaries between 0 and the duration (seconds from t0)");
    } else if (entry.has("boundaries")) {
      entry.at("boundaries").fail("boundaries without the set's sub_tasks");
    }
    if (groups > 0) {
      const Node goals = entry.at("orientation_goals");
      if (static_cast<Eigen::Index>(goals.size()) != groups)
        goals.fail("has " + std::to_string(goals.size()) + " quaternions, expected one per orientation group (" +
                   std::to_string(groups) + ")");
      dmp.orientation_goals.resize(4, groups);
      for (Eigen::Index g = 0; g < groups; ++g) {
        const Node q = goals.at(static_cast<std::size_t>(g));
        dmp.orientation_goals.col(g) = vector_of(q, 4, "w, x, y, z");
        if (!(std::fabs(dmp.orientation_goals.col(g).norm() - 1) <= 1e-9)) q.fail("expected a unit quaternion");
      }
    } else if (entry.has("orientation_goals")) {
      entry.at("orientation_goals").fail("orientation goals without the set's orientations");
    }
    set.dmps.push_back(std::move(dmp));
  }
  return set;
}

DmpSet load_dmp_set(const std::string& path) { return dmp_set_from_document(load_document(path)); }

}  // namespace tsm
