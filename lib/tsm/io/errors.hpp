#pragma once
// Typed errors of the library. The library never prints and never exits: it throws
// these, and each tool turns them into `TOOL: error: ...` and an exit code.
#include <stdexcept>
#include <string>

namespace tsm {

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
