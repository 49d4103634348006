// libFuzzer targets for every reader. One source, one target per reader, chosen
// at compile time by TSM_FUZZ_TARGET. A reader may reject its input with the library's
// typed errors (that is the point); anything else (a crash, a hang, a sanitizer
// report, another exception) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "tsm/dmp/dmp_set_io.hpp"
#include "tsm/io/dataset.hpp"
#include "tsm/io/document.hpp"
#include "tsm/io/errors.hpp"
#include "tsm/io/query_schedule.hpp"
#include "tsm/io/stream_input.hpp"
#include "tsm/io/trajectory_csv.hpp"
#include "tsm/metric/metric.hpp"
#include "tsm/sim/task.hpp"

namespace {
// Readers that take a path get the input through a file of the process's own.
[[maybe_unused]] std::string as_file(const std::string& text, const char* suffix) {
  static const std::string folder = [] {
    std::string f = (std::filesystem::temp_directory_path() / ("tsm-fuzz-" + std::to_string(::getpid()))).string();
    std::filesystem::create_directories(f);
    return f;
  }();
  const std::string path = folder + "/input" + suffix;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

void exercise(const std::string& text) {
#if TSM_FUZZ_TARGET == 1
  tsm::parse_trajectory_csv(text, "fuzz.csv");
#elif TSM_FUZZ_TARGET == 2
  tsm::parse_json_document(text, "fuzz.json");
#elif TSM_FUZZ_TARGET == 3
  tsm::parse_yaml_document(text, "fuzz.yaml");
#elif TSM_FUZZ_TARGET == 4
  // The manifest names trajectories: one valid CSV is there beside it.
  as_file("t,x\n0,1\n1,2\n2,3\n", ".csv");
  tsm::load_dataset(as_file(text, ".yaml"));
#elif TSM_FUZZ_TARGET == 5
  tsm::dmp_set_from_document(tsm::parse_json_document(text, "fuzz.json"));
#elif TSM_FUZZ_TARGET == 6
  tsm::metric_from_document(tsm::parse_yaml_document(text, "fuzz.yaml"));
#elif TSM_FUZZ_TARGET == 7
  tsm::load_task(as_file(text, ".yaml"));
#elif TSM_FUZZ_TARGET == 8
  tsm::read_query_schedule(as_file(text, ".csv"), {"h", "v"});
#elif TSM_FUZZ_TARGET == 9
  Eigen::VectorXd q(2);
  double t = 0;
  std::size_t begin = 0;
  int line = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    tsm::parse_stream_line(text.substr(begin, end - begin), ++line, t, q);
    begin = end + 1;
  }
#else
#error "TSM_FUZZ_TARGET must be 1..9"
#endif
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 16) return 0;
  try {
    exercise(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const tsm::InputError&) {
  } catch (const tsm::UsageError&) {
  }
  return 0;
}
