// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/base/text.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>

#include "tsm/base/errors.hpp"

namespace tsm {

std::string parent_folder(const std::string& path) {
  return std::filesystem::path(path).parent_path().string();
}

std::string resolve_relative(const std::string& base_file, const std::string& relative) {
  const std::filesystem::path rel(relative);
  if (rel.is_absolute() || base_file == "-") return relative;
  const std::filesystem::path folder = std::filesystem::path(base_file).parent_path();
  return (folder / rel).lexically_normal().string();
}

void append_number(std::string& out, double value) {
  if (!std::isfinite(value)) throw RunError("refusing to write a NaN or infinite number");
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

std::string format_number(double value) {
  std::string out;
  append_number(out, value);
  return out;
}

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

}  // namespace tsm
