// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/support.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace tsm {

QuerySupport::QuerySupport(const Eigen::MatrixXd& queries, const Metric& metric) {
  const Eigen::Index n = queries.cols();
  centroid_ = n ? Eigen::VectorXd(queries.rowwise().mean()) : Eigen::VectorXd::Zero(queries.rows());
  if (n < 2) return;
  const Eigen::MatrixXd centred = queries.colwise() - centroid_;
  for (std::size_t p = 0; p < metric.pieces.size(); ++p) {
    const MetricPiece& piece = metric.pieces[p];
    if (!(piece.alpha > 0) || piece.M.size() == 0) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> m(piece.M);
    const double top = m.eigenvalues().cwiseAbs().maxCoeff();
    if (!(top > 0)) continue;
    std::vector<Eigen::Index> kept;
    for (Eigen::Index k = 0; k < m.eigenvalues().size(); ++k)
      if (m.eigenvalues()(k) > 1e-9 * top) kept.push_back(k);
    Eigen::MatrixXd projection(static_cast<Eigen::Index>(kept.size()), queries.rows());
    for (std::size_t k = 0; k < kept.size(); ++k)
      projection.row(static_cast<Eigen::Index>(k)) = m.eigenvectors().col(kept[k]).transpose();
    const Eigen::MatrixXd z = projection * centred;
    Eigen::MatrixXd s = z * z.transpose() / static_cast<double>(n);
    const double ridge = 1e-12 * std::max(s.trace(), 1e-300);
    s.diagonal().array() += ridge;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e(s);
    const Eigen::VectorXd inv_sqrt = e.eigenvalues().cwiseMax(ridge).cwiseSqrt().cwiseInverse();
    Piece out;
    out.whiten = inv_sqrt.asDiagonal() * e.eigenvectors().transpose() * projection;
    out.farthest = (out.whiten * centred).colwise().norm().maxCoeff();
    out.index = p;
    if (out.farthest > 0) pieces_.push_back(std::move(out));
  }
}

QuerySupport::Verdict QuerySupport::check(const Eigen::Ref<const Eigen::VectorXd>& query) const {
  Verdict v;
  for (const Piece& p : pieces_) {
    const double r = (p.whiten * (query - centroid_)).norm() / p.farthest;
    if (!(r <= v.ratio)) {  // NaN counts as outside
      v.ratio = r;
      v.piece = p.index;
    }
  }
  v.outside = !(v.ratio <= kThreshold);
  if (pieces_.empty()) v.outside = false;
  return v;
}

}  // namespace tsm
