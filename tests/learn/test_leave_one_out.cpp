#include <catch2/catch.hpp>
#include <cmath>
#include <random>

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

namespace {
// The paper's demonstrations with Gaussian noise on every sample (seeded): their
// trajectories span as many dimensions as there are demonstrations, so the factor
// form cannot lean on the noiseless set's rank of 2.
const tsm::DmpSet& noisy_paper_dmps() {
  static const tsm::DmpSet set = [] {
    tsm::Dataset d = tsm::test::paper_dataset();
    std::mt19937 random(7);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (tsm::Demonstration& demo : d.demos)
      for (Eigen::Index k = 1; k + 1 < demo.trajectory.y.rows(); ++k) demo.trajectory.y(k, 0) += noise(random);
    return tsm::fit_dmp_set(tsm::Formulation{}, 1e-9, d);
  }();
  return set;
}

Eigen::MatrixXd full_metric(double alpha) {
  Eigen::MatrixXd a(2, 2);
  a << 0.7, 0.2, 0.2, 0.3;
  return alpha * a;
}
}  // namespace

TEST_CASE("the factor form of the leave-one-out agrees with the Gram form", "[learn][loo]") {
  for (const tsm::DmpSet* set : {&tsm::test::paper_dmps(), &noisy_paper_dmps()}) {
    const tsm::NormalizedRollouts r = tsm::normalized_rollouts(*set, 201);
    const tsm::LeaveOneOut gram(*set, r, 5.0, tsm::LeaveOneOut::Form::gram);
    const tsm::LeaveOneOut factor(*set, r, 5.0, tsm::LeaveOneOut::Form::factor);
    CHECK_FALSE(gram.factored());
    CHECK(factor.factored());
    for (const auto& [t0, t1] : {std::pair{0.0, 5.0}, std::pair{0.0, 3.0}, std::pair{3.2, 5.0}}) {
      const tsm::LeaveOneOut::Piece pg = gram.prepare(t0, t1), pf = factor.prepare(t0, t1);
      CHECK(pg.samples == pf.samples);
      CHECK(pg.twins == pf.twins);  // before t = 3 the noiseless set has twins (same h)
      for (double alpha : {0.01, 0.3, 3.0, 300.0}) {
        const Eigen::MatrixXd A = full_metric(alpha);
        Eigen::MatrixXd grad_g, grad_f;
        std::vector<double> per_g, per_f;
        const double eg = gram.squared_error(pg, A, &grad_g, &per_g);
        const double ef = factor.squared_error(pf, A, &grad_f, &per_f);
        CHECK(ef == Approx(eg).epsilon(1e-9));
        CHECK((grad_f - grad_g).norm() <= 1e-8 * grad_g.norm() + 1e-12 * eg);
        for (std::size_t i = 0; i < per_g.size(); ++i) CHECK(per_f[i] == Approx(per_g[i]).epsilon(1e-8).margin(1e-12 * eg));
        CHECK(factor.squared_error(pf, A, nullptr, nullptr, true) ==
              Approx(gram.squared_error(pg, A, nullptr, nullptr, true)).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("the factor form's gradient matches central differences", "[learn][loo]") {
  const tsm::DmpSet& set = noisy_paper_dmps();
  const tsm::LeaveOneOut loo(set, tsm::normalized_rollouts(set, 201), 5.0, tsm::LeaveOneOut::Form::factor);
  const tsm::LeaveOneOut::Piece piece = loo.prepare(0, 5);
  const Eigen::MatrixXd A = full_metric(0.5);
  Eigen::MatrixXd gradient;
  loo.squared_error(piece, A, &gradient);
  const double h = 1e-6;
  for (Eigen::Index a = 0; a < 2; ++a)
    for (Eigen::Index b = 0; b < 2; ++b) {
      Eigen::MatrixXd up = A, down = A;
      up(a, b) += h;
      down(a, b) -= h;
      const double fd = (loo.squared_error(piece, up) - loo.squared_error(piece, down)) / (2 * h);
      CHECK(gradient(a, b) == Approx(fd).epsilon(1e-5).margin(1e-9));
    }
}

TEST_CASE("tune_bandwidth in the factor form lands where the Gram form's does", "[learn][loo]") {
  for (const tsm::DmpSet* set : {&tsm::test::paper_dmps(), &noisy_paper_dmps()}) {
    const tsm::NormalizedRollouts r = tsm::normalized_rollouts(*set, 201);
    const tsm::LeaveOneOut gram(*set, r, 5.0, tsm::LeaveOneOut::Form::gram);
    const tsm::LeaveOneOut factor(*set, r, 5.0, tsm::LeaveOneOut::Form::factor);
    tsm::MetricPiece pg = isotropic(1.0, 5.0), pf = pg;
    int evaluations = 0, planned = 0;
    const double cg = tune_bandwidth(gram, pg);
    const double cf = tune_bandwidth(factor, pf, [&](int k, int total) {
      evaluations = k;
      planned = total;
    });
    CHECK(evaluations == planned);
    CHECK(evaluations == 30);
    // The factor form refines to 0.01 in log alpha: its alpha within 1 %, its cost
    // no worse than the Gram form's beyond what that step allows.
    CHECK(std::fabs(std::log(pf.alpha / pg.alpha)) <= 0.01);
    CHECK(cf <= cg * (1 + 1e-4));
  }
}

TEST_CASE("the local-linear leave-one-out gradient matches central differences", "[learn][loo]") {
  for (const tsm::DmpSet* set : {&tsm::test::paper_dmps(), &noisy_paper_dmps()}) {
    const tsm::LeaveOneOut loo(*set, tsm::normalized_rollouts(*set, 201), 5.0, tsm::LeaveOneOut::Form::gram);
    for (double ridge : {0.0, 1e-3, 1.0}) {
      tsm::LooWeighting weighting;
      weighting.kernel = tsm::Kernel::local_linear;
      weighting.ridge = ridge;
      for (const auto& [t0, t1] : {std::pair{0.0, 5.0}, std::pair{3.2, 5.0}}) {
        const tsm::LeaveOneOut::Piece piece = loo.prepare(t0, t1);
        const Eigen::MatrixXd A = full_metric(0.5);
        Eigen::MatrixXd gradient;
        loo.squared_error(piece, A, &gradient, nullptr, false, weighting);
        const double h = 1e-6;
        for (Eigen::Index a = 0; a < 2; ++a)
          for (Eigen::Index b = a; b < 2; ++b) {
            Eigen::MatrixXd up = A, down = A;
            up(a, b) += h;
            down(a, b) -= h;
            if (a != b) up(b, a) += h, down(b, a) -= h;
            const double fd = (loo.squared_error(piece, up, nullptr, nullptr, false, weighting) -
                               loo.squared_error(piece, down, nullptr, nullptr, false, weighting)) /
                              (2 * h);
            const double analytic = a == b ? gradient(a, b) : 2 * gradient(a, b);  // dC = <G, dA>
            INFO("ridge " << ridge << ", piece [" << t0 << ", " << t1 << "], entry " << a << b);
            CHECK(analytic == Approx(fd).epsilon(1e-5).margin(1e-8));
          }
      }
    }
  }
}
