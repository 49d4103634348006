// SPDX-License-Identifier: BSD-3-Clause
// Leave-one-out on real data: for every LASA shape, each demonstration is blended
// from the other six at its own query (its start point), with the metric that
// metric-init learns from those six (its defaults: the kernel chosen by their own
// leave-one-out, so the choice is scored on a demonstration it did not see), and
// compared with its own rollout in normalized time. Beside it, computed by the same
// code: metric-init with the Gaussian kernel and with the local-linear one, the
// nearest neighbour in query space, and an isotropic metric whose bandwidth (and
// ridge, for local-linear) is tuned on the same leave-one-out error of the six.
// Skipped (exit 77) without the data.
#include <catch2/catch.hpp>

#include "support/lasa.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "tsm/blend/blender.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/metric/bindings.hpp"
#include "tsm/metric/leave_one_out.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/metric/weights.hpp"
#include "tsm/base/stats.hpp"

namespace {
using tsm::test::lasa_dir;

double quantile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(p * static_cast<double>(v.size() - 1)))];
}

// RMSE of blending `held` from `others` under `piece`, over the normalized nodes.
double blend_error(const tsm::DmpSet& others, const tsm::MetricPiece& piece, const tsm::NormalizedRollouts& mine,
                   const tsm::NormalizedRollouts& theirs, const Eigen::VectorXd& query, bool nearest) {
  Eigen::MatrixXd queries(query.size(), static_cast<Eigen::Index>(others.dmps.size()));
  for (std::size_t j = 0; j < others.dmps.size(); ++j) queries.col(static_cast<Eigen::Index>(j)) = others.dmps[j].query;
  tsm::KernelWeights kernel(queries);
  Eigen::VectorXd w(queries.cols());
  kernel.compute(piece, query, w);
  if (nearest) {
    Eigen::Index best = 0;
    kernel.squared_distances().minCoeff(&best);
    w.setZero();
    w(best) = 1;
  }
  double sum = 0;
  for (std::size_t k = 0; k < mine.nodes; ++k)
    sum += (theirs.node_positions(k) * w - mine.node_positions(k).col(0)).squaredNorm();
  return std::sqrt(sum / static_cast<double>(mine.nodes * static_cast<std::size_t>(mine.positions.rows())));
}

// The same for a metric with bindings, by the Blender itself (which applies them:
// the offset or the similarity transport), sampled at the normalized nodes.
double bound_blend_error(const tsm::DmpSet& others, const tsm::Metric& metric, const tsm::NormalizedRollouts& mine,
                         const Eigen::VectorXd& query) {
  tsm::Blender blender(others, metric, query);
  Eigen::VectorXd y(mine.positions.rows());
  double sum = 0;
  for (std::size_t k = 0; k < mine.nodes; ++k) {
    blender.step(blender.duration() * static_cast<double>(k) / static_cast<double>(mine.nodes - 1), query, y);
    sum += (y - mine.node_positions(k).col(0)).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(mine.nodes * static_cast<std::size_t>(mine.positions.rows())));
}
}  // namespace

TEST_CASE("LASA leave-one-out: MDS metric beside nearest neighbour and a tuned isotropic metric", "[lasa][loo]") {
  const std::vector<std::filesystem::path> manifests = tsm::test::lasa_manifests();
  REQUIRE(manifests.size() == 30);
  const std::size_t nodes = 201;
  std::vector<double> mds, nn, iso, mds_ll, iso_ll, mds_g, choice, bound_mds, bound_iso, bound_offset;  // relative to the held-out demonstration's bounding-box diagonal
  int mds_beats_nn = 0, mds_beats_iso = 0;
  std::cout << std::fixed << std::setprecision(2)
            << "shape: median RMSE / bbox diagonal (%) of MDS metric | nearest neighbour | tuned isotropic\n";
  for (const auto& manifest : manifests) {
    const tsm::Dataset dataset = tsm::load_dataset(manifest.string());
    const tsm::DmpSet all = tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, dataset);
    std::vector<double> shape_mds, shape_nn, shape_iso, shape_mds_ll, shape_iso_ll, shape_mds_g, shape_choice;
    for (std::size_t i = 0; i < all.dmps.size(); ++i) {
      tsm::DmpSet others = all, held = all;
      others.dmps.erase(others.dmps.begin() + static_cast<std::ptrdiff_t>(i));
      held.dmps = {all.dmps[i]};
      const tsm::NormalizedRollouts theirs = tsm::normalized_rollouts(others, nodes);
      const tsm::NormalizedRollouts mine = tsm::normalized_rollouts(held, nodes);
      const double diagonal = tsm::bounding_box_diagonal(dataset.demos[i].trajectory.y);
      const Eigen::VectorXd& q = all.dmps[i].query;

      // The rows without bindings ask metric-init for none; the defaults find the
      // start point bound (bindings.hpp) and learn the metric for the bound blend.
      tsm::MetricInitOptions unbound;
      unbound.bindings.emplace();
      unbound.shape = tsm::MetricShape::mds;  // the rows named MDS
      const tsm::RecordedMetric learned = tsm::init_metric(others, unbound);
      const double e_mds = blend_error(others, learned.pieces[0], mine, theirs, q, false) / diagonal;
      const tsm::RecordedMetric defaults = tsm::init_metric(others, {});
      REQUIRE(defaults.bindings.size() == 2);
      bound_mds.push_back(bound_blend_error(others, defaults, mine, q) / diagonal);
      tsm::MetricInitOptions offset_options;
      offset_options.transport = tsm::QueryBinding::Transport::offset;
      bound_offset.push_back(bound_blend_error(others, tsm::init_metric(others, offset_options), mine, q) / diagonal);

      tsm::MetricPiece isotropic;
      isotropic.M = Eigen::MatrixXd::Identity(q.size(), q.size()) / static_cast<double>(q.size());
      isotropic.t_begin = 0;
      isotropic.t_end = learned.duration;
      const tsm::LeaveOneOut loo(others, theirs, learned.duration);
      tsm::tune_bandwidth(loo, isotropic);
      const double e_iso = blend_error(others, isotropic, mine, theirs, q, false) / diagonal;
      tsm::MetricPiece isotropic_bound = isotropic;
      tsm::tune_bandwidth(tsm::LeaveOneOut(others, tsm::loo_rollouts(others, nodes, defaults.bindings), learned.duration),
                          isotropic_bound);
      tsm::Metric isotropic_metric = defaults;
      isotropic_metric.pieces = {isotropic_bound};
      bound_iso.push_back(bound_blend_error(others, isotropic_metric, mine, q) / diagonal);
      const double e_nn = blend_error(others, isotropic, mine, theirs, q, true) / diagonal;
      // The same two metrics with local-linear weights, alpha and ridge by the leave-one-out.
      tsm::MetricInitOptions local = unbound, gaussian = unbound;
      local.kernel = tsm::Kernel::local_linear;
      gaussian.kernel = tsm::Kernel::gaussian;
      const tsm::RecordedMetric learned_ll = tsm::init_metric(others, local);
      const double e_mds_ll = blend_error(others, learned_ll.pieces[0], mine, theirs, q, false) / diagonal;
      const tsm::RecordedMetric learned_g = tsm::init_metric(others, gaussian);
      tsm::MetricInitOptions either = unbound;
      either.shape.reset();  // mds or standardized, chosen by the six's leave-one-out
      shape_choice.push_back(blend_error(others, tsm::init_metric(others, either).pieces[0], mine, theirs, q, false) /
                             diagonal);
      shape_mds_g.push_back(blend_error(others, learned_g.pieces[0], mine, theirs, q, false) / diagonal);
      tsm::MetricPiece isotropic_ll = isotropic, best_ll = isotropic;
      isotropic_ll.kernel = tsm::Kernel::local_linear;
      double best_cost = 1e300;
      for (double ridge : local.ridge_candidates) {
        isotropic_ll.ridge = ridge;
        const double c = tsm::tune_bandwidth(loo, isotropic_ll);
        if (c < best_cost) best_cost = c, best_ll = isotropic_ll;
      }
      const double e_iso_ll = blend_error(others, best_ll, mine, theirs, q, false) / diagonal;
      shape_mds_ll.push_back(e_mds_ll);
      shape_iso_ll.push_back(e_iso_ll);
      REQUIRE(std::isfinite(e_mds));
      shape_mds.push_back(e_mds);
      shape_nn.push_back(e_nn);
      shape_iso.push_back(e_iso);
      mds_beats_nn += e_mds < e_nn;
      mds_beats_iso += e_mds < e_iso;
    }
    std::cout << "  " << std::setw(17) << std::left << manifest.parent_path().filename().string() << std::right
              << std::setw(7) << 100 * tsm::median(shape_mds) << std::setw(9) << 100 * tsm::median(shape_nn)
              << std::setw(9) << 100 * tsm::median(shape_iso) << "\n";
    mds.insert(mds.end(), shape_mds.begin(), shape_mds.end());
    nn.insert(nn.end(), shape_nn.begin(), shape_nn.end());
    iso.insert(iso.end(), shape_iso.begin(), shape_iso.end());
    mds_ll.insert(mds_ll.end(), shape_mds_ll.begin(), shape_mds_ll.end());
    iso_ll.insert(iso_ll.end(), shape_iso_ll.begin(), shape_iso_ll.end());
    mds_g.insert(mds_g.end(), shape_mds_g.begin(), shape_mds_g.end());
    choice.insert(choice.end(), shape_choice.begin(), shape_choice.end());
  }
  REQUIRE(mds.size() == 210);
  auto line = [](const char* name, const std::vector<double>& v) {
    double mean = 0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    std::cout << "  " << std::setw(22) << std::left << name << std::right << " mean " << 100 * mean << " %, median "
              << 100 * tsm::median(v)
              << " %, quartiles " << 100 * quantile(v, 0.25) << " / " << 100 * quantile(v, 0.75) << " %, 90th "
              << 100 * quantile(v, 0.9) << " %, max " << 100 * quantile(v, 1.0) << " %\n";
  };
  std::cout << "LASA leave-one-out, 210 held-out demonstrations, RMSE / bounding-box diagonal:\n";
  line("MDS, kernel by LOO", mds);
  line("MDS Gaussian (paper)", mds_g);
  line("matrix by LOO too", choice);
  line("nearest neighbour", nn);
  line("tuned isotropic", iso);
  line("MDS local-linear", mds_ll);
  line("isotropic local-linear", iso_ll);
  line("defaults, start bound", bound_mds);
  line("the same, offset", bound_offset);
  line("isotropic, start bound", bound_iso);
  std::cout << "  MDS metric better than nearest neighbour on " << mds_beats_nn << " / 210, than tuned isotropic on "
            << mds_beats_iso << " / 210\n";
  // Blending with a learned bandwidth must not be worse than copying the nearest
  // demonstration: its bandwidth can always collapse to nearest-neighbour weights.
  CHECK(tsm::median(mds) <= tsm::median(nn));
}

int main(int argc, char** argv) {
  return tsm::test::lasa_main(argc, argv, "the real-data leave-one-out test");
}
