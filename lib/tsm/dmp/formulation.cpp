// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/formulation.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"

namespace tsm {

std::string Formulation::name() const {
  return kind == FormulationKind::linear_phase ? "linear-phase" : "ijspeert2013";
}

FormulationKind Formulation::kind_from_name(const std::string& name) {
  if (name == "linear-phase") return FormulationKind::linear_phase;
  if (name == "ijspeert2013") return FormulationKind::ijspeert2013;
  throw UsageError("unknown DMP formulation \"" + excerpt(name) + "\", expected linear-phase or ijspeert2013");
}

double Formulation::center(int i) const {
  return basis_count == 1 ? 0.5 : static_cast<double>(i) / (basis_count - 1);
}

double Formulation::sigma() const {
  return basis_width * (basis_count == 1 ? 0.5 : 1.0 / (basis_count - 1));
}

void Formulation::basis(double s, Eigen::Ref<Eigen::VectorXd> out) const {
  const int n = basis_count;
  const double spacing = n == 1 ? 1.0 : 1.0 / (n - 1);
  const double sig = sigma();
  const double origin = center(0);
  const int nearest = std::clamp(static_cast<int>(std::lround((s - origin) / spacing)), 0, n - 1);
  const double u = (s - center(nearest)) / sig;
  const double d = spacing / sig;
  const double q = std::exp(-d * d);
  const bool normalized = kind == FormulationKind::ijspeert2013;
  // Normalized activations are computed relative to the nearest one, which keeps
  // them finite however far s lies outside [0, 1].
  const double peak = normalized ? 1.0 : std::exp(-0.5 * u * u);
  out[nearest] = peak;
  double up = std::exp(u * d - 0.5 * d * d);
  double down = std::exp(-u * d - 0.5 * d * d);
  double value = peak;
  for (int i = nearest + 1; i < n; ++i) {
    value *= up;
    up *= q;
    out[i] = value;
  }
  value = peak;
  for (int i = nearest - 1; i >= 0; --i) {
    value *= down;
    down *= q;
    out[i] = value;
  }
  if (normalized) out /= out.sum();
}

double Formulation::gate(double s) const {
  return kind == FormulationKind::ijspeert2013 ? std::exp(-alpha_x * s) : 1.0;
}

double Formulation::amplitude(double start, double goal) const {
  return kind == FormulationKind::ijspeert2013 ? goal - start : 1.0;
}

double unit_start_response(const Formulation& formulation, double s) {
  s = std::clamp(s, 0.0, 1.0);
  const double a = formulation.alpha_z, k = formulation.alpha_z * formulation.beta_z;
  const double disc = a * a - 4 * k;
  if (std::fabs(disc) <= 1e-12 * a * a) {
    const double r = a / 2;
    return (1 + r * s) * std::exp(-r * s);
  }
  if (disc > 0) {
    const double r1 = (-a + std::sqrt(disc)) / 2, r2 = (-a - std::sqrt(disc)) / 2;
    return (r2 * std::exp(r1 * s) - r1 * std::exp(r2 * s)) / (r2 - r1);
  }
  const double sigma = a / 2, omega = std::sqrt(-disc) / 2;
  return std::exp(-sigma * s) * (std::cos(omega * s) + sigma / omega * std::sin(omega * s));
}

}  // namespace tsm
