// SPDX-License-Identifier: BSD-3-Clause
// Reproduction of real human demonstrations: every LASA handwriting demonstration
// (30 shapes x 7) is fitted with the default formulation and basis count, and its
// reproduction RMSE must be at most 1 % of its bounding-box diagonal. Skipped
// (exit 77, reported by ctest as skipped) when the data folder is absent.
#include <catch2/catch.hpp>

#include "support/lasa.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "tsm/dmp/fit.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/base/stats.hpp"

namespace {
using tsm::test::lasa_dir;
}  // namespace

TEST_CASE("every LASA demonstration is reproduced within 1 % of its bounding-box diagonal", "[lasa]") {
  const std::vector<std::filesystem::path> manifests = tsm::test::lasa_manifests();
  REQUIRE(manifests.size() == 30);
  std::vector<double> relative;
  std::string worst;
  double worst_value = 0;
  for (const auto& manifest : manifests) {
    const tsm::Dataset dataset = tsm::load_dataset(manifest.string());
    const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, dataset);
    for (std::size_t k = 0; k < set.dmps.size(); ++k) {
      const double r = set.dmps[k].rmse / tsm::bounding_box_diagonal(dataset.demos[k].trajectory.y);
      INFO(manifest.parent_path().filename().string() << "/" << set.dmps[k].id << ": " << 100 * r << " %");
      CHECK(r <= 0.01);
      relative.push_back(r);
      if (r > worst_value) {
        worst_value = r;
        worst = manifest.parent_path().filename().string() + "/" + set.dmps[k].id;
      }
    }
  }
  CHECK(relative.size() == 210);
  std::cout << "LASA reproduction, " << relative.size() << " demonstrations, RMSE / bounding-box diagonal: median "
            << 100 * tsm::median(relative) << " %, max " << 100 * worst_value << " % (" << worst << ")\n";
}

int main(int argc, char** argv) {
  return tsm::test::lasa_main(argc, argv, "the real-data reproduction test");
}
