// SPDX-License-Identifier: BSD-3-Clause
// segment: merge adjacent metric pieces whose matrices are alike into segments.

#include "refine_cli.hpp"
#include "tool.hpp"
#include "tsm/formats/logs.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/segmentation_io.hpp"
#include "tsm/os/output.hpp"
#include "tsm/segment/recordings.hpp"
#include "tsm/segment/segment.hpp"

namespace {
// Recordings mode: the dataset's demonstrations cut and labelled, the segmentation file
// written, one line per demonstration printed.
void cut_recordings(const std::string& manifest, const std::string& output, bool quiet) {
  const tsm::Dataset data = tsm::load_dataset(manifest);
  const tsm::RecordingSegmentation result = tsm::segment_recordings(data);
  tsm::OutputFiles outputs;
  outputs.add(output, tsm::to_json_text(tsm::segmentation_to_json(result)));
  outputs.commit();
  if (quiet) return;
  using tsm::tool::num;
  tsm::tool::note("segment: " + std::to_string(result.demos.size()) + " recordings cut at their rests and speed "
                  "minima; labels from " + result.reference + "'s segments");
  for (const tsm::RecordingCut& cut : result.demos) {
    std::string line = "  " + cut.id + ": " + std::to_string(cut.boundaries.size()) +
                       (cut.boundaries.size() == 1 ? " boundary" : " boundaries");
    for (const tsm::CutBoundary& b : cut.boundaries) line += " " + num(b.t);
    line += "; labels";
    for (int l : cut.labels) line += " " + std::to_string(l);
    tsm::tool::note(line);
  }
}
}  // namespace

// The tool's options (CLI11), then one library call per step (Kaldi's layout): its
// length is the options'.
int main(int argc, char** argv) {
  tsm::tool::App app("segment",
                      "Segments a task into skills (paper section III): adjacent metric pieces whose unit-trace "
                      "matrices are closer than the threshold in Frobenius norm (1 by default: the query directions that "
                      "matter less than 45 degrees apart) are merged, the closest first, and a "
                      "merged piece is learned again (metric-init, then refinement) before the next comparison; then each "
                      "boundary moves to where the pieces beside it explain the demonstrations best, when that is "
                      "significantly better. Given a dataset manifest and no --metric, it cuts each recording into "
                      "sub-tasks from its own samples instead (both ends of every rest, the speed minima between rests), "
                      "labels the same sub-task alike in every recording and writes a segmentation file.",
                      "segment dmps.json --metric refined8.json -o segments.json");
  std::string dmps, metric_path, output = "-";
  std::optional<double> threshold;
  bool automatic = false, widest_gap = false, no_relearn = false, no_boundary_search = false, heldout_merge = false, quiet = false;
  tsm::tool::RefineCli refine_cli;
  app.add_option("INPUT", dmps, "DMP set (from dmp-fit) with --metric; or a dataset manifest, without --metric")->required();
  app.add_option("--metric", metric_path, "the over-segmented metric (from metric-init or metric-refine)");
  app.add_option("-o,--output", output,
                 "segmented metric (or, for recordings, segmentation file) to write (JSON), - for stdout")
      ->capture_default_str();
  auto* t = app.add_option("--threshold", threshold,
                           "merge while the closest adjacent distance is below this (default 1: the query directions "
                           "that matter 45 degrees apart)")
               ->check(tsm::tool::finite_number());
  auto* a = app.add_flag("--auto", automatic, "the default threshold, 1 (accepted for older scripts)")->excludes(t);
  app.add_flag("--widest-gap", widest_gap, "choose the threshold at the widest gap of the sorted distances")
      ->excludes(t)
      ->excludes(a);
  app.add_flag("--no-relearn", no_relearn, "merge by the duration-weighted mean instead of learning again");
  app.add_flag("--no-boundary-search", no_boundary_search,
               "keep the merged boundaries on the input's grid (the paper's rule) instead of moving each to where "
               "the pieces beside it explain the demonstrations best");
  app.add_flag("--heldout-merge", heldout_merge,
               "after the threshold's merges, merge adjacent pieces while the merged layout's leave-one-out RMSE is "
               "not significantly higher (one-sided signed-rank test at 5 %); needs relearning and the loo cost");
  std::string alpha_text;
  app.add_option("--alpha", alpha_text,
                 "bandwidth rule of relearning, as metric-init's (default: the rule the input was made with, else loo)");
  refine_cli.add_to(app);
  std::string log_path;
  app.add_option("--log", log_path,
                 "CSV of every decision (step, kind, boundary, distance, rmse_increase, p, merged), one row each");
  bool verbose = false;
  app.add_flag("-q,--quiet", quiet, "print no report and no progress");
  app.add_flag("-v,--verbose", verbose,
               "also print the decisions: each merge and why, and each segment's kernel and bandwidth")
      ->excludes(app.get_option("--quiet"));
  tsm::tool::Progress progress;
  progress.add_to(app);

  return tsm::tool::run(app, argc, argv, [&] {
    tsm::tool::require_one_stdin({{"INPUT", dmps}, {"--metric", metric_path}});
    if (metric_path.empty()) {
      const tsm::Document doc = tsm::load_document(dmps);
      const tsm::Node format = tsm::Node::root(doc).at("format");
      if (format.string() != "tsm-dataset")
        throw tsm::UsageError("--metric is required with " + dmps +
                              " (a DMP set is segmented by its metric; a dataset manifest without --metric is cut as "
                              "recordings)");
      cut_recordings(dmps, output, quiet);
      return;
    }
    const tsm::DmpSet set = tsm::load_dmp_set(dmps);
    tsm::require_queries(set, dmps);
    const tsm::RecordedMetric metric = tsm::load_metric(metric_path);
    tsm::require_same_queries(metric, set.query_names, metric_path);
    tsm::SegmentOptions options;
    options.threshold = threshold;
    options.widest_gap = widest_gap;
    options.relearn = !no_relearn;
    options.boundary_search = !no_boundary_search;
    options.heldout_merge = heldout_merge;
    if (alpha_text.empty()) {
      tsm::relearn_as_made(metric, options.init);
    } else {
      tsm::tool::parse_bandwidth(alpha_text, options.init);
    }
    options.cost = refine_cli.cost(set);
    if (heldout_merge && (no_relearn || !options.cost.leave_one_out()))
      throw tsm::UsageError("--heldout-merge needs relearning and the loo cost (it compares leave-one-out errors)");
    options.refine = refine_cli.refine(options.cost.differentiable());
    options.init.threads = options.refine.search.threads;
    progress.start("segment", quiet);
    if (progress.on()) options.progress = [&](const std::string& what) { progress(what); };
    tsm::SegmentResult result = tsm::segment(set, metric, options);
    progress.done();
    tsm::tool::calibrate_band("segment", set, result.metric, quiet);
    tsm::OutputFiles outputs;
    if (!log_path.empty()) outputs.add(log_path, tsm::format_segment_log(result));
    outputs.add(output, tsm::to_json_text(tsm::metric_to_json(result.metric)));
    outputs.commit();
    if (quiet) return;
    using tsm::tool::num;
    std::string line = "segment: adjacent distances";
    for (double d : result.input_distances) line += " " + num(d);
    tsm::tool::note(line);
    if (!result.meaningless.empty()) {
      line = "segment: pieces whose metric means nothing (no preference, merged first):";
      for (std::size_t k : result.meaningless) line += " " + std::to_string(k);
      tsm::tool::note(line);
    }
    tsm::tool::note("segment: threshold " + num(result.threshold) + " (" + result.threshold_rule + "), " +
                    std::to_string(result.merges.size()) + " merges, " + std::to_string(result.metric.pieces.size()) +
                    " segments");
    if (verbose) {
      std::size_t step = 0;
      for (const tsm::Merge& m : result.merges)
        if (!m.heldout)
          tsm::tool::note("segment: merge " + std::to_string(++step) + ": boundary " + num(m.t_boundary) +
                          " s, distance " + num(m.distance) +
                          (m.meaningless ? " (beside a piece whose metric means nothing: counted as 0)"
                                         : " (the closest pair, below the threshold)") +
                          (options.relearn ? "; the merged piece learned again" : "; matrices averaged"));
    }
    if (result.metric.pieces.size() == 1 && result.heldout_rounds.empty())
      tsm::tool::note("segment: one segment: no two pieces' metrics differ by the threshold");
    for (const auto& round : result.heldout_rounds) {
      line = "segment: held-out merge round:";
      for (const tsm::HeldoutTrial& t : round)
        line += " " + num(t.boundary) + " (RMSE " + tsm::tool::signed_num(t.rmse_increase) + ", p " + num(t.p) +
                (t.merged ? ", merged)" : ")");
      tsm::tool::note(line);
    }
    if (result.metric.pieces.size() == 1 && !result.heldout_rounds.empty())
      tsm::tool::note("segment: one segment: no boundary makes the demonstrations generalize better");
    if (!result.merged_boundaries.empty()) {
      line = "segment: boundaries searched:";
      for (std::size_t k = 0; k < result.merged_boundaries.size(); ++k)
        line += " " + num(result.merged_boundaries[k]) + " -> " + num(result.searched_boundaries[k]);
      if (result.search_gain)
        line += "; held-out RMSE gain " + num(*result.search_gain) + " +- " + num(*result.search_gain_error) +
                " (standard error): " + (result.search_kept ? "kept" : "not significant, the merged ones kept");
      tsm::tool::note(line);
    }
    for (std::size_t k = 0; k < result.boundary_evidence.size(); ++k) {
      const tsm::HeldoutTrial& e = result.boundary_evidence[k];
      tsm::tool::note("segment: boundary " + num(e.boundary) + ": distance " + num(result.final_distances[k]) +
                      "; merged, the held-out RMSE " + tsm::tool::signed_num(e.rmse_increase) + " (p " + num(e.p) + ")");
    }
    for (std::size_t k = 0; k < result.metric.pieces.size(); ++k) {
      const tsm::MetricPiece& piece = result.metric.pieces[k];
      std::string members;
      for (std::size_t g : result.groups[k]) members += (members.empty() ? "" : ",") + std::to_string(g);
      line = "  segment " + std::to_string(k) + ": [" + num(piece.t_begin) + ", " + num(piece.t_end) +
             "] s, input pieces " + members;
      if (verbose)
        line += "; " + tsm::kernel_name(piece.kernel) +
                (tsm::kernel_type(piece.kernel).ridge ? " ridge " + num(piece.ridge) : "") + ", alpha " +
                num(piece.alpha);
      tsm::tool::note(line);
    }
  });
}
