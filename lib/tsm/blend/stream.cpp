// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/blend/stream.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "tsm/base/errors.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

bool parse_stream_line(const std::string& text, int line, double& t, Eigen::Ref<Eigen::VectorXd> query,
                       const std::string& source) {
  std::size_t pos = 0;
  auto is_separator = [](char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; };
  auto next_field = [&](std::string_view& field) {
    while (pos < text.size() && is_separator(text[pos])) ++pos;
    if (pos >= text.size()) return false;
    const std::size_t begin = pos;
    while (pos < text.size() && !is_separator(text[pos])) ++pos;
    field = std::string_view(text).substr(begin, pos - begin);
    return true;
  };
  std::string_view field;
  if (!next_field(field) || field[0] == '#') return false;
  const Eigen::Index expected = query.size() + 1;
  for (Eigen::Index k = 0; k < expected; ++k) {
    if (k > 0 && !next_field(field))
      throw InputError(source, line,
                       "expected " + std::to_string(expected) + " numbers (t and the query), found " + std::to_string(k));
    double v = 0;
    const char* first = field.data() + (field[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(first, field.data() + field.size(), v);
    if (r.ec != std::errc() || r.ptr != field.data() + field.size() || !std::isfinite(v))
      throw InputError(source, line, "\"" + excerpt(field) + "\" is not a finite number");
    if (k == 0) t = v;
    else query(k - 1) = v;
  }
  if (next_field(field))
    throw InputError(source, line, "more than " + std::to_string(expected) + " numbers (t and the query)");
  return true;
}

namespace {
// `line` is the caller's buffer: once it has grown to a setpoint's length, a
// setpoint allocates nothing.
// With the band (BlendOptions::uncertainty), its values follow the setpoint's.
void write_setpoint(std::ostream& out, double t, const Eigen::VectorXd& y, const Eigen::VectorXd& band,
                    std::string& line) {
  line.clear();
  append_number(line, t);
  for (Eigen::Index d = 0; d < y.size(); ++d) {
    line += ' ';
    append_number(line, y(d));
  }
  for (Eigen::Index d = 0; d < band.size(); ++d) {
    line += ' ';
    append_number(line, band(d));
  }
  line += '\n';
  out.write(line.data(), static_cast<std::streamsize>(line.size()));
  out.flush();
}
}  // namespace

void stream_blend(const DmpSet& set, const Metric& metric, std::optional<Eigen::VectorXd> query, double dt,
                  const BlendOptions& options, std::istream& in, std::ostream& out, const std::string& source,
                  const std::function<void(double, const Eigen::VectorXd&)>& on_query) {
  const auto q = static_cast<Eigen::Index>(set.query_names.size());
  Eigen::VectorXd update(q);
  double t_in = 0;
  std::string text;
  int line = 0;
  bool pending = false;  // an update read before the blender existed
  while (!query && std::getline(in, text)) {
    if (parse_stream_line(text, ++line, t_in, update, source)) {
      query = update;
      pending = true;
    }
  }
  if (!query) throw InputError(source, line, "no query update and no initial query: nothing to blend");
  if (on_query) on_query(0.0, *query);
  BlendOptions grid = options;
  grid.grid_step = dt;
  grid.streamed_rollouts = true;  // the first setpoint does not wait for the last node
  grid.threads = std::max(1, options.threads - 1);  // a core left to the loop while the workers run
  Blender blender(set, metric, *query, grid);
  Eigen::VectorXd current = *query, y(blender.dofs());
  std::string line_out;
  line_out.reserve(static_cast<std::size_t>(32 * (blender.dofs() + blender.band().size() + 1)));
  long long k = 0;
  double last_time = -1e300;
  // Setpoints at the control times k dt up to `until` (inclusive or not).
  auto emit_until = [&](double until, bool inclusive) {
    const double slack = 1e-12 * std::max(1.0, until);
    while (inclusive ? static_cast<double>(k) * dt <= until + slack : static_cast<double>(k) * dt < until - slack) {
      const double t = static_cast<double>(k) * dt;
      blender.step(t, current, y);
      write_setpoint(out, t, y, blender.band(), line_out);
      ++k;
    }
  };
  auto apply = [&] {
    if (t_in < last_time) throw InputError(source, line, "time went backwards");
    last_time = t_in;
    if (t_in > blender.duration()) {
      // Past the movement's end: its rest with the query in force, then the last
      // setpoint held, one line for this input line (never every dt up to t_in).
      emit_until(blender.duration(), true);
      if (on_query && update != current) on_query(t_in, update);
      current = update;
      write_setpoint(out, t_in, y, blender.band(), line_out);
      return;
    }
    emit_until(t_in, false);  // before the update: the query in force until now
    if (on_query && update != current) on_query(t_in, update);
    current = update;
    emit_until(t_in, true);
  };
  if (pending) apply();
  while (std::getline(in, text))
    if (parse_stream_line(text, ++line, t_in, update, source)) apply();
  emit_until(blender.duration(), true);
}

}  // namespace tsm
