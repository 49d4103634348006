// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>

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

TEST_CASE("formulation names", "[dmp][basis]") {
  CHECK(tsm::Formulation::kind_from_name("ijspeert2013") == tsm::FormulationKind::ijspeert2013);
  CHECK(tsm::Formulation::kind_from_name("linear-phase") == tsm::FormulationKind::linear_phase);
  CHECK_THROWS_AS(tsm::Formulation::kind_from_name("hoffmann"), tsm::UsageError);
}
