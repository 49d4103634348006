// SPDX-License-Identifier: BSD-3-Clause
// dmp-rollout: integrate one DMP of a DMP set and write the trajectory CSV.
#include "tool.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/trajectory_csv.hpp"

int main(int argc, char** argv) {
  tsm::tool::App app("dmp-rollout",
                      "Integrates one demonstration's DMP (RK4) and writes a trajectory CSV. With no options it "
                      "reproduces the demonstration on its own time grid.",
                      "dmp-rollout angle.dmps.json --demo demo0 --dt 0.01 --goal 5,5 -o demo0.csv");
  std::string dmps, demo, output = "-", goal, start;
  std::optional<double> dt, duration;
  app.add_option("DMPS", dmps, "DMP set (from dmp-fit), - for stdin")->required();
  app.add_option("--demo", demo, "id of the demonstration to roll out")->required();
  app.add_option("-o,--output", output, "trajectory CSV to write, - for stdout")->capture_default_str();
  app.add_option("--dt", dt, "uniform output step in seconds (default: the demonstration's own grid)")
      ->check(tsm::tool::finite_number());
  app.add_option("--goal", goal, "new goal, one value per degree of freedom, comma-separated");
  app.add_option("--start", start, "new start, one value per degree of freedom, comma-separated");
  app.add_option("--duration", duration, "new duration tau in seconds (temporal scaling)")
      ->check(tsm::tool::finite_number());

  return tsm::tool::run(app, argc, argv, [&] {
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    const tsm::Dmp& dmp = set.find(demo);
    tsm::RolloutOptions options;
    options.dt = dt;
    options.duration = duration;
    const auto dofs = static_cast<Eigen::Index>(set.output_names().size());
    if (!goal.empty()) options.goal = tsm::tool::parse_numbers(goal, "--goal", dofs);
    if (!start.empty()) options.start = tsm::tool::parse_numbers(start, "--start", dofs);
    tsm::write_output_file(output, tsm::format_trajectory_csv(tsm::rollout(set, dmp, options)));
  });
}
