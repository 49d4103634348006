#include <catch2/catch.hpp>
#include <cmath>

#include "support/paper_fixture.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/learn/leave_one_out.hpp"

namespace {
tsm::MetricPiece isotropic(double alpha, double t_end) {
  tsm::MetricPiece p;
  p.M = Eigen::Matrix2d::Identity() / 2;
  p.alpha = alpha;
  p.t_begin = 0;
  p.t_end = t_end;
  return p;
}
}  // namespace

TEST_CASE("the leave-one-out cost equals the blend of the others written out", "[learn][loo]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::NormalizedRollouts r = tsm::normalized_rollouts(set, 101);
  const tsm::LeaveOneOut loo(set, r, 5.0);
  const tsm::MetricPiece piece = isotropic(0.3, 5.0);
  const auto n = static_cast<Eigen::Index>(set.dmps.size());
  double sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
    for (Eigen::Index j = 0; j < n; ++j) {
      if (j == i) continue;
      const Eigen::Vector2d d = set.dmps[j].query - set.dmps[i].query;
      w(j) = std::exp(-0.3 * 0.5 * d.squaredNorm());
    }
    w /= w.sum();
    for (std::size_t k = 0; k < r.nodes; ++k) sum += std::pow(r.node_positions(k).row(0).dot(w) - r.node_positions(k)(0, i), 2);
  }
  CHECK(loo.piece_cost(piece) == Approx(sum / (15.0 * 101)).epsilon(1e-12));
  tsm::Metric m;
  m.query_names = {"h", "v"};
  m.duration = 5;
  m.pieces = {piece};
  CHECK(loo.cost(m) == Approx(loo.piece_cost(piece)).epsilon(1e-12));
}

TEST_CASE("tune_bandwidth finds a minimum of the leave-one-out cost", "[learn][loo]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::LeaveOneOut loo(set, tsm::normalized_rollouts(set, 101), 5.0);
  tsm::MetricPiece piece = isotropic(1.0, 5.0);
  const double best = tune_bandwidth(loo, piece);
  CHECK(best == Approx(loo.piece_cost(piece)));
  for (double factor : {0.5, 0.9, 1.1, 2.0}) {
    tsm::MetricPiece other = piece;
    other.alpha *= factor;
    CHECK(loo.piece_cost(other) >= best);
  }
}
