// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/logs.hpp"

#include <optional>

#include "tsm/base/text.hpp"
#include "tsm/formats/trajectory_csv.hpp"

namespace tsm {

namespace {
// A CSV cell: quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string csv_cell(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}
}  // namespace

std::string format_init_log(const MetricInitReport& report) {
  std::string out = "piece,candidate,kernel,ridge,matrix,evaluation,alpha,loo_cost,chosen\n";
  for (const BandwidthLogRow& row : report.evaluations) {
    const PieceReport& piece = report.pieces.at(row.piece);
    const CandidateReport& c = piece.candidates.at(row.candidate);
    out += std::to_string(row.piece) + "," + std::to_string(row.candidate) + "," + kernel_name(c.kernel) + "," +
           format_number(c.ridge) + "," + matrix_name(c.shape) + "," +
           std::to_string(row.evaluation.evaluation) + "," + format_number(row.evaluation.alpha) + "," +
           format_number(row.evaluation.cost) + "," + (c.chosen ? "1" : "0") + "\n";
  }
  return out;
}

std::string format_refine_log(const RefineResult& result) {
  std::vector<std::string> names{"iteration", "evaluations", "mean_cost", "best_cost"};
  const std::size_t pieces = result.log.empty() ? 0 : result.log.front().piece_costs.size();
  for (std::size_t k = 0; k < pieces; ++k) names.push_back("piece_" + std::to_string(k));
  Eigen::MatrixXd rows(static_cast<Eigen::Index>(result.log.size()), static_cast<Eigen::Index>(names.size()));
  for (std::size_t r = 0; r < result.log.size(); ++r) {
    const auto& row = result.log[r];
    const auto i = static_cast<Eigen::Index>(r);
    rows(i, 0) = row.search.iteration;
    rows(i, 1) = static_cast<double>(row.search.evaluations);
    rows(i, 2) = row.search.mean_cost;
    rows(i, 3) = row.search.best_cost;
    for (std::size_t k = 0; k < pieces; ++k) rows(i, static_cast<Eigen::Index>(4 + k)) = row.piece_costs[k];
  }
  return format_csv_table(names, rows);
}

std::string format_segment_log(const SegmentResult& result) {
  std::string out = "step,kind,boundary,distance,rmse_increase,p,merged\n";
  auto row = [&](std::size_t step, const char* kind, double boundary, std::optional<double> distance,
                 std::optional<double> increase, std::optional<double> p, bool merged) {
    auto cell = [](std::optional<double> v) { return v ? format_number(*v) : std::string(); };
    out += std::to_string(step) + "," + kind + "," + format_number(boundary) + "," + cell(distance) + "," +
           cell(increase) + "," + cell(p) + "," + (merged ? "1" : "0") + "\n";
  };
  std::size_t step = 0;
  for (const Merge& m : result.merges)
    if (!m.heldout) row(++step, m.meaningless ? "meaningless" : "threshold", m.t_boundary, m.distance, {}, {}, true);
  for (const auto& round : result.heldout_rounds) {
    ++step;
    for (const HeldoutTrial& t : round) row(step, "heldout", t.boundary, {}, t.rmse_increase, t.p, t.merged);
  }
  ++step;
  for (std::size_t k = 0; k < result.boundary_evidence.size(); ++k) {
    const HeldoutTrial& e = result.boundary_evidence[k];
    row(step, "evidence", e.boundary, k < result.final_distances.size() ? std::optional<double>(result.final_distances[k])
                                                                         : std::nullopt,
        e.rmse_increase, e.p, false);
  }
  return out;
}

std::string format_demos_log(const std::vector<std::string>& query_names, const std::vector<GeneratedDemo>& demos) {
  std::string out = "demo,id";
  for (const std::string& q : query_names) out += "," + q;
  out += ",samples,duration,path_length,displacement\n";
  for (std::size_t k = 0; k < demos.size(); ++k) {
    const GeneratedDemo& d = demos[k];
    const Trajectory& tr = d.trajectory;
    double path = 0;
    for (Eigen::Index i = 1; i < tr.samples(); ++i) path += (tr.y.row(i) - tr.y.row(i - 1)).norm();
    const double duration = tr.samples() ? tr.t(tr.samples() - 1) - tr.t(0) : 0.0;
    const double displacement = tr.samples() ? (tr.y.row(tr.samples() - 1) - tr.y.row(0)).norm() : 0.0;
    out += std::to_string(k + 1) + "," + csv_cell(d.entry.id);
    for (Eigen::Index j = 0; j < d.entry.query.size(); ++j) out += "," + format_number(d.entry.query(j));
    out += "," + std::to_string(tr.samples()) + "," + format_number(duration) + "," + format_number(path) + "," +
           format_number(displacement) + "\n";
  }
  return out;
}

}  // namespace tsm
