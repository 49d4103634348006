// SPDX-License-Identifier: BSD-3-Clause
// dmp-fit: encode each demonstration of a dataset manifest as a discrete DMP.
#include <algorithm>
#include <optional>
#include <iostream>

#include "tool.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/time_warp.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/segmentation_io.hpp"
#include "tsm/base/text.hpp"
#include "tsm/base/stats.hpp"

namespace {

// Each demonstration's cut from the segmentation file, matched by id, registered on
// the sub-tasks they all have (tsm::common_sub_tasks).
tsm::CommonSubTasks registered_cuts(const tsm::Dataset& dataset, const std::string& path) {
  const tsm::SegmentationFile file = tsm::load_segmentation(path);
  std::vector<tsm::SubTaskCut> cuts;
  for (const tsm::Demonstration& demo : dataset.demos) {
    const auto found = std::find_if(file.demos.begin(), file.demos.end(),
                                    [&](const tsm::DemoSegments& d) { return d.id == demo.id; });
    if (found == file.demos.end())
      throw tsm::InputError(path, 0, "has no demonstration \"" + demo.id + "\" of the dataset");
    cuts.push_back({demo.id, found->boundaries, found->labels});
  }
  try {
    return tsm::common_sub_tasks(cuts);
  } catch (const tsm::UsageError& e) {
    throw tsm::InputError(path, 0, e.what());
  }
}

// The set fitted with `basis` functions, or with the count for the tolerance; in
// registered time when the sub-tasks are given.
tsm::BasisChoice fit_set(tsm::Formulation formulation, double regularization, const tsm::Dataset& dataset,
                         tsm::FitTarget target, std::optional<int> basis, double tolerance, int basis_limit,
                         const std::optional<tsm::CommonSubTasks>& common) {
  if (!basis)
    return tsm::fit_for_tolerance(formulation, regularization, dataset, target, tolerance, basis_limit,
                                  common ? &common->boundaries : nullptr, common ? &common->labels : nullptr);
  formulation.basis_count = *basis;
  tsm::BasisChoice choice;
  choice.set = common ? tsm::fit_registered_dmp_set(formulation, regularization, dataset, common->boundaries,
                                                    common->labels, target)
                      : tsm::fit_dmp_set(formulation, regularization, dataset, target);
  return choice;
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
                 "basis functions per degree of freedom (default: the fewest that reproduce every demonstration "
                 "within --tolerance, see there)")
      ->check(CLI::Range(1, 100000));
  double tolerance = tsm::default_reproduction_tolerance;
  int basis_limit = tsm::default_basis_limit;
  app.add_option("--tolerance", tolerance,
                 "without --basis: the reproduction RMSE every demonstration should meet, as a fraction of its "
                 "bounding-box diagonal; the basis count starts at 100 (or the shortest demonstration's sample "
                 "count, at least 50) and doubles up to --basis-limit and the shortest demonstration's sample count "
                 "until it is met, or until a doubling lowers the largest error by less than a quarter (the noise "
                 "of a recording)")
      ->capture_default_str()
      ->check(tsm::tool::finite_number())
      ->check(CLI::NonNegativeNumber)
      ->excludes("--basis");
  app.add_option("--basis-limit", basis_limit, "without --basis: the largest basis count --tolerance may choose")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000))
      ->excludes("--basis");
  app.add_option("--formulation", formulation_name, "linear-phase (well posed when start = goal) or ijspeert2013")
      ->capture_default_str();
  app.add_option("--regularization", regularization, "ridge weight, relative to the mean diagonal of Phi^T Phi")
      ->capture_default_str()
      ->check(tsm::tool::finite_number())
      ->check(CLI::NonNegativeNumber);
  std::string fit_name = "rollout";
  app.add_option("--fit", fit_name,
                 "what the weights are fitted to: acceleration (the target forcing term from finite differences of "
                 "the samples) or rollout (the positions the rollout reproduces, by least squares through its "
                 "linear map)")
      ->capture_default_str();
  std::string segments;
  app.add_option("--segments", segments,
                 "segmentation file (from segment MANIFEST): fit each demonstration in registered time, its "
                 "sub-task boundaries moved to phases common to all, so that metric pieces cover one sub-task in "
                 "every demonstration and a blend takes each sub-task's duration from the query");
  app.add_flag("-q,--quiet", quiet, "print no summary");

  return tsm::tool::run(app, argc, argv, [&] {
    formulation.kind = tsm::Formulation::kind_from_name(formulation_name);
    const std::optional<tsm::FitTarget> target = tsm::fit_target_names.find(fit_name);
    if (!target) throw tsm::UsageError("unknown --fit \"" + tsm::excerpt(fit_name) + "\", expected " + tsm::fit_target_names.list());
    const tsm::Dataset dataset = tsm::load_dataset(manifest);
    std::optional<tsm::CommonSubTasks> common;
    if (!segments.empty()) common = registered_cuts(dataset, segments);
    const std::vector<int> merged = common ? common->merged : std::vector<int>{};
    tsm::BasisChoice choice;
    try {
      choice = fit_set(formulation, regularization, dataset, *target, basis, tolerance, basis_limit, common);
    } catch (const tsm::UsageError& e) {
      if (!common) throw;
      throw tsm::InputError(segments, 0, e.what());  // the cut does not fit a demonstration
    }
    const tsm::DmpSet& set = choice.set;
    formulation.basis_count = set.formulation.basis_count;
    tsm::write_output_file(output, tsm::to_json_text(tsm::dmp_set_to_json(set)));
    // Implausible times are reported even with -q: a unit mistake is not a summary.
    for (const std::string& warning : tsm::timing_warnings(dataset)) tsm::tool::note("dmp-fit: warning: " + warning);
    if (quiet) return;
    if (!set.sub_tasks.empty()) {
      std::string kept, merged_text;
      for (int l : set.sub_tasks.labels) kept += (kept.empty() ? "" : ", ") + std::to_string(l);
      for (int l : merged) merged_text += (merged_text.empty() ? "" : ", ") + std::to_string(l);
      tsm::tool::note("dmp-fit: registered on the sub-tasks every demonstration has: " + kept +
                      (merged_text.empty() ? "" : " (labels " + merged_text + ", which some lack, are merged into the sub-task before them)"));
    }
    std::vector<double> relative;
    std::string why;
    if (!basis) {
      std::string tried;
      for (const auto& [count, error] : choice.tried)
        tried += (tried.empty() ? "" : ", ") + std::to_string(count) + ": " + tsm::tool::percent(error);
      const std::string of = tsm::tool::percent(tolerance) + " of the bounding-box diagonal";
      const std::string stop =
          choice.stop == tsm::BasisChoice::Stop::tolerance ? "the fewest within the tolerance, " + of
          : choice.stop == tsm::BasisChoice::Stop::no_gain
              ? "more would lower the largest error by less than a quarter; tolerance " + of
              : "the limit: --basis-limit or the shortest demonstration's samples; tolerance " + of;
      why = " (" + stop + "; largest RMSE / bbox diagonal at " + tried + ")";
    }
    tsm::tool::note("dmp-fit: " + std::to_string(set.dmps.size()) + " demonstrations, formulation " +
                    formulation.name() + ", fit to the " + fit_name + ", " + std::to_string(formulation.basis_count) +
                    " basis functions" + why);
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
