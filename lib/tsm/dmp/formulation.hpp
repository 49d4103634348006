// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The DMP formulations tsm offers. Both share the transformation system
//
//   tau z' = alpha_z (beta_z (g - y) - z) + f(s),     tau y' = z,
//
// the normalized time s = (t - t0) / tau (0 at the start, 1 at the end of the
// demonstration), and N Gaussian basis functions spread evenly in time:
//
//   psi_i(s) = exp(-(s - c_i)^2 / (2 sigma^2)),  c_i = i / (N - 1),  sigma = width / (N - 1)
//
// (for N = 1, c_0 = 1/2 and sigma = width / 2). They differ in the forcing term:
//
//   linear-phase (default):  f_d(s) = sum_i w_di psi_i(s)
//     unnormalized Gaussians in time, not scaled by (g - y0): well posed when start
//     and goal coincide, and f fades out by itself a few sigma after s = 1.
//   ijspeert2013:            f_d(s) = (sum_i w_di psi_i(s) / sum_i psi_i(s)) x(s) (g_d - y0_d)
//     with the exponential phase x(s) = exp(-alpha_x s) (tau x' = -alpha_x x), as in
//     Ijspeert et al., Neural Computation 25(2), 2013, eq. 2.1-2.4, but with the
//     bases evenly spaced in time rather than in phase. Degenerate when g = y0.
//
// The phase is evaluated in closed form rather than integrated: it is the exact
// solution of the canonical system.
#include <string>

#include <Eigen/Core>

#include "tsm/base/names.hpp"

namespace tsm {

enum class FormulationKind { linear_phase, ijspeert2013 };
inline constexpr NameTable<FormulationKind, 2> formulation_names{
    {{{FormulationKind::linear_phase, "linear-phase"}, {FormulationKind::ijspeert2013, "ijspeert2013"}}}};

struct Formulation {
  FormulationKind kind = FormulationKind::linear_phase;
  double alpha_z = 25.0;
  double beta_z = 6.25;                    // alpha_z / 4: critically damped
  double alpha_x = 4.605170185988091;      // ln 100: x(1) = 0.01 (ijspeert2013 only)
  int basis_count = 100;
  double basis_width = 1.0;                // sigma in units of the centre spacing

  std::string name() const;
  // Throws UsageError for an unknown name; lists the known ones.
  static FormulationKind kind_from_name(const std::string& name);

  double center(int i) const;
  double sigma() const;

  // The basis activations psi_i(s) (normalized to sum 1 for ijspeert2013); see
  // BasisFunctions. No allocation; `out` has basis_count entries.
  void basis(double s, Eigen::Ref<Eigen::VectorXd> out) const;

  // The per-DOF factor the weighted basis sum is multiplied by at phase s:
  // 1 for linear-phase, x(s) (g_d - y0_d) for ijspeert2013. Equal for every d up to
  // the (g - y0) factor, which `amplitude` returns.
  double gate(double s) const;
  double amplitude(double start, double goal) const;
};

// The basis of a formulation with its constants computed once (what the fit and the
// integrator evaluate thousands of times). evaluate() needs two or three exp() calls:
// walking out from the nearest centre, psi_{i+1} = psi_i r_i with
// r_i = exp(u d - d^2/2) q^i, u = (s - c_near)/sigma, d = spacing/sigma and
// q = exp(-d^2). Two interleaved chains each take two steps at once,
// psi_{i+2} = psi_i r_i r_{i+1}, with r_{i+2} r_{i+3} = r_i r_{i+1} q^4, so the
// dependent multiplications are half as many. The factor walking away from s never
// exceeds 1, so nothing overflows; normalized activations are computed relative to
// the nearest one, which keeps them finite however far s lies outside [0, 1].
class BasisFunctions {
 public:
  explicit BasisFunctions(const Formulation& formulation);
  int size() const { return n_; }
  // `out` has size() entries.
  void evaluate(double s, double* out) const;
  void evaluate(double s, Eigen::Ref<Eigen::VectorXd> out) const { evaluate(s, out.data()); }

  // The Gram matrix of the basis over samples needs only its diagonal and first
  // sub-diagonal: the product of two Gaussians of equal width is a Gaussian centred
  // halfway between them, psi_i psi_j = exp(-(i - j)^2 d^2 / 4) exp(-(s - (c_i + c_j)/2)^2 / sigma^2),
  // so with a per-sample factor w_k (the gate, the normalization) and i - j = 2k or 2k + 1,
  //   sum_k w_k^2 psi_i psi_j = q^(k^2) G_mm (m = (i + j)/2)  or  q^(k(k+1)) G_(j+k+1, j+k).
  // Fills `gram` (size() x size(), symmetric) from the diagonal `diagonal`
  // and the sub-diagonal `sub` (size() - 1 entries, G_(i+1, i)).
  void gram_from_bands(const Eigen::VectorXd& diagonal, const Eigen::VectorXd& sub, Eigen::MatrixXd& gram) const;

 private:
  int n_;
  bool normalized_;
  double origin_, spacing_, inv_spacing_, inv_sigma_, d_, half_d2_, q_, q2_, q3_, q4_;
};

// The transformation system's response to a unit start offset with no forcing, in
// normalized time s in [0, 1] (clamped): y'' + alpha_z y' + alpha_z beta_z y = 0,
// y(0) = 1, y'(0) = 0 (critically damped by default: (1 + alpha_z s / 2) e^(-alpha_z s / 2)).
// A rollout of the linear-phase formulation moved by delta in start and Delta in goal
// changes by delta h(s) + Delta (1 - h(s)).
double unit_start_response(const Formulation& formulation, double s);

}  // namespace tsm
