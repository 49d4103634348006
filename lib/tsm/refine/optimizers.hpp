// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Policy search over a parameter vector theta for a cost to minimize. The black-box
// methods draw each rollout's exploration from its own seeded stream (seed,
// iteration, rollout), evaluate the rollouts of an iteration on several threads and
// reduce them in rollout order, so the result is the same for any thread count.
// Every method returns the best parameters it evaluated (the start included).
//
//   power  PoWER (Kober and Peters, Policy search for motor primitives in robotics,
//          NIPS 2008 / Machine Learning 2011): theta <- theta + sum_j R_j eps_j / sum_j R_j
//          over the best `rollouts` rollouts of all so far (importance sampling),
//          eps_j = theta_j - theta, with R_j = exp(-h (c_j - c_min) / (c_max - c_min)).
//   pi2    PI^2 in its black-box form (Stulp and Sigaud, Path integral policy
//          improvement with covariance matrix adaptation, ICML 2012): the same
//          exponentiated normalized costs (h = 10) over the current batch,
//          theta <- sum_k P_k theta_k, and the exploration decays by `decay` per update.
//   pg     PGPE (Sehnke et al., Parameter-exploring policy gradients, Neural Networks
//          23(4), 2010) with symmetric sampling: mu += a_mu sum_k r_k eps_k,
//          sigma += a_sigma sum_k s_k (eps_k^2 - sigma^2) / sigma, costs normalized by the
//          batch's spread (a_mu = 0.2, a_sigma = 0.1).
//   cmaes  CMA-ES, (mu/mu_w, lambda) with cumulative step-size adaptation and rank-one
//          plus rank-mu covariance updates, with the default constants of Hansen's
//          tutorial (The CMA Evolution Strategy: A Tutorial, 2016, table 1).
//   lbfgs  limited-memory BFGS (Debian's LBFGSpp) with the strong Wolfe line search of
//          Nocedal and Wright (Numerical Optimization, algorithms 3.5 and 3.6) on a cost
//          with a gradient; it stops when the gradient norm falls below `tolerance`
//          times the initial cost, or when the cost has stopped falling
//          (search_lbfgs). A line search that fails (LBFGSpp throws) restarts the
//          solver from the best point with a fresh memory while restarts make
//          progress; then the run ends at the best point found, with a note.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tsm {

using Objective = std::function<double(const Eigen::VectorXd&)>;           // thread-safe
using GradientObjective = std::function<double(const Eigen::VectorXd&, Eigen::VectorXd&)>;

struct SearchOptions {
  int iterations = 50;
  int rollouts = 16;
  double sigma = 0.03;        // initial exploration per parameter
  std::uint64_t seed = 1;
  int threads = 1;
  double h = 10;              // PoWER and PI^2 cost sharpness
  double decay = 0.95;        // PI^2 exploration decay per update
  double tolerance = 1e-6;    // lbfgs: gradient norm, relative to the initial cost
  // lbfgs: the search also ends when the objective fell by less than `change`
  // (relative) over the last `change_iterations` iterations.
  double change = 1e-4;
  int change_iterations = 10;
};

struct SearchLogRow {
  int iteration = 0;
  long evaluations = 0;
  double mean_cost = 0;       // of the iteration's rollouts
  double best_cost = 0;       // so far
  Eigen::VectorXd best;       // the parameters of best_cost
};

struct SearchResult {
  Eigen::VectorXd best;
  double best_cost = 0;
  double start_cost = 0;
  long evaluations = 0;
  std::vector<SearchLogRow> log;
  std::vector<std::string> notes;
  bool converged = false;     // lbfgs: the gradient test passed, and nothing else
  // lbfgs: what ended the search: "gradient" (the gradient test), "relative change"
  // (SearchOptions::change), "iterations" (the bound), "line search" (it failed and a
  // restart made no progress), "nothing to search" (a zero cost or gradient at the start).
  std::string stopped_by;
  double gradient_norm = -1;  // lbfgs: at the best point
  double gradient_tolerance = -1;
  // lbfgs: line-search trials at a point that is not finite (never evaluated) or
  // whose cost or gradient was not finite (rejected, as a failed step).
  long non_finite = 0;
};

using SearchProgress = std::function<void(const SearchLogRow&)>;

SearchResult search_power(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                          const SearchProgress& progress = {});
SearchResult search_pi2(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                        const SearchProgress& progress = {});
SearchResult search_pgpe(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                         const SearchProgress& progress = {});
SearchResult search_cmaes(const Objective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                          const SearchProgress& progress = {});
// L-BFGS (memory 6) with the strong-Wolfe line search of Nocedal and Wright and the
// curvature memory of LBFGSpp; `iterations` bounds the iterations, each logged (and
// passed to `progress`). It stops when the gradient norm is below tolerance times the
// starting cost (converged), or when the objective fell by less than `change`
// (relative, default 1e-4) over `change_iterations` (10) iterations; stopped_by says
// which. The curvature pair of a step is kept only when y^T s > 0, a
// non-descent direction is replaced by the steepest one, and a failed line search
// (a non-finite value included) restarts from the best point with an empty memory.
SearchResult search_lbfgs(const GradientObjective& f, const Eigen::VectorXd& start, const SearchOptions& o,
                          const SearchProgress& progress = {});

// Evaluates f at every point on `threads` threads; costs in point order.
std::vector<double> evaluate_all(const Objective& f, const std::vector<Eigen::VectorXd>& points, int threads);

}  // namespace tsm
