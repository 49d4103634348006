// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The LASA handwriting demonstrations for the real-data tests: where they are, their
// manifests, and a main() that skips (exit 77, ctest's SKIP_RETURN_CODE) without them.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "support/catch_session.hpp"

namespace tsm::test {

inline std::string lasa_dir() {
  const char* dir = std::getenv("TSM_LASA_DIR");
  return dir ? dir : "../shared/data/lasa";
}

// Every shape's dataset.json, sorted by shape name.
inline std::vector<std::filesystem::path> lasa_manifests() {
  std::vector<std::filesystem::path> manifests;
  for (const auto& entry : std::filesystem::directory_iterator(lasa_dir()))
    if (std::filesystem::exists(entry.path() / "dataset.json")) manifests.push_back(entry.path() / "dataset.json");
  std::sort(manifests.begin(), manifests.end());
  return manifests;
}

// Runs the Catch session when the data are there; otherwise says so and returns 77.
inline int lasa_main(int argc, char** argv, const char* what) {
  if (!std::filesystem::is_directory(lasa_dir())) {
    std::cout << "SKIPPED: LASA demonstrations not found at " << lasa_dir() << " (set TSM_LASA_DIR); " << what
              << " did not run.\n";
    return 77;
  }
  return run_catch(argc, argv);
}

}  // namespace tsm::test
