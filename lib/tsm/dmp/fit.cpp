// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/fit.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "tsm/dmp/finite_difference.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/dmp/time_warp.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

namespace {
constexpr Eigen::Index kEndSamples = 10;

// Replaces rows [lo, lo + k) of y by their least-squares quadratic in t (time
// centred and scaled over the window for conditioning); with fewer than 3 rows, or
// all times equal, nothing changes.
void smooth_end(const Eigen::VectorXd& t, Eigen::MatrixXd& y, Eigen::Index lo, Eigen::Index k) {
  if (k < 4) return;
  const double centre = t.segment(lo, k).mean();
  const double span = t(lo + k - 1) - t(lo);
  if (!(span > 0)) return;
  Eigen::MatrixXd x(k, 3);
  for (Eigen::Index i = 0; i < k; ++i) {
    const double u = (t(lo + i) - centre) / span;
    x.row(i) << 1.0, u, u * u;
  }
  const Eigen::MatrixXd coefficients = x.colPivHouseholderQr().solve(y.middleRows(lo, k));
  y.middleRows(lo, k) = x * coefficients;
}
}  // namespace

void fit_weights(const Formulation& formulation, double regularization, const Trajectory& demo, Dmp& dmp,
                 FitWorkspace& ws) {
  const Eigen::Index n = demo.samples();
  const Eigen::Index d = demo.dofs();
  const int nb = formulation.basis_count;
  dmp.t0 = demo.t(0);
  dmp.duration = demo.t(n - 1) - demo.t(0);
  dmp.grid.t = demo.t;
  // Times since t0 before any arithmetic: a logger's t0 (1e15 us since the epoch) is
  // far larger than the steps.
  const Eigen::VectorXd t = demo.t.array() - dmp.t0;
  // The ends smoothed (see the header): the first and last kEndSamples samples, a
  // quarter of the samples each when there are fewer than 40, none below 16.
  ws.y = demo.y;
  const Eigen::Index k = std::min(kEndSamples, n / 4);
  smooth_end(t, ws.y, 0, k);
  smooth_end(t, ws.y, n - k, k);
  const Eigen::MatrixXd& y = ws.y;
  dmp.start = y.row(0).transpose();
  dmp.goal = y.row(n - 1).transpose();

  differentiate(t, y, ws.dy, ws.ddy);
  dmp.start_velocity = ws.dy.row(0).transpose();
  const double tau = dmp.duration;
  const double az = formulation.alpha_z, bz = formulation.beta_z;
  ws.targets.resize(n, d);
  ws.targets = tau * tau * ws.ddy - az * (bz * (dmp.goal.transpose().replicate(n, 1) - y) - tau * ws.dy);

  // The normal equations accumulated sample by sample, without Phi: its row phi_k
  // goes into Phi^T f and into the two bands of Phi^T Phi the rest follows from
  // (BasisFunctions::gram_from_bands).
  const BasisFunctions basis(formulation);
  ws.psi.resize(nb);
  ws.diagonal.setZero(nb);
  ws.sub.setZero(std::max(nb - 1, 0));
  ws.rhs.setZero(nb, d);
  double* phi = ws.psi.data();
  double* diagonal = ws.diagonal.data();
  double* sub = ws.sub.data();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double s = t(k) / tau;
    basis.evaluate(s, phi);
    const double gate = formulation.gate(s);
    if (gate != 1.0)
      for (int i = 0; i < nb; ++i) phi[i] *= gate;
    for (int i = 0; i < nb; ++i) diagonal[i] += phi[i] * phi[i];
    for (int i = 0; i + 1 < nb; ++i) sub[i] += phi[i + 1] * phi[i];
    for (Eigen::Index j = 0; j < d; ++j) {
      const double target = ws.targets(k, j);
      double* rhs = ws.rhs.col(j).data();
      for (int i = 0; i < nb; ++i) rhs[i] += phi[i] * target;
    }
  }
  basis.gram_from_bands(ws.diagonal, ws.sub, ws.gram);
  const double lambda = regularization * ws.diagonal.sum() / nb;
  ws.gram.diagonal().array() += lambda;
  Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> ldlt(ws.gram);
  if (ldlt.info() != Eigen::Success) throw RunError("the DMP normal equations could not be factorized");
  const Eigen::MatrixXd v = ldlt.solve(ws.rhs);  // nb x d
  dmp.weights.resize(d, nb);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double a = formulation.amplitude(dmp.start(j), dmp.goal(j));
    const double scale = std::max({1.0, std::fabs(dmp.start(j)), std::fabs(dmp.goal(j))});
    if (std::fabs(a) <= 1e-12 * scale)
      dmp.weights.row(j).setZero();
    else
      dmp.weights.row(j) = v.col(j).transpose() / a;
  }
}

Dmp fit_dmp(const Formulation& formulation, double regularization, const Trajectory& demo, const std::string& file,
            FitWorkspace* workspace) {
  const Eigen::Index n = demo.samples();
  if (n < 3 || n < formulation.basis_count)
    throw InputError(file, 0,
                     "has " + std::to_string(n) + " samples; fitting " + std::to_string(formulation.basis_count) +
                         " basis functions needs at least " +
                         std::to_string(std::max<Eigen::Index>(3, formulation.basis_count)) +
                         " (use fewer basis functions)");
  FitWorkspace local;
  FitWorkspace& ws = workspace ? *workspace : local;
  Dmp dmp;
  fit_weights(formulation, regularization, demo, dmp, ws);
  if (!ws.dy.allFinite() || !ws.ddy.allFinite() || !ws.targets.allFinite() || !dmp.weights.allFinite()) {
    Eigen::VectorXd steps = demo.t.tail(n - 1) - demo.t.head(n - 1);
    throw InputError(file, 0,
                     "its velocities or accelerations overflow a double (largest |value| " +
                         format_number(demo.y.cwiseAbs().maxCoeff()) + ", smallest time step " +
                         format_number(steps.minCoeff()) + " s); expected values and steps in usable units");
  }
  const Eigen::MatrixXd reproduced = rollout_positions(formulation, dmp, {}, demo.t.array() - dmp.t0);
  const Eigen::MatrixXd error = reproduced - demo.y;
  dmp.rmse_per_dof = (error.colwise().squaredNorm() / static_cast<double>(n)).cwiseSqrt().transpose();
  dmp.rmse = std::sqrt(error.squaredNorm() / static_cast<double>(error.size()));
  return dmp;
}

DmpSet fit_dmp_set(const Formulation& formulation, double regularization, const Dataset& dataset) {
  if (formulation.basis_count < 1) throw UsageError("the basis count must be at least 1");
  if (!(regularization >= 0) || !std::isfinite(regularization))
    throw UsageError("the regularization must be a finite number >= 0");
  DmpSet set;
  set.formulation = formulation;
  set.regularization = regularization;
  set.dof_names = dataset.dof_names;
  set.query_names = dataset.query_names;
  PoseLayout layout;
  if (!dataset.orientations.empty()) {
    if (formulation.kind != FormulationKind::linear_phase)
      throw UsageError("orientation groups need the linear_phase formulation: ijspeert2013's amplitude g - y0 "
                       "vanishes for a rotation vector relative to the goal");
    set.orientations = dataset.orientations;
    set.dof_names = pose_rows(dataset.dof_names, dataset.orientations);
    layout = set.layout();
  }
  FitWorkspace workspace;
  for (const Demonstration& demo : dataset.demos) {
    Eigen::Matrix4Xd goals;
    Dmp dmp = layout.empty() ? fit_dmp(formulation, regularization, demo.trajectory, demo.trajectory_path, &workspace)
                             : fit_dmp(formulation, regularization, to_rows(demo.trajectory, layout, goals),
                                       demo.trajectory_path, &workspace);
    dmp.orientation_goals = goals;
    dmp.id = demo.id;
    dmp.query = demo.query;
    set.dmps.push_back(std::move(dmp));
  }
  return set;
}

DmpSet fit_registered_dmp_set(const Formulation& formulation, double regularization, const Dataset& dataset,
                              const std::vector<Eigen::VectorXd>& boundaries, const std::vector<int>& labels) {
  if (boundaries.size() != dataset.demos.size()) throw UsageError("expected sub-task boundaries for every demonstration");
  if (labels.size() != static_cast<std::size_t>(boundaries.empty() ? 0 : boundaries[0].size() + 1))
    throw UsageError("expected one sub-task label more than boundaries");
  std::vector<double> durations;
  for (const Demonstration& demo : dataset.demos) durations.push_back(demo.trajectory.t(demo.trajectory.samples() - 1) - demo.trajectory.t(0));
  Eigen::VectorXd phases;
  try {
    phases = common_phases(boundaries, durations);
  } catch (const UsageError& e) {
    throw UsageError(std::string(e.what()) + " (demonstrations in the order of the manifest)");
  }
  Dataset registered = dataset;
  for (std::size_t i = 0; i < registered.demos.size(); ++i) {
    Trajectory& t = registered.demos[i].trajectory;
    const double t0 = t.t(0);
    const Eigen::VectorXd own = own_knots(boundaries[i], durations[i]);
    const Eigen::VectorXd reg = registered_knots(phases, durations[i]);
    for (Eigen::Index k = 0; k < t.t.size(); ++k) t.t(k) = t0 + piecewise_linear(t.t(k) - t0, own, reg);
    t.t(t.t.size() - 1) = t0 + durations[i];  // the end exactly where it was
  }
  DmpSet set = fit_dmp_set(formulation, regularization, registered);
  for (std::size_t i = 0; i < set.dmps.size(); ++i) set.dmps[i].boundaries = boundaries[i];
  set.sub_tasks.labels = labels;
  set.sub_tasks.phases = phases;
  return set;
}

double bounding_box_diagonal(const Eigen::MatrixXd& y) {
  return (y.colwise().maxCoeff() - y.colwise().minCoeff()).norm();
}

int default_basis_count(const Dataset& dataset) {
  const int preferred = Formulation{}.basis_count;
  Eigen::Index shortest = preferred;
  for (const Demonstration& d : dataset.demos) shortest = std::min(shortest, d.trajectory.samples());
  return static_cast<int>(std::max<Eigen::Index>(shortest, 50));
}

}  // namespace tsm
