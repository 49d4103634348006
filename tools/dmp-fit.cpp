// SPDX-License-Identifier: BSD-3-Clause
// dmp-fit: encode each demonstration of a dataset manifest as a discrete DMP.
#include <algorithm>
#include <optional>
#include <iostream>

#include "tool.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/segmentation_io.hpp"
#include "tsm/base/text.hpp"
#include "tsm/base/stats.hpp"

namespace {

// Each demonstration's boundaries from the segmentation file, matched by id, on the
// sub-tasks that every demonstration has: a label that some lack is merged into the
// sub-task before it, and each kept label's boundary is where it first starts. The
// labels must not go back in any demonstration (segment's labels do not: they follow
// one reference's order).
tsm::DmpSet fit_registered(const tsm::Formulation& formulation, double regularization, const tsm::Dataset& dataset,
                           const std::string& path, std::vector<int>& dropped) {
  const tsm::SegmentationFile file = tsm::load_segmentation(path);
  std::vector<const tsm::DemoSegments*> cuts;
  for (const tsm::Demonstration& demo : dataset.demos) {
    const auto found = std::find_if(file.demos.begin(), file.demos.end(),
                                    [&](const tsm::DemoSegments& d) { return d.id == demo.id; });
    if (found == file.demos.end())
      throw tsm::InputError(path, 0, "has no demonstration \"" + demo.id + "\" of the dataset");
    for (std::size_t k = 1; k < found->labels.size(); ++k)
      if (found->labels[k] < found->labels[k - 1])
        throw tsm::InputError(path, 0, "demonstration " + demo.id + ": its labels go back (" +
                                           std::to_string(found->labels[k - 1]) + " then " +
                                           std::to_string(found->labels[k]) +
                                           "); registering needs sub-tasks in one order in every demonstration");
    cuts.push_back(&*found);
  }
  std::vector<int> common;  // in the first demonstration's order
  for (int label : cuts[0]->labels) {
    if (!common.empty() && common.back() == label) continue;
    bool everywhere = true;
    for (const tsm::DemoSegments* c : cuts)
      everywhere = everywhere && std::find(c->labels.begin(), c->labels.end(), label) != c->labels.end();
    if (everywhere) common.push_back(label);
    else if (std::find(dropped.begin(), dropped.end(), label) == dropped.end()) dropped.push_back(label);
  }
  for (const tsm::DemoSegments* c : cuts)
    for (int label : c->labels)
      if (std::find(common.begin(), common.end(), label) == common.end() &&
          std::find(dropped.begin(), dropped.end(), label) == dropped.end())
        dropped.push_back(label);
  std::sort(dropped.begin(), dropped.end());
  if (common.size() < 2)
    throw tsm::InputError(path, 0, "its demonstrations have fewer than two sub-tasks in common: nothing to register");
  std::vector<Eigen::VectorXd> boundaries;
  for (const tsm::DemoSegments* c : cuts) {
    Eigen::VectorXd b(static_cast<Eigen::Index>(common.size()) - 1);
    for (std::size_t k = 1; k < common.size(); ++k) {
      const auto first = std::find(c->labels.begin(), c->labels.end(), common[k]) - c->labels.begin();
      b(static_cast<Eigen::Index>(k) - 1) = c->boundaries[static_cast<std::size_t>(first) - 1];
    }
    boundaries.push_back(b);
  }
  try {
    return tsm::fit_registered_dmp_set(formulation, regularization, dataset, boundaries, common);
  } catch (const tsm::UsageError& e) {
    throw tsm::InputError(path, 0, e.what());
  }
}

}  // namespace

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
  std::string segments;
  app.add_option("--segments", segments,
                 "segmentation file (from segment MANIFEST): fit each demonstration in registered time, its "
                 "sub-task boundaries moved to phases common to all, so that metric pieces cover one sub-task in "
                 "every demonstration and a blend takes each sub-task's duration from the query");
  app.add_flag("-q,--quiet", quiet, "print no summary");

  return tsm::tool::run(app, argc, argv, [&] {
    formulation.kind = tsm::Formulation::kind_from_name(formulation_name);
    const tsm::Dataset dataset = tsm::load_dataset(manifest);
    formulation.basis_count = basis ? *basis : tsm::default_basis_count(dataset);
    std::vector<int> dropped;
    const tsm::DmpSet set = segments.empty() ? tsm::fit_dmp_set(formulation, regularization, dataset)
                                             : fit_registered(formulation, regularization, dataset, segments, dropped);
    tsm::write_output_file(output, tsm::to_json_text(tsm::dmp_set_to_json(set)));
    // Implausible times are reported even with -q: a unit mistake is not a summary.
    for (const std::string& warning : tsm::timing_warnings(dataset)) tsm::tool::note("dmp-fit: warning: " + warning);
    if (quiet) return;
    if (!set.sub_tasks.empty()) {
      std::string kept, merged;
      for (int l : set.sub_tasks.labels) kept += (kept.empty() ? "" : ", ") + std::to_string(l);
      for (int l : dropped) merged += (merged.empty() ? "" : ", ") + std::to_string(l);
      tsm::tool::note("dmp-fit: registered on the sub-tasks every demonstration has: " + kept +
                      (merged.empty() ? "" : " (labels " + merged + ", which some lack, are merged into the sub-task before them)"));
    }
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
