// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/metric.hpp"

#include <algorithm>

#include <cmath>


#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"

namespace tsm {

std::size_t Metric::piece_at(double t) const {
  for (std::size_t k = 0; k + 1 < pieces.size(); ++k)
    if (t < pieces[k].t_end) return k;
  return pieces.size() - 1;
}

void normalize_piece(const Eigen::MatrixXd& raw, double alpha, MetricPiece& piece) {
  const Eigen::Index n = raw.rows();
  // Scaled by a power of two near the largest entry first (exact), so that a matrix
  // near the largest double keeps its trace finite.
  const double largest = raw.cwiseAbs().maxCoeff();
  const double s = largest > 0 && std::isfinite(largest) ? std::ldexp(1.0, std::ilogb(largest)) : 1.0;
  const Eigen::MatrixXd scaled = raw / s;
  const double trace = scaled.trace();
  if (!(trace * s > 1e-300) || !std::isfinite(trace)) {
    piece.M = Eigen::MatrixXd::Identity(n, n) / static_cast<double>(n);
    piece.alpha = 0;
    return;
  }
  piece.M = 0.5 * (scaled + scaled.transpose()) / trace;
  piece.alpha = alpha > 0 ? alpha * s * trace : 0.0;
  if (!std::isfinite(piece.alpha))
    throw RunError("the bandwidth alpha x trace(M) = " + format_number(alpha) + " x " + format_number(trace) + " x 2^" +
                   std::to_string(std::ilogb(s)) + " overflows a double");
}

Eigen::MatrixXd paper_form(const MetricPiece& piece) {
  const double m00 = piece.M(0, 0);
  return m00 > 0 ? Eigen::MatrixXd(piece.M / m00) : piece.M;
}

std::string kernel_name(Kernel kernel) { return kernel_names.name(kernel); }

void require_same_queries(const Metric& metric, const std::vector<std::string>& query_names,
                          const std::string& metric_file) {
  if (metric.query_names == query_names) return;
  auto join = [](const std::vector<std::string>& v) {
    std::string s = "[";
    for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + v[k];
    return s + "]";
  };
  throw InputError(metric_file, 0,
                   "query names " + join(metric.query_names) + " differ from the DMP set's " + join(query_names));
}

}  // namespace tsm
