// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/base/errors.hpp"

#include <string_view>

#include <Eigen/Core>

namespace tsm {

namespace {
// eigen_cache_sizes, set when the library loads. This unit defines the errors that
// every tool and entry point uses, so a static link keeps the initializer.
const bool eigen_blocking_fixed = [] {
  Eigen::setCpuCacheSizes(eigen_cache_sizes[0], eigen_cache_sizes[1], eigen_cache_sizes[2]);
  return true;
}();
}  // namespace

bool eigen_blocking_is_fixed() { return eigen_blocking_fixed; }

namespace {
std::string located(const std::string& file, int line, const std::string& message) {
  std::string out;
  out.reserve(file.size() + message.size() + 16);
  out.append(file.empty() ? std::string_view("-") : std::string_view(file));
  if (line > 0) out.append(":").append(std::to_string(line));
  out.append(": ").append(message);
  return out;
}
}  // namespace

std::string excerpt(std::string_view text) {
  constexpr std::size_t limit = 80;
  std::string out;
  std::size_t k = 0, shown = 0;
  static const char* hex = "0123456789ABCDEF";
  while (k < text.size() && shown < limit) {
    const auto c = static_cast<unsigned char>(text[k]);
    if (c == 0xEF && k + 2 < text.size() && static_cast<unsigned char>(text[k + 1]) == 0xBB &&
        static_cast<unsigned char>(text[k + 2]) == 0xBF) {
      out += "<byte-order mark>";
      k += 3;
      shown += 1;
      continue;
    }
    std::size_t length = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    bool valid = length > 0 && k + length <= text.size();
    for (std::size_t j = 1; valid && j < length; ++j)
      valid = (static_cast<unsigned char>(text[k + j]) >> 6) == 2;
    if (valid && length == 1 && (c < 0x20 || c == 0x7F)) valid = false;
    if (!valid) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
      k += 1;
    } else {
      out.append(text.substr(k, length));
      k += length;
    }
    ++shown;
  }
  if (k < text.size()) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

InputError::InputError(std::string file, int line, const std::string& message)
    : std::runtime_error(located(file, line, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

}  // namespace tsm
