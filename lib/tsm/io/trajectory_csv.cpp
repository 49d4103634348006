#include "tsm/io/trajectory_csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <set>

#include "tsm/io/errors.hpp"
#include "tsm/io/text.hpp"

namespace tsm {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// Splits one line at commas, honouring double-quoted fields ("" is a quote).
std::vector<std::string> split_fields(const std::string& line, const std::string& file, int lineno) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false, was_quoted = false;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quoted) {
      if (c == '"') {
        if (k + 1 < line.size() && line[k + 1] == '"') {
          field += '"';
          ++k;
        } else {
          quoted = false;
        }
      } else {
        field += c;
      }
    } else if (c == '"' && trim(field).empty()) {
      quoted = true;
      was_quoted = true;
      field.clear();
    } else if (c == ',') {
      fields.push_back(was_quoted ? field : trim(field));
      field.clear();
      was_quoted = false;
    } else {
      if (was_quoted && c != ' ' && c != '\t')
        throw InputError(file, lineno, "text after a closing quote");
      if (!was_quoted) field += c;
    }
  }
  if (quoted) throw InputError(file, lineno, "unterminated quoted field");
  fields.push_back(was_quoted ? field : trim(field));
  return fields;
}

struct Line {
  std::string text;
  int number;
};

// The content lines of a CSV: CR stripped, comments and blank lines dropped.
std::vector<Line> content_lines(const std::string& text) {
  std::vector<Line> out;
  std::size_t pos = 0;
  int number = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    ++number;
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string stripped = trim(line);
    if (stripped.empty() || stripped[0] == '#') continue;
    out.push_back({line, number});
  }
  return out;
}

double parse_field(const std::string& field, const std::string& column, const std::string& file, int lineno) {
  const char* first = field.data();
  const char* last = field.data() + field.size();
  if (!field.empty() && field[0] == '+') ++first;
  double v = 0;
  const auto r = std::from_chars(first, last, v);
  if (field.empty() || r.ec == std::errc::invalid_argument || r.ptr != last)
    throw InputError(file, lineno, "column `" + column + "`: \"" + field + "\" is not a number");
  if (r.ec == std::errc::result_out_of_range) {
    // from_chars reports underflow as out of range too: a tiny value reads as 0 or a
    // denormal, which is fine; an overflow is not.
    const double strtod_value = std::strtod(std::string(first, last).c_str(), nullptr);
    if (std::isfinite(strtod_value)) return strtod_value;
    throw InputError(file, lineno, "column `" + column + "`: \"" + field + "\" is out of range");
  }
  if (!std::isfinite(v))
    throw InputError(file, lineno, "column `" + column + "`: NaN or infinity, expected a finite number");
  return v;
}

std::string quote_if_needed(const std::string& name) {
  if (name.find_first_of(",\"#") == std::string::npos && trim(name) == name) return name;
  std::string out = "\"";
  for (char c : name) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

CsvTable parse_csv_table(const std::string& text, const std::string& file) {
  if (text.empty()) throw InputError(file, 0, "empty file, expected a header line");
  const std::vector<Line> lines = content_lines(text);
  if (lines.empty()) throw InputError(file, 0, "no header line, expected a header such as `t,x`");
  CsvTable table;
  table.names = split_fields(lines[0].text, file, lines[0].number);
  std::set<std::string> seen;
  for (const std::string& name : table.names) {
    if (name.empty()) throw InputError(file, lines[0].number, "empty column name in the header");
    if (!seen.insert(name).second)
      throw InputError(file, lines[0].number, "duplicate column name `" + name + "`");
  }
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const std::vector<std::string> fields = split_fields(lines[k].text, file, lines[k].number);
    if (fields.size() != table.names.size())
      throw InputError(file, lines[k].number,
                       "expected " + std::to_string(table.names.size()) + " fields as in the header, found " +
                           std::to_string(fields.size()));
    std::vector<double> row;
    row.reserve(fields.size());
    for (std::size_t c = 0; c < fields.size(); ++c)
      row.push_back(parse_field(fields[c], table.names[c], file, lines[k].number));
    table.rows.push_back(std::move(row));
    table.lines.push_back(lines[k].number);
  }
  return table;
}

Trajectory parse_trajectory_csv(const std::string& text, const std::string& file) {
  const CsvTable table = parse_csv_table(text, file);
  const int header_line = [&] {
    for (const Line& l : content_lines(text)) return l.number;
    return 1;
  }();
  if (table.names.front() != "t")
    throw InputError(file, header_line, "first column is `" + table.names.front() + "`, expected `t` (time in seconds)");
  if (table.names.size() < 2)
    throw InputError(file, header_line, "no degree-of-freedom column after `t`");
  if (table.rows.empty()) throw InputError(file, header_line, "header only, expected data rows after it");
  Trajectory out;
  out.dof_names.assign(table.names.begin() + 1, table.names.end());
  const auto n = static_cast<Eigen::Index>(table.rows.size());
  const auto d = static_cast<Eigen::Index>(out.dof_names.size());
  out.t.resize(n);
  out.y.resize(n, d);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto& row = table.rows[static_cast<std::size_t>(k)];
    out.t(k) = row[0];
    for (Eigen::Index c = 0; c < d; ++c) out.y(k, c) = row[static_cast<std::size_t>(c + 1)];
    if (k > 0 && !(out.t(k) > out.t(k - 1)))
      throw InputError(file, table.lines[static_cast<std::size_t>(k)],
                       "time " + format_number(out.t(k)) + " is not after the previous " +
                           format_number(out.t(k - 1)) + ", expected strictly increasing `t`");
  }
  return out;
}

Trajectory read_trajectory_csv(const std::string& path) {
  return parse_trajectory_csv(read_text_file(path), path);
}

std::string format_csv_table(const std::vector<std::string>& names, const Eigen::MatrixXd& rows) {
  std::string out;
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (c) out += ',';
    out += quote_if_needed(names[c]);
  }
  out += '\n';
  for (Eigen::Index k = 0; k < rows.rows(); ++k) {
    for (Eigen::Index c = 0; c < rows.cols(); ++c) {
      if (c) out += ',';
      append_number(out, rows(k, c));
    }
    out += '\n';
  }
  return out;
}

std::string format_trajectory_csv(const Trajectory& trajectory) {
  std::vector<std::string> names{"t"};
  names.insert(names.end(), trajectory.dof_names.begin(), trajectory.dof_names.end());
  Eigen::MatrixXd rows(trajectory.samples(), trajectory.dofs() + 1);
  rows.col(0) = trajectory.t;
  rows.rightCols(trajectory.dofs()) = trajectory.y;
  return format_csv_table(names, rows);
}

}  // namespace tsm
