// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "tsm/dmp/formulation.hpp"
#include "tsm/base/errors.hpp"

TEST_CASE("the basis recurrence equals the Gaussians written out", "[dmp][basis]") {
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    for (int count : {1, 2, 7, 25, 50, 200}) {
      for (double width : {0.5, 1.0, 2.0}) {
        tsm::Formulation f;
        f.kind = kind;
        f.basis_count = count;
        f.basis_width = width;
        Eigen::VectorXd psi(count), direct(count);
        for (double s = -0.4; s <= 1.4; s += 0.0137) {
          f.basis(s, psi);
          const double sigma = width * (count == 1 ? 0.5 : 1.0 / (count - 1));
          Eigen::VectorXd exponent(count);
          for (int i = 0; i < count; ++i) {
            const double c = count == 1 ? 0.5 : static_cast<double>(i) / (count - 1);
            exponent(i) = -(s - c) * (s - c) / (2 * sigma * sigma);
          }
          if (kind == tsm::FormulationKind::ijspeert2013) {
            // Normalized: shift by the largest exponent so that nothing underflows.
            direct = (exponent.array() - exponent.maxCoeff()).exp().matrix();
            direct /= direct.sum();
          } else {
            direct = exponent.array().exp().matrix();
          }
          for (int i = 0; i < count; ++i) REQUIRE(psi(i) == Approx(direct(i)).margin(1e-12).epsilon(1e-11));
        }
      }
    }
  }
}

TEST_CASE("normalized activations stay finite far outside the movement", "[dmp][basis]") {
  tsm::Formulation f;
  f.kind = tsm::FormulationKind::ijspeert2013;
  Eigen::VectorXd psi(f.basis_count);
  f.basis(40.0, psi);
  CHECK(psi.allFinite());
  CHECK(psi(f.basis_count - 1) == Approx(1.0));
  f.kind = tsm::FormulationKind::linear_phase;
  f.basis(40.0, psi);
  CHECK(psi.allFinite());
  CHECK(psi.maxCoeff() == 0.0);  // the unnormalized forcing has faded out
}

TEST_CASE("the activations stay finite and sensible for any s, however large", "[dmp][basis]") {
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    tsm::Formulation f;
    f.kind = kind;
    f.basis_count = 25;
    Eigen::VectorXd psi(f.basis_count);
    for (double s : {-1e300, -1e6, 1e6, 1e300}) {
      INFO(f.name() << " s " << s);
      f.basis(s, psi);
      CHECK(psi.allFinite());
      CHECK(psi.minCoeff() >= 0.0);
      // The normalized activations put everything on the nearest end.
      if (kind == tsm::FormulationKind::ijspeert2013) CHECK(psi(s < 0 ? 0 : f.basis_count - 1) == 1.0);
    }
  }
}

TEST_CASE("the Gram matrix from its two bands equals Phi^T Phi summed sample by sample", "[dmp][basis]") {
  // The fit's normal equations: the closed form psi_i psi_j = exp(-(i-j)^2 d^2 / 4) x
  // (a Gaussian centred halfway) against the plain sum over samples, with a random
  // positive factor per sample (the gate and the normalization are such factors) and
  // a non-uniform grid. Both are sums of positive terms, so each entry is accurate to
  // about (samples) x epsilon relative: 1e-11 is a bound, not a fit to the result.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  for (const auto kind : {tsm::FormulationKind::linear_phase, tsm::FormulationKind::ijspeert2013}) {
    for (int count : {1, 2, 7, 25, 200}) {
      for (double width : {0.5, 1.0, 2.0}) {
        tsm::Formulation f;
        f.kind = kind;
        f.basis_count = count;
        f.basis_width = width;
        const tsm::BasisFunctions basis(f);
        Eigen::MatrixXd direct = Eigen::MatrixXd::Zero(count, count);
        Eigen::VectorXd diagonal = Eigen::VectorXd::Zero(count), sub = Eigen::VectorXd::Zero(std::max(count - 1, 0));
        Eigen::VectorXd psi(count);
        for (int k = 0; k < 700; ++k) {
          const double s = std::pow(unit(rng), 1.3);
          basis.evaluate(s, psi);
          psi *= 0.5 + unit(rng);
          direct += psi * psi.transpose();
          diagonal.array() += psi.array().square();
          for (int i = 0; i + 1 < count; ++i) sub(i) += psi(i + 1) * psi(i);
        }
        Eigen::MatrixXd banded;
        basis.gram_from_bands(diagonal, sub, banded);
        INFO(f.name() << ", " << count << " bases, width " << width);
        double worst = 0;
        for (int i = 0; i < count; ++i)
          for (int j = 0; j < count; ++j) {
            REQUIRE(banded(i, j) == banded(j, i));
            worst = std::max(worst, std::fabs(banded(i, j) - direct(i, j)) /
                                        std::max(direct(i, j), std::numeric_limits<double>::min()));
          }
        CHECK(worst <= 1e-11);
      }
    }
  }
}

TEST_CASE("formulation names", "[dmp][basis]") {
  CHECK(tsm::Formulation::kind_from_name("ijspeert2013") == tsm::FormulationKind::ijspeert2013);
  CHECK(tsm::Formulation::kind_from_name("linear-phase") == tsm::FormulationKind::linear_phase);
  CHECK_THROWS_AS(tsm::Formulation::kind_from_name("hoffmann"), tsm::UsageError);
}
