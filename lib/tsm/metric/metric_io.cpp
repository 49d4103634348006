// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/metric/metric_io.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "tsm/base/errors.hpp"
#include "tsm/io/text.hpp"

namespace tsm {

Json matrix_json(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::optional<Eigen::MatrixXd> matrix_of_json(const Json& rows, Eigen::Index n) {
  if (!rows.is_array() || static_cast<Eigen::Index>(rows.size()) != n) return std::nullopt;
  Eigen::MatrixXd m(n, n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const Json& row = rows[static_cast<std::size_t>(r)];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != n) return std::nullopt;
    for (Eigen::Index c = 0; c < n; ++c) {
      const Json& v = row[static_cast<std::size_t>(c)];
      if (!v.is_number()) return std::nullopt;
      m(r, c) = v.get<double>();
    }
  }
  return m;
}

Json metric_to_json(const RecordedMetric& metric) {
  Json doc = Json::object();
  doc["format"] = "tsm-metric";
  doc["version"] = 1;
  doc["query_names"] = metric.query_names;
  doc["kernel"] = "gaussian";
  doc["normalization"] = "unit-trace";
  doc["duration"] = metric.duration;
  Json pieces = Json::array();
  for (const MetricPiece& p : metric.pieces) {
    Json j = Json::object();
    j["t_begin"] = p.t_begin;
    j["t_end"] = p.t_end;
    j["M"] = matrix_json(p.M);
    j["alpha"] = p.alpha;
    if (p.rho) j["rho"] = *p.rho;
    if (p.kernel != Kernel::gaussian) {
      j["kernel"] = kernel_name(p.kernel);
      j["ridge"] = p.ridge;
    }
    pieces.push_back(std::move(j));
  }
  doc["pieces"] = std::move(pieces);
  if (!metric.bindings.empty()) {
    Json bindings = Json::array();
    for (const QueryBinding& b : metric.bindings) {
      Json j{{"query", b.query}, {"dof", b.dof}, {"to", b.to == QueryBinding::To::start ? "start" : "goal"}};
      if (b.transport == QueryBinding::Transport::similarity) j["transport"] = "similarity";
      bindings.push_back(std::move(j));
    }
    doc["bindings"] = std::move(bindings);
  }
  if (!metric.record.empty()) doc["record"] = metric.record;
  return doc;
}

RecordedMetric metric_from_document(const Document& doc) {
  const Node root = Node::root(doc);
  require_format(root, "tsm-metric", 1);
  RecordedMetric metric;
  const Node names = root.at("query_names");
  metric.query_names = names.strings();
  if (metric.query_names.empty()) names.fail("expected at least one query name");
  const auto n = static_cast<Eigen::Index>(metric.query_names.size());
  if (root.has("kernel") && root.at("kernel").string() != "gaussian")
    root.at("kernel").fail("unknown kernel \"" + excerpt(root.at("kernel").string()) + "\", expected gaussian");
  if (root.has("normalization") && root.at("normalization").string() != "unit-trace")
    root.at("normalization").fail("expected unit-trace");
  const Node duration = root.at("duration");
  metric.duration = duration.number();
  if (!(metric.duration > 0)) duration.fail("expected a positive duration in seconds");

  const Node pieces = root.at("pieces");
  if (pieces.size() == 0) pieces.fail("expected at least one piece");
  for (const Node& node : pieces.items()) {
    MetricPiece p;
    p.t_begin = node.at("t_begin").number();
    p.t_end = node.at("t_end").number();
    if (!(p.t_end > p.t_begin)) node.at("t_end").fail("expected t_end > t_begin");
    const double tolerance = 1e-9 * std::max(1.0, metric.duration);
    if (metric.pieces.empty()) {
      if (std::fabs(p.t_begin) > tolerance) node.at("t_begin").fail("the first piece must begin at 0");
    } else {
      const double previous = metric.pieces.back().t_end;
      if (p.t_begin < previous - tolerance)
        node.at("t_begin").fail("overlaps the previous piece, which ends at " + format_number(previous));
      if (p.t_begin > previous + tolerance)
        node.at("t_begin").fail("leaves a gap after the previous piece, which ends at " + format_number(previous));
      p.t_begin = previous;
    }
    const Node m = node.at("M");
    if (static_cast<Eigen::Index>(m.size()) != n)
      m.fail("has " + std::to_string(m.size()) + " rows, expected " + std::to_string(n) + " (one per query name)");
    Eigen::MatrixXd raw(n, n);
    for (Eigen::Index r = 0; r < n; ++r) {
      const Node row = m.at(static_cast<std::size_t>(r));
      const std::vector<double> values = row.numbers();
      if (static_cast<Eigen::Index>(values.size()) != n)
        row.fail("has " + std::to_string(values.size()) + " columns, expected " + std::to_string(n) +
                 " (M must be square, one row and column per query name)");
      for (Eigen::Index c = 0; c < n; ++c) raw(r, c) = values[static_cast<std::size_t>(c)];
    }
    const double scale = std::max(1e-300, raw.cwiseAbs().maxCoeff());
    if ((raw - raw.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) m.fail("is not symmetric");
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(raw);
    if (eig.eigenvalues().minCoeff() < -1e-9 * scale)
      m.fail("has the negative eigenvalue " + format_number(eig.eigenvalues().minCoeff()) +
             ", expected positive semi-definite");
    if (!(raw.trace() > 0)) m.fail("is zero; for uniform weights give any M with alpha 0");
    double alpha = 1;
    if (node.has("alpha")) {
      alpha = node.at("alpha").number();
      if (alpha < 0) node.at("alpha").fail("expected a bandwidth >= 0");
    }
    try {
      normalize_piece(raw, alpha, p);
    } catch (const RunError& e) {
      (node.has("alpha") ? node.at("alpha") : m).fail(e.what());
    }
    if (node.has("rho") && !node.at("rho").json().is_null()) {
      const Node rho = node.at("rho");
      p.rho = rho.number();
      if (!(*p.rho > 0)) rho.fail("expected a cutoff > 0");
    }
    if (node.has("kernel")) {
      const Node kernel = node.at("kernel");
      const std::string name = kernel.string();
      if (name == "local-linear") p.kernel = Kernel::local_linear;
      else if (name != "gaussian")
        kernel.fail("unknown kernel \"" + excerpt(name) + "\", expected gaussian or local-linear");
    }
    if (node.has("ridge")) {
      const Node ridge = node.at("ridge");
      p.ridge = ridge.number();
      if (!(p.ridge >= 0) || !std::isfinite(p.ridge)) ridge.fail("expected a ridge >= 0");
      if (p.kernel != Kernel::local_linear) ridge.fail("a ridge needs kernel: local-linear");
    }
    metric.pieces.push_back(std::move(p));
  }
  const double end = metric.pieces.back().t_end;
  if (std::fabs(end - metric.duration) > 1e-9 * std::max(1.0, metric.duration))
    pieces.at(pieces.size() - 1).at("t_end").fail("the last piece must end at the duration " +
                                                 format_number(metric.duration));
  metric.pieces.back().t_end = metric.duration;
  if (root.has("bindings")) {
    const Node bindings = root.at("bindings");
    for (std::size_t k = 0; k < bindings.size(); ++k) {
      const Node b = bindings.at(k);
      QueryBinding binding;
      binding.query = b.at("query").string();
      if (std::find(metric.query_names.begin(), metric.query_names.end(), binding.query) == metric.query_names.end())
        b.at("query").fail("\"" + excerpt(binding.query) + "\" is not one of the query names");
      binding.dof = b.at("dof").string();
      const std::string to = b.at("to").string();
      if (to == "goal") binding.to = QueryBinding::To::goal;
      else if (to != "start") b.at("to").fail("expected start or goal");
      if (b.has("transport")) {
        const std::string transport = b.at("transport").string();
        if (transport == "similarity") binding.transport = QueryBinding::Transport::similarity;
        else if (transport != "offset") b.at("transport").fail("expected offset or similarity");
        if (binding.transport == QueryBinding::Transport::similarity && binding.to == QueryBinding::To::goal)
          b.at("transport").fail("the similarity transport is for start bindings only");
      }
      if (!metric.bindings.empty() && binding.to == QueryBinding::To::start)
        for (const QueryBinding& other : metric.bindings)
          if (other.to == QueryBinding::To::start && other.transport != binding.transport)
            b.fail("every start binding must have the same transport");
      for (const QueryBinding& other : metric.bindings)
        if (other.dof == binding.dof && other.to == binding.to)
          b.fail("the " + to + " of \"" + excerpt(binding.dof) + "\" is bound twice");
      metric.bindings.push_back(binding);
    }
  }
  if (root.has("record")) metric.record = root.at("record").json();
  return metric;
}

RecordedMetric load_metric(const std::string& path) { return metric_from_document(load_document(path)); }

}  // namespace tsm
