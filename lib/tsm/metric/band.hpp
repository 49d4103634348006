// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The predictive band of a blend (blend --uncertainty): the standard deviation of a
// new demonstration's samples at query q, normalized time s and DMP row d,
//
//   sd(q, s, d)^2 = c_p^2 (1 + sum_i w_i^2) phi(q)^gamma_p V_p(q, s, d) + f_d^2,
//   V_p(q, s, d)  = sum_i k_i r_i(s, d)^2 / sum_i k_i,    k_i = exp(-beta_p alpha_p d_i^2),
//   r_i(s, d)^2   = e_i(s, d)^2 / ((1 + sum_k w_(-i)k^2) phi_i^gamma_p),
//
// with p the metric piece that covers s, w the blend's weights at q, d_i^2 =
// (q - q_i)^T M_p (q - q_i), e_i the leave-one-out residual of demonstration i (its
// samples minus the blend of the others at its own query, with their weights w_(-i)
// under the piece that covers each node), taken on the samples a leave-one-out
// compares (bindings.hpp's remove_bound_parts: a bound end's own term drops out, so
// the band closes where a binding pins the blend), and f_d^2 the mean over the
// demonstrations of their DMP fit's squared RMSE in row d (what the DMP itself does
// not reproduce of a recording's samples). phi is the squared distance to the nearest
// demonstration, min_i d_i^2 at q and min_(k != i) d_ik^2 for a held-out i, over the
// median of the latter (floored at 1e-6): with gamma_p > 0 the band narrows near a
// demonstration and widens away from all of them, as a smooth function's blend error
// does (gamma = 2: an error that grows as the squared distance), and with gamma_p = 0
// it does not, as noise does.
//
// Why this form. For a linear smoother yhat(q) = sum_i w_i y_i of samples y_i = f(q_i)
// + eps_i with independent noise of variance sigma^2, a new sample at q misses the
// blend by f(q) - sum_i w_i f(q_i) + eps - sum_i w_i eps_i, of variance
// sigma^2 (1 + sum_i w_i^2) plus the bias squared. A held-out residual e_i has that
// form at q_i with w_(-i), so r_i^2 estimates sigma^2 (plus a bias term) at q_i; V
// pools the r_i^2 near q (beta_p = 0: all of them alike) and c_p absorbs what the
// pooling misses. With equal weights over k demonstrations (alpha = 0) whose values
// have sample variance S^2, the band with c = 1 is sd^2 = (1 + 1/k) S^2 exactly, the
// predictive variance of a new draw from a normal of unknown mean (a test checks it).
// A local-linear fit's weights grow as it extrapolates, and 1 + sum_i w_i^2 with them,
// so the band widens outside the demonstrations.
//
// Calibration (calibrate_bands; metric-init, metric-refine and segment call it on the
// metric they write): per piece, each demonstration j is held out and given the band
// of the others, s_j^2 = (1 + sum_k w_(-j)k^2) V_(-j)(q_j) (V over i != j), which is
// compared with |e_j| over the piece's nodes and rows. For each distance exponent gamma
// in {0, 0.5, 1, 2} and pooling beta in {0, 1/16, 1/4, 1} the scale c is the 95 %
// quantile of |e_j| / s_j over 1.96, so that 95 % of the held-out entries lie within 1.96 c s_j (the quantile, not a Gaussian fit:
// held-out errors have heavier tails than a normal, and the 2.5 and 97.5 % quantiles are
// what minimizes the interval score). The candidates are scored by the interval score
// at 95 % (Gneiting and Raftery 2007: 2 * 1.96 c s + 40 * the miss beyond it) summed
// over each held-out demonstration, and chosen by the project's rule (ModelSelector):
// the simplest (gamma 0, beta 0; then one of them nonzero) unless the lowest-score one
// is significantly better on those paired scores. So a handful of demonstrations (LASA's
// six per fold) keeps the plain band, and on a grid, where every held-out demonstration
// lies one spacing from the others and the scores cannot tell the exponents apart,
// gamma stays 0. Within a row, s_j^2 is floored at 1e-12 of the row's mean e^2 (a row the
// others reproduce exactly); a row with no residual at all is left out. Work: the
// residuals cost O(n m (q^2 + nodes rows)) for m = min(n, 1000) held out, the
// calibration O(16 n h rows nodes) for h = min(m, 200) and at most 100 nodes a piece.
//
// A band is not a bound: it says how far a new demonstration at q would likely lie
// from the blend if the demonstrations were draws of the same process, and nothing
// about a query the demonstrations do not cover (support.hpp's extrapolation check).
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tsm/dmp/dmp.hpp"
#include "tsm/dmp/normalized_rollouts.hpp"
#include "tsm/metric/metric.hpp"

namespace tsm {

// The pooling candidates of the calibration (beta, a fraction of the piece's alpha).
inline const std::vector<double> band_pooling_candidates{0.0, 1.0 / 16, 0.25, 1.0};
// The distance exponents (gamma).
inline const std::vector<double> band_distance_candidates{0.0, 0.5, 1.0, 2.0};

// What the band needs of the demonstrations, per node j of `samples`' grid.
struct BandResiduals {
  // Above held_limit demonstrations, the residuals of every k-th are made
  // (k = ceil(n / held_limit)) and only those take part in the pooling; the
  // calibration holds out at most calibration_limit of those and scores at most
  // calibration_nodes nodes per piece (every k-th).
  static constexpr std::size_t held_limit = 1000, calibration_limit = 200, calibration_nodes = 100;
  std::vector<Eigen::Index> held;  // the demonstrations with residuals
  Eigen::VectorXd mask;            // per demonstration: 1 for those, else 0 (their columns are 0)
  Eigen::MatrixXd squared;     // rows x (demos * nodes), node j in columns [j demos, (j + 1) demos): e_i(s_j)^2
  Eigen::MatrixXd normalized;  // the same layout: r_i(s_j)^2
  Eigen::MatrixXd leverage;    // pieces x demos: 1 + sum_k w_(-i)k^2
  Eigen::MatrixXd nearness;    // pieces x demos: phi_i
  Eigen::VectorXd nearest_median;  // per piece: the median of min_(k != i) d_ik^2 that phi is relative to
  auto node_normalized(std::size_t j) const {
    return normalized.middleCols(static_cast<Eigen::Index>(j) * leverage.cols(), leverage.cols());
  }
};

// The leave-one-out residuals of the demonstrations (queries: one column each) on
// `samples` (loo_rollouts, or remove_bound_parts of the set's rollouts), under
// `metric`'s pieces. Needs two demonstrations (with one, every residual is 0).
BandResiduals band_residuals(const NormalizedRollouts& samples, const Metric& metric, const Eigen::MatrixXd& queries);

// f_d^2: the mean over the set's demonstrations of rmse_per_dof(d)^2, per row.
Eigen::VectorXd fit_variance(const DmpSet& set);

// The band's entries: per position row its own (first row, 1), per orientation group
// one (its first row, 3), in row order; and their names, NAME_sd.
std::vector<std::pair<Eigen::Index, Eigen::Index>> band_parts(const DmpSet& set);
std::vector<std::string> band_names(const DmpSet& set);

// phi(q)^gamma of the piece (its band's distance exponent) from the squared
// distances at q under the piece and the piece's nearest_median. No allocation.
double band_nearness(const MetricPiece& piece, double median, const Eigen::Ref<const Eigen::VectorXd>& squared_distances);

// The pooling kernel k_i = mask_i exp(-beta alpha (d_i^2 - min_k d_k^2)) from squared
// distances under the piece, the minimum over the masked-in (a non-finite distance:
// the nearest of them alone). No allocation.
void band_kernel(const MetricPiece& piece, const Eigen::Ref<const Eigen::VectorXd>& squared_distances,
                 const Eigen::Ref<const Eigen::VectorXd>& mask, Eigen::Ref<Eigen::VectorXd> out);

// What the calibration found for one piece.
struct BandCalibration {
  PieceBand band;
  double held_out = 0;                  // entries compared (held-out demonstrations x nodes x rows)
  double coverage68 = 0, coverage95 = 0;  // share of them with |e_j| <= 1 (1.96) times c s_j
};

// Calibrates every piece's band (metric.pieces[p].band) on the set's demonstrations,
// as above; returns what it found per piece. With fewer than three demonstrations,
// each piece gets scale 1 and pooling 0 (nothing to hold out against).
std::vector<BandCalibration> calibrate_bands(const DmpSet& set, Metric& metric);

}  // namespace tsm
