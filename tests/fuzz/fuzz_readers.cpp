// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer targets for every reader. One source, one target per reader, chosen
// at compile time by TSM_FUZZ_TARGET; without it, the program that replays a corpus
// (main below). A reader may reject its input with the library's typed errors (that
// is the point); anything else (a crash, a hang, a sanitizer report, another
// exception) is a finding.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>
#include <vector>

#include "tsm/formats/task_io.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/formats/query_csv.hpp"
#include "tsm/blend/stream.hpp"
#include "tsm/formats/trajectory_csv.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/formats/recording_import.hpp"
#include "tsm/formats/segmentation_io.hpp"
#include "tsm/sim/task.hpp"

namespace {
// Readers that take a path get the input through a file of the process's own.
const std::string& scratch_folder() {
  static const std::string folder =
      (std::filesystem::temp_directory_path() / ("tsm-fuzz-" + std::to_string(::getpid()))).string();
  return folder;
}

std::string as_file(const std::string& text, const char* suffix) {
  std::filesystem::create_directories(scratch_folder());
  const std::string path = scratch_folder() + "/input" + suffix;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

void exercise(int target, const std::string& text) {
  switch (target) {
    case 1:
      tsm::parse_trajectory_csv(text, "fuzz.csv");
      break;
    case 2:
      tsm::parse_json_document(text, "fuzz.json");
      break;
    case 3:
      tsm::parse_yaml_document(text, "fuzz.yaml");
      break;
    case 4:
      // The manifest names trajectories: one valid CSV is there beside it.
      as_file("t,x,qw,qx,qy,qz\n0,1,1,0,0,0\n1,2,0.8,0.6,0,0\n2,3,-0.6,-0.8,0,0.0001\n", ".csv");
      tsm::load_dataset(as_file(text, ".yaml"));
      break;
    case 5:
      tsm::dmp_set_from_document(tsm::parse_json_document(text, "fuzz.json"));
      break;
    case 6:
      tsm::metric_from_document(tsm::parse_yaml_document(text, "fuzz.yaml"));
      break;
    case 7:
      tsm::load_task(as_file(text, ".yaml"));
      break;
    case 8:
      tsm::read_query_schedule(as_file(text, ".csv"), {"h", "v"});
      break;
    case 9: {
      Eigen::VectorXd q(2);
      double t = 0;
      std::size_t begin = 0;
      int line = 0;
      while (begin <= text.size()) {
        const std::size_t end = std::min(text.find('\n', begin), text.size());
        tsm::parse_stream_line(text.substr(begin, end - begin), ++line, t, q);
        begin = end + 1;
      }
      break;
    }
    case 10:
      tsm::segmentation_from_document(tsm::parse_yaml_document(text, "fuzz.yaml"));
      break;
    case 11: {
      // A logger's recording: detected separator, preamble, units; missing cells
      // interpolated, and refused.
      tsm::ImportOptions options;
      options.interpolate_missing = true;
      tsm::import_recording(text, "fuzz.tsv", options);
      options.interpolate_missing = false;
      options.scale = 0.001;
      tsm::import_recording(text, "fuzz.tsv", options);
      break;
    }
  }
}

// The reader may refuse the input with a typed error; anything else escapes.
int run_one(int target, const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 16) return 0;
  try {
    exercise(target, std::string(reinterpret_cast<const char*>(data), size));
  } catch (const tsm::InputError&) {
  } catch (const tsm::UsageError&) {
  }
  return 0;
}
}  // namespace

#ifdef TSM_FUZZ_TARGET
#if TSM_FUZZ_TARGET < 1 || TSM_FUZZ_TARGET > 11
#error "TSM_FUZZ_TARGET must be 1..11"
#endif
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return run_one(TSM_FUZZ_TARGET, data, size);
}
#else
// Without libFuzzer: replay a corpus (the seeds and every input a fuzzer found),
// as a regression test in every build, sanitizers included.
//   tsm_fuzz_replay TARGET FILE_OR_FOLDER...
int main(int argc, char** argv) {
  constexpr const char* kTargets[] = {"csv",  "json",     "yaml",   "manifest",     "dmps",     "metric",
                                      "task", "schedule", "stream", "segmentation", "recording"};
  int target = 0;
  for (int i = 0; argc > 1 && i < 11; ++i)
    if (std::string(argv[1]) == kTargets[i]) target = i + 1;
  if (target == 0 || argc < 3) {
    std::fprintf(stderr,
                 "usage: tsm_fuzz_replay csv|json|yaml|manifest|dmps|metric|task|schedule|stream|segmentation|recording "
                 "PATH...\n");
    return 2;
  }
  std::vector<std::filesystem::path> files;
  for (int i = 2; i < argc; ++i) {
    if (std::filesystem::is_directory(argv[i])) {
      for (const auto& entry : std::filesystem::recursive_directory_iterator(argv[i]))
        if (entry.is_regular_file()) files.push_back(entry.path());
    } else {
      files.emplace_back(argv[i]);
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "tsm_fuzz_replay: error: %s: cannot open\n", file.c_str());
      return 1;
    }
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    run_one(target, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::filesystem::remove_all(scratch_folder());
  std::printf("%s: %zu inputs replayed, none crashed\n", argv[1], files.size());
  return files.empty() ? 1 : 0;
}
#endif
