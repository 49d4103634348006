// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <random>

#include "support/paper_fixture.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/metric/leave_one_out.hpp"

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
  // The twin rule written out plainly: in each of 20 equal windows of the nodes, j is
  // a twin of i when their squared distance summed over the window is at most 1e-4
  // of the median over pairs (none when every other one is).
  const std::size_t windows = 20;
  std::vector<std::vector<std::vector<char>>> twin(windows, std::vector<std::vector<char>>(n, std::vector<char>(n, 0)));
  for (std::size_t k = 0; k < windows; ++k) {
    Eigen::MatrixXd d2 = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t node = k * r.nodes / windows; node < (k + 1) * r.nodes / windows; ++node)
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < n; ++j) d2(i, j) += std::pow(r.node_positions(node)(0, i) - r.node_positions(node)(0, j), 2);
    std::vector<double> pairs;
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = i + 1; j < n; ++j) pairs.push_back(d2(i, j));
    std::sort(pairs.begin(), pairs.end());
    const double median = pairs.size() % 2 ? pairs[pairs.size() / 2]
                                           : 0.5 * (pairs[pairs.size() / 2 - 1] + pairs[pairs.size() / 2]);
    for (Eigen::Index i = 0; i < n; ++i) {
      int count = 0;
      for (Eigen::Index j = 0; j < n; ++j) count += (twin[k][i][j] = j != i && d2(i, j) <= 1e-4 * median);
      if (count == n - 1) std::fill(twin[k][i].begin(), twin[k][i].end(), 0);
    }
  }
  double sum = 0;
  int same_h_twins = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    same_h_twins += twin[0][i][(i / 3) * 3 + (i + 1) % 3];  // h-major grid: i's next-v neighbour
    for (std::size_t node = 0; node < r.nodes; ++node) {
      const std::size_t k = node * windows / r.nodes;
      const std::size_t window = (k + 1) * r.nodes / windows <= node ? k + 1 : k;
      Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i || twin[window][i][j]) continue;
        const Eigen::Vector2d d = set.dmps[j].query - set.dmps[i].query;
        w(j) = std::exp(-0.3 * 0.5 * d.squaredNorm());
      }
      w /= w.sum();
      sum += std::pow(r.node_positions(node).row(0).dot(w) - r.node_positions(node)(0, i), 2);
    }
  }
  CHECK(same_h_twins == n);  // at the start y does not depend on v: same-h demonstrations are twins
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
tsm::DmpSet noisy_paper_set(const tsm::Formulation& formulation) {
  tsm::Dataset d = tsm::test::paper_dataset();
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (tsm::Demonstration& demo : d.demos)
    for (Eigen::Index k = 1; k + 1 < demo.trajectory.y.rows(); ++k) demo.trajectory.y(k, 0) += noise(random);
  return tsm::fit_dmp_set(formulation, 1e-9, d);
}

const tsm::DmpSet& noisy_paper_dmps() {
  static const tsm::DmpSet set = noisy_paper_set(tsm::Formulation{});
  return set;
}

Eigen::MatrixXd full_metric(double alpha) {
  Eigen::MatrixXd a(2, 2);
  a << 0.7, 0.2, 0.2, 0.3;
  return alpha * a;
}

// A piece of full_metric(1) at alpha 0.4 with `kernel` (ridge 0.01 when local-linear).
tsm::MetricPiece full_piece(tsm::Kernel kernel, double t_begin, double t_end) {
  tsm::MetricPiece piece;
  piece.t_begin = t_begin;
  piece.t_end = t_end;
  piece.M = full_metric(1.0);
  piece.alpha = 0.4;
  piece.kernel = kernel;
  piece.ridge = kernel == tsm::Kernel::local_linear ? 0.01 : 0.0;
  return piece;
}
}  // namespace

TEST_CASE("the factor form of the leave-one-out agrees with the Gram form", "[learn][loo]") {
  for (const tsm::DmpSet* set : {&tsm::test::paper_dmps(), &noisy_paper_dmps()}) {
    const tsm::NormalizedRollouts r = tsm::normalized_rollouts(*set, 201);
    const tsm::LeaveOneOut gram(*set, r, 5.0, tsm::LeaveOneOut::Form::gram);
    const tsm::LeaveOneOut factor(*set, r, 5.0, tsm::LeaveOneOut::Form::factor);
    CHECK_FALSE(gram.factored());
    CHECK(factor.factored());
    // The last two pieces have 2 and 3 nodes, fewer samples than half the 15
    // demonstrations: the Gram form computes them by the direct form Y^T (Y w).
    for (const auto& [t0, t1] : {std::pair{0.0, 5.0}, std::pair{0.0, 3.0}, std::pair{3.2, 5.0}, std::pair{3.2, 3.23},
                                 std::pair{1.0, 1.05}}) {
      const tsm::LeaveOneOut::Piece pg = gram.prepare(t0, t1), pf = factor.prepare(t0, t1);
      CHECK((pg.direct.size() > 0) == (t1 - t0 < 0.1));
      // The whole axis spans several twin blocks, some sharing a held-out one's twins:
      // the Gram form sums those blocks' matrices (group_grams); the factor form does not.
      if (t0 == 0.0 && t1 == 5.0) {
        CHECK(pg.blocks.size() > 1);
        CHECK_FALSE(pg.group_grams.empty());
        CHECK(pf.group_grams.empty());
      }
      CHECK(pg.samples == pf.samples);
      CHECK(pg.twins == pf.twins);
      // The Gram form's rounding: (w - e)^T G (w - e) loses about eps * max|G| per
      // held-out demonstration when the error is near zero (same-h neighbours before t = 3).
      const double rounding = 1e-13 * static_cast<double>(pg.gram.rows()) * pg.gram.cwiseAbs().maxCoeff();
      for (double alpha : {0.01, 0.3, 3.0, 300.0}) {
        const Eigen::MatrixXd A = full_metric(alpha);
        Eigen::MatrixXd grad_g, grad_f;
        std::vector<double> per_g, per_f;
        const double eg = gram.squared_error(pg, A, &grad_g, &per_g);
        const double ef = factor.squared_error(pf, A, &grad_f, &per_f);
        CHECK(ef == Approx(eg).epsilon(1e-9).margin(rounding));
        CHECK((grad_f - grad_g).norm() <= 1e-8 * grad_g.norm() + 1e-12 * eg + rounding);
        for (std::size_t i = 0; i < per_g.size(); ++i) CHECK(per_f[i] == Approx(per_g[i]).epsilon(1e-8).margin(rounding));
        CHECK(factor.squared_error(pf, A, nullptr, nullptr, true) ==
              Approx(gram.squared_error(pg, A, nullptr, nullptr, true)).epsilon(1e-9).margin(rounding));
      }
    }
  }
}

TEST_CASE("the leave-one-out cost of a metric does not depend on its piece layout", "[learn][loo]") {
  // One piece over [0, 5] and the same piece written three times (cut at 1 and 2.6,
  // neither on a twin window's edge): every node is judged with the same weights and
  // the same twins left out, so the costs must agree to rounding, whatever the kernel
  // and the form. The noiseless paper set has twins before t = 3 only (same h), so
  // its one piece is scored as blocks; the noisy set has a duplicated demonstration
  // (another query, the same trajectory), a twin over the whole axis.
  tsm::DmpSet duplicated = noisy_paper_dmps();
  duplicated.dmps.push_back(duplicated.dmps[4]);
  duplicated.dmps.back().query(1) += 0.5;
  for (const tsm::DmpSet* set : {&tsm::test::paper_dmps(), static_cast<const tsm::DmpSet*>(&duplicated)}) {
    for (const tsm::LeaveOneOut::Form form : {tsm::LeaveOneOut::Form::gram, tsm::LeaveOneOut::Form::factor}) {
      const tsm::LeaveOneOut loo(*set, tsm::normalized_rollouts(*set, 201), 5.0, form);
      for (const tsm::Kernel kernel : {tsm::Kernel::gaussian, tsm::Kernel::local_linear}) {
        const tsm::MetricPiece piece = full_piece(kernel, 0, 5);
        tsm::Metric one, three;
        one.duration = three.duration = 5;
        one.pieces = {piece};
        for (const auto& [t0, t1] : {std::pair{0.0, 1.0}, std::pair{1.0, 2.6}, std::pair{2.6, 5.0}}) {
          tsm::MetricPiece p = piece;
          p.t_begin = t0;
          p.t_end = t1;
          three.pieces.push_back(p);
        }
        const double c1 = loo.cost(one), c3 = loo.cost(three);
        CHECK(c1 > 0);
        CHECK(c3 == Approx(c1).epsilon(1e-12));
      }
      const tsm::LeaveOneOut::Piece early = loo.prepare(0, 1), late = loo.prepare(4.05, 4.2), whole = loo.prepare(0, 5);
      INFO("duplicated set " << (set == &duplicated) << ", late blocks " << late.blocks.size());
      REQUIRE(late.blocks.empty());
      CHECK(late.twins[0].empty());
      if (set == &duplicated) {
        CHECK(late.twins[4] == std::vector<Eigen::Index>{15});
        CHECK(late.twins[15] == std::vector<Eigen::Index>{4});
      } else {
        // Demonstrations 0, 1, 2 are h = 3 at v = 1, 2, 3: twins at the start, not
        // after t = 3 (the DMPs' smoothing of the kink at t = 3 makes the windows just
        // before and after it segments of their own).
        REQUIRE(early.blocks.empty());
        CHECK(early.twins[0] == std::vector<Eigen::Index>{1, 2});
        CHECK(whole.blocks.size() >= 2);
      }
    }
  }
}

TEST_CASE("the factor form's gradient matches central differences", "[learn][loo]") {
  // Every kernel (analytic in both forms); symmetric perturbations of A,
  // dC = <G, dA>: an off-diagonal slope is twice G_ab. The regressions' gradients also
  // agree with the Gram form's.
  const tsm::DmpSet& set = noisy_paper_dmps();
  const tsm::NormalizedRollouts r = tsm::normalized_rollouts(set, 201);
  const tsm::LeaveOneOut loo(set, r, 5.0, tsm::LeaveOneOut::Form::factor);
  const tsm::LeaveOneOut gram(set, r, 5.0, tsm::LeaveOneOut::Form::gram);
  const tsm::LeaveOneOut::Piece piece = loo.prepare(0, 5), gram_piece = gram.prepare(0, 5);
  for (const tsm::Kernel kernel : {tsm::Kernel::gaussian, tsm::Kernel::local_linear, tsm::Kernel::local_quadratic}) {
    REQUIRE(tsm::kernel_type(kernel).analytic_gradient);
    const tsm::LooWeighting weighting{kernel, tsm::kernel_type(kernel).ridge ? 0.01 : 0.0, std::nullopt};
    for (const double alpha : {0.5, 20.0}) {
      const Eigen::MatrixXd A = full_metric(alpha);
      Eigen::MatrixXd gradient, gram_gradient;
      loo.squared_error(piece, A, &gradient, nullptr, false, weighting);
      gram.squared_error(gram_piece, A, &gram_gradient, nullptr, false, weighting);
      INFO("kernel " << tsm::kernel_name(kernel) << ", alpha " << alpha);
      CHECK((gradient - gram_gradient).norm() <= 1e-7 * gram_gradient.norm());
      // The quadratic fit's solve (six regressors, a few neighbours at alpha 20) rounds
      // more: at steps of 1e-6 its differences carry noise of 1e-5 of the slope, at
      // 1e-5 they agree with the analytic gradient to 1e-6 (and at 1e-4 to 5e-6, the
      // differences' own truncation).
      const double h = (kernel == tsm::Kernel::local_quadratic ? 1e-5 : 1e-6) * alpha;
      for (Eigen::Index a = 0; a < 2; ++a)
        for (Eigen::Index b = a; b < 2; ++b) {
          Eigen::MatrixXd up = A, down = A;
          up(a, b) += h;
          down(a, b) -= h;
          if (a != b) {
            up(b, a) += h;
            down(b, a) -= h;
          }
          const double fd = (loo.squared_error(piece, up, nullptr, nullptr, false, weighting) -
                             loo.squared_error(piece, down, nullptr, nullptr, false, weighting)) /
                            (2 * h);
          INFO("entry " << a << b << ", gradient norm " << gradient.norm());
          CHECK((a == b ? gradient(a, b) : 2 * gradient(a, b)) == Approx(fd).epsilon(1e-5).margin(1e-8 * gradient.norm()));
        }
    }
  }
}

TEST_CASE("tune_bandwidth in the factor form lands where the Gram form's does", "[learn][loo]") {
  // With 50 basis functions. With the default 100 the noisy set's cost has a dip at
  // alpha 10^1.25 (in units of the median distance) only 0.16 % below the
  // nearest-neighbour plateau that starts at 10^2, narrower than the factor form's
  // one-point-a-decade scan can see: there it stops on the plateau, 0.16 % above.
  tsm::Formulation fifty;
  fifty.basis_count = 50;
  static const tsm::DmpSet plain = tsm::fit_dmp_set(fifty, 1e-9, tsm::test::paper_dataset());
  static const tsm::DmpSet noisy = noisy_paper_set(fifty);
  for (const tsm::DmpSet* set : {&plain, &noisy}) {
    const tsm::NormalizedRollouts r = tsm::normalized_rollouts(*set, 201);
    const tsm::LeaveOneOut gram(*set, r, 5.0, tsm::LeaveOneOut::Form::gram);
    const tsm::LeaveOneOut factor(*set, r, 5.0, tsm::LeaveOneOut::Form::factor);
    tsm::MetricPiece pg = isotropic(1.0, 5.0), pf = pg;
    int evaluations = 0, planned = 0;
    const double cg = tune_bandwidth(gram, pg);
    double lowest = INFINITY, lowest_alpha = 0;
    const double cf = tune_bandwidth(factor, pf, [&](const tsm::BandwidthEvaluation& e) {
      evaluations = e.evaluation;
      planned = e.planned;
      if (e.cost < lowest) {
        lowest = e.cost;
        lowest_alpha = e.alpha;
      }
    });
    // What each evaluation reports is what the search chose from: its lowest is the
    // cost returned, at the alpha set.
    CHECK(lowest == cf);
    CHECK(lowest_alpha == Approx(pf.alpha).epsilon(1e-12));
    // One point a decade (15), then at most 13 of Brent's steps.
    CHECK(planned == 28);
    CHECK(evaluations <= planned);
    CHECK(evaluations >= 18);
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

TEST_CASE("a demonstration its neighbours reproduce exactly has error 0, not a negative rounding", "[learn][loo]") {
  // (7, 2) is the centre of the paper grid: symmetric weights reproduce anything
  // bilinear there, so its error is 0 up to rounding, which (w - e)^T G (w - e) can
  // make negative; the square root of the report must never see that (it was NaN).
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::LeaveOneOut loo(set, tsm::normalized_rollouts(set, 201), 5.0, tsm::LeaveOneOut::Form::gram);
  for (double alpha : {0.01, 0.5, 3.0}) {
    tsm::Metric m;
    m.query_names = {"h", "v"};
    m.duration = 5;
    m.pieces = {isotropic(alpha, 5.0)};
    m.pieces[0].M << 0.2, 0, 0, 0.8;  // h spacing 2, v spacing 1: the same weight per grid step
    const std::vector<double> rmse = loo.demo_rmse(m);
    for (double e : rmse) CHECK((std::isfinite(e) && e >= 0));
    CHECK(rmse[7] < 1e-6);
  }
}

TEST_CASE("per-node leave-one-out errors sum to the piece's and match a one-node piece each", "[learn][loo]") {
  // The weights do not depend on the node, so the squared error of a piece is the sum
  // of its nodes' errors, each node with its own twin segment's twins; the paper set's
  // piece over [0.5, 4.5] spans several twin segments (blocks), which must not change
  // that. Each node's error is also what a piece over that node alone scores.
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  for (const tsm::LeaveOneOut::Form form : {tsm::LeaveOneOut::Form::gram, tsm::LeaveOneOut::Form::factor}) {
    const tsm::LeaveOneOut loo(set, tsm::normalized_rollouts(set, 201), 5.0, form);
    for (const tsm::Kernel kernel : {tsm::Kernel::gaussian, tsm::Kernel::local_linear}) {
      const tsm::MetricPiece piece = full_piece(kernel, 0.5, 4.5);
      const tsm::LeaveOneOut::Piece data = loo.prepare(piece.t_begin, piece.t_end);
      REQUIRE(data.blocks.size() >= 2);
      const double whole = loo.squared_error(data, piece.alpha * piece.M, nullptr, nullptr, false,
                                             tsm::LooWeighting::of(piece));
      const auto nodes = loo.node_errors(piece, piece.t_begin, piece.t_end);
      REQUIRE(nodes.size() == 161);  // 0.5 to 4.5 s on the 25 ms grid of 201 nodes
      CHECK(nodes.front().first == Approx(0.5));
      CHECK(nodes.back().first == Approx(4.5));
      double sum = 0;
      for (const auto& [t, e] : nodes) {
        CHECK(e >= 0);
        sum += e;
      }
      CHECK(sum == Approx(whole).epsilon(1e-10));
      for (std::size_t j : {std::size_t{0}, std::size_t{40}, std::size_t{100}, std::size_t{160}}) {
        const double t = nodes[j].first;
        const tsm::LeaveOneOut::Piece one = loo.prepare(t, t);
        CHECK(one.nodes == 1);
        CHECK(nodes[j].second == Approx(loo.squared_error(one, piece.alpha * piece.M, nullptr, nullptr, false,
                                                          tsm::LooWeighting::of(piece)))
                                     .epsilon(1e-10));
      }
    }
  }
}

TEST_CASE("local-quadratic: exact on the paper task's bilinear reach, one cost in both forms, a gradient by "
          "differences in the analytic kernels' convention",
          "[learn][loo][local-quadratic]") {
  const tsm::DmpSet& set = tsm::test::paper_dmps();
  const tsm::NormalizedRollouts r = tsm::normalized_rollouts(set, 201);
  const tsm::LeaveOneOut gram(set, r, 5.0, tsm::LeaveOneOut::Form::gram);
  const tsm::LeaveOneOut factor(set, r, 5.0, tsm::LeaveOneOut::Form::factor);
  const Eigen::MatrixXd A = full_metric(0.5);
  tsm::LooWeighting quadratic, linear;
  quadratic.kernel = tsm::Kernel::local_quadratic;
  quadratic.ridge = 1e-6;
  linear.kernel = tsm::Kernel::local_linear;
  linear.ridge = 1e-6;
  // After t = 3, y = h exp(-(t - 1)^2 / 1.2) + 0.1 h v (t - 3): bilinear in the query,
  // which the quadratic fit reproduces (to the DMPs' own error) and the linear one cannot.
  const tsm::LeaveOneOut::Piece reach = gram.prepare(3.2, 5.0);
  const double lq = gram.squared_error(reach, A, nullptr, nullptr, false, quadratic);
  const double ll = gram.squared_error(reach, A, nullptr, nullptr, false, linear);
  CHECK(lq < 1e-3 * ll);
  CHECK(factor.squared_error(factor.prepare(3.2, 5.0), A, nullptr, nullptr, false, quadratic) ==
        Approx(lq).epsilon(1e-6).margin(1e-12));
  // dC = <G, dA> along a random symmetric direction, for the local-quadratic gradient
  // as for the local-linear one (both analytic), with and without a ridge.
  const tsm::LeaveOneOut::Piece whole = gram.prepare(0.0, 5.0);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0, 1);
  Eigen::Matrix2d B;
  B << n(rng), n(rng), 0, n(rng);
  B(1, 0) = B(0, 1);
  tsm::LooWeighting ridged = quadratic;
  ridged.ridge = 1;
  for (const tsm::LooWeighting& w : {quadratic, linear, ridged}) {
    Eigen::MatrixXd gradient;
    gram.squared_error(whole, A, &gradient, nullptr, false, w);
    const double t = 1e-5;
    const double fd = (gram.squared_error(whole, A + t * B, nullptr, nullptr, false, w) -
                       gram.squared_error(whole, A - t * B, nullptr, nullptr, false, w)) /
                      (2 * t);
    INFO(tsm::kernel_name(w.kernel));
    CHECK((gradient.array() * B.array()).sum() == Approx(fd).epsilon(1e-4).margin(1e-9));
  }
}

TEST_CASE("several candidates scored and tuned together get what each gets alone, to the bit", "[learn][loo]") {
  // squared_errors and tune_bandwidths share the distances, the Gaussian weights and
  // (per kernel) the regression's sums across candidates; each candidate's numbers
  // must be those of its own squared_error and tune_bandwidth, in both forms, with
  // and without a cutoff.
  const tsm::DmpSet& set = noisy_paper_dmps();
  const tsm::NormalizedRollouts r = tsm::normalized_rollouts(set, 201);
  for (const tsm::LeaveOneOut::Form form : {tsm::LeaveOneOut::Form::gram, tsm::LeaveOneOut::Form::factor}) {
    const tsm::LeaveOneOut loo(set, r, 5.0, form);
    for (const std::optional<double> rho : {std::optional<double>(), std::optional<double>(1.5)}) {
      std::vector<tsm::MetricPiece> pieces;
      for (const auto& [kernel, ridge] : {std::pair{tsm::Kernel::gaussian, 0.0}, {tsm::Kernel::local_linear, 1e-4},
                                          {tsm::Kernel::local_linear, 1.0}, {tsm::Kernel::local_quadratic, 1e-4},
                                          {tsm::Kernel::local_linear, 100.0}, {tsm::Kernel::local_quadratic, 0.01}}) {
        tsm::MetricPiece p = full_piece(kernel, 0, 5);
        p.ridge = ridge;
        p.rho = rho;
        pieces.push_back(p);
      }
      const tsm::LeaveOneOut::Piece data = loo.prepare(0, 5);
      std::vector<tsm::LooWeighting> weightings;
      for (const tsm::MetricPiece& p : pieces) weightings.push_back(tsm::LooWeighting::of(p));
      const Eigen::MatrixXd A = full_metric(3.0);
      std::vector<double> together;
      loo.squared_errors(data, A, weightings, together);
      REQUIRE(together.size() == pieces.size());
      for (bool coarse : {true, false}) {
        std::vector<tsm::MetricPiece> tuned = pieces;
        const std::vector<double> costs = tsm::tune_bandwidths(loo, data, tuned, coarse);
        for (std::size_t c = 0; c < pieces.size(); ++c) {
          INFO("form " << (form == tsm::LeaveOneOut::Form::gram ? "gram" : "factor") << ", rho " << rho.has_value()
                       << ", candidate " << c << ", coarse " << coarse);
          CHECK(together[c] == loo.squared_error(data, A, nullptr, nullptr, false, weightings[c]));
          tsm::MetricPiece alone = pieces[c];
          const double cost = tsm::tune_bandwidth(loo, data, alone, {}, coarse);
          CHECK(costs[c] == cost);
          CHECK(tuned[c].alpha == alone.alpha);
        }
      }
      // The candidates differ: a shared buffer left over from the one before would show.
      CHECK(together[0] != together[1]);
      CHECK(together[1] != together[2]);
      CHECK(together[3] != together[5]);
    }
  }
}
