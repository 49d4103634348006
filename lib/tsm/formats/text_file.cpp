// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/text_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "tsm/base/errors.hpp"

namespace tsm {

namespace {
// A UTF-8 byte-order mark (Excel writes one) is dropped; UTF-16 and UTF-32 are named.
std::string checked_encoding(std::string text, const std::string& path) {
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) return text.substr(3);
  if (text.compare(0, 4, std::string("\xFF\xFE\0\0", 4)) == 0 || text.compare(0, 4, std::string("\0\0\xFE\xFF", 4)) == 0)
    throw InputError(path, 1, "is UTF-32 text (it starts with a UTF-32 byte-order mark); expected UTF-8");
  if (text.compare(0, 2, "\xFF\xFE") == 0 || text.compare(0, 2, "\xFE\xFF") == 0)
    throw InputError(path, 1, "is UTF-16 text (it starts with a UTF-16 byte-order mark); expected UTF-8: save it as "
                              "UTF-8 or plain text");
  return text;
}
}  // namespace

std::string read_text_file(const std::string& path) {
  if (path == "-") {
    std::ostringstream buffer;
    buffer << std::cin.rdbuf();
    return checked_encoding(buffer.str(), path);
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, 0, "is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  // In blocks (a DMP set of 5,000 demonstrations is 12 MB), not a character at a time;
  // the same for a pipe or a device, whose size is not known ahead.
  std::string text;
  if (std::filesystem::is_regular_file(path, ec)) {
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec) text.reserve(static_cast<std::size_t>(size));  // the whole file, no regrowth and no slack
  }
  std::vector<char> block(1 << 16);
  while (in.read(block.data(), static_cast<std::streamsize>(block.size())) || in.gcount() > 0)
    text.append(block.data(), static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw InputError(path, 0, "read failed");
  return checked_encoding(std::move(text), path);
}

std::pair<int, std::size_t> line_and_column(std::string_view text, std::size_t offset) {
  const std::string_view before = text.substr(0, offset);
  const int line = 1 + static_cast<int>(std::count(before.begin(), before.end(), '\n'));
  const std::size_t start = before.rfind('\n');
  return {line, offset - (start == std::string_view::npos ? 0 : start + 1) + 1};
}

void refuse_nul_bytes(std::string_view text, const std::string& file) {
  const std::size_t nul = text.find('\0');
  if (nul == std::string_view::npos) return;
  const auto [line, column] = line_and_column(text, nul);
  throw InputError(file, line, "binary data (NUL byte) at line " + std::to_string(line) + ", column " +
                                   std::to_string(column) + ": expected UTF-8 text (UTF-16 text has NUL bytes too)");
}

}  // namespace tsm
