#include "tsm/io/errors.hpp"

#include <string_view>

namespace tsm {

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

InputError::InputError(std::string file, int line, const std::string& message)
    : std::runtime_error(located(file, line, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

}  // namespace tsm
