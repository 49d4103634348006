// SPDX-License-Identifier: BSD-3-Clause
// demo-import: recordings as loggers write them -> a dataset manifest and trajectory CSVs.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "tool.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/formats/recording_import.hpp"

namespace fs = std::filesystem;

namespace {

// The recordings among `inputs` (files, or folders of .csv, .tsv and .txt files), less
// the queries file `queries` where a folder holds it, in name order within a folder.
std::vector<std::string> recording_paths(const std::vector<std::string>& inputs, const std::string& queries) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const std::string& in : inputs) {
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found;
      for (const fs::directory_entry& e : fs::directory_iterator(in, ec)) {
        const std::string ext = e.path().extension().string();
        if (!queries.empty() && fs::equivalent(e.path(), queries, ec)) continue;
        if (e.is_regular_file(ec) && (ext == ".csv" || ext == ".tsv" || ext == ".txt")) found.push_back(e.path().string());
      }
      if (ec) throw tsm::InputError(in, 0, "cannot list the folder: " + ec.message());
      if (found.empty()) throw tsm::InputError(in, 0, "the folder holds no .csv, .tsv or .txt file");
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else {
      out.push_back(in);
    }
  }
  return out;
}

// "a,b,c" as {a, b, c}; an empty name is a usage error of `option`.
std::vector<std::string> comma_list(const std::string& text, const std::string& option) {
  std::vector<std::string> out(1);
  for (const char c : text) {
    if (c == ',') out.emplace_back();
    else out.back() += c;
  }
  for (const std::string& name : out)
    if (name.empty()) throw tsm::UsageError(option + ": an empty column name in \"" + tsm::excerpt(text) + "\"");
  return out;
}

char delimiter_of(const std::string& name) {
  if (name.empty()) return 0;
  if (name == "tab" || name == "\\t") return '\t';
  if (name == "comma") return ',';
  if (name == "semicolon") return ';';
  if (name.size() == 1) return name[0];
  throw tsm::UsageError("--delimiter: \"" + tsm::excerpt(name) + "\" is not tab, comma, semicolon or one character");
}

}  // namespace

// The tool's options (CLI11), then one library call per step (Kaldi's layout): its
// length is the options'.
int main(int argc, char** argv) {
  tsm::tool::App app("demo-import",
                      "Turns recordings as loggers write them (CSV or TSV, with a preamble, units, missing cells) into "
                      "a dataset manifest and one trajectory CSV each, in seconds, ready for dmp-fit. Prints each "
                      "recording's duration, rate and degrees of freedom, and warns about implausible times.",
                      "demo-import recordings/ --queries queries.csv --columns-like 'Hand top *' --scale 0.001 -o demos/");
  std::vector<std::string> inputs;
  std::string queries_path, folder, time_unit, delimiter_name, missing = "refuse", columns_text;
  tsm::ImportOptions options;
  std::optional<int> skip_rows;
  std::optional<double> start, end;
  bool quiet = false;
  app.add_option("RECORDINGS", inputs, "recording files, or folders of .csv/.tsv/.txt files")->required();
  app.add_option("--queries", queries_path,
                 "CSV of one query per recording: a first column naming the recording (file name, with or without "
                 "extension), then one column per query variable (without it, a dataset with no query variables: "
                 "enough for dmp-fit and segment, not for metric-init or blend)");
  app.add_option("-o,--output", folder, "folder to write dataset.json and the trajectories into (created if missing)")
      ->required();
  app.add_option("--time-column", options.time_column, "the time column (default: the first named t, time or timestamp)");
  app.add_option("--time-unit", time_unit, "s, ms, us or ns (default: from the column's name, as in `timestamp [ms]`, else s)")
      ->check(CLI::IsMember({"s", "ms", "us", "ns"}));
  app.add_option("--columns", columns_text, "the degree-of-freedom columns, comma-separated, in this order");
  app.add_option("--columns-like", options.columns_like, "the degree-of-freedom columns matching this glob (* and ?)");
  app.add_option("--scale", options.scale, "multiply every degree of freedom (0.001: millimetres to metres)")
      ->capture_default_str()
      ->check(tsm::tool::finite_number());
  app.add_option("--skip-rows", skip_rows, "lines before the header (default: found from the file)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--delimiter", delimiter_name, "tab, comma, semicolon or one character (default: found from the file)");
  app.add_option("--missing", missing, "missing cells (null, NaN, NA, empty): refuse, or interpolate linearly in time")
      ->capture_default_str()
      ->check(CLI::IsMember({"refuse", "interpolate"}));
  app.add_option("--start", start, "drop rows before this time (seconds)")->check(tsm::tool::finite_number());
  app.add_option("--end", end, "drop rows after this time (seconds)")->check(tsm::tool::finite_number());
  std::vector<std::string> quaternions;
  app.add_option("--quaternion", quaternions,
                 "NAME=W,X,Y,Z: four of the columns hold a unit quaternion (w first), an orientation group of the "
                 "dataset; repeat for more groups. --scale does not apply to them")
      ->take_all();
  app.add_flag("-q,--quiet", quiet, "print no summary (warnings still)");
  app.get_option("--columns")->excludes(app.get_option("--columns-like"));

  return tsm::tool::run(app, argc, argv, [&] {
    if (!time_unit.empty()) options.seconds_per_unit = tsm::seconds_per_time_unit(time_unit);
    if (!columns_text.empty()) options.columns = comma_list(columns_text, "--columns");
    std::vector<tsm::OrientationGroup> groups;
    for (const std::string& spec : quaternions) {
      const std::size_t eq = spec.find('=');
      const std::vector<std::string> names =
          eq == std::string::npos ? std::vector<std::string>{} : comma_list(spec.substr(eq + 1), "--quaternion");
      if (eq == 0 || names.size() != 4)
        throw tsm::UsageError("--quaternion \"" + tsm::excerpt(spec) + "\": expected NAME=W,X,Y,Z (four column names)");
      tsm::OrientationGroup group;
      group.name = spec.substr(0, eq);
      std::copy(names.begin(), names.end(), group.columns.begin());
      options.unscaled.insert(options.unscaled.end(), names.begin(), names.end());
      groups.push_back(group);
    }
    if (!(options.scale != 0)) throw tsm::UsageError("--scale: 0 would erase every degree of freedom");
    if (start && end && !(*end > *start)) throw tsm::UsageError("--end must be after --start");
    options.skip_rows = skip_rows;
    options.delimiter = delimiter_of(delimiter_name);
    options.interpolate_missing = missing == "interpolate";
    options.start = start;
    options.end = end;

    const tsm::QueryTable queries = queries_path.empty() ? tsm::QueryTable{} : tsm::read_query_table(queries_path);
    std::map<std::string, std::size_t> query_row;
    for (std::size_t k = 0; k < queries.ids.size(); ++k) query_row[queries.ids[k]] = k;

    tsm::Dataset dataset;  // for the timing checks
    dataset.query_names = queries.names;
    std::vector<tsm::ManifestEntry> entries;
    std::vector<std::pair<std::string, tsm::Trajectory>> frame_tables;  // ID.frames.csv: t and the frame numbers
    std::set<std::string> ids, used_rows;
    std::vector<std::string> summary;
    for (const std::string& path : recording_paths(inputs, queries_path)) {
      tsm::ImportedRecording r = tsm::import_recording_file(path, options);
      const fs::path p(path);
      const std::string id = p.stem().string();
      if (!ids.insert(id).second)
        throw tsm::UsageError("two recordings are named \"" + tsm::excerpt(id) + "\"; give each its own file name");
      auto row = query_row.find(p.filename().string());
      if (row == query_row.end()) row = query_row.find(id);
      if (row == query_row.end() && !queries_path.empty())
        throw tsm::InputError(queries_path, 0, "no query for the recording \"" + tsm::excerpt(id) + "\" (" + path + ")");
      if (row != query_row.end()) used_rows.insert(row->first);
      if (!dataset.demos.empty() && r.trajectory.dof_names != dataset.dof_names)
        throw tsm::InputError(path, r.header_line, "its degree-of-freedom columns differ from " +
                                                       dataset.demos.front().trajectory_path + "'s");
      const tsm::Timing timing = tsm::timing_of(r.trajectory);
      std::string line = id + "\t" + std::to_string(r.trajectory.samples()) + "\t" + tsm::tool::num(timing.duration) +
                         "\t" + tsm::tool::num(timing.rate) + "\t" + std::to_string(r.trajectory.dofs()) + "\t" +
                         std::to_string(r.header_line) + "\t" + std::to_string(r.interpolated);
      summary.push_back(line);
      if (dataset.demos.empty()) {
        dataset.dof_names = r.trajectory.dof_names;
        std::string about = "time column `" + r.time_column + "`, unit " +
                            (r.seconds_per_unit == 1 ? "s" : r.seconds_per_unit == 1e-3 ? "ms"
                                                         : r.seconds_per_unit == 1e-6 ? "us" : "ns") +
                            " (" + r.time_unit_source + ")" + (r.decimal_comma ? "; decimal commas" : "");
        for (const std::string& n : r.unit_notes) about += "; " + n;
        if (!r.skipped_columns.empty()) {
          about += "; text columns left out:";
          for (const std::string& c : r.skipped_columns) about += " `" + c + "`";
        }
        summary.insert(summary.begin(), about);
      }
      tsm::Demonstration demo;
      demo.id = id;
      if (row != query_row.end()) {
        const std::vector<double>& q = queries.values[row->second];
        demo.query = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
      }
      demo.trajectory_path = path;
      demo.trajectory = std::move(r.trajectory);
      entries.push_back({id, demo.query, id + ".csv", r.frames.empty() ? "" : id + ".frames.csv"});
      if (!r.frames.empty()) {
        tsm::Trajectory frames;
        frames.dof_names = {r.frame_column};
        frames.t = demo.trajectory.t;
        frames.y = Eigen::Map<const Eigen::VectorXd>(r.frames.data(), static_cast<Eigen::Index>(r.frames.size()));
        frame_tables.push_back({id + ".frames.csv", std::move(frames)});
      }
      dataset.demos.push_back(std::move(demo));
    }
    // Orientation groups: their columns unscaled (above), unit and sign-continuous.
    dataset.orientations = groups;
    tsm::repair_orientations(dataset);
    std::vector<std::string> unused;  // rows for recordings not imported this time: said, not refused
    for (std::size_t k = 0; k < queries.ids.size(); ++k)
      if (!used_rows.count(queries.ids[k])) unused.push_back(queries.ids[k] + " (line " + std::to_string(queries.lines[k]) + ")");

    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) throw tsm::RunError("cannot create folder " + folder + ": " + ec.message());
    tsm::OutputFiles outputs;
    for (const tsm::Demonstration& demo : dataset.demos)
      outputs.add((fs::path(folder) / (demo.id + ".csv")).string(), tsm::format_trajectory_csv(demo.trajectory));
    for (const auto& [name, table] : frame_tables)
      outputs.add((fs::path(folder) / name).string(), tsm::format_trajectory_csv(table));
    // The manifest last: it only ever names CSVs that are complete.
    outputs.add((fs::path(folder) / "dataset.json").string(),
                tsm::to_json_text(tsm::dataset_manifest(queries.names, entries, dataset.orientations)));
    outputs.commit();

    for (const std::string& warning : tsm::timing_warnings(dataset))
      tsm::tool::note("demo-import: warning: " + warning);
    if (quiet) return;
    for (const std::string& n : dataset.notes) tsm::tool::note("demo-import: " + n);
    if (!unused.empty()) {
      std::string line = "demo-import: " + std::to_string(unused.size()) + " row" + (unused.size() == 1 ? "" : "s") + " of " +
                         queries_path + " name no recording given, left out:";
      for (const std::string& u : unused) line += " " + u;
      tsm::tool::note(line);
    }
    tsm::tool::note("demo-import: " + std::to_string(dataset.demos.size()) + " recordings, " +
                    std::to_string(dataset.dof_names.size()) + " degrees of freedom, " + summary.front());
    tsm::tool::note("id\trows\tduration_s\trate_hz\tdofs\theader_line\tfilled");
    for (std::size_t k = 1; k < summary.size(); ++k) tsm::tool::note(summary[k]);
  });
}
