// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Recordings as loggers write them, read into trajectories (`demo-import`). A
// recording is a text table: optional preamble lines (Qualisys writes ten:
// NO_OF_FRAMES, FREQUENCY, MARKER_NAMES, ...), a header of column names, then rows.
// What this reads that the trajectory CSV does not:
//   - a separator found from the file: tab, semicolon or comma (the one that gives a
//     header followed by a row of as many fields), or a given one;
//   - a preamble found from the file: the header is the first line whose fields are
//     all names (none is a number) and that the next line matches in field count
//     with at least one number; or a given number of lines to skip;
//   - a trailing separator on every line (an empty last column), dropped;
//   - a time column in any unit, given or read from the name (`timestamp [ms]`,
//     `time (us)`, `t_ns`), converted to seconds;
//   - the degree-of-freedom columns chosen by name or by a glob pattern (`Hand top *`),
//     multiplied by a scale (0.001 turns millimetres into metres; a unit in a name's
//     brackets or parentheses that the scale turns into another known unit of its kind
//     is rewritten, `x [mm]` to `x [m]`, and one it does not is said); by default every
//     column but the time, a frame counter (`frame`, `index`, `sample`) and text
//     columns (a `status` column of words);
//   - missing cells (`null`, `NaN`, `NA`, empty) refused with their line and column,
//     or interpolated linearly in time (held at the ends);
//   - rows outside [start, end] (seconds, on the converted time axis) dropped.
#include <optional>
#include <string>
#include <vector>

#include "tsm/formats/trajectory_csv.hpp"

namespace tsm {

struct ImportOptions {
  std::string time_column;                  // "" = the first of t, time, timestamp, seconds (any case, any unit suffix)
  std::optional<double> seconds_per_unit;   // the time unit; unset = from the column's name, else seconds
  std::vector<std::string> columns;         // exact names, in order
  std::string columns_like;                 // a glob (* and ?) over the names, when `columns` is empty
  double scale = 1;                         // every degree of freedom is multiplied by it,
  std::vector<std::string> unscaled;        // but these columns (a quaternion's, say), kept as read
  std::optional<int> skip_rows;             // lines before the header; unset = detected
  char delimiter = 0;                       // 0 = detected
  bool interpolate_missing = false;         // false: a missing cell is an error
  std::optional<double> start, end;         // keep rows with start <= t <= end (seconds)
};

struct ImportedRecording {
  Trajectory trajectory;                    // t in seconds, the chosen columns scaled, lines the file's
  int header_line = 0;                      // 1-based
  char delimiter = ',';
  double seconds_per_unit = 1;
  std::string time_unit_source;             // "the column's name", "given", or "assumed (seconds)"
  std::string time_column;
  std::vector<std::string> skipped_columns; // text columns left out by default
  std::size_t interpolated = 0;             // missing cells filled in
  std::size_t rows_trimmed = 0;             // rows outside [start, end]
  bool decimal_comma = false;               // numbers written 0,02 (found when commas do not separate fields)
  std::vector<std::string> unit_notes;      // units in the names rewritten by the scale, or kept and why
  std::string frame_column;                 // the frame counter's column (`Frame`), "" when there is none
  std::vector<double> frames;               // its value at every kept row
};

// Reads one recording. InputError with the file and line for anything it cannot read
// (no header, a row with another field count, a cell that is not a number, a missing
// cell when they are refused, a time that does not increase); UsageError for options
// that do not fit the file (an unknown column, a pattern that matches nothing).
ImportedRecording import_recording(const std::string& text, const std::string& file, const ImportOptions& options);
ImportedRecording import_recording_file(const std::string& path, const ImportOptions& options);

// Seconds per unit for s, ms, us, ns (also sec, msec, usec, nsec, µs); nullopt otherwise.
std::optional<double> seconds_per_time_unit(const std::string& unit);

// `text` matches `pattern`, where * is any run of characters and ? any one.
bool glob_match(const std::string& pattern, const std::string& text);

// The queries of the recordings: a CSV whose first column names the recording (its
// file name, with or without the extension) and whose other columns are the query
// variables, named in the header; separated by commas, or by tabs or semicolons, with
// which a decimal comma (0,35) is read as the decimal point. Returns the names and, per
// id, the values and line.
struct QueryTable {
  std::vector<std::string> names;
  std::vector<std::string> ids;
  std::vector<std::vector<double>> values;
  std::vector<int> lines;
};
QueryTable read_query_table(const std::string& path);

}  // namespace tsm
