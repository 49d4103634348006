// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Typed errors of the library. The library never prints and never exits: it throws
// these, and each tool turns them into `TOOL: error: ...` and an exit code.
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace tsm {

// The cache sizes (bytes: L1, L2, L3) that Eigen's matrix products are blocked for,
// whatever the processor has, set when the library loads (eigen_blocking_is_fixed()
// says it was). The blocking sets the order in which a long product's terms are
// summed, so fixing it makes Eigen's products independent of the processor's caches;
// libm's transcendental functions may still round differently on processors with and
// without FMA.
inline constexpr std::array<std::ptrdiff_t, 3> eigen_cache_sizes{48 * 1024, 1280 * 1024, 24 * 1024 * 1024};
bool eigen_blocking_is_fixed();

// Bad data in an input file: carries the file and, where there is one, the line
// (1-based; 0 when the problem is not tied to one line). Tools exit 1 on it.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string message_;
};

// A piece of input text fit to quote in a message: at most about 80 characters (a
// longer text is cut, with its length said), control bytes and bytes that are not
// UTF-8 as \xNN, a byte-order mark named as such. Input text of any size or kind may
// reach a message only through this.
std::string excerpt(std::string_view text);

// Bad use of a tool or a library call: an option value that cannot be right
// whatever the data. Tools exit 2 on it.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& message) : std::runtime_error(message) {}
};

// A run that could not complete on valid input (an output that cannot be written,
// a numerical failure). Tools exit 1 on it.
class RunError : public std::runtime_error {
 public:
  explicit RunError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace tsm
