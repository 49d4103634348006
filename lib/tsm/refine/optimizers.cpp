// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/refine/optimizers.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <numeric>
#include <random>
#include <stdexcept>
#include <thread>

#include <Eigen/Eigenvalues>
#include <LBFGS.h>

#include "tsm/base/errors.hpp"
#include "tsm/base/parallel.hpp"

namespace tsm {

std::vector<double> evaluate_all(const Objective& f, const std::vector<Eigen::VectorXd>& points, int threads) {
  std::vector<double> costs(points.size());
  parallel_for(points.size(), threads, [&](std::size_t k) { costs[k] = f(points[k]); });
  return costs;
}

namespace {

// Standard normal draws of rollout k in iteration `it`: its own stream.
Eigen::VectorXd draw(std::uint64_t seed, int it, int k, Eigen::Index n) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(it), static_cast<std::uint32_t>(k)};
  std::mt19937_64 rng(seq);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd z(n);
  for (Eigen::Index i = 0; i < n; ++i) z(i) = normal(rng);
  return z;
}

// exp(-h (c - min) / (max - min)), normalized to sum 1.
Eigen::VectorXd exponentiated(const std::vector<double>& costs, double h) {
  const auto [lo, hi] = std::minmax_element(costs.begin(), costs.end());
  const double range = *hi - *lo;
  Eigen::VectorXd p(static_cast<Eigen::Index>(costs.size()));
  for (std::size_t k = 0; k < costs.size(); ++k)
    p(static_cast<Eigen::Index>(k)) = range > 0 ? std::exp(-h * (costs[k] - *lo) / range) : 1.0;
  return p / p.sum();
}

struct Tracker {
  SearchResult result;
  const Objective& f;
  const SearchProgress& progress;
  Tracker(const Objective& objective, const Eigen::VectorXd& start, const SearchProgress& p) : f(objective), progress(p) {
    result.best = start;
    result.best_cost = result.start_cost = f(start);
    result.evaluations = 1;
  }
  void batch(const std::vector<Eigen::VectorXd>& points, const std::vector<double>& costs) {
    result.evaluations += static_cast<long>(points.size());
    for (std::size_t k = 0; k < points.size(); ++k)
      if (costs[k] < result.best_cost) {
        result.best_cost = costs[k];
        result.best = points[k];
      }
  }
  // The costs of `points` (on `threads` threads), counted and the best kept.
  std::vector<double> evaluate(const std::vector<Eigen::VectorXd>& points, int threads) {
    std::vector<double> costs = evaluate_all(f, points, threads);
    batch(points, costs);
    return costs;
  }
  // The search's result once the final mean is evaluated (it is the best when it is).
  SearchResult finish(const Eigen::VectorXd& mean) {
    evaluate({mean}, 1);
    return result;
  }
  void log(int iteration, const std::vector<double>& costs) {
    SearchLogRow row;
    row.iteration = iteration;
    row.evaluations = result.evaluations;
    row.mean_cost = std::accumulate(costs.begin(), costs.end(), 0.0) / static_cast<double>(costs.size());
    row.best_cost = result.best_cost;
    row.best = result.best;
    result.log.push_back(row);
    if (progress) progress(row);
  }
};

void check(const SearchOptions& o) {
  if (o.iterations < 1) throw UsageError("the number of iterations must be at least 1");
  if (o.rollouts < 2) throw UsageError("the rollouts per update must be at least 2");
  if (!(o.sigma > 0)) throw UsageError("the initial exploration sigma must be positive");
}

}  // namespace

SearchResult search_power(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                          const SearchProgress& progress) {
  check(o);
  Tracker tracker(f, start, progress);
  Eigen::VectorXd mean = start;
  std::vector<std::pair<double, Eigen::VectorXd>> memory;  // (cost, theta) of every rollout
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<Eigen::VectorXd> points;
    for (int k = 0; k < o.rollouts; ++k) points.push_back(mean + o.sigma * draw(o.seed, it, k, start.size()));
    const std::vector<double> costs = tracker.evaluate(points, o.threads);
    for (int k = 0; k < o.rollouts; ++k) memory.emplace_back(costs[static_cast<std::size_t>(k)], points[static_cast<std::size_t>(k)]);
    // Importance sampling: the best `rollouts` of all rollouts so far (stable order on ties).
    std::stable_sort(memory.begin(), memory.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    memory.resize(std::min<std::size_t>(memory.size(), static_cast<std::size_t>(o.rollouts)));
    std::vector<double> best_costs;
    for (const auto& m : memory) best_costs.push_back(m.first);
    const Eigen::VectorXd r = exponentiated(best_costs, o.h);
    Eigen::VectorXd step = Eigen::VectorXd::Zero(start.size());
    for (std::size_t j = 0; j < memory.size(); ++j) step += r(static_cast<Eigen::Index>(j)) * (memory[j].second - mean);
    mean += step;
    tracker.log(it, costs);
  }
  return tracker.finish(mean);
}

SearchResult search_pi2(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                        const SearchProgress& progress) {
  check(o);
  Tracker tracker(f, start, progress);
  Eigen::VectorXd mean = start;
  double sigma = o.sigma;
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<Eigen::VectorXd> points;
    for (int k = 0; k < o.rollouts; ++k) points.push_back(mean + sigma * draw(o.seed, it, k, start.size()));
    const std::vector<double> costs = tracker.evaluate(points, o.threads);
    const Eigen::VectorXd p = exponentiated(costs, o.h);
    Eigen::VectorXd next = Eigen::VectorXd::Zero(start.size());
    for (int k = 0; k < o.rollouts; ++k) next += p(k) * points[static_cast<std::size_t>(k)];
    mean = next;
    sigma *= o.decay;
    tracker.log(it, costs);
  }
  return tracker.finish(mean);
}

SearchResult search_pgpe(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                         const SearchProgress& progress) {
  check(o);
  Tracker tracker(f, start, progress);
  const Eigen::Index n = start.size();
  Eigen::VectorXd mu = start;
  Eigen::VectorXd sigma = Eigen::VectorXd::Constant(n, o.sigma);
  const int pairs = std::max(1, o.rollouts / 2);
  const double a_mu = 0.2, a_sigma = 0.1;
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<Eigen::VectorXd> eps, points;
    for (int k = 0; k < pairs; ++k) {
      eps.push_back(sigma.cwiseProduct(draw(o.seed, it, k, n)));
      points.push_back(mu + eps.back());
      points.push_back(mu - eps.back());
    }
    const std::vector<double> costs = tracker.evaluate(points, o.threads);
    const double mean = std::accumulate(costs.begin(), costs.end(), 0.0) / static_cast<double>(costs.size());
    double spread = 0;
    for (double c : costs) spread = std::max(spread, std::fabs(c - mean));
    if (spread > 0) {
      Eigen::VectorXd d_mu = Eigen::VectorXd::Zero(n), d_sigma = Eigen::VectorXd::Zero(n);
      for (int k = 0; k < pairs; ++k) {
        const double plus = costs[static_cast<std::size_t>(2 * k)], minus = costs[static_cast<std::size_t>(2 * k + 1)];
        const double r = (minus - plus) / (2 * spread);          // reward = -cost
        const double s = (mean - 0.5 * (plus + minus)) / spread;  // better than the baseline: > 0
        d_mu += r * eps[static_cast<std::size_t>(k)];
        d_sigma += s * ((eps[static_cast<std::size_t>(k)].array().square() - sigma.array().square()) / sigma.array()).matrix();
      }
      mu += a_mu * d_mu / pairs;
      sigma = (sigma + a_sigma * d_sigma / pairs).cwiseMax(1e-3 * o.sigma);
    }
    tracker.log(it, costs);
  }
  return tracker.finish(mu);
}

SearchResult search_cmaes(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                          const SearchProgress& progress) {
  check(o);
  Tracker tracker(f, start, progress);
  const Eigen::Index n = start.size();
  const int lambda = o.rollouts, mu = lambda / 2;
  Eigen::VectorXd w(mu);
  for (int i = 0; i < mu; ++i) w(i) = std::log(mu + 0.5) - std::log(i + 1.0);
  w /= w.sum();
  const double mu_eff = 1.0 / w.squaredNorm();
  const double dn = static_cast<double>(n);
  const double c_sigma = (mu_eff + 2) / (dn + mu_eff + 5);
  const double d_sigma = 1 + 2 * std::max(0.0, std::sqrt((mu_eff - 1) / (dn + 1)) - 1) + c_sigma;
  const double c_c = (4 + mu_eff / dn) / (dn + 4 + 2 * mu_eff / dn);
  const double c_1 = 2 / ((dn + 1.3) * (dn + 1.3) + mu_eff);
  const double c_mu = std::min(1 - c_1, 2 * (mu_eff - 2 + 1 / mu_eff) / ((dn + 2) * (dn + 2) + mu_eff));
  const double chi_n = std::sqrt(dn) * (1 - 1 / (4 * dn) + 1 / (21 * dn * dn));
  Eigen::VectorXd mean = start, p_sigma = Eigen::VectorXd::Zero(n), p_c = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd c = Eigen::MatrixXd::Identity(n, n), b = c, inv_sqrt_c = c;
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  double sigma = o.sigma;
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<Eigen::VectorXd> points, ys;
    for (int k = 0; k < lambda; ++k) {
      ys.push_back(b * d.cwiseProduct(draw(o.seed, it, k, n)));
      points.push_back(mean + sigma * ys.back());
    }
    const std::vector<double> costs = tracker.evaluate(points, o.threads);
    std::vector<int> order(static_cast<std::size_t>(lambda));
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int z) { return costs[static_cast<std::size_t>(a)] < costs[static_cast<std::size_t>(z)]; });
    Eigen::VectorXd y_w = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < mu; ++i) y_w += w(i) * ys[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
    mean += sigma * y_w;
    p_sigma = (1 - c_sigma) * p_sigma + std::sqrt(c_sigma * (2 - c_sigma) * mu_eff) * (inv_sqrt_c * y_w);
    const double generation = it + 1.0;
    const bool h_sigma = p_sigma.norm() / std::sqrt(1 - std::pow(1 - c_sigma, 2 * generation)) < (1.4 + 2 / (dn + 1)) * chi_n;
    p_c = (1 - c_c) * p_c + (h_sigma ? std::sqrt(c_c * (2 - c_c) * mu_eff) : 0.0) * y_w;
    Eigen::MatrixXd rank_mu = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < mu; ++i) {
      const Eigen::VectorXd& y = ys[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
      rank_mu += w(i) * y * y.transpose();
    }
    const double delta_h = h_sigma ? 0.0 : c_c * (2 - c_c);
    c = (1 - c_1 - c_mu) * c + c_1 * (p_c * p_c.transpose() + delta_h * c) + c_mu * rank_mu;
    sigma *= std::exp((c_sigma / d_sigma) * (p_sigma.norm() / chi_n - 1));
    c = 0.5 * (c + c.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
    b = eig.eigenvectors();
    d = eig.eigenvalues().cwiseMax(1e-300).cwiseSqrt();
    inv_sqrt_c = b * d.cwiseInverse().asDiagonal() * b.transpose();
    tracker.log(it, costs);
  }
  return tracker.finish(mean);
}

// Long by design: LBFGSpp's iteration with tsm's stopping tests, its recovery from a
// line search that fails or meets a non-finite point, and the log, which share the
// search's state at every step.
SearchResult search_lbfgs(const GradientObjective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                          const SearchProgress& progress) {
  if (o.iterations < 1) throw UsageError("the number of iterations must be at least 1");
  SearchResult result;
  const Eigen::Index n = start.size();
  Eigen::VectorXd x = start, grad(n);
  result.start_cost = result.best_cost = f(x, grad);
  result.best = start;
  result.evaluations = 1;
  result.gradient_norm = grad.norm();
  result.gradient_tolerance = o.tolerance * std::max(result.start_cost, 1e-300);
  if (!std::isfinite(result.start_cost) || !grad.allFinite())
    throw RunError("the L-BFGS search's starting point has a cost or gradient that is not finite");
  if (!(result.start_cost > 0) || !(result.gradient_norm > 0)) {
    // Nothing to do (a zero cost cannot be lowered, a zero gradient gives no
    // direction), and no scale to divide by.
    result.converged = true;
    result.stopped_by = "nothing to search";
    SearchLogRow row;
    row.evaluations = 1;
    row.mean_cost = row.best_cost = result.start_cost;
    row.best = start;
    result.log.push_back(row);
    if (progress) progress(row);
    return result;
  }
  // The search sees the objective divided by its starting value, so that the
  // relative-change stop below is relative whatever the cost's units (LBFGSpp's own
  // test compares the change with max(|f|, 1)).
  const double scale = 1.0 / std::max(std::fabs(result.start_cost), 1e-300);
  constexpr double inf = std::numeric_limits<double>::infinity();
  auto scaled = [&](const Eigen::VectorXd& at, Eigen::VectorXd& g) {
    // A trial point that is not finite (a step that overflowed) is refused unevaluated:
    // the cost is never asked about it.
    if (!at.allFinite()) {
      ++result.non_finite;
      g.setZero(at.size());
      return inf;
    }
    const double fx = f(at, g);
    ++result.evaluations;
    if (!std::isfinite(fx) || !g.allFinite()) ++result.non_finite;
    if (std::isfinite(fx) && g.allFinite() && fx < result.best_cost) {
      result.best_cost = fx;
      result.best = at;
      result.gradient_norm = g.norm();
    }
    g *= scale;
    // A non-finite value ends the line search (LBFGSpp throws on it); the restart
    // below goes on from the best finite point.
    return std::isfinite(fx) && g.allFinite() ? fx * scale : inf;
  };
  LBFGSpp::LBFGSParam<double> param;
  param.linesearch = LBFGSpp::LBFGS_LINESEARCH_BACKTRACKING_STRONG_WOLFE;
  constexpr int memory = 6;
  const int past = std::max(1, o.change_iterations);
  const double delta = o.change;  // relative change of the objective over `past` iterations
  LBFGSpp::BFGSMat<double> bfgs;
  bfgs.reset(static_cast<int>(n), memory);
  double fx = 1.0;  // scaled
  grad *= scale;
  Eigen::VectorXd direction = -grad, xp(n), gp(n);
  double step = 1.0 / std::max(direction.norm(), 1e-300);
  std::vector<double> history{fx};
  int restarts = 0;
  auto log_row = [&](int iteration) {
    SearchLogRow row;
    row.iteration = iteration;
    row.evaluations = result.evaluations;
    row.mean_cost = fx / scale;
    row.best_cost = result.best_cost;
    row.best = result.best;
    result.log.push_back(row);
    if (progress) progress(row);
  };
  for (int iteration = 1; iteration <= o.iterations; ++iteration) {
    if (result.gradient_norm <= result.gradient_tolerance) {
      result.converged = true;
      result.stopped_by = "gradient";
      break;
    }
    xp = x;
    gp = grad;
    const double before = fx;
    try {
      LBFGSpp::LineSearchNocedalWright<double>::LineSearch(scaled, fx, x, grad, step, direction, xp, param);
      // A line search that returns at a point that is not finite (every trial refused)
      // failed as surely as one that throws.
      if (!std::isfinite(fx) || !x.allFinite() || !grad.allFinite())
        throw std::runtime_error("the line search ended at a point that is not finite");
    } catch (const RunError&) {
      throw;  // the objective's own failure (a cost that cannot be computed), not the line search's
    } catch (const UsageError&) {
      throw;
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      // A failed line search (no descent along the direction, a non-finite value, no
      // step found): start again from the best point with an empty curvature memory,
      // as long as the restart before it made progress.
      x = result.best;
      fx = scaled(x, grad);
      if (!(fx < before) || restarts >= 20) {
        result.notes.push_back(std::string("the L-BFGS line search stopped (") + e.what() + ") after " +
                               std::to_string(restarts) + " restarts; finished with the best point found");
        result.stopped_by = "line search";
        log_row(iteration);
        break;
      }
      ++restarts;
      bfgs.reset(static_cast<int>(n), memory);
      direction = -grad;
      step = 1.0 / std::max(direction.norm(), 1e-300);
      history.assign(1, fx);
      log_row(iteration);
      continue;
    }
    log_row(iteration);
    history.push_back(fx);
    if (static_cast<int>(history.size()) > past) {
      const double old = history[history.size() - 1 - past];
      if (std::fabs(old - fx) <= delta * std::max(std::fabs(old), std::fabs(fx))) {
        result.stopped_by = "relative change";
        break;
      }
    }
    // The curvature update only when y^T s > 0 (it keeps the inverse Hessian
    // estimate positive definite, so the next direction descends).
    const Eigen::VectorXd sk = x - xp, yk = grad - gp;
    if (sk.dot(yk) > 1e-12 * sk.norm() * yk.norm()) bfgs.add_correction(sk, yk);
    bfgs.apply_Hv(grad, -1.0, direction);
    if (!(direction.dot(grad) < 0)) {
      bfgs.reset(static_cast<int>(n), memory);
      direction = -grad;
    }
    step = 1.0;
  }
  if (result.gradient_norm <= result.gradient_tolerance) {
    result.converged = true;
    result.stopped_by = "gradient";
  }
  if (result.stopped_by.empty()) result.stopped_by = "iterations";
  // Refused trials are routine on the way (a first step of length 1 can overflow a
  // metric of small entries) and said only when the search did not end by a stopping
  // test.
  if (result.non_finite > 0 && result.stopped_by != "gradient" && result.stopped_by != "relative change")
    result.notes.push_back(std::to_string(result.non_finite) +
                           " line-search trials were at a point, or gave a cost or gradient, that is not finite; "
                           "they were refused as failed steps");
  if (result.log.empty()) log_row(0);
  return result;
}

}  // namespace tsm
