// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/trajectory_csv.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <set>
#include <string_view>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/text_file.hpp"

namespace tsm {

namespace {

// The lines of a CSV, from memory or streamed from a file (so that a large file is
// never held whole): CR stripped, numbered from 1, a UTF-8 byte-order mark skipped.
class LineSource {
 public:
  LineSource(std::string_view text, std::string file) : text_(text), file_name_(std::move(file)) {}
  LineSource(std::FILE* f, std::string file) : file_(f), file_name_(std::move(file)) {}
  ~LineSource() { std::free(buffer_); }
  LineSource(const LineSource&) = delete;
  LineSource& operator=(const LineSource&) = delete;

  bool next(std::string_view& line) {
    if (file_) {
      errno = 0;
      const ssize_t n = ::getline(&buffer_, &capacity_, file_);
      if (n < 0) {
        if (std::ferror(file_)) throw InputError(file_name_, number_ + 1, std::string("read failed: ") + std::strerror(errno));
        return false;
      }
      line = std::string_view(buffer_, static_cast<std::size_t>(n));
      if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
    } else {
      if (pos_ >= text_.size()) return false;
      std::size_t end = text_.find('\n', pos_);
      if (end == std::string_view::npos) end = text_.size();
      line = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
    }
    ++number_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (number_ == 1) line = check_encoding(line);
    if (const std::size_t nul = line.find('\0'); nul != std::string_view::npos)
      throw InputError(file_name_, number_, "binary data (NUL byte) at line " + std::to_string(number_) + ", column " +
                                                std::to_string(nul + 1) + ": expected UTF-8 text (UTF-16 text has NUL bytes too)");
    return true;
  }

  // The next line that is neither blank nor a `#` comment.
  bool next_content(std::string_view& line) {
    while (next(line)) {
      const std::string_view stripped = trim(line);
      if (stripped.empty() || stripped[0] == '#') continue;
      return true;
    }
    return false;
  }

  int number() const { return number_; }

 private:
  std::string_view check_encoding(std::string_view line) const {
    if (line.substr(0, 3) == "\xEF\xBB\xBF") return line.substr(3);  // Excel's "CSV UTF-8"
    if (line.substr(0, 2) == "\xFF\xFE" || line.substr(0, 2) == "\xFE\xFF")
      throw InputError(file_name_, 1, "is UTF-16 text (it starts with a UTF-16 byte-order mark); expected UTF-8: "
                                      "save it as UTF-8 or plain text");
    return line;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  std::FILE* file_ = nullptr;
  char* buffer_ = nullptr;
  std::size_t capacity_ = 0;
  int number_ = 0;
  std::string file_name_;
};

// Splits one line at commas, honouring double-quoted fields ("" is a quote), into
// `fields` (whose strings are reused from line to line); returns the field count.
std::size_t split_fields(std::string_view line, const std::string& file, int lineno, std::vector<std::string>& fields) {
  std::size_t count = 0;
  auto field = [&]() -> std::string& {
    if (count == fields.size()) fields.emplace_back();
    std::string& f = fields[count];
    f.clear();
    return f;
  };
  std::string* current = &field();
  bool quoted = false, was_quoted = false;
  auto finish = [&] {
    if (!was_quoted) {
      const std::string_view t = trim(*current);
      if (t.size() != current->size()) *current = std::string(t);
    }
    ++count;
  };
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quoted) {
      if (c == '"') {
        if (k + 1 < line.size() && line[k + 1] == '"') {
          *current += '"';
          ++k;
        } else {
          quoted = false;
        }
      } else {
        *current += c;
      }
    } else if (c == '"' && trim(*current).empty() && !was_quoted) {
      quoted = true;
      was_quoted = true;
      current->clear();
    } else if (c == ',') {
      finish();
      current = &field();
      was_quoted = false;
    } else {
      if (was_quoted && c != ' ' && c != '\t') throw InputError(file, lineno, "text after a closing quote");
      if (!was_quoted) *current += c;
    }
  }
  if (quoted) throw InputError(file, lineno, "unterminated quoted field");
  finish();
  return count;
}

// When a line with no comma has semicolons or tabs: what the file probably is, for
// the message (a spreadsheet exported with a locale's separator, a logger's TSV).
std::string separator_hint(std::string_view line) {
  if (line.find(',') != std::string_view::npos) return "";
  if (line.find(';') != std::string_view::npos)
    return "; the line is separated by semicolons, expected commas (a spreadsheet's locale export? save as CSV "
           "with comma separators and decimal points)";
  if (line.find('\t') != std::string_view::npos)
    return "; the line is separated by tabs, expected commas (a TSV file? convert the tabs to commas)";
  return "";
}

double parse_field(const std::string& field, const std::string& column, const std::string& file, int lineno) {
  const char* first = field.data();
  const char* last = field.data() + field.size();
  if (!field.empty() && field[0] == '+') ++first;
  double v = 0;
  const auto r = std::from_chars(first, last, v);
  if (field.empty() || r.ec == std::errc::invalid_argument || r.ptr != last)
    throw InputError(file, lineno, "column `" + excerpt(column) + "`: \"" + excerpt(field) + "\" is not a number");
  if (r.ec == std::errc::result_out_of_range) {
    // from_chars reports underflow as out of range too: a tiny value reads as 0 or a
    // denormal, which is fine; an overflow is not.
    const double strtod_value = std::strtod(std::string(first, last).c_str(), nullptr);
    if (std::isfinite(strtod_value)) return strtod_value;
    throw InputError(file, lineno, "column `" + excerpt(column) + "`: \"" + excerpt(field) + "\" is out of range");
  }
  if (!std::isfinite(v))
    throw InputError(file, lineno, "column `" + excerpt(column) + "`: NaN or infinity, expected a finite number");
  return v;
}

std::string quote_if_needed(const std::string& name) {
  if (name.find_first_of(",\"#") == std::string::npos && std::string(trim(name)) == name) return name;
  std::string out = "\"";
  for (char c : name) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// The header line: the column names, checked. Returns the header's line number.
int read_header(LineSource& source, const std::string& file, std::vector<std::string>& names) {
  std::string_view line;
  if (!source.next_content(line)) {
    if (source.number() == 0) throw InputError(file, 0, "empty file, expected a header line");
    throw InputError(file, 0, "no header line, expected a header such as `t,x`");
  }
  std::vector<std::string> fields;
  const std::size_t count = split_fields(line, file, source.number(), fields);
  names.assign(fields.begin(), fields.begin() + static_cast<std::ptrdiff_t>(count));
  if (count == 1) {
    const std::string hint = separator_hint(line);
    if (!hint.empty())
      throw InputError(file, source.number(), "one column named `" + excerpt(names[0]) + "`" + hint);
  }
  std::set<std::string> seen;
  for (const std::string& name : names) {
    if (name.empty()) throw InputError(file, source.number(), "empty column name in the header");
    if (!seen.insert(name).second)
      throw InputError(file, source.number(), "duplicate column name `" + excerpt(name) + "`");
  }
  return source.number();
}

// Rows of `columns` numbers, each passed to `row(values, line)`.
template <class RowFn>
void read_rows(LineSource& source, const std::string& file, const std::vector<std::string>& names, RowFn&& row) {
  std::vector<std::string> fields;
  std::vector<double> values(names.size());
  std::string_view line;
  while (source.next_content(line)) {
    const int lineno = source.number();
    const std::size_t count = split_fields(line, file, lineno, fields);
    if (count != names.size())
      throw InputError(file, lineno,
                       "expected " + std::to_string(names.size()) + " fields as in the header, found " +
                           std::to_string(count) + separator_hint(line));
    for (std::size_t c = 0; c < count; ++c) values[c] = parse_field(fields[c], names[c], file, lineno);
    row(values, lineno);
  }
}

Trajectory parse_trajectory(LineSource& source, const std::string& file, std::size_t content_lines) {
  Trajectory out;
  std::vector<std::string> names;
  const int header_line = read_header(source, file, names);
  // A first line without a separator is not a CSV header: nothing of it is quoted (a
  // manifest may name any readable file, and its first line may be private).
  if (names.size() == 1 && names.front() != "t")
    throw InputError(file, header_line,
                     "its first line is not a CSV header (it has no comma): expected `t,NAME,...` "
                     "(a trajectory CSV; is it the file you meant?)");
  if (names.front() != "t")
    throw InputError(file, header_line,
                     "first column is `" + excerpt(names.front()) + "`, expected `t` (time in seconds)");
  if (names.size() < 2) throw InputError(file, header_line, "no degree-of-freedom column after `t`");
  out.dof_names.assign(names.begin() + 1, names.end());
  const auto n = static_cast<Eigen::Index>(content_lines > 0 ? content_lines - 1 : 0);
  const auto d = static_cast<Eigen::Index>(out.dof_names.size());
  if (n == 0) throw InputError(file, header_line, "header only, expected data rows after it");
  // Exactly the rows the first pass counted: the numbers go straight into their
  // arrays, with no copy and no growth.
  out.t.resize(n);
  out.y.resize(n, d);
  out.lines.resize(static_cast<std::size_t>(n));
  Eigen::Index k = 0;
  read_rows(source, file, names, [&](const std::vector<double>& values, int lineno) {
    if (k >= n) throw InputError(file, lineno, "the file changed while it was read");
    out.t(k) = values[0];
    out.lines[static_cast<std::size_t>(k)] = lineno;
    for (Eigen::Index c = 0; c < d; ++c) out.y(k, c) = values[static_cast<std::size_t>(c + 1)];
    if (k > 0 && !(out.t(k) > out.t(k - 1)))
      throw InputError(file, lineno,
                       "time " + format_number(out.t(k)) + " is not after the previous " + format_number(out.t(k - 1)) +
                           ", expected strictly increasing `t`");
    ++k;
  });
  if (k != n) throw InputError(file, 0, "the file changed while it was read");
  return out;
}

std::size_t count_content_lines(LineSource& source) {
  std::size_t count = 0;
  std::string_view line;
  while (source.next_content(line)) ++count;
  return count;
}

}  // namespace

CsvTable parse_csv_table(const std::string& text, const std::string& file) {
  LineSource source(text, file);
  CsvTable table;
  read_header(source, file, table.names);
  read_rows(source, file, table.names, [&](const std::vector<double>& values, int lineno) {
    table.rows.push_back(values);
    table.lines.push_back(lineno);
  });
  return table;
}

Trajectory parse_trajectory_csv(const std::string& text, const std::string& file) {
  if (text.empty()) throw InputError(file, 0, "empty file, expected a header line");
  LineSource counting(text, file);
  const std::size_t lines = count_content_lines(counting);
  LineSource source(text, file);
  return parse_trajectory(source, file, lines);
}

Trajectory read_trajectory_csv(const std::string& path) {
  if (path == "-") return parse_trajectory_csv(read_text_file(path), path);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "is a folder, expected a file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> closer(f, std::fclose);
  struct stat st {};
  const bool seekable = ::fstat(::fileno(f), &st) == 0 && S_ISREG(st.st_mode);
  if (!seekable) {  // a FIFO or a device: read once, from the descriptor already open
    std::string text;
    char buffer[1 << 16];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) text.append(buffer, n);
    if (std::ferror(f)) throw InputError(path, 0, std::string("read failed: ") + std::strerror(errno));
    return parse_trajectory_csv(text, path);
  }
  if (st.st_size == 0) throw InputError(path, 0, "empty file, expected a header line");
  // Two passes over the file: count the rows, then parse them into arrays of exactly
  // that size; the text is never held whole (peak memory: the numbers themselves).
  std::size_t lines = 0;
  {
    LineSource counting(f, path);
    lines = count_content_lines(counting);
  }
  std::rewind(f);
  LineSource source(f, path);
  return parse_trajectory(source, path, lines);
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
