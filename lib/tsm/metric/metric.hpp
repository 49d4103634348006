// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A time-dependent Mahalanobis metric on query space (paper eq. 2 and 4): pieces
// that cover the time axis [0, duration] in order, each with its matrix M, its
// bandwidth alpha and an optional cutoff rho.
//
// Time: piece times are seconds on the metric's reference axis [0, duration] (the
// mean demonstration duration when metric-init made it). A blend of duration T maps
// its time t to the metric time t * duration / T, so demonstrations of different
// durations share the pieces in normalized time; when every duration is equal, the
// metric time is the blend's own time.
//
// Normalization: M is stored with unit trace, so that it stays well defined when a
// query variable does not matter in a piece (the seed authors' M[0][0] = 1 form
// breaks when M[0][0] is near 0), and its scale lives in alpha: the weight of a
// demonstration is exp(-alpha (q - q_i)^T M (q - q_i)).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tsm/base/names.hpp"

namespace tsm {

// How a piece turns kernel values into blend weights (metric/weights.hpp).
// (kernels.hpp: the table of kernels, their weights and how they are chosen.)
enum class Kernel {
  gaussian,        // paper eq. 1: w_i = s_i / sum_j s_j, a convex combination
  local_linear,    // locally weighted linear regression on the query (Ude et al. 2010), with a ridge
  local_quadratic  // locally weighted quadratic regression on the query (local_quadratic.hpp), with a ridge
};

// A piece's predictive band (band.hpp): sd^2 = scale^2 (1 + sum_i w_i^2) phi^distance V
// + f^2, the residuals in V pooled with k_i = exp(-pooling alpha d_i^2), phi the squared
// distance to the nearest demonstration (relative). Calibrated by leave-one-out.
struct PieceBand {
  double scale = 1;     // c_p > 0
  double pooling = 0;   // beta_p >= 0, a fraction of alpha
  double distance = 0;  // gamma_p >= 0
};

struct MetricPiece {
  double t_begin = 0, t_end = 1;
  Eigen::MatrixXd M;              // unit trace, symmetric positive semi-definite
  double alpha = 1;               // bandwidth, >= 0 (0: every demonstration weighs the same)
  std::optional<double> rho;      // cutoff: s_i = 0 where d_i^2 > rho * mean_j d_j^2 (nearest kept)
  Kernel kernel = Kernel::gaussian;
  double ridge = 0;               // local regression: lambda >= 0 on the whitened slopes (infinity: gaussian)
  std::optional<PieceBand> band;  // unset: no calibrated band (a hand-written metric)
};

// The ridges the leave-one-out chooses a local-linear piece's from (metric-init's
// kernel choice, metric-refine's choice again at the refined matrix).
inline const std::vector<double> default_ridge_candidates{1e-4, 1e-2, 1, 100};

inline constexpr NameTable<Kernel, 3> kernel_names{{{{Kernel::gaussian, "gaussian"},
                                                      {Kernel::local_linear, "local-linear"},
                                                      {Kernel::local_quadratic, "local-quadratic"}}}};
// kernel_names.name(kernel).
std::string kernel_name(Kernel kernel);

// A query variable bound to a degree of freedom's start or goal (LASA's start point,
// reach's target): the blended DMP is then rolled out from, or to, the bound value.
// How each demonstration is carried to the bound value (bindings.hpp):
//  - offset: the DMP's own start and goal adaptation on top of the blended forcing
//    terms (the start offset fades as the transformation system's response h(s));
//  - similarity (start bindings only, every DOF's start bound, all of them so): each
//    demonstration rotated and scaled about the goal so that its start lands on the
//    query's, which for a DMP is its forcing term rotated and scaled (after Koutras
//    and Doulgeri, "A novel DMP formulation for global and frame independent spatial
//    scaling in the task space", IEEE RO-MAN 2020).
//
// An orientation group's start or goal (base/orientation.hpp) can be bound to a query
// variable that is an angle theta (rad) about a fixed axis a: the bound orientation is
//
//   o(theta) = Exp(theta a) o_0       (o_0 the orientation at theta = 0),
//
// and the blended orientation q(s) is turned onto it by the same fade as a position's
// offset, on the sphere: q(s) <- Exp(f(s) Log(o(theta) o_hat^-1)) q(s), with o_hat the
// blend's own goal (start) and f = 1 - h (h) for a goal (start). Or four query
// variables (w, x, y, z) are the bound orientation itself, o = q / |q| (either sign):
// the same fade.
struct AxisBinding {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();      // a, unit
  Eigen::Vector4d at_zero = Eigen::Vector4d(1, 0, 0, 0);  // o_0, unit, w first
};

struct QueryBinding {
  enum class To { start, goal };
  enum class Transport { offset, similarity };
  static constexpr NameTable<To, 2> to_names{{{{To::start, "start"}, {To::goal, "goal"}}}};
  static constexpr NameTable<Transport, 2> transport_names{
      {{{Transport::offset, "offset"}, {Transport::similarity, "similarity"}}}};
  std::string query;  // a query name
  std::string dof;    // a degree of freedom of the DMP set, or with `axis` an orientation group's name
  To to = To::start;
  Transport transport = Transport::offset;
  std::optional<AxisBinding> axis = std::nullopt;  // set: `query` is an angle about axis->axis (offset transport only)
  // set: these four query variables (w, x, y, z; `query` is the first) are the
  // orientation group's bound orientation
  std::optional<std::array<std::string, 4>> quaternion = std::nullopt;
  bool orientation() const { return axis || quaternion; }
};

// The metric alone: what blending needs. How it was made (its record) travels beside
// it, as metric_io.hpp's RecordedMetric, so that this header and the blender's know
// no file format.
struct Metric {
  std::vector<std::string> query_names;
  double duration = 1;
  std::vector<MetricPiece> pieces;
  std::vector<QueryBinding> bindings;

  // The piece that covers metric time t (the first for t < 0, the last past the end).
  std::size_t piece_at(double t) const;
};

// Splits a raw positive semi-definite matrix into the stored form: M / trace(M) and
// alpha * trace(M). A zero matrix is returned as I / n with alpha 0 (uniform weights).
void normalize_piece(const Eigen::MatrixXd& raw, double alpha, MetricPiece& piece);

// The paper's form of a stored piece: M / M[0][0] (for comparison with the paper);
// NaN-free: when M[0][0] is 0 the matrix is returned as is.
Eigen::MatrixXd paper_form(const MetricPiece& piece);

// UsageError unless the metric's query names equal the DMP set's.
void require_same_queries(const Metric& metric, const std::vector<std::string>& query_names,
                          const std::string& metric_file);

}  // namespace tsm
