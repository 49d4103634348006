// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/formulation.hpp"

#include <algorithm>
#include <cmath>

#include "tsm/base/errors.hpp"

namespace tsm {

std::string Formulation::name() const { return formulation_names.name(kind); }

FormulationKind Formulation::kind_from_name(const std::string& name) {
  if (const std::optional<FormulationKind> kind = formulation_names.find(name)) return *kind;
  throw UsageError("unknown DMP formulation \"" + excerpt(name) + "\", expected " + formulation_names.list());
}

double Formulation::center(int i) const {
  return basis_count == 1 ? 0.5 : static_cast<double>(i) / (basis_count - 1);
}

double Formulation::sigma() const {
  return basis_width * (basis_count == 1 ? 0.5 : 1.0 / (basis_count - 1));
}

void Formulation::basis(double s, Eigen::Ref<Eigen::VectorXd> out) const { BasisFunctions(*this).evaluate(s, out); }

BasisFunctions::BasisFunctions(const Formulation& f)
    : n_(f.basis_count), normalized_(f.kind == FormulationKind::ijspeert2013) {
  origin_ = f.center(0);
  spacing_ = n_ == 1 ? 1.0 : 1.0 / (n_ - 1);
  inv_spacing_ = 1.0 / spacing_;
  const double sigma = f.sigma();
  inv_sigma_ = 1.0 / sigma;
  d_ = spacing_ / sigma;
  half_d2_ = 0.5 * d_ * d_;
  q_ = std::exp(-d_ * d_);
  q2_ = q_ * q_;
  q3_ = q2_ * q_;
  q4_ = q2_ * q2_;
}

void BasisFunctions::evaluate(double s, double* out) const {
  const int n = n_;
  // The nearest centre, clamped in floating point first (s may be huge, or NaN).
  const double position = std::floor((s - origin_) * inv_spacing_ + 0.5);
  const int nearest = position >= n - 1 ? n - 1 : (position >= 0 ? static_cast<int>(position) : 0);
  const double u = (s - (origin_ + nearest * spacing_)) * inv_sigma_;
  const double peak = normalized_ ? 1.0 : std::exp(-0.5 * u * u);
  out[nearest] = peak;
  // Upwards r_0 = exp(u d - d^2/2), downwards exp(-u d - d^2/2).
  auto walk = [&](double r, int count, int step, double* at) {
    if (count <= 0) return;
    double a = peak * r;       // psi at offset 1
    double b = a * r * q_;     // offset 2
    double ra = r * r * q3_;   // r_1 r_2: offset 1 -> 3
    double rb = ra * q2_;      // r_2 r_3: offset 2 -> 4
    int m = 1;
    for (; m + 1 <= count; m += 2) {
      at[m * step] = a;
      at[(m + 1) * step] = b;
      a *= ra;
      b *= rb;
      ra *= q4_;
      rb *= q4_;
    }
    if (m <= count) at[m * step] = a;
  };
  walk(std::exp(u * d_ - half_d2_), n - 1 - nearest, 1, out + nearest);
  walk(std::exp(-u * d_ - half_d2_), nearest, -1, out + nearest);
  if (normalized_) {
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += out[i];
    const double inv = 1.0 / sum;
    for (int i = 0; i < n; ++i) out[i] *= inv;
  }
}

void BasisFunctions::gram_from_bands(const Eigen::VectorXd& diagonal, const Eigen::VectorXd& sub,
                                     Eigen::MatrixXd& gram) const {
  const int n = n_;
  gram.resize(n, n);
  // factor(delta) = exp(-(delta^2 - delta mod 2) d^2 / 4): q^(k^2) or q^(k(k+1)).
  for (int delta = 0; delta < n; ++delta) {
    const int k = delta / 2;
    const double factor = delta % 2 == 0 ? std::exp(-d_ * d_ * k * k) : std::exp(-d_ * d_ * k * (k + 1));
    for (int j = 0; j + delta < n; ++j)
      gram(j, j + delta) = gram(j + delta, j) = factor * (delta % 2 == 0 ? diagonal(j + k) : sub(j + k));
  }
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
