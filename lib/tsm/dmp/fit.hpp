// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Fitting a DMP to one demonstration by ridge regression of the forcing term.
//
// The ends first: over the first and the last 10 samples (a quarter of them below
// 40 samples, none below 16), the samples are replaced by a least-squares quadratic in t. It is exact
// where the trajectory is quadratic there (a movement from or to rest), and it
// averages a logger's noise out of the start, the start velocity and the goal, which
// the rollout takes from single samples.
//
// With tau = t_end - t0, g = y(t_end), y0 = y(t0) and y', y'' from non-uniform
// finite differences, the target forcing term at each sample is
//
//   f_target(t) = tau^2 y'' - alpha_z (beta_z (g - y) - tau y')
//
// and the weights solve, per degree of freedom d, the ridge least squares
//
//   min_w || Phi w a_d - f_target_d ||^2 + lambda || a_d w ||^2,
//
// Phi_ki = gate(s_k) psi_i(s_k) and a_d the formulation's amplitude (1, or g - y0),
// by an LDLT factorization of the normal equations (Phi^T Phi + lambda I) v = Phi^T f,
// Phi^T Phi built from its two central bands (BasisFunctions::gram_from_bands),
// w = v / a_d. lambda = regularization * trace(Phi^T Phi) / N, so that the
// regularization is relative and does not depend on units or sample count.
//
// The rollout fit (FitTarget::rollout) fits the positions the rollout reproduces
// instead of the target acceleration. The rollout on the demonstration's own grid
// (rollout_positions: RK4 with its sub-steps) is linear in the weights, so the
// reproduced positions are
//
//   y_d(t_k) = u_d(t_k) + sum_i R_ki v_di,      v_d = a_d w_d,
//
// u_d the rollout without forcing from the same start, start velocity and goal, and
// column i of R the rollout from rest at 0 with goal 0 and forcing gate(s) psi_i(s)
// alone, both by the integrator's own arithmetic (one RK4 run over N + D columns).
// Then, per degree of freedom,
//
//   (R^T R + lambda I) v_d = R^T (y_d - u_d),   lambda = regularization * trace(R^T R) / N,
//
// the least-squares reproduction for the basis, not limited by finite differences
// of the samples (a kink, a logger's noise), solved by the LDLT of the normal
// equations and two steps of iterative refinement on the least-squares residual
// (y - u) - R v (the normal equations square R's condition number; refined, the
// weights do not depend on how a build rounds the products). It costs O(n N^2)
// against O(n N).
#include <vector>

#include "tsm/dmp/dmp.hpp"
#include "tsm/base/dataset.hpp"
#include "tsm/base/names.hpp"
#include "tsm/base/trajectory.hpp"

namespace tsm {

enum class FitTarget { acceleration, rollout };
inline constexpr NameTable<FitTarget, 2> fit_target_names{
    {{{FitTarget::acceleration, "acceleration"}, {FitTarget::rollout, "rollout"}}}};

// Reusable buffers for fitting many demonstrations without reallocation.
struct FitWorkspace {
  Eigen::MatrixXd gram, targets, dy, ddy, rhs, y;
  Eigen::MatrixXd response, free;  // the rollout fit's map R (transposed) and y - u
  double lambda = 0;
  Eigen::VectorXd psi, diagonal, sub;
};

// Fits the DMP and fills in its reproduction RMSE. The trajectory needs at least
// 3 samples and at least as many samples as basis functions (InputError naming
// `file` otherwise). A DOF whose amplitude vanishes (ijspeert2013 with g = y0)
// cannot be fitted; its weights are zero and the RMSE shows it.
Dmp fit_dmp(const Formulation& formulation, double regularization, const Trajectory& demo,
            const std::string& file = "", FitWorkspace* workspace = nullptr,
            FitTarget target = FitTarget::acceleration);

// The weights only, without the reproduction rollout (the benchmarked kernel).
void fit_weights(const Formulation& formulation, double regularization, const Trajectory& demo, Dmp& dmp,
                 FitWorkspace& workspace, FitTarget target = FitTarget::acceleration);

// Fits every demonstration of a dataset (what dmp-fit does).
DmpSet fit_dmp_set(const Formulation& formulation, double regularization, const Dataset& dataset,
                   FitTarget target = FitTarget::acceleration);

// The same in registered time (time_warp.hpp; dmp-fit --segments): `boundaries[i]` are
// demonstration i's interior sub-task boundaries in seconds from its first sample, and
// `labels` the sub-tasks' labels, the same sequence in every demonstration. Each
// demonstration's samples keep their values and move to their registered times; the
// reproduction RMSE is the same in either time. UsageError naming the demonstration
// for a boundary count or position that does not fit.
DmpSet fit_registered_dmp_set(const Formulation& formulation, double regularization, const Dataset& dataset,
                              const std::vector<Eigen::VectorXd>& boundaries, const std::vector<int>& labels,
                              FitTarget target = FitTarget::acceleration);

// The basis count dmp-fit uses when none is given: Formulation's default (100), or as
// many as the shortest demonstration has samples when that is fewer, but at least 50
// (the earlier default, so every dataset that fitted then still fits, and one too
// short for 50 gets the same error as then).
int default_basis_count(const Dataset& dataset);

// The basis count for a reproduction tolerance (dmp-fit's default). From `first`
// (default_basis_count), the count doubles, up to `limit` and the shortest
// demonstration's sample count (the last step may be smaller than a doubling; never
// below `first`), until
// every demonstration's reproduction RMSE is within `tolerance` times its bounding-box
// diagonal. The count stays where the next one would lower the largest relative RMSE
// by less than a quarter: the basis resolves the movement and what is left is the
// recording's noise, which more basis functions would fit.
struct BasisChoice {
  DmpSet set;                                  // fitted with the chosen count
  std::vector<std::pair<int, double>> tried;   // each count and its largest RMSE / bbox diagonal
  enum class Stop { tolerance, no_gain, limit } stop = Stop::tolerance;
};
constexpr double default_reproduction_tolerance = 2e-5;
constexpr int default_basis_limit = 400;
BasisChoice fit_for_tolerance(const Formulation& formulation, double regularization, const Dataset& dataset,
                              FitTarget target, double tolerance = default_reproduction_tolerance,
                              int limit = default_basis_limit,
                              const std::vector<Eigen::VectorXd>* boundaries = nullptr,
                              const std::vector<int>* labels = nullptr);

// The diagonal of the axis-aligned bounding box of a trajectory's samples: the
// scale the reproduction error is judged against.
double bounding_box_diagonal(const Eigen::MatrixXd& y);

}  // namespace tsm
