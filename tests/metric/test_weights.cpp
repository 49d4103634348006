// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "support/alloc_counter.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/metric/weights.hpp"

namespace {
tsm::MetricPiece random_piece(std::mt19937_64& rng, int q) {
  std::normal_distribution<double> n(0, 1);
  Eigen::MatrixXd z = Eigen::MatrixXd::NullaryExpr(q, q, [&] { return n(rng); });
  tsm::MetricPiece p;
  tsm::normalize_piece(z * z.transpose(), 0.3, p);
  return p;
}
}  // namespace

TEST_CASE("kernel weights equal eq. 2 written out", "[metric][weights]") {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const int q = 1 + trial % 4, demos = 2 + trial % 9;
    const tsm::MetricPiece piece = random_piece(rng, q);
    const Eigen::MatrixXd queries = Eigen::MatrixXd::NullaryExpr(q, demos, [&] { return 2 * n(rng); });
    const Eigen::VectorXd query = Eigen::VectorXd::NullaryExpr(q, [&] { return n(rng); });
    tsm::KernelWeights kernel(queries);
    Eigen::VectorXd w(demos);
    kernel.compute(piece, query, w);
    // Plain: s_i = exp(-alpha sum_ab (q - q_i)_a M_ab (q - q_i)_b), divided by the sum.
    std::vector<double> s(static_cast<std::size_t>(demos));
    double total = 0;
    for (int i = 0; i < demos; ++i) {
      double d2 = 0;
      for (int a = 0; a < q; ++a)
        for (int b = 0; b < q; ++b) d2 += (query(a) - queries(a, i)) * piece.M(a, b) * (query(b) - queries(b, i));
      s[static_cast<std::size_t>(i)] = std::exp(-piece.alpha * d2);
      total += s[static_cast<std::size_t>(i)];
    }
    for (int i = 0; i < demos; ++i) REQUIRE(w(i) == Approx(s[static_cast<std::size_t>(i)] / total).margin(1e-12));
  }
}

TEST_CASE("a query far from every demonstration gives finite weights dominated by the nearest", "[metric][weights]") {
  Eigen::MatrixXd queries(2, 3);
  queries << 0, 1, 3, 0, 0, 0;
  tsm::MetricPiece piece;
  piece.M = Eigen::Matrix2d::Identity() / 2;
  piece.alpha = 1;
  tsm::KernelWeights kernel(queries);
  Eigen::VectorXd w(3);
  kernel.compute(piece, Eigen::Vector2d(1003, 0), w);  // exp(-~5e5) underflows without log-sum-exp
  CHECK(w.allFinite());
  CHECK(w(2) == Approx(1.0));
  CHECK(w.sum() == Approx(1.0));
}

TEST_CASE("the cutoff zeroes distant demonstrations but never the nearest", "[metric][weights]") {
  Eigen::MatrixXd queries(1, 4);
  queries << 0, 1, 2, 10;
  tsm::MetricPiece piece;
  piece.M = Eigen::MatrixXd::Identity(1, 1);
  piece.alpha = 0.01;
  piece.rho = 1.0;  // d^2 = 0.25, 0.25, 2.25, 90.25 at q = 0.5: mean 23.25
  tsm::KernelWeights kernel(queries);
  Eigen::VectorXd w(4);
  kernel.compute(piece, Eigen::VectorXd::Constant(1, 0.5), w);
  CHECK(w(3) == 0.0);
  CHECK(w(2) > 0.0);
  piece.rho = 1e-9;  // everything beyond the limit: the nearest keeps all the weight
  kernel.compute(piece, Eigen::VectorXd::Constant(1, 0.4), w);
  CHECK(w(0) == 1.0);
  CHECK(w.sum() == 1.0);
  piece.rho.reset();
  piece.alpha = 0;  // uniform
  kernel.compute(piece, Eigen::VectorXd::Constant(1, 7), w);
  CHECK((w.array() == 0.25).all());
}

TEST_CASE("computing weights allocates nothing, whatever the kernel", "[metric][weights][alloc]") {
  TSM_REQUIRE_ALLOCATION_COUNTING();
  std::mt19937_64 rng(3);
  tsm::MetricPiece piece = random_piece(rng, 3);
  const Eigen::MatrixXd queries = Eigen::MatrixXd::Random(3, 100);
  tsm::KernelWeights kernel(queries);
  Eigen::VectorXd w(100);
  const Eigen::Vector3d q(0.1, 0.2, 0.3);
  for (const tsm::KernelType& type : tsm::kernel_types()) {
    piece.kernel = type.kernel;
    piece.ridge = type.ridge ? 0.01 : 0.0;
    CHECK(tsm::test::allocations_during([&] {
            for (int r = 0; r < 100; ++r) kernel.compute(piece, q, w);
          }) == 0);
  }
}

namespace {
// The local-regression weights by a second, plain route: weighted least squares on the
// raw query differences e = q_i - q, regressors X = [1, e^T] (and, `quadratic`, the
// products e_a e_b for a <= b), through a QR of sqrt(K) X; the weights are the first row
// of (X^T K X)^-1 X^T K. Without a ridge, the whitening changes the regressors' basis,
// not the fit.
Eigen::VectorXd plain_local_regression(const tsm::MetricPiece& p, const Eigen::MatrixXd& queries,
                                       const Eigen::VectorXd& q, bool quadratic) {
  const Eigen::Index n = queries.cols(), d = queries.rows();
  const Eigen::Index cols = 1 + d + (quadratic ? d * (d + 1) / 2 : 0);
  Eigen::VectorXd k(n);
  Eigen::MatrixXd x(n, cols);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::VectorXd e = queries.col(i) - q;
    k(i) = std::exp(-p.alpha * e.dot(p.M * e));
    Eigen::Index c = 0;
    x(i, c++) = 1;
    for (Eigen::Index a = 0; a < d; ++a) x(i, c++) = e(a);
    for (Eigen::Index a = 0; quadratic && a < d; ++a)
      for (Eigen::Index b = a; b < d; ++b) x(i, c++) = e(a) * e(b);
  }
  const Eigen::MatrixXd sx = k.cwiseSqrt().asDiagonal() * x;
  const Eigen::MatrixXd pinv = sx.colPivHouseholderQr().solve(Eigen::MatrixXd(k.cwiseSqrt().asDiagonal()));
  return pinv.row(0).transpose();
}
}  // namespace

namespace {
// The local regression of `kernel` (quadratic or not) against plain_local_regression at
// queries partly outside the demonstrations' box, and its exact reproduction of
// y = 0.5 + a^T q (+ q^T B q for the quadratic), which the Gaussian blend is biased on.
void check_local_regression(tsm::Kernel kernel_kind, bool quadratic, std::uint64_t seed, Eigen::Index n,
                            double reach, double tolerance) {
  std::mt19937_64 rng(seed);
  for (int q : {1, 2, 3}) {
    tsm::MetricPiece piece = random_piece(rng, q);
    piece.kernel = kernel_kind;
    piece.ridge = 0;
    const Eigen::MatrixXd queries = Eigen::MatrixXd::Random(q, n);
    tsm::KernelWeights kernel(queries);
    Eigen::VectorXd w(n), y(n);
    const Eigen::VectorXd a = Eigen::VectorXd::Random(q);
    const Eigen::MatrixXd b = quadratic ? Eigen::MatrixXd(Eigen::MatrixXd::Random(q, q)) : Eigen::MatrixXd::Zero(q, q);
    auto f = [&](const Eigen::VectorXd& x) { return 0.5 + a.dot(x) + x.dot(b * x); };
    for (Eigen::Index i = 0; i < n; ++i) y(i) = f(queries.col(i));
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd query = reach * Eigen::VectorXd::Random(q);
      kernel.compute(piece, query, w);
      CHECK_FALSE(kernel.fell_back());
      CHECK(w.sum() == Approx(1).epsilon(tolerance));
      CHECK((w - plain_local_regression(piece, queries, query, quadratic)).norm() <= 1e3 * tolerance * w.norm());
      CHECK(w.dot(y) == Approx(f(query)).epsilon(1e2 * tolerance).margin(tolerance));
    }
  }
}
}  // namespace

TEST_CASE("local-linear weights are weighted least squares and reproduce linear functions", "[metric][weights]") {
  check_local_regression(tsm::Kernel::local_linear, false, 5, 40, 1.3, 1e-11);
}

TEST_CASE("local-linear weights agree with least squares on both sides of the Cholesky path's rank proof",
          "[metric][weights]") {
  // Demonstrations on the diagonal of the plane, moved off it by `spread`: from well conditioned
  // (the Cholesky factor proves full rank) to nearly singular (det S' below 1e-12 m^m:
  // the pseudo-inverse, at 3e-6), the weights stay the weighted least squares fit.
  std::mt19937_64 rng(17);
  tsm::MetricPiece piece = random_piece(rng, 2);
  piece.kernel = tsm::Kernel::local_linear;
  piece.ridge = 0;
  piece.M = Eigen::Matrix2d::Identity() / 2;
  piece.alpha = 1;
  for (double spread : {0.3, 1e-2, 1e-4, 1e-5, 3e-6}) {
    Eigen::MatrixXd queries(2, 12);
    for (Eigen::Index i = 0; i < 12; ++i)
      queries.col(i) << -1 + 2.0 * static_cast<double>(i) / 11, -1 + 2.0 * static_cast<double>(i) / 11 + spread * ((i % 3) - 1.0);
    tsm::KernelWeights kernel(queries);
    Eigen::VectorXd w(12);
    const Eigen::Vector2d q(0.1, 0.1);
    kernel.compute(piece, q, w);
    CHECK_FALSE(kernel.fell_back());
    const Eigen::VectorXd plain = plain_local_regression(piece, queries, q, false);
    INFO("spread " << spread);
    CHECK((w - plain).norm() <= 1e-5 * plain.norm());  // 4.5e-7 at the last, det S' 2.0e-11
  }
}

TEST_CASE("a large ridge gives the Gaussian weights; a singular system is said", "[metric][weights]") {
  std::mt19937_64 rng(9);
  tsm::MetricPiece gaussian = random_piece(rng, 2);
  tsm::MetricPiece local = gaussian;
  local.kernel = tsm::Kernel::local_linear;
  local.ridge = 1e12;
  const Eigen::MatrixXd queries = Eigen::MatrixXd::Random(2, 20);
  tsm::KernelWeights kernel(queries);
  Eigen::VectorXd wg(20), wl(20);
  const Eigen::Vector2d q(0.2, -0.4);
  kernel.compute(gaussian, q, wg);
  kernel.compute(local, q, wl);
  CHECK((wl - wg).cwiseAbs().maxCoeff() <= 1e-9);
  // Two demonstrations cannot fit a plane in 2-D without a ridge.
  const Eigen::MatrixXd two = (Eigen::MatrixXd(2, 2) << 0, 1, 0, 1).finished();
  tsm::KernelWeights pair(two);
  Eigen::VectorXd w2(2);
  local.ridge = 0;
  pair.compute(local, q, w2);
  CHECK(pair.fell_back());
  CHECK(pair.fallbacks() == 1);
  CHECK(w2.sum() == Approx(1));  // the minimum-norm fit along the line through the two
}

TEST_CASE("local-quadratic weights are weighted least squares and reproduce quadratic functions",
          "[metric][weights][local-quadratic]") {
  check_local_regression(tsm::Kernel::local_quadratic, true, 11, 60, 1.2, 1e-10);
}

TEST_CASE("local-quadratic: a large ridge leaves the Gaussian blend, too few demonstrations are said",
          "[metric][weights][local-quadratic]") {
  std::mt19937_64 rng(12);
  tsm::MetricPiece piece = random_piece(rng, 2);
  const Eigen::MatrixXd queries = Eigen::MatrixXd::Random(2, 30);
  tsm::KernelWeights kernel(queries);
  Eigen::VectorXd gaussian(30), w(30);
  const Eigen::Vector2d query(0.2, -0.1);
  kernel.compute(piece, query, gaussian);
  piece.kernel = tsm::Kernel::local_quadratic;
  piece.ridge = 1e12;
  kernel.compute(piece, query, w);
  CHECK((w - gaussian).cwiseAbs().maxCoeff() < 1e-9);
  // Five demonstrations for six regressors, no ridge: the minimum-norm fit, said.
  tsm::KernelWeights five(queries.leftCols(5));
  Eigen::VectorXd w5(5);
  piece.ridge = 0;
  five.compute(piece, query, w5);
  CHECK(five.fell_back());
  CHECK(w5.allFinite());
}

TEST_CASE("local-quadratic with a ridge is the whitened ridge fit, whatever the whitening's rotation",
          "[metric][weights][local-quadratic]") {
  // The header's fit written out: u = T^T e with T = A^(1/2) (symmetric root), regressors
  // [1, u, u_a^2, sqrt(2) u_a u_b (a < b)] (so that the penalty on their coefficients is
  // ||b||^2 + ||C||_F^2), weights e1^T (X^T K X + lambda diag(0, I))^-1 X^T K by a
  // dense solve. Then the same queries turned by an orthogonal Q (q -> Q q, M -> Q M Q^T):
  // the same weights.
  std::mt19937_64 rng(21);
  for (int q : {2, 3}) {
    tsm::MetricPiece piece = random_piece(rng, q);
    piece.kernel = tsm::Kernel::local_quadratic;
    const Eigen::Index n = 25;
    const Eigen::MatrixXd queries = Eigen::MatrixXd::Random(q, n);
    const Eigen::VectorXd query = 0.3 * Eigen::VectorXd::Random(q);
    const Eigen::MatrixXd A = piece.alpha * piece.M;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> split(A);
    const Eigen::MatrixXd root = split.eigenvectors() * split.eigenvalues().cwiseSqrt().asDiagonal() *
                                 split.eigenvectors().transpose();
    const Eigen::Index p = 1 + q + q * (q + 1) / 2;
    for (double ridge : {1e-3, 0.1, 10.0}) {
      piece.ridge = ridge;
      Eigen::MatrixXd x(n, p);
      Eigen::VectorXd k(n);
      for (Eigen::Index j = 0; j < n; ++j) {
        const Eigen::VectorXd e = queries.col(j) - query;
        k(j) = std::exp(-e.dot(A * e));
        const Eigen::VectorXd u = root * e;
        Eigen::Index c = 0;
        x(j, c++) = 1;
        for (Eigen::Index a = 0; a < q; ++a) x(j, c++) = u(a);
        for (Eigen::Index a = 0; a < q; ++a)
          for (Eigen::Index b = a; b < q; ++b) x(j, c++) = (a == b ? 1.0 : std::sqrt(2.0)) * u(a) * u(b);
      }
      Eigen::MatrixXd system = x.transpose() * k.asDiagonal() * x;
      system.diagonal().tail(p - 1).array() += ridge * k.sum();  // the kernel normalized to sum 1
      const Eigen::MatrixXd solved = system.ldlt().solve(Eigen::MatrixXd(x.transpose() * k.asDiagonal()));
      Eigen::VectorXd expected = solved.row(0).transpose();
      expected /= expected.sum();
      tsm::KernelWeights kernel(queries);
      Eigen::VectorXd w(n);
      kernel.compute(piece, query, w);
      INFO("q " << q << ", ridge " << ridge);
      CHECK((w - expected).norm() <= 1e-10 * expected.norm());
      // Turned by Q (from the QR of a random matrix).
      const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(Eigen::MatrixXd::Random(q, q)).householderQ();
      tsm::MetricPiece turned = piece;
      turned.M = Q * piece.M * Q.transpose();
      tsm::KernelWeights turned_kernel(Q * queries);
      Eigen::VectorXd wt(n);
      turned_kernel.compute(turned, Q * query, wt);
      CHECK((wt - w).norm() <= 1e-10 * w.norm());
    }
  }
}
