#pragma once
// Whole-file text input and output. Output is atomic: a temporary file in the same
// folder, renamed over the target only once it is complete, so a failed run never
// leaves a truncated file and never clobbers the previous result.
#include <string>
#include <string_view>

namespace tsm {

// Reads a whole file; "-" reads stdin. A missing or unreadable file is an InputError
// naming the path.
std::string read_text_file(const std::string& path);

// Writes `content` to `path` atomically; "-" writes stdout. Throws RunError when the
// file cannot be written (the target is then left as it was).
void write_text_file_atomic(const std::string& path, std::string_view content);

// The folder part of a path ("" for a bare file name), and a path joined to it.
std::string parent_folder(const std::string& path);
std::string resolve_relative(const std::string& base_file, const std::string& relative);

// Shortest text that reads back to the same double (std::to_chars). Throws RunError
// for NaN and infinities, which no tsm file may contain.
std::string format_number(double value);
void append_number(std::string& out, double value);

}  // namespace tsm
