// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The parameters metric-refine searches, per piece k, in one of two forms:
//  - factor (the policy searches, and any fixed alpha or M[0][0] = 1 setting): a
//    q x q matrix Z_k with M_k = N(Z_k Z_k^T) (positive semi-definite by
//    construction) and log alpha_k. N is the normalization: unit trace (default), or
//    the seed authors' M[0][0] = 1. The effective metric is A_k = alpha_k N(Z_k Z_k^T).
//    Rotations Z -> Z R and the scale of Z leave A unchanged: q (q - 1) / 2 + 1 flat
//    directions, harmless to a policy search, costly to a quasi-Newton one;
//  - cholesky (lbfgs with learned alpha and unit trace): the q (q + 1) / 2 entries of
//    a lower-triangular L_k with A_k = L_k L_k^T, which is one-to-one up to the signs
//    of L's columns: no flat directions.
// The metric file stores A with unit trace as always.
#include <vector>

#include <Eigen/Core>

#include "tsm/metric/metric.hpp"

#include "tsm/base/names.hpp"

namespace tsm {

enum class Normalization { trace, m00 };
inline constexpr NameTable<Normalization, 2> normalization_names{
    {{{Normalization::trace, "trace"}, {Normalization::m00, "m00"}}}};
enum class Parameterization { factor, cholesky };

class MetricParameters {
 public:
  // The layout and the starting point come from `initial`. With `fix_alpha`, alpha is
  // not a parameter: it keeps the value it has in the chosen normalization.
  // `cholesky` needs a learned alpha and the unit-trace normalization.
  MetricParameters(const Metric& initial, Normalization normalization, bool fix_alpha,
                   Parameterization form = Parameterization::factor);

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

  Eigen::MatrixXd l_of(const Eigen::VectorXd& theta, Eigen::Index piece) const;

  Metric base_;
  Parameterization form_;
  Normalization normalization_;
  bool fix_alpha_;
  Eigen::Index q_, pieces_, per_piece_;
  std::vector<double> fixed_alpha_;
  Eigen::VectorXd initial_;
};

}  // namespace tsm
