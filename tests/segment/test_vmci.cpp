// SPDX-License-Identifier: BSD-3-Clause
// Boundary proposals against people's: the 15 pick-and-place motion-capture recordings
// of ../shared/data/vmci-pick-and-place (Qualisys TSV exports, read by the project's
// importer, with the segments a person marked). Each recording's hand marker
// ("Hand top", metres) is judged on its own, its proposals against its own human
// boundaries: a human boundary is found when a proposal lies within 0.25 s, each
// proposal finding at most one, and recall and precision are counted as change-point
// benchmarks do (TCPDBench: van den Burg and Williams, "An evaluation of change point
// detection algorithms", 2020), without the trivial points at the two ends.
//
// The human boundaries: every start and end of a marked segment (the finer "*_part"
// marks left out; a second count takes them in), less the recording's own first and
// last frame, which the export is trimmed to. Three proposals:
//   - speed minima of the recording itself (boundary_candidates, thinned);
//   - what a new user gets: the recording fitted as a DMP with dmp-fit's defaults and
//     metric-init --split extrema's boundaries (extrema_boundaries: its extrema and
//     speed minima);
//   - the whole set: the 15 recordings aligned in time by dynamic time warping onto
//     the first, their mean's speed minima mapped back into each recording.
// Skipped (exit 77) with a message when the folder is absent.
#include <catch2/catch.hpp>

#include "support/catch_session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include "tsm/dmp/fit.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/formats/recording_import.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/segment/boundaries.hpp"
#include "tsm/segment/dtw.hpp"
#include "tsm/segment/recordings.hpp"

namespace {
namespace fs = std::filesystem;

std::string vmci_dir() {
  const char* dir = std::getenv("TSM_VMCI_DIR");
  return dir ? dir : "../shared/data/vmci-pick-and-place";
}

constexpr double frame_rate = 60;  // the exports' FREQUENCY
constexpr double margin = 0.25;    // seconds
constexpr std::size_t nodes = 1001;

struct Recording {
  std::string name;
  tsm::Trajectory hand;            // t in seconds (the export's Time), Hand top X/Y/Z in metres
  std::vector<double> human;       // interior human boundaries, seconds from the first frame
  std::vector<double> human_parts; // the same with the *_part marks
  std::vector<std::pair<std::string, std::pair<double, double>>> segments;  // main marks: label, [start, end] s
  Eigen::MatrixXd resampled;       // 3 x nodes, uniform on [0, duration]
  double duration = 0;
};

// The hand path at `nodes` uniform times over the recording (linear interpolation).
Eigen::MatrixXd resample(const tsm::Trajectory& tr) {
  const double t0 = tr.t(0), t1 = tr.t(tr.t.size() - 1);
  Eigen::MatrixXd out(tr.y.cols(), static_cast<Eigen::Index>(nodes));
  Eigen::Index k = 0;
  for (std::size_t j = 0; j < nodes; ++j) {
    const double t = t0 + (t1 - t0) * static_cast<double>(j) / static_cast<double>(nodes - 1);
    while (k + 2 < tr.t.size() && tr.t(k + 1) < t) ++k;
    const double u = std::clamp((t - tr.t(k)) / (tr.t(k + 1) - tr.t(k)), 0.0, 1.0);
    out.col(static_cast<Eigen::Index>(j)) = ((1 - u) * tr.y.row(k) + u * tr.y.row(k + 1)).transpose();
  }
  return out;
}

std::vector<Recording> load_recordings() {
  std::vector<Recording> out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(vmci_dir()))
    if (e.path().extension() == ".tsv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  tsm::ImportOptions options;
  options.columns_like = "Hand top *";
  options.scale = 0.001;
  options.interpolate_missing = true;
  for (const fs::path& f : files) {
    Recording r;
    r.name = f.stem().string();
    r.hand = tsm::import_recording_file(f.string(), options).trajectory;
    r.duration = r.hand.t(r.hand.t.size() - 1) - r.hand.t(0);
    r.resampled = resample(r.hand);
    const fs::path marks = f.parent_path() / (r.name + "_manually_segmented.json");
    std::ifstream in(marks);
    std::stringstream text;
    text << in.rdbuf();
    const tsm::Json segments = tsm::Json::parse(text.str());
    // Frame f is at time (f - 1) / 60 (the export's Time column); times here count from the first frame.
    const double first = std::round(r.hand.t(0) * frame_rate) + 1;
    auto add = [&](std::vector<double>& to, double frame) {
      const double t = (frame - first) / frame_rate;
      if (t > 0.5 / frame_rate && t < r.duration - 0.5 / frame_rate &&
          std::none_of(to.begin(), to.end(), [&](double x) { return std::abs(x - t) < 0.5 / frame_rate; }))
        to.push_back(t);
    };
    for (const auto& s : segments) {
      const bool part = s["label"].get<std::string>().find("_part") != std::string::npos;
      if (!part)
        r.segments.push_back({s["label"].get<std::string>(),
                              {(s["start index"].get<double>() - first) / frame_rate, (s["end index"].get<double>() - first) / frame_rate}});
      for (const char* key : {"start index", "end index"}) {
        if (!part) add(r.human, s[key].get<double>());
        add(r.human_parts, s[key].get<double>());
      }
    }
    std::sort(r.human.begin(), r.human.end());
    std::sort(r.human_parts.begin(), r.human_parts.end());
    out.push_back(std::move(r));
  }
  return out;
}

struct Score {
  std::size_t found = 0, proposals = 0, human = 0;
  void add(const Score& o) {
    found += o.found;
    proposals += o.proposals;
    human += o.human;
  }
  double recall() const { return human ? static_cast<double>(found) / static_cast<double>(human) : 0; }
  double precision() const { return proposals ? static_cast<double>(found) / static_cast<double>(proposals) : 0; }
};

// Each human boundary, in order, takes the nearest unused proposal within the margin.
Score score(const std::vector<double>& proposals, const std::vector<double>& human) {
  Score s;
  s.proposals = proposals.size();
  s.human = human.size();
  std::vector<bool> used(proposals.size(), false);
  for (double h : human) {
    std::size_t best = proposals.size();
    for (std::size_t p = 0; p < proposals.size(); ++p)
      if (!used[p] && std::abs(proposals[p] - h) <= margin &&
          (best == proposals.size() || std::abs(proposals[p] - h) < std::abs(proposals[best] - h)))
        best = p;
    if (best < proposals.size()) {
      used[best] = true;
      ++s.found;
    }
  }
  return s;
}

// Interior times of thin_boundaries (its ends dropped).
std::vector<double> interior(const std::vector<double>& b) { return {b.begin() + 1, b.end() - 1}; }

std::vector<double> speed_minima(const Eigen::MatrixXd& path, double duration) {
  return interior(tsm::thin_boundaries(tsm::boundary_candidates(path, duration).speed_minima, duration));
}

// A new user's proposals: the one recording as a dataset, fitted with dmp-fit's defaults,
// then metric-init --split extrema's boundaries.
std::vector<double> new_user(const Recording& r) {
  tsm::Dataset data;
  data.query_names = {"run"};
  data.dof_names = r.hand.dof_names;
  tsm::Demonstration d;
  d.id = r.name;
  d.query = Eigen::VectorXd::Zero(1);
  d.trajectory = r.hand;
  d.trajectory.t.array() -= r.hand.t(0);
  data.demos.push_back(d);
  const tsm::DmpSet set = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, data);
  return interior(tsm::extrema_boundaries(set, r.duration));
}

// Dynamic time warping of b onto a (columns are samples), squared Euclidean cost, the
// usual three steps: for each column of a, the mean index of b matched to it.
std::vector<double> warp(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const auto n = static_cast<std::size_t>(a.cols());
  const tsm::Warp w = tsm::dynamic_time_warp(n, static_cast<std::size_t>(b.cols()), [&](std::size_t i, std::size_t j) {
    return (a.col(static_cast<Eigen::Index>(i)) - b.col(static_cast<Eigen::Index>(j))).squaredNorm();
  });
  std::vector<double> sum(n, 0), count(n, 0);
  for (const auto& [i, j] : w.path) {
    sum[i] += static_cast<double>(j);
    count[i] += 1;
  }
  for (std::size_t k = 0; k < n; ++k) sum[k] /= count[k];
  return sum;
}

const std::vector<Recording>& recordings() {
  static const std::vector<Recording> r = load_recordings();
  return r;
}
}  // namespace

TEST_CASE("speed minima of the hand against people's boundaries, per recording, within 0.25 s", "[vmci]") {
  const auto& all = recordings();
  REQUIRE(all.size() == 15);
  // The whole set aligned onto the first recording: the mean path in its time, and
  // where each node of it lies in every recording (DTW over the paths less their start).
  const Recording& reference = all.front();
  std::vector<std::vector<double>> to_recording;
  Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(3, static_cast<Eigen::Index>(nodes));
  for (const Recording& r : all) {
    const Eigen::MatrixXd a = reference.resampled.colwise() - reference.resampled.col(0);
    const Eigen::MatrixXd b = r.resampled.colwise() - r.resampled.col(0);
    to_recording.push_back(warp(a, b));
    for (std::size_t j = 0; j < nodes; ++j) {
      const double x = to_recording.back()[j];
      const auto lo = static_cast<Eigen::Index>(std::floor(x));
      const auto hi = std::min<Eigen::Index>(lo + 1, static_cast<Eigen::Index>(nodes) - 1);
      mean.col(static_cast<Eigen::Index>(j)) += (1 - (x - static_cast<double>(lo))) * b.col(lo) + (x - static_cast<double>(lo)) * b.col(hi);
    }
  }
  mean /= static_cast<double>(all.size());
  const std::vector<double> aligned = speed_minima(mean, 1.0);  // in the reference's normalized time

  Score own, user, whole, own_parts;
  std::cout << std::fixed << std::setprecision(2)
            << "recording       human  speed minima: proposals recall precision | new user (dmp-fit, --split extrema): "
               "proposals recall precision | whole set (DTW): recall precision\n";
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Recording& r = all[k];
    const std::vector<double> mine = speed_minima(r.resampled, r.duration);
    const std::vector<double> theirs = new_user(r);
    std::vector<double> mapped;
    for (double u : aligned) {
      const double x = to_recording[k][static_cast<std::size_t>(std::lround(u * static_cast<double>(nodes - 1)))];
      mapped.push_back(r.duration * x / static_cast<double>(nodes - 1));
    }
    const Score a = score(mine, r.human), b = score(theirs, r.human), c = score(mapped, r.human);
    own.add(a);
    user.add(b);
    whole.add(c);
    own_parts.add(score(mine, r.human_parts));
    std::cout << std::left << std::setw(16) << r.name << std::right << std::setw(5) << r.human.size() << std::setw(16)
              << a.proposals << std::setw(7) << a.recall() << std::setw(10) << a.precision() << std::setw(40)
              << b.proposals << std::setw(7) << b.recall() << std::setw(10) << b.precision() << std::setw(25)
              << c.recall() << std::setw(10) << c.precision() << "\n";
  }
  std::cout << "total           " << std::setw(5) << own.human << std::setw(16) << own.proposals << std::setw(7)
            << own.recall() << std::setw(10) << own.precision() << std::setw(40) << user.proposals << std::setw(7)
            << user.recall() << std::setw(10) << user.precision() << std::setw(25) << whole.recall() << std::setw(10)
            << whole.precision() << "\n"
            << "the whole set aligned: " << aligned.size() << " speed minima of the mean, " << whole.proposals
            << " proposals in all\n"
            << "speed minima against the boundaries with the *_part marks: " << own_parts.human << " human, recall "
            << own_parts.recall() << ", precision " << own_parts.precision() << "\n";
  // 112 interior starts and ends of the main segments (an independent count: python3 over
  // the JSON files); the floors are this proposal rule's figures less a few points, so a
  // change to the rule that loses human boundaries shows.
  CHECK(own.human == 112);
  CHECK(own.recall() >= 0.55);
  CHECK(own.precision() >= 0.8);
}

TEST_CASE("segment's recordings mode against people's boundaries and labels", "[vmci]") {
  const auto& all = recordings();
  REQUIRE(all.size() == 15);
  tsm::Dataset data;
  data.dof_names = all.front().hand.dof_names;
  for (const Recording& r : all) {
    tsm::Demonstration d;
    d.id = r.name;
    d.trajectory = r.hand;
    data.demos.push_back(d);
  }
  const tsm::RecordingSegmentation cut = tsm::segment_recordings(data);
  Score mine, minima, none;
  auto f1 = [](const Score& s) { return s.found ? 2 * s.recall() * s.precision() / (s.recall() + s.precision()) : 0.0; };
  std::cout << std::fixed << std::setprecision(2)
            << "recording       human | segment: proposals recall precision F1 | speed minima: F1 | no boundary: F1\n";
  // Label consistency: each human segment takes the label of the tsm segment it overlaps
  // most; the share of human segments whose label is the one most of their kind received.
  std::map<std::string, std::map<int, int>> votes;
  std::vector<std::pair<std::string, int>> given;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Recording& r = all[k];
    const tsm::RecordingCut& c = cut.demos[k];
    std::vector<double> proposals;
    for (const tsm::CutBoundary& b : c.boundaries) proposals.push_back(b.t);
    const Score a = score(proposals, r.human), b = score(speed_minima(r.resampled, r.duration), r.human),
                n = score({}, r.human);
    mine.add(a);
    minima.add(b);
    none.add(n);
    std::cout << std::left << std::setw(16) << r.name << std::right << std::setw(5) << r.human.size() << std::setw(12)
              << a.proposals << std::setw(7) << a.recall() << std::setw(10) << a.precision() << std::setw(6) << f1(a)
              << std::setw(18) << f1(b) << std::setw(17) << f1(n) << "\n";
    for (const auto& [label, span] : r.segments) {
      double best = -1;
      int chosen = -1;
      for (std::size_t s = 0; s < c.labels.size(); ++s) {
        const double a0 = s == 0 ? 0.0 : c.boundaries[s - 1].t, a1 = s == c.boundaries.size() ? c.duration : c.boundaries[s].t;
        const double overlap = std::min(a1, span.second) - std::max(a0, span.first);
        if (overlap > best) {
          best = overlap;
          chosen = c.labels[s];
        }
      }
      ++votes[label][chosen];
      given.push_back({label, chosen});
    }
  }
  std::size_t consistent = 0;
  for (const auto& [label, chosen] : given) {
    const auto& v = votes[label];
    const auto top = std::max_element(v.begin(), v.end(), [](const auto& x, const auto& y) { return x.second < y.second; });
    if (top->first == chosen) ++consistent;
  }
  const double consistency = static_cast<double>(consistent) / static_cast<double>(given.size());
  std::cout << "total           " << std::setw(5) << mine.human << std::setw(12) << mine.proposals << std::setw(7)
            << mine.recall() << std::setw(10) << mine.precision() << std::setw(6) << f1(mine) << std::setw(18) << f1(minima)
            << std::setw(17) << f1(none) << "\n"
            << std::setprecision(3) << "segment: recall " << mine.recall() << ", precision " << mine.precision()
            << ", F1 " << f1(mine) << "; speed minima: recall " << minima.recall() << ", precision " << minima.precision() << "\n"
            << "labels from " << cut.reference << ": " << consistent << " of " << given.size()
            << " human segments carry their kind's most common label (" << consistency << ")\n";
  CHECK(mine.human == 112);
  CHECK(f1(mine) > f1(minima));
  // Floors a little below this rule's figures (F1 0.95, labels 0.93), so that a change
  // that loses boundaries or labels shows.
  CHECK(f1(mine) >= 0.93);
  CHECK(consistency >= 0.9);
}

int main(int argc, char** argv) {
  if (!fs::is_directory(vmci_dir())) {
    std::cout << "SKIPPED: the vMCI pick-and-place recordings not found at " << vmci_dir()
              << " (set TSM_VMCI_DIR); the human-boundary test did not run.\n";
    return 77;
  }
  return tsm::test::run_catch(argc, argv);
}
