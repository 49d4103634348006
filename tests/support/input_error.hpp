// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The line of the InputError a reader throws, for the tests of every reader's refusals.
#include <string>

#include "tsm/base/errors.hpp"

namespace tsm::test {

// The line of the InputError that `read()` throws, its message into `message` when given;
// -1 when it throws none.
template <class Read>
int input_error_line(Read&& read, std::string* message = nullptr) {
  try {
    read();
  } catch (const tsm::InputError& e) {
    if (message) *message = e.what();
    return e.line();
  }
  return -1;
}

}  // namespace tsm::test
