// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/dmp/fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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
// The rollout's linear map (see the header): column k of `response` (N x n, R
// transposed) is the rollout at t(k) of each basis function's forcing alone from rest
// at 0 with goal 0, row k of `free` (n x D) each DOF's rollout without forcing. The steps are
// rollout_positions' (its sub-steps, the forcing at t, t + h/2 and t + h).
void rollout_map(const Formulation& formulation, const Eigen::VectorXd& t, const Dmp& dmp, Eigen::MatrixXd& response,
                 Eigen::MatrixXd& free) {
  const int nb = formulation.basis_count;
  const Eigen::Index d = dmp.start.size(), n = t.size(), m = nb + d;
  const double tau = dmp.duration, inv_tau = 1.0 / tau;
  const double az = formulation.alpha_z, bz = formulation.beta_z;
  const double max_step = tau * std::min(0.25 / az, 0.25 * formulation.sigma());
  const BasisFunctions basis(formulation);
  Eigen::ArrayXd y = Eigen::ArrayXd::Zero(m), z = Eigen::ArrayXd::Zero(m), goal = Eigen::ArrayXd::Zero(m);
  y.tail(d) = dmp.start.array();
  z.tail(d) = tau * dmp.start_velocity.array();
  goal.tail(d) = dmp.goal.array();
  Eigen::ArrayXd f0 = Eigen::ArrayXd::Zero(m), fm = f0, f1 = f0;
  Eigen::ArrayXd y1(m), z1(m), y2(m), z2(m), y3(m), z3(m), kz0(m), kz1(m), kz2(m), kz3(m);
  auto forcing = [&](double time, Eigen::ArrayXd& out) {
    const double s = time / tau;
    basis.evaluate(s, out.data());
    out.head(nb) *= formulation.gate(s);
  };
  response.resize(nb, n);
  free.resize(n, d);
  response.col(0).setZero();
  free.row(0) = dmp.start.transpose();
  double now = 0;
  forcing(now, f0);
  for (Eigen::Index k = 1; k < n; ++k) {
    const double interval = t(k) - t(k - 1);
    const int substeps = std::max(1, static_cast<int>(std::ceil(interval / max_step)));
    const double h = interval / substeps;
    for (int j = 0; j < substeps; ++j) {
      forcing(now + 0.5 * h, fm);
      forcing(now + h, f1);
      kz0 = (az * (bz * (goal - y) - z) + f0) * inv_tau;
      y1 = y + 0.5 * h * z * inv_tau;
      z1 = z + 0.5 * h * kz0;
      kz1 = (az * (bz * (goal - y1) - z1) + fm) * inv_tau;
      y2 = y + 0.5 * h * z1 * inv_tau;
      z2 = z + 0.5 * h * kz1;
      kz2 = (az * (bz * (goal - y2) - z2) + fm) * inv_tau;
      y3 = y + h * z2 * inv_tau;
      z3 = z + h * kz2;
      kz3 = (az * (bz * (goal - y3) - z3) + f1) * inv_tau;
      y += (h / 6.0) * (z + 2.0 * z1 + 2.0 * z2 + z3) * inv_tau;
      z += (h / 6.0) * (kz0 + 2.0 * kz1 + 2.0 * kz2 + kz3);
      now += h;
      f0.swap(f1);
    }
    response.col(k) = y.head(nb).matrix();
    free.row(k) = y.tail(d).matrix().transpose();
  }
}

// The normal equations of the acceleration fit (the header's first problem) in
// ws.gram and ws.rhs, accumulated sample by sample without Phi: its row phi_k goes
// into Phi^T f and into the two bands of Phi^T Phi the rest follows from
// (BasisFunctions::gram_from_bands).
void acceleration_normal_equations(const Formulation& formulation, double regularization, const Eigen::VectorXd& t,
                                   const Eigen::MatrixXd& y, const Dmp& dmp, FitWorkspace& ws) {
  const Eigen::Index n = y.rows(), d = y.cols();
  const int nb = formulation.basis_count;
  const double tau = dmp.duration;
  const double az = formulation.alpha_z, bz = formulation.beta_z;
  ws.targets.resize(n, d);
  ws.targets = tau * tau * ws.ddy - az * (bz * (dmp.goal.transpose().replicate(n, 1) - y) - tau * ws.dy);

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
}

// The normal equations of the rollout fit (the header's second problem).
void rollout_normal_equations(const Formulation& formulation, double regularization, const Eigen::VectorXd& t,
                              const Eigen::MatrixXd& y, const Dmp& dmp, FitWorkspace& ws) {
  const int nb = formulation.basis_count;
  rollout_map(formulation, t, dmp, ws.response, ws.free);
  ws.gram.setZero(nb, nb);
  ws.gram.selfadjointView<Eigen::Lower>().rankUpdate(ws.response);
  ws.free = y - ws.free;
  ws.rhs.noalias() = ws.response * ws.free;
  ws.targets = ws.rhs;  // what fit_dmp checks for overflow
  ws.lambda = regularization * ws.gram.diagonal().sum() / nb;
  ws.gram.diagonal().array() += ws.lambda;
}
}  // namespace

void fit_weights(const Formulation& formulation, double regularization, const Trajectory& demo, Dmp& dmp,
                 FitWorkspace& ws, FitTarget target) {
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
  if (target == FitTarget::rollout)
    rollout_normal_equations(formulation, regularization, t, y, dmp, ws);
  else
    acceleration_normal_equations(formulation, regularization, t, y, dmp, ws);
  Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> ldlt(ws.gram);
  if (ldlt.info() != Eigen::Success) throw RunError("the DMP normal equations could not be factorized");
  Eigen::MatrixXd v = ldlt.solve(ws.rhs);  // nb x d
  if (target == FitTarget::rollout) {
    // Two steps of iterative refinement on the least-squares residual itself,
    // r = (y - u) - R v (ws.free holds y - u): the normal equations square R's condition
    // number (about 1e10 at 400 basis functions), so rounding alone moves their
    // solution by about 1e-6; refined, the weights are the least-squares problem's to
    // about cond(R) epsilon, and the same whichever way a build rounds its products.
    const double lambda = ws.lambda;
    for (int step = 0; step < 2; ++step) {
      const Eigen::MatrixXd residual = ws.free - ws.response.transpose() * v;
      const Eigen::MatrixXd correction = ldlt.solve(ws.response * residual - lambda * v);
      v += correction;
    }
  }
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
            FitWorkspace* workspace, FitTarget target) {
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
  fit_weights(formulation, regularization, demo, dmp, ws, target);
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

DmpSet fit_dmp_set(const Formulation& formulation, double regularization, const Dataset& dataset,
                   FitTarget target) {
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
    Dmp dmp = layout.empty() ? fit_dmp(formulation, regularization, demo.trajectory, demo.trajectory_path, &workspace,
                                       target)
                             : fit_dmp(formulation, regularization, to_rows(demo.trajectory, layout, goals),
                                       demo.trajectory_path, &workspace, target);
    dmp.orientation_goals = goals;
    dmp.id = demo.id;
    dmp.query = demo.query;
    set.dmps.push_back(std::move(dmp));
  }
  return set;
}

DmpSet fit_registered_dmp_set(const Formulation& formulation, double regularization, const Dataset& dataset,
                              const std::vector<Eigen::VectorXd>& boundaries, const std::vector<int>& labels,
                              FitTarget target) {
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
  DmpSet set = fit_dmp_set(formulation, regularization, registered, target);
  for (std::size_t i = 0; i < set.dmps.size(); ++i) set.dmps[i].boundaries = boundaries[i];
  set.sub_tasks.labels = labels;
  set.sub_tasks.phases = phases;
  return set;
}

BasisChoice fit_for_tolerance(const Formulation& formulation, double regularization, const Dataset& dataset,
                              FitTarget target, double tolerance, int limit,
                              const std::vector<Eigen::VectorXd>* boundaries, const std::vector<int>* labels) {
  if (!(tolerance >= 0) || !std::isfinite(tolerance)) throw UsageError("the reproduction tolerance must be a finite number >= 0");
  if (limit < 1) throw UsageError("the basis limit must be at least 1");
  Eigen::Index shortest = std::numeric_limits<Eigen::Index>::max();
  for (const Demonstration& d : dataset.demos) shortest = std::min(shortest, d.trajectory.samples());
  const int first = default_basis_count(dataset);  // too few samples for it: fit_dmp's error
  const int top = std::max(first, static_cast<int>(std::min<Eigen::Index>(limit, shortest)));
  auto fit = [&](int count) {
    Formulation f = formulation;
    f.basis_count = count;
    return boundaries ? fit_registered_dmp_set(f, regularization, dataset, *boundaries, *labels, target)
                      : fit_dmp_set(f, regularization, dataset, target);
  };
  auto worst = [&](const DmpSet& set) {
    double w = 0;
    for (std::size_t k = 0; k < set.dmps.size(); ++k) {
      const double diagonal = bounding_box_diagonal(dataset.demos[k].trajectory.y);
      w = std::max(w, diagonal > 0 ? set.dmps[k].rmse / diagonal : (set.dmps[k].rmse > 0 ? 1.0 : 0.0));
    }
    return w;
  };
  BasisChoice choice;
  int count = first;
  choice.set = fit(count);
  double error = worst(choice.set);
  choice.tried.emplace_back(count, error);
  while (true) {
    if (error <= tolerance) {
      choice.stop = BasisChoice::Stop::tolerance;
      break;
    }
    if (count >= top) {
      choice.stop = BasisChoice::Stop::limit;
      break;
    }
    const int next = std::min(2 * count, top);
    DmpSet candidate = fit(next);
    const double next_error = worst(candidate);
    choice.tried.emplace_back(next, next_error);
    if (!(next_error < 0.75 * error)) {
      choice.stop = BasisChoice::Stop::no_gain;
      break;
    }
    count = next;
    error = next_error;
    choice.set = std::move(candidate);
  }
  return choice;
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
