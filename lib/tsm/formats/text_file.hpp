// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Whole-file text input for the readers of every format.
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

namespace tsm {

// Reads a whole file; "-" reads stdin. A UTF-8 byte-order mark is dropped; UTF-16 and
// UTF-32 text, a folder, a missing or unreadable file are each an InputError naming
// the path.
std::string read_text_file(const std::string& path);

// The line (from 1) and column (from 1) of the byte at `offset` of `text`.
std::pair<int, std::size_t> line_and_column(std::string_view text, std::size_t offset);

// InputError naming `file` at the first NUL byte's line and column: binary data, or
// UTF-16 text without a byte-order mark.
void refuse_nul_bytes(std::string_view text, const std::string& file);

}  // namespace tsm
