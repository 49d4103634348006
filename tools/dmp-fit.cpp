// SPDX-License-Identifier: BSD-3-Clause
// dmp-fit: encode each demonstration of a dataset manifest as a discrete DMP.
#include <optional>
#include <iostream>

#include "tool.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/base/text.hpp"
#include "tsm/base/stats.hpp"

int main(int argc, char** argv) {
  tsm::tool::App app("dmp-fit",
                      "Fits one multi-DOF discrete DMP per demonstration of a dataset manifest and writes the DMP "
                      "set. Prints each demonstration's duration, sampling rate and reproduction RMSE on stderr, and warns about times that look like a wrong unit (even with -q).",
                      "simulate-lwr demos data/tasks/paper-synthetic.yaml -o demos/ && dmp-fit demos/dataset.json -o dmps.json");
  std::string manifest, output = "-", formulation_name = "linear-phase";
  tsm::Formulation formulation;
  double regularization = 1e-9;
  bool quiet = false;
  app.add_option("MANIFEST", manifest, "dataset manifest (JSON or YAML), - for stdin")->required();
  app.add_option("-o,--output", output, "DMP set to write (JSON), - for stdout")->capture_default_str();
  std::optional<int> basis;
  app.add_option("--basis", basis,
                 "basis functions per degree of freedom (default 100, or as many as the shortest demonstration has "
                 "samples, but at least 50; 100 reproduce the paper task's demonstrations to 0.0012 RMSE, 50 to "
                 "0.0032)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--formulation", formulation_name, "linear-phase (well posed when start = goal) or ijspeert2013")
      ->capture_default_str();
  app.add_option("--regularization", regularization, "ridge weight, relative to the mean diagonal of Phi^T Phi")
      ->capture_default_str()
      ->check(tsm::tool::finite_number())
      ->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", quiet, "print no summary");

  return tsm::tool::run(app, argc, argv, [&] {
    formulation.kind = tsm::Formulation::kind_from_name(formulation_name);
    const tsm::Dataset dataset = tsm::load_dataset(manifest);
    formulation.basis_count = basis ? *basis : tsm::default_basis_count(dataset);
    const tsm::DmpSet set = tsm::fit_dmp_set(formulation, regularization, dataset);
    tsm::write_output_file(output, tsm::to_json_text(tsm::dmp_set_to_json(set)));
    // Implausible times are reported even with -q: a unit mistake is not a summary.
    for (const std::string& warning : tsm::timing_warnings(dataset)) tsm::tool::note("dmp-fit: warning: " + warning);
    if (quiet) return;
    std::vector<double> relative;
    tsm::tool::note("dmp-fit: " + std::to_string(set.dmps.size()) + " demonstrations, formulation " +
                    formulation.name() + ", " + std::to_string(formulation.basis_count) + " basis functions" +
                    (!basis && formulation.basis_count < tsm::Formulation{}.basis_count
                         ? " (as many as the shortest demonstration has samples)"
                         : ""));
    tsm::tool::note("id\tduration_s\trate_hz\trmse\trmse/bbox-diagonal");
    for (std::size_t k = 0; k < set.dmps.size(); ++k) {
      const double diagonal = tsm::bounding_box_diagonal(dataset.demos[k].trajectory.y);
      const double r = diagonal > 0 ? set.dmps[k].rmse / diagonal : 0.0;
      relative.push_back(r);
      const tsm::Timing timing = tsm::timing_of(dataset.demos[k].trajectory);
      using tsm::tool::num;
      tsm::tool::note(set.dmps[k].id + "\t" + num(timing.duration) + "\t" + num(timing.rate) + "\t" +
                      num(set.dmps[k].rmse) + "\t" + tsm::tool::percent(r));
    }
    tsm::tool::note("rmse/bbox-diagonal: median " + tsm::tool::percent(tsm::median(relative)) + ", max " +
                    tsm::tool::percent(*std::max_element(relative.begin(), relative.end())));
  });
}
