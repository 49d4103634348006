#pragma once
// The parameters metric-refine searches: for each piece k, a q x q matrix Z_k with
// M_k = N(Z_k Z_k^T) (positive semi-definite by construction) and log alpha_k. N is
// the normalization: unit trace (default), or the seed authors' M[0][0] = 1. The
// effective metric of a piece is A_k = alpha_k N(Z_k Z_k^T); the metric file stores it
// with unit trace as always.
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"

namespace tsm {

enum class Normalization { trace, m00 };

class MetricParameters {
 public:
  // The layout and the starting point come from `initial`. With `fix_alpha`, alpha is
  // not a parameter: it keeps the value it has in the chosen normalization.
  MetricParameters(const Metric& initial, Normalization normalization, bool fix_alpha);

  Eigen::Index size() const { return pieces_ * per_piece_; }
  Eigen::Index pieces() const { return pieces_; }
  const Eigen::VectorXd& initial() const { return initial_; }

  Metric decode(const Eigen::VectorXd& theta) const;
  // N_k(theta): the normalized matrices (for the anchoring penalty).
  std::vector<Eigen::MatrixXd> normalized(const Eigen::VectorXd& theta) const;
  std::vector<Eigen::MatrixXd> effective(const Eigen::VectorXd& theta) const;  // A_k

  // d/dtheta from dC/dA_k (the cost) and dP/dN_k (the penalty), both symmetric.
  Eigen::VectorXd chain(const Eigen::VectorXd& theta, const std::vector<Eigen::MatrixXd>& dA,
                        const std::vector<Eigen::MatrixXd>& dN) const;

 private:
  Eigen::MatrixXd z_of(const Eigen::VectorXd& theta, Eigen::Index piece) const;
  double alpha_of(const Eigen::VectorXd& theta, Eigen::Index piece) const;
  Eigen::MatrixXd normalize(const Eigen::MatrixXd& p) const;

  Metric base_;
  Normalization normalization_;
  bool fix_alpha_;
  Eigen::Index q_, pieces_, per_piece_;
  std::vector<double> fixed_alpha_;
  Eigen::VectorXd initial_;
};

}  // namespace tsm
