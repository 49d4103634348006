// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/io/stream_input.hpp"

#include <charconv>
#include <cmath>

#include "tsm/base/errors.hpp"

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

}  // namespace tsm
