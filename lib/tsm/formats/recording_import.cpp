// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/recording_import.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <set>
#include <string_view>

#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/text_file.hpp"

namespace tsm {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The file's lines, CR stripped, a UTF-8 byte-order mark skipped.
std::vector<std::string_view> split_lines(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  std::vector<std::string_view> lines;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    pos = end + 1;
  }
  return lines;
}

// Fields of one line at `delimiter`, double quotes honoured ("" is a quote), each
// unquoted field trimmed.
std::vector<std::string> split(std::string_view line, char delimiter) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quoted) {
      if (c == '"' && k + 1 < line.size() && line[k + 1] == '"') {
        fields.back() += '"';
        ++k;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"' && trim(fields.back()).empty()) {
      quoted = true;
      fields.back().clear();
    } else if (c == delimiter) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  for (std::string& f : fields) f = std::string(trim(f));
  return fields;
}

// A header's names: a trailing empty one (a separator ending the line) dropped.
std::vector<std::string> header_names(std::string_view line, char delimiter) {
  std::vector<std::string> names = split(line, delimiter);
  if (names.size() > 1 && names.back().empty()) names.pop_back();
  return names;
}

// A row's fields for a header of `columns` names: one trailing empty field past them
// (a separator ending the line) dropped, so that an empty last cell stays a cell.
std::vector<std::string> row_fields(std::string_view line, char delimiter, std::size_t columns) {
  std::vector<std::string> fields = split(line, delimiter);
  if (fields.size() == columns + 1 && fields.back().empty()) fields.pop_back();
  return fields;
}

bool is_missing(const std::string& field) {
  const std::string l = lower(field);
  return l.empty() || l == "null" || l == "nan" || l == "na" || l == "n/a" || l == "none";
}

// The number in `field`, or nullopt when it is not one (missing cells included). With
// `decimal_comma`, one comma is the decimal point ("0,02", as European spreadsheets
// write numbers).
std::optional<double> number_of(const std::string& field, bool decimal_comma = false) {
  if (field.empty()) return std::nullopt;
  if (decimal_comma && field.find(',') != std::string::npos) {
    if (field.find('.') != std::string::npos || std::count(field.begin(), field.end(), ',') != 1) return std::nullopt;
    std::string dotted = field;
    std::replace(dotted.begin(), dotted.end(), ',', '.');
    return number_of(dotted);
  }
  const char* first = field.data();
  const char* last = field.data() + field.size();
  if (*first == '+') ++first;
  double v = 0;
  const auto r = std::from_chars(first, last, v);
  if (r.ec != std::errc() || r.ptr != last || !std::isfinite(v)) return std::nullopt;
  return v;
}

// A field that is a number, with a decimal comma too unless commas separate the fields.
bool has_number(const std::vector<std::string>& fields, char delimiter) {
  return std::any_of(fields.begin(), fields.end(),
                     [&](const std::string& f) { return number_of(f, delimiter != ',').has_value(); });
}

std::size_t next_content(const std::vector<std::string_view>& lines, std::size_t from) {
  while (from < lines.size() && trim(lines[from]).empty()) ++from;
  return from;
}

// The header's index for `delimiter`, or lines.size() when none is found.
std::size_t find_header(const std::vector<std::string_view>& lines, char delimiter) {
  for (std::size_t i = next_content(lines, 0); i < lines.size(); i = next_content(lines, i + 1)) {
    const std::vector<std::string> names = header_names(lines[i], delimiter);
    if (names.size() < 2 || has_number(names, delimiter)) continue;
    const std::size_t j = next_content(lines, i + 1);
    if (j >= lines.size()) break;
    const std::vector<std::string> row = row_fields(lines[j], delimiter, names.size());
    if (row.size() == names.size() && has_number(row, delimiter)) return i;
  }
  return lines.size();
}

// "timestamp [ms]" -> ("timestamp", "ms"); "t_ns" -> ("t", "ns"); "time" -> ("time", "").
std::pair<std::string, std::string> name_and_unit(const std::string& name) {
  const std::string l = lower(name);
  for (const auto& [open, close] : {std::pair{'[', ']'}, std::pair{'(', ')'}}) {
    const auto a = l.rfind(open);
    if (a != std::string::npos && !l.empty() && l.back() == close)
      return {std::string(trim(std::string_view(l).substr(0, a))), std::string(trim(l.substr(a + 1, l.size() - a - 2)))};
  }
  for (const char sep : {'_', ' '}) {
    const auto a = l.rfind(sep);
    if (a != std::string::npos && seconds_per_time_unit(l.substr(a + 1)))
      return {std::string(trim(std::string_view(l).substr(0, a))), l.substr(a + 1)};
  }
  return {l, ""};
}

// A degree of freedom's name after --scale: a unit in brackets or parentheses that the
// scale turns into another known unit of the same kind is rewritten ("x [mm]" scaled
// by 0.001 is "x [m]"); `note` says what happened to a unit that it does not.
std::string scaled_name(const std::string& name, double scale, std::string& note) {
  if (scale == 1) return name;
  static const std::vector<std::vector<std::pair<const char*, double>>> kinds{
      {{"m", 1}, {"cm", 1e-2}, {"mm", 1e-3}, {"um", 1e-6}, {"km", 1e3}, {"in", 0.0254}, {"ft", 0.3048}},
      {{"rad", 1}, {"mrad", 1e-3}, {"deg", 0.017453292519943295}},
      {{"m/s", 1}, {"mm/s", 1e-3}, {"cm/s", 1e-2}}};
  for (const auto& [open, close] : {std::pair{'[', ']'}, std::pair{'(', ')'}}) {
    const auto a = name.rfind(open);
    if (a == std::string::npos || name.back() != close) continue;
    const std::string unit = std::string(trim(std::string_view(name).substr(a + 1, name.size() - a - 2)));
    for (const auto& kind : kinds)
      for (const auto& [from, factor] : kind) {
        if (unit != from) continue;
        for (const auto& [to, to_factor] : kind)
          if (std::fabs(factor / (scale * to_factor) - 1) < 1e-9)
            return name.substr(0, a + 1) + to + std::string(1, close);
        note = "`" + excerpt(name) + "` scaled by " + format_number(scale) + " is in no unit of " + unit +
               "'s kind: its name keeps [" + unit + "]";
        return name;
      }
    note = "`" + excerpt(name) + "`: the unit " + excerpt(unit) + " is not one tsm knows, scaled by " +
           format_number(scale) + " it keeps its name";
    return name;
  }
  return name;
}

bool is_time_name(const std::string& name) {
  const std::string base = name_and_unit(name).first;
  return base == "t" || base == "time" || base == "timestamp" || base == "seconds" || base == "time stamp";
}

bool is_counter_name(const std::string& name) {
  const std::string base = name_and_unit(name).first;
  return base == "frame" || base == "index" || base == "sample" || base == "#" || base == "frame number";
}

std::string list_names(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t k = 0; k < names.size() && k < 12; ++k) out += (k ? ", " : "") + excerpt(names[k]);
  if (names.size() > 12) out += ", ... (" + std::to_string(names.size()) + " columns)";
  return out;
}

std::size_t column_named(const std::vector<std::string>& names, const std::string& wanted, const std::string& what) {
  const auto it = std::find(names.begin(), names.end(), wanted);
  if (it != names.end()) return static_cast<std::size_t>(it - names.begin());
  const std::string near = nearest_name(wanted, names);
  throw UsageError("no " + what + " column named \"" + excerpt(wanted) + "\"" +
                   (near.empty() ? "" : "; did you mean \"" + excerpt(near) + "\"?") + " (the columns are " +
                   list_names(names) + ")");
}

const char* delimiter_name(char d) { return d == '\t' ? "tab" : d == ';' ? "semicolon" : d == ',' ? "comma" : "?"; }

}  // namespace

std::optional<double> seconds_per_time_unit(const std::string& unit) {
  const std::string u = lower(unit);
  if (u == "s" || u == "sec" || u == "secs" || u == "seconds" || u == "second") return 1.0;
  if (u == "ms" || u == "msec" || u == "milliseconds") return 1e-3;
  if (u == "us" || u == "usec" || u == "\xC2\xB5s" || u == "microseconds") return 1e-6;
  if (u == "ns" || u == "nsec" || u == "nanoseconds") return 1e-9;
  return std::nullopt;
}

bool glob_match(const std::string& pattern, const std::string& text) {
  // Iterative matching with backtracking to the last star.
  std::size_t p = 0, t = 0, star = std::string::npos, mark = 0;
  while (t < text.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == text[t])) {
      ++p;
      ++t;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = t;
    } else if (star != std::string::npos) {
      p = star + 1;
      t = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

namespace {

// The degree-of-freedom columns: named (`columns`), matched (`columns_like`), or every
// column but the time, a frame counter and the text columns of the first data row
// (named into `skipped`).
std::vector<std::size_t> choose_columns(const std::vector<std::string>& names, std::size_t time,
                                        const std::vector<std::string>& first, bool decimal_comma, char delimiter,
                                        const ImportOptions& options, const std::string& file, int header_line,
                                        std::vector<std::string>& skipped) {
  auto number = [&](const std::string& f) { return number_of(f, decimal_comma); };
  std::vector<std::size_t> dofs;
  if (!options.columns.empty()) {
    for (const std::string& c : options.columns) {
      const std::size_t k = column_named(names, c, "degree-of-freedom");
      if (k == time) throw UsageError("the column \"" + excerpt(c) + "\" is the time column");
      if (std::find(dofs.begin(), dofs.end(), k) != dofs.end())
        throw UsageError("the column \"" + excerpt(c) + "\" is named twice");
      dofs.push_back(k);
    }
  } else if (!options.columns_like.empty()) {
    for (std::size_t c = 0; c < names.size(); ++c)
      if (c != time && glob_match(options.columns_like, names[c])) dofs.push_back(c);
    if (dofs.empty())
      throw UsageError(file + ": no column matches \"" + excerpt(options.columns_like) + "\" (the columns are " +
                       list_names(names) + ")");
  } else {
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (c == time || is_counter_name(names[c])) continue;
      if (c < first.size() && !number(first[c]) && !is_missing(first[c])) {
        skipped.push_back(names[c]);
        continue;
      }
      dofs.push_back(c);
    }
    if (dofs.empty())
      throw InputError(file, header_line,
                       std::string("no numeric column besides the time") +
                           (delimiter == ',' ? " (numbers with a decimal comma, 0,02, are read when tabs or semicolons "
                                               "separate the fields: --delimiter semicolon)"
                                             : ""));
  }
  return dofs;
}

// Missing cells (NaN in `y`, one row per time of `t`): linear in time between the known
// neighbours, held at the ends. Returns how many were filled; InputError for a column
// with no value at all.
std::size_t interpolate_missing(const std::vector<double>& t, std::vector<std::vector<double>>& y,
                                const std::vector<std::string>& names, const std::vector<std::size_t>& dofs,
                                const std::string& file, int header_line) {
  const std::size_t n = t.size();
  std::size_t filled = 0;
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    std::vector<std::size_t> known;
    for (std::size_t r = 0; r < n; ++r)
      if (!std::isnan(y[r][k])) known.push_back(r);
    if (known.empty())
      throw InputError(file, header_line, "column `" + excerpt(names[dofs[k]]) + "` has no values, only missing ones");
    std::size_t next = 0;
    for (std::size_t r = 0; r < n; ++r) {
      while (next < known.size() && known[next] < r) ++next;
      if (!std::isnan(y[r][k])) continue;
      ++filled;
      if (next == 0) {
        y[r][k] = y[known.front()][k];
      } else if (next == known.size()) {
        y[r][k] = y[known.back()][k];
      } else {
        const std::size_t a = known[next - 1], b = known[next];
        const double u = (t[r] - t[a]) / (t[b] - t[a]);
        y[r][k] = (1 - u) * y[a][k] + u * y[b][k];
      }
    }
  }
  return filled;
}

}  // namespace

// Long by design: a logger's file read in one pass, in the order its parts come (the
// preamble, the header and its units, the time column, the columns chosen
// (choose_columns), the rows, their missing cells (interpolate_missing)), each refusal
// naming the line it is found on.
ImportedRecording import_recording(const std::string& text, const std::string& file, const ImportOptions& options) {
  refuse_nul_bytes(text, file);
  const std::vector<std::string_view> lines = split_lines(text);
  ImportedRecording out;

  // The separator and the header.
  std::size_t header = lines.size();
  char delimiter = options.delimiter;
  if (options.skip_rows) {
    header = next_content(lines, static_cast<std::size_t>(*options.skip_rows));
    if (header >= lines.size())
      throw InputError(file, 0, "no header after the " + std::to_string(*options.skip_rows) + " skipped lines");
    if (!delimiter) {
      std::size_t best = 0;
      for (const char d : {'\t', ';', ','}) {
        const std::size_t n = header_names(lines[header], d).size();
        if (n > best) best = n, delimiter = d;
      }
    }
  } else {
    std::size_t best = 0;
    for (const char d : options.delimiter ? std::vector<char>{options.delimiter} : std::vector<char>{'\t', ';', ','}) {
      const std::size_t h = find_header(lines, d);
      if (h < lines.size() && header_names(lines[h], d).size() > best)
        best = header_names(lines[h], d).size(), header = h, delimiter = d;
    }
    if (header >= lines.size())
      throw InputError(file, 0,
                       std::string("no header found: expected a line of column names followed by a row with as many "
                                   "fields and numbers in it") +
                           (options.delimiter ? std::string(", separated by ") + delimiter_name(options.delimiter) : ""));
  }
  out.delimiter = delimiter;
  out.header_line = static_cast<int>(header) + 1;
  const std::vector<std::string> names = header_names(lines[header], delimiter);
  {
    std::set<std::string> seen;
    for (const std::string& n : names) {
      if (n.empty()) throw InputError(file, out.header_line, "empty column name in the header");
      if (!seen.insert(n).second) throw InputError(file, out.header_line, "duplicate column name `" + excerpt(n) + "`");
    }
  }

  // The time column and its unit.
  std::size_t time = names.size();
  if (!options.time_column.empty()) {
    time = column_named(names, options.time_column, "time");
  } else {
    for (std::size_t c = 0; c < names.size() && time == names.size(); ++c)
      if (is_time_name(names[c])) time = c;
    if (time == names.size())
      throw UsageError(file + ": no time column found (none is named t, time or timestamp); name it (the columns are " +
                       list_names(names) + ")");
  }
  out.time_column = names[time];
  const std::string unit_in_name = name_and_unit(names[time]).second;
  const std::optional<double> named = seconds_per_time_unit(unit_in_name);
  if (options.seconds_per_unit) {
    out.seconds_per_unit = *options.seconds_per_unit;
    out.time_unit_source = "given";
    if (named && std::fabs(*named / *options.seconds_per_unit - 1) > 1e-9)
      throw UsageError(file + ": the time column `" + excerpt(names[time]) + "` says its unit is " + unit_in_name +
                       ", but another unit was given");
  } else if (named) {
    out.seconds_per_unit = *named;
    out.time_unit_source = "the column's name";
  } else {
    out.seconds_per_unit = 1;
    out.time_unit_source = "assumed (seconds)";
  }

  // The first data row, for the default choice of columns.
  const std::size_t first_row = next_content(lines, header + 1);
  if (first_row >= lines.size()) throw InputError(file, out.header_line, "header only, expected data rows after it");
  const std::vector<std::string> first = row_fields(lines[first_row], delimiter, names.size());
  // Decimal commas: when commas do not separate the fields and the first row has a
  // field that is a number only with its comma read as the decimal point.
  out.decimal_comma = delimiter != ',' && std::any_of(first.begin(), first.end(), [](const std::string& f) {
                        return !number_of(f) && number_of(f, true);
                      });
  auto number = [&](const std::string& f) { return number_of(f, out.decimal_comma); };

  const std::vector<std::size_t> dofs =
      choose_columns(names, time, first, out.decimal_comma, delimiter, options, file, out.header_line, out.skipped_columns);
  std::vector<double> scales;  // per degree of freedom
  for (const std::size_t c : dofs) {
    const bool kept = std::find(options.unscaled.begin(), options.unscaled.end(), names[c]) != options.unscaled.end();
    scales.push_back(kept ? 1 : options.scale);
    std::string note;
    out.trajectory.dof_names.push_back(scaled_name(names[c], scales.back(), note));
    if (out.trajectory.dof_names.back() != names[c])
      out.unit_notes.push_back("`" + names[c] + "` is `" + out.trajectory.dof_names.back() + "` after --scale");
    if (!note.empty()) out.unit_notes.push_back(note);
  }

  // The frame counter, kept beside the trajectory: the first column named as one that
  // is not a degree of freedom and holds a number in the first row.
  std::size_t counter = names.size();
  for (std::size_t c = 0; c < names.size() && counter == names.size(); ++c)
    if (c != time && is_counter_name(names[c]) && std::find(dofs.begin(), dofs.end(), c) == dofs.end() &&
        c < first.size() && number(first[c]))
      counter = c;
  if (counter < names.size()) out.frame_column = names[counter];

  // The rows.
  std::vector<double> t;
  std::vector<int> row_lines;
  std::vector<std::vector<double>> y;  // per row
  double previous = -INFINITY;
  for (std::size_t i = first_row; i < lines.size(); i = next_content(lines, i + 1)) {
    const int lineno = static_cast<int>(i) + 1;
    const std::vector<std::string> fields = row_fields(lines[i], delimiter, names.size());
    if (fields.size() != names.size())
      throw InputError(file, lineno,
                       "expected " + std::to_string(names.size()) + " fields as in the header (line " +
                           std::to_string(out.header_line) + "), found " + std::to_string(fields.size()));
    const std::optional<double> ti = number(fields[time]);
    if (!ti)
      throw InputError(file, lineno, "column `" + excerpt(names[time]) + "`: \"" + excerpt(fields[time]) +
                                         "\" is not a time, expected a number");
    const double seconds = *ti * out.seconds_per_unit;
    if (!(seconds > previous))
      throw InputError(file, lineno,
                       "time " + format_number(*ti) + " is not after the previous row's, expected increasing times");
    previous = seconds;
    if ((options.start && seconds < *options.start) || (options.end && seconds > *options.end)) {
      ++out.rows_trimmed;
      continue;
    }
    std::vector<double> values(dofs.size());
    for (std::size_t k = 0; k < dofs.size(); ++k) {
      const std::string& f = fields[dofs[k]];
      if (const std::optional<double> v = number(f)) {
        values[k] = *v * scales[k];
      } else if (is_missing(f)) {
        if (!options.interpolate_missing)
          throw InputError(file, lineno, "column `" + excerpt(names[dofs[k]]) + "`: a missing value (\"" + excerpt(f) +
                                             "\"), expected a number; missing values are refused unless interpolated "
                                             "(demo-import --missing interpolate)");
        values[k] = NAN;
      } else {
        throw InputError(file, lineno, "column `" + excerpt(names[dofs[k]]) + "`: \"" + excerpt(f) + "\" is not a number");
      }
    }
    if (counter < names.size()) {
      const std::optional<double> frame = number(fields[counter]);
      if (!frame)
        throw InputError(file, lineno, "column `" + excerpt(names[counter]) + "`: \"" + excerpt(fields[counter]) +
                                           "\" is not a frame number");
      out.frames.push_back(*frame);
    }
    t.push_back(seconds);
    row_lines.push_back(lineno);
    y.push_back(std::move(values));
  }
  if (t.size() < 2)
    throw InputError(file, 0,
                     std::to_string(t.size()) + " rows" + (out.rows_trimmed ? " inside the kept time span" : "") +
                         ", expected at least 2");

  out.interpolated = interpolate_missing(t, y, names, dofs, file, out.header_line);
  const std::size_t n = t.size();
  out.trajectory.t = Eigen::Map<const Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(n));
  out.trajectory.y.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(dofs.size()));
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t k = 0; k < dofs.size(); ++k)
      out.trajectory.y(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = y[r][k];
  out.trajectory.lines = std::move(row_lines);
  return out;
}

ImportedRecording import_recording_file(const std::string& path, const ImportOptions& options) {
  return import_recording(read_text_file(path), path, options);
}

QueryTable read_query_table(const std::string& path) {
  const std::string text = read_text_file(path);
  const std::vector<std::string_view> lines = split_lines(text);
  QueryTable out;
  const std::size_t header = next_content(lines, 0);
  if (header >= lines.size()) throw InputError(path, 0, "empty file, expected a header such as `recording,x,y`");
  // Commas, or else tabs or semicolons, whichever the header has; with tabs or
  // semicolons, a decimal comma is read as the decimal point (0,35).
  const std::string_view head = lines[header];
  const char delimiter = head.find(',') != std::string_view::npos    ? ','
                         : head.find('\t') != std::string_view::npos ? '\t'
                         : head.find(';') != std::string_view::npos  ? ';'
                                                                     : ',';
  std::vector<std::string> names = header_names(lines[header], delimiter);
  if (names.size() < 2)
    throw InputError(path, static_cast<int>(header) + 1,
                     "expected a header of a recording column and at least one query name, such as `recording,x,y` "
                     "(separated by commas, tabs or semicolons)");
  out.names.assign(names.begin() + 1, names.end());
  std::set<std::string> seen(out.names.begin(), out.names.end());
  if (seen.size() != out.names.size()) throw InputError(path, static_cast<int>(header) + 1, "query names must differ");
  std::set<std::string> ids;
  for (std::size_t i = next_content(lines, header + 1); i < lines.size(); i = next_content(lines, i + 1)) {
    const int lineno = static_cast<int>(i) + 1;
    const std::vector<std::string> fields = row_fields(lines[i], delimiter, names.size());
    if (fields.size() != names.size())
      throw InputError(path, lineno,
                       "expected " + std::to_string(names.size()) + " fields as in the header, found " +
                           std::to_string(fields.size()));
    if (fields[0].empty()) throw InputError(path, lineno, "empty recording name");
    if (!ids.insert(fields[0]).second)
      throw InputError(path, lineno, "recording \"" + excerpt(fields[0]) + "\" has a query already");
    std::vector<double> values;
    for (std::size_t c = 1; c < fields.size(); ++c) {
      const std::optional<double> v = number_of(fields[c], delimiter != ',');
      if (!v)
        throw InputError(path, lineno, "column `" + excerpt(names[c]) + "`: \"" + excerpt(fields[c]) + "\" is not a number" +
                                           (delimiter == ',' && fields[c].find(',') == std::string::npos
                                                ? "" : " (a decimal comma is read where tabs or semicolons separate the fields)"));
      values.push_back(*v);
    }
    out.ids.push_back(fields[0]);
    out.values.push_back(std::move(values));
    out.lines.push_back(lineno);
  }
  if (out.ids.empty()) throw InputError(path, static_cast<int>(header) + 1, "header only, expected one row per recording");
  return out;
}

}  // namespace tsm
