// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Writing a run's outputs without damaging what they replace. How a path is written
// follows what it names:
//   - a regular file, or a path that does not exist: a temporary file in the same
//     folder, fsync, rename over the target; an existing file's mode (and, as root,
//     owner) is kept;
//   - a symbolic link: the same, on the file the link points to; the link stays;
//   - a character device, FIFO or socket, `-`, /dev/stdout, /dev/stderr, /dev/fd/N or
//     /proc/self/fd/N: opened (or taken) and written directly, never renamed over;
//   - a folder or a block device: refused.
// Nothing that is not a regular file is ever replaced. A run stages all its outputs in
// one OutputFiles and commits them together at its end: a run that fails before the
// commit leaves every output as it was. Where the file system allows it (O_TMPFILE),
// a temporary has no name while it is written: it is linked as `.NAME.tmp.PID.XXXXXX`
// just before its rename, so that even a SIGKILL during the write leaves nothing
// beside the output. Elsewhere the temporary carries that name from the start; a
// commit removes the stale ones of its targets whose process is gone (left behind by a
// SIGKILL), and the interrupt cleanup removes a run's own.
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

namespace tsm {

class OutputFiles {
 public:
  // Stages `content` for `path`. Two stages for the same file are a UsageError.
  void add(const std::string& path, std::string content);
  bool empty() const { return entries_.empty(); }

  // Writes every staged output: all temporaries first (a failure there changes
  // nothing), then the renames in the order staged, then the direct writes. Throws
  // RunError naming the path that could not be written.
  void commit();

 private:
  struct Entry {
    std::string path;
    std::string content;
  };
  std::vector<Entry> entries_;
  // What names each staged file (its descriptor, inode, absolute path) -> its entry:
  // a thousand outputs are checked against each other in linear time.
  std::unordered_map<std::string, std::size_t> names_;
};

// Writes all of `content` to an open descriptor (retrying short writes and EINTR);
// RunError naming `path` otherwise.
void write_to_descriptor(int fd, std::string_view content, const std::string& path);

// One output on its own: OutputFiles with one entry.
void write_output_file(const std::string& path, std::string_view content);

// Refuses, as a UsageError naming both options, two outputs that are the same file
// (both `-`, the same path, or two names of one file), before any work is done.
// `outputs` holds (option, path) pairs; empty paths (option not given) are skipped.
// Character devices such as /dev/null may be named more than once.
void require_distinct_outputs(const std::vector<std::pair<std::string, std::string>>& outputs);

}  // namespace tsm
