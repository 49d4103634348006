// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/dataset.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <set>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

namespace {
std::string join(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t k = 0; k < names.size(); ++k) out += (k ? ", " : "") + names[k];
  return out + "]";
}

std::string rounded(double value) {  // four significant digits, for messages
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}
void read_orientations(const Node& list, Dataset& out) {
  std::set<std::string> names, used;
  for (const Node& entry : list.items()) {
    require_known_fields(entry, {"name", "dofs"}, "an orientation group");
    OrientationGroup group;
    const Node name = entry.at("name");
    group.name = name.string();
    if (group.name.empty()) name.fail("expected a non-empty group name");
    if (!names.insert(group.name).second) name.fail("duplicate orientation group \"" + excerpt(group.name) + "\"");
    if (std::find(out.dof_names.begin(), out.dof_names.end(), group.name) != out.dof_names.end())
      name.fail("the group name \"" + excerpt(group.name) + "\" is also a column name; give the group another");
    const Node dofs = entry.at("dofs");
    const std::vector<std::string> d = dofs.strings();
    if (d.size() != 4)
      dofs.fail("has " + std::to_string(d.size()) + " names, expected 4: the quaternion's w, x, y, z columns");
    for (std::size_t k = 0; k < 4; ++k) {
      if (std::find(out.dof_names.begin(), out.dof_names.end(), d[k]) == out.dof_names.end())
        dofs.fail("names the column \"" + excerpt(d[k]) + "\", which the trajectories do not have: they have " +
                  join(out.dof_names));
      if (!used.insert(d[k]).second) dofs.fail("the column \"" + excerpt(d[k]) + "\" is in two orientation groups");
      group.columns[k] = d[k];
    }
    out.orientations.push_back(group);
  }
  repair_orientations(out);
}
}  // namespace

void repair_orientations(Dataset& dataset) {
  std::set<std::string> names, used;
  for (const OrientationGroup& group : dataset.orientations) {
    if (group.name.empty() || !names.insert(group.name).second ||
        std::find(dataset.dof_names.begin(), dataset.dof_names.end(), group.name) != dataset.dof_names.end())
      throw UsageError("orientation group \"" + excerpt(group.name) +
                       "\": expected a non-empty name that is neither another group's nor a column's");
    std::array<Eigen::Index, 4> columns{};
    for (std::size_t k = 0; k < 4; ++k) {
      if (!used.insert(group.columns[k]).second)
        throw UsageError("orientation group \"" + excerpt(group.name) + "\": the column \"" +
                         excerpt(group.columns[k]) + "\" is in two orientation groups");
      const auto it = std::find(dataset.dof_names.begin(), dataset.dof_names.end(), group.columns[k]);
      if (it == dataset.dof_names.end())
        throw UsageError("orientation group \"" + excerpt(group.name) + "\": no column \"" + excerpt(group.columns[k]) +
                         "\" among the degrees of freedom " + join(dataset.dof_names));
      columns[k] = it - dataset.dof_names.begin();
    }
    const std::string names4 = group.columns[0] + ", " + group.columns[1] + ", " + group.columns[2] + ", " + group.columns[3];
    QuaternionRepair repair;
    for (Demonstration& demo : dataset.demos) {
      const Eigen::Index bad = repair_quaternions(demo.trajectory, columns, repair);
      if (bad >= 0) {
        double norm = 0;
        for (Eigen::Index k : columns) norm += demo.trajectory.y(bad, k) * demo.trajectory.y(bad, k);
        const int line = demo.trajectory.lines.empty() ? 0 : demo.trajectory.lines[static_cast<std::size_t>(bad)];
        throw InputError(demo.trajectory_path, line,
                         "columns " + names4 + " (orientation group \"" + excerpt(group.name) + "\"): |q| = " +
                             rounded(std::sqrt(norm)) + ", expected a unit quaternion (within " +
                             rounded(kUnitTolerance) + " of 1)");
      }
    }
    if (repair.normalized > 0)
      dataset.notes.push_back("orientation group \"" + group.name + "\": " + std::to_string(repair.normalized) +
                              " quaternions normalized (|q| was off 1 by up to " + rounded(repair.largest_drift) + ")");
    if (repair.flipped > 0)
      dataset.notes.push_back("orientation group \"" + group.name + "\": " + std::to_string(repair.flipped) +
                              " quaternions negated to make the signs continuous (q and -q are the same rotation)");
  }
}

Dataset load_dataset(const std::string& manifest_path) {
  const Document doc = load_document(manifest_path);
  const Node root = format_root(doc, "tsm-dataset", 1);
  require_known_fields(root, {"format", "version", "query_names", "demos", "orientations"}, "a dataset manifest");

  Dataset out;
  const Node names = root.at("query_names");
  out.query_names = names.strings();
  std::set<std::string> unique_names(out.query_names.begin(), out.query_names.end());
  if (unique_names.size() != out.query_names.size()) names.fail("query names must differ from each other");

  const Node demos = root.at("demos");
  if (demos.size() == 0) demos.fail("expected at least one demonstration");
  std::set<std::string> ids;
  for (const Node& entry : demos.items()) {
    Demonstration demo;
    require_known_fields(entry, {"id", "query", "trajectory", "frames"}, "a demonstration");
    if (entry.has("frames") && entry.at("frames").string().empty()) entry.at("frames").fail("expected a file name");
    const Node id = entry.at("id");
    demo.id = id.string();
    if (demo.id.empty()) id.fail("expected a non-empty id");
    if (!ids.insert(demo.id).second) id.fail("duplicate demonstration id \"" + excerpt(demo.id) + "\"");

    const Node query = entry.at("query");
    const std::vector<double> q = query.numbers();
    if (q.size() != out.query_names.size())
      query.fail("has " + std::to_string(q.size()) + " values, expected " +
                 std::to_string(out.query_names.size()) + " as `query_names` " + join(out.query_names));
    demo.query = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));

    const Node trajectory = entry.at("trajectory");
    demo.trajectory_path = resolve_relative(manifest_path, trajectory.string());
    std::error_code ec;
    if (!std::filesystem::exists(demo.trajectory_path, ec))
      trajectory.fail("trajectory file " + demo.trajectory_path + " does not exist");
    demo.trajectory = read_trajectory_csv(demo.trajectory_path);

    if (out.demos.empty()) {
      out.dof_names = demo.trajectory.dof_names;
    } else if (demo.trajectory.dof_names != out.dof_names) {
      trajectory.fail("trajectory " + demo.trajectory_path + " has degrees of freedom " +
                      join(demo.trajectory.dof_names) + ", expected " + join(out.dof_names) + " as in " +
                      out.demos.front().trajectory_path);
    }
    out.demos.push_back(std::move(demo));
  }
  if (root.has("orientations")) read_orientations(root.at("orientations"), out);
  return out;
}

Timing timing_of(const Trajectory& trajectory) {
  Timing out;
  const Eigen::Index n = trajectory.samples();
  if (n == 0) return out;
  out.t0 = trajectory.t(0);
  out.duration = trajectory.t(n - 1) - trajectory.t(0);
  if (n > 1) {
    std::vector<double> steps(static_cast<std::size_t>(n - 1));
    for (Eigen::Index k = 0; k + 1 < n; ++k) steps[static_cast<std::size_t>(k)] = trajectory.t(k + 1) - trajectory.t(k);
    const double step = median(steps);
    out.rate = step > 0 ? 1 / step : 0;
  }
  return out;
}

std::vector<std::string> timing_warnings(const Dataset& dataset) {
  std::vector<std::string> out;
  const Demonstration* slowest = nullptr;
  const Demonstration* fastest = nullptr;
  double slow = INFINITY, fast = 0;
  for (const Demonstration& demo : dataset.demos) {
    const Timing t = timing_of(demo.trajectory);
    const std::string who = "demonstration \"" + excerpt(demo.id) + "\" (" + demo.trajectory_path + ")";
    if (t.duration > 3600)
      out.push_back(who + " lasts " + rounded(t.duration) + " s, over an hour: is its time column in seconds?");
    if (std::fabs(t.t0) > 60 && std::fabs(t.t0) > 10 * t.duration)
      out.push_back(who + " starts at t = " + rounded(t.t0) +
                    " s, far from 0: an absolute timestamp? (the fit uses t - t0, but check the unit)");
    if (t.rate > 0 && t.rate <= 1)
      out.push_back(who + " is sampled every " + rounded(1 / t.rate) +
                    " s (median step): is its time column in milliseconds?");
    if (t.rate > 0 && t.rate < slow) slow = t.rate, slowest = &demo;
    if (t.rate > fast) fast = t.rate, fastest = &demo;
  }
  if (slowest && fastest && fast > 1.5 * slow)
    out.push_back("sampling rates differ between demonstrations: " + rounded(slow) + " Hz (\"" +
                  excerpt(slowest->id) + "\") to " + rounded(fast) + " Hz (\"" + excerpt(fastest->id) +
                  "\"): recorded with different loggers or units?");
  return out;
}

Json dataset_manifest(const std::vector<std::string>& query_names, const std::vector<ManifestEntry>& entries,
                      const std::vector<OrientationGroup>& orientations) {
  Json doc = Json::object();
  doc["format"] = "tsm-dataset";
  doc["version"] = 1;
  doc["query_names"] = query_names;
  Json demos = Json::array();
  for (const ManifestEntry& e : entries) {
    Json d = Json::object();
    d["id"] = e.id;
    d["query"] = std::vector<double>(e.query.data(), e.query.data() + e.query.size());
    d["trajectory"] = e.trajectory;
    if (!e.frames.empty()) d["frames"] = e.frames;
    demos.push_back(std::move(d));
  }
  doc["demos"] = std::move(demos);
  if (!orientations.empty()) {
    Json groups = Json::array();
    for (const OrientationGroup& g : orientations)
      groups.push_back(Json{{"name", g.name}, {"dofs", std::vector<std::string>(g.columns.begin(), g.columns.end())}});
    doc["orientations"] = std::move(groups);
  }
  return doc;
}

}  // namespace tsm
