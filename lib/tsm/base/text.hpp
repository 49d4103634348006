// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Text that every layer shares: path strings, trimming and number formatting. Reading
// a file is formats/text_file.hpp; writing one, os/output.hpp.
#include <string>
#include <string_view>

namespace tsm {


// The folder part of a path ("" for a bare file name), and a path joined to it.
std::string parent_folder(const std::string& path);
std::string resolve_relative(const std::string& base_file, const std::string& relative);

// `s` without its leading and trailing spaces and tabs.
std::string_view trim(std::string_view s);

// Shortest text that reads back to the same double (std::to_chars). Throws RunError
// for NaN and infinities, which no tsm file may contain.
std::string format_number(double value);
void append_number(std::string& out, double value);

}  // namespace tsm
