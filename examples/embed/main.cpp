// SPDX-License-Identifier: BSD-3-Clause
// Embedding tsm in a C++ controller: load the DMP set and the metric that the tools
// wrote (dmp-fit, metric-init / metric-refine / segment), then blend at 1 kHz with the
// Blender, whose step allocates nothing, under a query that may change at every step.
//
//   blend-at-1khz DMPS.json METRIC.json Q1 [Q2 ...]
//
// prints the final setpoint. Exit status as the tools': 1 for a file that cannot be
// read (the message names the file and the line), 2 for bad usage.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <tsm/base/errors.hpp>
#include <tsm/blend/blender.hpp>
#include <tsm/formats/dmp_set_io.hpp>
#include <tsm/formats/metric_io.hpp>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: blend-at-1khz DMPS.json METRIC.json Q1 [Q2 ...]\n");
    return 2;
  }
  try {
    // Loading reads and checks whole files: do it before the control loop starts.
    const tsm::DmpSet set = tsm::load_dmp_set(argv[1]);
    const tsm::RecordedMetric metric = tsm::load_metric(argv[2]);
    Eigen::VectorXd query(argc - 3);
    for (int k = 3; k < argc; ++k) {
      char* end = nullptr;
      query(k - 3) = std::strtod(argv[k], &end);
      if (end == argv[k] || *end != '\0') throw tsm::UsageError(std::string("not a number: ") + argv[k]);
    }
    // UsageError when the metric's query names differ from the set's or the query has
    // the wrong length.
    tsm::Blender blender(set, metric, query);
    Eigen::VectorXd y(blender.dofs());  // allocated once, before the loop
    const double dt = 1e-3;
    const long steps = static_cast<long>(blender.duration() / dt + 0.5);
    for (long k = 0; k <= steps; ++k) {
      // A controller reads the situation here (it may change: the Blender moves to the
      // new weights by eq. 3) and sends y to the robot.
      blender.step(static_cast<double>(k) * dt, query, y);
    }
    std::printf("t = %.3f s:", static_cast<double>(steps) * dt);
    for (Eigen::Index d = 0; d < y.size(); ++d) std::printf(" %s = %.9g", set.dof_names[static_cast<std::size_t>(d)].c_str(), y(d));
    std::printf("\n");
    return 0;
  } catch (const tsm::InputError& e) {
    std::fprintf(stderr, "blend-at-1khz: error: %s\n", e.what());
    return 1;
  } catch (const tsm::UsageError& e) {
    std::fprintf(stderr, "blend-at-1khz: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blend-at-1khz: error: %s\n", e.what());
    return 1;
  }
}
