// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/refine/parameters.hpp"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "tsm/base/errors.hpp"

namespace tsm {

namespace {
constexpr double kTiny = 1e-300;
}

MetricParameters::MetricParameters(const Metric& initial, Normalization normalization, bool fix_alpha,
                                   Parameterization form)
    : base_(initial),
      form_(form),
      normalization_(normalization),
      fix_alpha_(fix_alpha),
      q_(static_cast<Eigen::Index>(initial.query_names.size())),
      pieces_(static_cast<Eigen::Index>(initial.pieces.size())),
      per_piece_(form == Parameterization::cholesky ? q_ * (q_ + 1) / 2 : q_ * q_ + (fix_alpha ? 0 : 1)) {
  if (form == Parameterization::cholesky && (fix_alpha || normalization != Normalization::trace))
    throw UsageError("the Cholesky parameterization learns alpha with the unit-trace normalization");
  initial_.resize(size());
  for (Eigen::Index k = 0; k < pieces_; ++k) {
    const MetricPiece& piece = initial.pieces[static_cast<std::size_t>(k)];
    if (form == Parameterization::cholesky) {
      // L from the Cholesky factor of A = alpha M, A nudged by 1e-12 of its trace on
      // the diagonal so that a singular A (a variable that does not matter) factors.
      Eigen::MatrixXd a = piece.alpha * piece.M;
      a.diagonal().array() += 1e-12 * std::max(a.trace(), 1e-300);
      const Eigen::LLT<Eigen::MatrixXd> llt(a);
      if (llt.info() != Eigen::Success) throw UsageError("a piece's metric is not positive semi-definite");
      const Eigen::MatrixXd l = llt.matrixL();
      Eigen::Index at = k * per_piece_;
      for (Eigen::Index c = 0; c < q_; ++c)
        for (Eigen::Index r = c; r < q_; ++r) initial_(at++) = l(r, c);
      fixed_alpha_.push_back(piece.alpha);
      continue;
    }
    // Z with Z Z^T = M (unit trace), by the symmetric eigendecomposition.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(piece.M);
    Eigen::MatrixXd z = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
    double alpha = piece.alpha;  // of the unit-trace form
    if (normalization == Normalization::m00) {
      if (!(piece.M(0, 0) > 1e-12))
        throw UsageError("the M[0][0] = 1 normalization needs M[0][0] > 0 in every piece");
      alpha *= piece.M(0, 0);   // A = alpha M = (alpha M00) (M / M00)
      z /= std::sqrt(piece.M(0, 0));
    }
    Eigen::Map<Eigen::MatrixXd>(initial_.data() + k * per_piece_, q_, q_) = z;
    fixed_alpha_.push_back(alpha);
    if (!fix_alpha) initial_(k * per_piece_ + q_ * q_) = std::log(std::max(alpha, 1e-300));
  }
}

Eigen::MatrixXd MetricParameters::l_of(const Eigen::VectorXd& theta, Eigen::Index piece) const {
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(q_, q_);
  Eigen::Index at = piece * per_piece_;
  for (Eigen::Index c = 0; c < q_; ++c)
    for (Eigen::Index r = c; r < q_; ++r) l(r, c) = theta(at++);
  return l;
}

Eigen::MatrixXd MetricParameters::z_of(const Eigen::VectorXd& theta, Eigen::Index piece) const {
  return Eigen::Map<const Eigen::MatrixXd>(theta.data() + piece * per_piece_, q_, q_);
}

double MetricParameters::alpha_of(const Eigen::VectorXd& theta, Eigen::Index piece) const {
  return fix_alpha_ ? fixed_alpha_[static_cast<std::size_t>(piece)] : std::exp(theta(piece * per_piece_ + q_ * q_));
}

Eigen::MatrixXd MetricParameters::normalize(const Eigen::MatrixXd& p) const {
  const double scale = normalization_ == Normalization::trace ? p.trace() : p(0, 0);
  return p / std::max(scale, kTiny);
}

std::vector<Eigen::MatrixXd> MetricParameters::normalized(const Eigen::VectorXd& theta) const {
  std::vector<Eigen::MatrixXd> out;
  for (Eigen::Index k = 0; k < pieces_; ++k) {
    if (form_ == Parameterization::cholesky) {
      const Eigen::MatrixXd l = l_of(theta, k);
      out.push_back(normalize(l * l.transpose()));
      continue;
    }
    const Eigen::MatrixXd z = z_of(theta, k);
    out.push_back(normalize(z * z.transpose()));
  }
  return out;
}

std::vector<Eigen::MatrixXd> MetricParameters::effective(const Eigen::VectorXd& theta) const {
  if (form_ == Parameterization::cholesky) {
    std::vector<Eigen::MatrixXd> out;
    for (Eigen::Index k = 0; k < pieces_; ++k) {
      const Eigen::MatrixXd l = l_of(theta, k);
      out.push_back(l * l.transpose());
    }
    return out;
  }
  std::vector<Eigen::MatrixXd> out = normalized(theta);
  for (Eigen::Index k = 0; k < pieces_; ++k) out[static_cast<std::size_t>(k)] *= alpha_of(theta, k);
  return out;
}

Metric MetricParameters::decode(const Eigen::VectorXd& theta) const {
  Metric metric = base_;
  const std::vector<Eigen::MatrixXd> a = effective(theta);
  for (Eigen::Index k = 0; k < pieces_; ++k) {
    MetricPiece& piece = metric.pieces[static_cast<std::size_t>(k)];
    normalize_piece(a[static_cast<std::size_t>(k)], 1.0, piece);
  }
  return metric;
}

Eigen::VectorXd MetricParameters::chain(const Eigen::VectorXd& theta, const std::vector<Eigen::MatrixXd>& dA,
                                        const std::vector<Eigen::MatrixXd>& dN) const {
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(size());
  for (Eigen::Index k = 0; k < pieces_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    if (form_ == Parameterization::cholesky) {
      // A = L L^T, N = A / tr(A): dP/dA = dP/dN / tau - (<dP/dN, A> / tau^2) I; then
      // dJ/dL = 2 sym(dJ/dA) L, its lower triangle.
      const Eigen::MatrixXd l = l_of(theta, k);
      const Eigen::MatrixXd a = l * l.transpose();
      Eigen::MatrixXd g = dA[ks];
      if (!dN.empty()) {
        const double tau = std::max(a.trace(), kTiny);
        g += dN[ks] / tau;
        g.diagonal().array() -= dN[ks].cwiseProduct(a).sum() / (tau * tau);
      }
      const Eigen::MatrixXd dl = (g + g.transpose()) * l;
      Eigen::Index at = k * per_piece_;
      for (Eigen::Index c = 0; c < q_; ++c)
        for (Eigen::Index r = c; r < q_; ++r) grad(at++) = dl(r, c);
      continue;
    }
    const Eigen::MatrixXd z = z_of(theta, k);
    const Eigen::MatrixXd p = z * z.transpose();
    const double alpha = alpha_of(theta, k);
    const Eigen::MatrixXd n = normalize(p);
    // dC/dN = alpha dC/dA + dP/dN; d/dlog alpha = alpha <dC/dA, N>.
    Eigen::MatrixXd g = alpha * dA[ks];
    if (!dN.empty()) g += dN[ks];
    Eigen::MatrixXd dz;
    if (normalization_ == Normalization::trace) {
      // N = P / tr(P): dN = dP / tau - P dtau / tau^2, dP = dZ Z^T + Z dZ^T, dtau = 2 <Z, dZ>.
      const double tau = std::max(p.trace(), kTiny);
      dz = (2.0 / tau) * (g * z - (g.cwiseProduct(p).sum() / tau) * z);
    } else {
      // N = P / P00: dN = dP / P00 - P dP00 / P00^2, dP00 = 2 Z_0 . dZ_0.
      const double p00 = std::max(p(0, 0), kTiny);
      dz = (2.0 / p00) * (g * z);
      dz.row(0) -= (2.0 * g.cwiseProduct(p).sum() / (p00 * p00)) * z.row(0);
    }
    Eigen::Map<Eigen::MatrixXd>(grad.data() + k * per_piece_, q_, q_) = dz;
    if (!fix_alpha_) grad(k * per_piece_ + q_ * q_) = alpha * dA[ks].cwiseProduct(n).sum();
  }
  return grad;
}

}  // namespace tsm
