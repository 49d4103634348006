// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Whole-file text input for the readers of every format.
#include <string>

namespace tsm {

// Reads a whole file; "-" reads stdin. A UTF-8 byte-order mark is dropped; UTF-16 and
// UTF-32 text, a folder, a missing or unreadable file are each an InputError naming
// the path.
std::string read_text_file(const std::string& path);

}  // namespace tsm
