// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/metric_io.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/Eigenvalues>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/metric/bandwidth.hpp"
#include "tsm/metric/kernels.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/segment/segment.hpp"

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

namespace {
Json init_record(const InitStep& step) {
  const InitRules& rules = step.rules;
  Json record = Json::object();
  record["made_by"] = "metric-init";
  record["method"] = "classical multidimensional scaling of mean squared trajectory distances";
  const BandwidthRule bandwidth = rules.bandwidth.value_or(BandwidthRule::loo);
  record["bandwidth"] = bandwidth_rule_name(bandwidth);
  if (bandwidth == BandwidthRule::fixed) record["alpha"] = rules.alpha;
  Json shapes = Json::array();
  for (MetricShape shape : rules.matrix) shapes.push_back(matrix_name(shape));
  record["matrix"] = shapes;
  if (step.nested) record["choice"] = "nested leave-one-out";
  if (rules.matrix_chosen) record["matrix_choice"] = "nested leave-one-out";
  record["kernel"] = rules.kernels_chosen ? "loo" : kernel_name(rules.kernel.value_or(Kernel::gaussian));
  record["fit_residual"] = step.fit_residual;
  return record;
}

Json refine_record(const RefineStep& step) {
  Json record = Json::object();
  record["made_by"] = "metric-refine";
  record["algorithm"] = algorithm_name(step.algorithm);
  record["cost"] = step.cost;
  record["initial_cost"] = step.initial_cost;
  record["final_cost"] = step.final_cost;
  record["evaluations"] = step.evaluations;
  if (step.kept_initial) record["kept_initial"] = "the refined metric scored worse when evaluated again";
  record["anchor"] = step.anchor;
  record["parameters"] = step.cholesky ? "cholesky" : "factor";
  record["normalization"] = step.normalization == Normalization::trace ? "unit-trace" : "m00";
  record["alpha"] = step.fix_alpha ? "fixed" : "learned";
  if (step.algorithm != RefineAlgorithm::lbfgs) {
    record["seed"] = step.search.seed;
    record["iterations"] = step.search.iterations;
    record["rollouts"] = step.search.rollouts;
    record["sigma"] = step.search.sigma;
  } else {
    record["converged"] = step.converged;
    if (!step.stopped_by.empty()) record["stopped_by"] = step.stopped_by;
    if (step.by_piece) record["search"] = "one per piece";
    record["gradient_norm"] = step.gradient_norm;
    record["gradient_tolerance"] = step.gradient_tolerance;
  }
  if (!step.kept.empty()) {
    Json kept = Json::array();
    for (std::size_t k = 0; k < step.kept.size(); ++k)
      if (step.kept[k]) kept.push_back(k);
    record["kept_pieces"] = kept;
  }
  if (!step.initial.empty()) record["initial"] = record_json(step.initial);
  if (step.kernel_rechoice) {
    Json made = Json::array();
    for (const KernelSwitch& w : *step.kernel_rechoice) {
      Json entry{{"piece", w.piece}, {"from", kernel_name(w.from)}, {"to", kernel_name(w.to)},
                 {"from_cost", w.from_cost}, {"to_cost", w.to_cost}};
      if (kernel_type(w.from).ridge) entry["from_ridge"] = w.from_ridge;
      if (kernel_type(w.to).ridge) entry["to_ridge"] = w.to_ridge;
      made.push_back(entry);
    }
    record["kernel_rechoice"] = made;
  }
  if (step.kernel_rechoice_kept)
    record["kernel_rechoice_kept"] =
        "the refined first choice: the search after the switch scored " + format_number(*step.kernel_rechoice_kept);
  if (step.nested)
    record["nested"] = Json{{"folds", step.nested->folds},
                            {"folds_by", step.nested->folds_by},
                            {"initial_error", step.nested->initial_error},
                            {"refined_error", step.nested->refined_error},
                            {"kept", step.nested->refined_better() ? "refined" : "initial"}};
  return record;
}

Json segment_record(const SegmentStep& result) {
  Json record = Json::object();
  record["made_by"] = "segment";
  record["comparison"] =
      "unit-trace Frobenius distance of adjacent pieces' matrices (eq. 5); 0 beside a piece whose metric means nothing";
  record["threshold"] = result.threshold;
  record["threshold_rule"] = result.threshold_rule;
  record["adjacent_distances"] = result.input_distances;
  record["meaningless_pieces"] = result.meaningless;
  const std::vector<double>& boundaries = result.boundaries;
  record["boundaries"] = boundaries;
  {
    // Why each boundary stands: its distance at the end (the pieces relearned), which
    // the threshold's merges left at or above the threshold; with relearning and the
    // loo cost, also what merging it would do to the held-out RMSE.
    Json evidence = Json::array();
    for (std::size_t k = 0; k < boundaries.size(); ++k) {
      Json e{{"boundary", boundaries[k]}, {"distance", result.final_distances[k]}};
      if (k < result.boundary_evidence.size()) {
        e["merged_rmse_increase"] = result.boundary_evidence[k].rmse_increase;
        e["merged_p"] = result.boundary_evidence[k].p;
      }
      evidence.push_back(std::move(e));
    }
    record["boundary_evidence"] = evidence;
  }
  if (!result.merged_boundaries.empty()) {
    record["merged_boundaries"] = result.merged_boundaries;
    Json search{{"rule", "each boundary where the pieces beside it explain the demonstrations best"}};
    if (result.search_cost_merged) {
      search["searched_boundaries"] = result.searched_boundaries;
      search["loo_merged"] = *result.search_cost_merged;
      search["loo_searched"] = *result.search_cost_searched;
      search["rmse_gain"] = *result.search_gain;
      search["rmse_gain_standard_error"] = *result.search_gain_error;
      search["kept"] = result.search_kept ? "searched (held-out RMSE lower significantly, by a one-sided signed-rank test at 5 %, and by over 1 % of the mean)"
                                          : "merged (the searched layout is not significantly and materially better)";
    } else {
      search["kept"] = "merged (the search moved no boundary)";
    }
    record["boundary_search"] = search;
  }
  Json groups = Json::array();
  for (const auto& g : result.groups) groups.push_back(g);
  record["segments"] = groups;
  Json merges = Json::array();
  for (const Merge& m : result.merges)
    merges.push_back(Json{{"left", m.left},
                          {"distance", m.distance},
                          {"boundary_removed", m.t_boundary},
                          {"why", m.heldout       ? "held out: the merged layout generalizes no worse"
                                  : m.meaningless ? "a piece beside it has a meaningless metric (no preference)"
                                                  : "the closest pair, below the threshold"}});
  record["merges"] = merges;
  record["final_distances"] = result.final_distances;
  if (!result.heldout_rounds.empty()) {
    Json rounds = Json::array();
    for (const auto& round : result.heldout_rounds) {
      Json r = Json::array();
      for (const HeldoutTrial& t : round)
        r.push_back(Json{{"boundary", t.boundary}, {"rmse_increase", t.rmse_increase}, {"p", t.p},
                         {"merged", t.merged}});
      rounds.push_back(std::move(r));
    }
    record["heldout_merges"] = Json{{"rule", "merge the pair whose merged layout's held-out RMSE is not higher both "
                                             "significantly (one-sided Wilcoxon signed-rank, 5 %) and by over 1 % of "
                                             "the mean RMSE, the cheapest first"},
                                    {"rounds", std::move(rounds)}};
  }
  record["relearn"] = result.relearn;
  if (!result.input.empty()) record["input"] = record_json(result.input);
  return record;
}

// metric-init's rules from its record (the fields it writes: init_record).
InitRules init_rules(const Json& record) {
  InitRules rules;
  rules.bandwidth.reset();
  if (record.contains("bandwidth") && record["bandwidth"].is_string()) {
    rules.bandwidth = bandwidth_rule_from_name(record["bandwidth"].get<std::string>());
    if (rules.bandwidth == BandwidthRule::fixed) {
      if (record.contains("alpha") && record["alpha"].is_number()) rules.alpha = record["alpha"].get<double>();
      else rules.bandwidth.reset();
    }
  }
  // Records from before the kernel choice name none: they were Gaussian.
  const std::string kernel =
      record.contains("kernel") && record["kernel"].is_string() ? record["kernel"].get<std::string>() : "gaussian";
  rules.kernels_chosen = kernel == "loo";
  rules.kernel = kernel_names.find(kernel);
  rules.matrix_chosen = record.contains("matrix_choice");
  rules.matrix_listed = record.contains("matrix") && record["matrix"].is_array();
  if (rules.matrix_listed)
    for (const Json& m : record["matrix"])
      rules.matrix.push_back(m.is_string() ? matrix_names.find(m.get<std::string>()).value_or(MetricShape::mds)
                                           : MetricShape::mds);
  return rules;
}
}  // namespace

Json record_json(const MetricProvenance& provenance) {
  const ProvenanceStep* made = provenance.made.get();
  if (!made) return Json::object();
  if (const auto* stored = dynamic_cast<const StoredRecord*>(made)) return stored->record;
  if (const auto* init = dynamic_cast<const InitStep*>(made)) return init_record(*init);
  if (const auto* refine = dynamic_cast<const RefineStep*>(made)) return refine_record(*refine);
  if (const auto* segment = dynamic_cast<const SegmentStep*>(made)) return segment_record(*segment);
  throw RunError("a metric's provenance holds a step the metric file has no record for");
}

MetricProvenance provenance_of_record(const Json& record) {
  MetricProvenance provenance;
  if (record.empty()) return provenance;
  provenance.made = std::make_shared<StoredRecord>(record);
  // metric-init's record, inside refined or segmented ones (under "initial" or "input").
  const Json* at = &record;
  for (int depth = 0; depth < 64 && at->is_object(); ++depth) {
    if (at->value("made_by", "") == "metric-init") {
      provenance.init = init_rules(*at);
      break;
    }
    const char* inner = at->contains("initial") ? "initial" : at->contains("input") ? "input" : nullptr;
    if (!inner) break;
    at = &(*at)[inner];
  }
  return provenance;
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
    if (p.band) j["band"] = {{"scale", p.band->scale}, {"pooling", p.band->pooling}, {"distance", p.band->distance}};
    pieces.push_back(std::move(j));
  }
  doc["pieces"] = std::move(pieces);
  if (!metric.bindings.empty()) {
    Json bindings = Json::array();
    for (const QueryBinding& b : metric.bindings) {
      Json j{{"query", b.query}, {"dof", b.dof}, {"to", QueryBinding::to_names.name(b.to)}};
      if (b.transport != QueryBinding::Transport::offset) j["transport"] = QueryBinding::transport_names.name(b.transport);
      if (b.axis) {
        j["axis"] = {b.axis->axis(0), b.axis->axis(1), b.axis->axis(2)};
        j["at_zero"] = {b.axis->at_zero(0), b.axis->at_zero(1), b.axis->at_zero(2), b.axis->at_zero(3)};
      }
      if (b.quaternion) j["quaternion"] = {(*b.quaternion)[0], (*b.quaternion)[1], (*b.quaternion)[2], (*b.quaternion)[3]};
      bindings.push_back(std::move(j));
    }
    doc["bindings"] = std::move(bindings);
  }
  Json record = record_json(metric.provenance);
  if (!record.empty()) doc["record"] = std::move(record);
  return doc;
}

namespace {
// A piece's band (metric.hpp's PieceBand), each field checked at its line.
PieceBand read_band(const Node& band) {
  require_known_fields(band, {"scale", "pooling", "distance"}, "a metric piece's band");
  PieceBand b;
  const Node scale = band.at("scale");
  b.scale = scale.number();
  if (!(b.scale > 0) || !std::isfinite(b.scale)) scale.fail("expected a band scale > 0");
  if (band.has("pooling")) {
    const Node pooling = band.at("pooling");
    b.pooling = pooling.number();
    if (!(b.pooling >= 0) || !std::isfinite(b.pooling)) pooling.fail("expected a band pooling >= 0");
  }
  if (band.has("distance")) {
    const Node distance = band.at("distance");
    b.distance = distance.number();
    if (!(b.distance >= 0) || !(b.distance <= 8)) distance.fail("expected a band distance exponent in [0, 8]");
  }
  return b;
}
}  // namespace

// Long by design: the metric file's fields in their order, each read with its check and
// the line of the field in its message.
RecordedMetric metric_from_document(const Document& doc) {
  const Node root = format_root(doc, "tsm-metric", 1);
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
      const std::optional<Kernel> known = kernel_names.find(name);
      if (!known) kernel.fail("unknown kernel \"" + excerpt(name) + "\", expected " + kernel_names.list());
      p.kernel = *known;
    }
    if (node.has("ridge")) {
      const Node ridge = node.at("ridge");
      p.ridge = ridge.number();
      if (!(p.ridge >= 0) || !std::isfinite(p.ridge)) ridge.fail("expected a ridge >= 0");
      if (!kernel_type(p.kernel).ridge) ridge.fail("a ridge needs a kernel that takes one: " + ridge_kernel_names());
    }
    if (node.has("band")) p.band = read_band(node.at("band"));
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
      const auto bound_to = QueryBinding::to_names.find(to);
      if (!bound_to) b.at("to").fail("expected " + QueryBinding::to_names.list());
      binding.to = *bound_to;
      if (b.has("transport")) {
        const auto transport = QueryBinding::transport_names.find(b.at("transport").string());
        if (!transport) b.at("transport").fail("expected " + QueryBinding::transport_names.list());
        binding.transport = *transport;
        if (binding.transport == QueryBinding::Transport::similarity && binding.to == QueryBinding::To::goal)
          b.at("transport").fail("the similarity transport is for start bindings only");
      }
      if (b.has("axis") || b.has("at_zero")) {
        // An angle about a fixed axis bound to an orientation group (metric.hpp).
        AxisBinding axis;
        const Node a = b.at("axis"), zero = b.at("at_zero");
        const std::vector<double> av = a.numbers(), zv = zero.numbers();
        if (av.size() != 3) a.fail("expected the axis as 3 numbers");
        if (zv.size() != 4) zero.fail("expected the orientation at angle 0 as a quaternion w, x, y, z");
        axis.axis = Eigen::Vector3d(av[0], av[1], av[2]);
        axis.at_zero = Eigen::Vector4d(zv[0], zv[1], zv[2], zv[3]);
        if (!(std::fabs(axis.axis.norm() - 1) <= 1e-6)) a.fail("expected a unit axis");
        if (!(std::fabs(axis.at_zero.norm() - 1) <= 1e-6)) zero.fail("expected a unit quaternion");
        if (binding.transport != QueryBinding::Transport::offset)
          b.at("transport").fail("an angle binding carries the orientation by its own fade, not a transport");
        binding.axis = axis;
      }
      if (b.has("quaternion")) {
        // Four query variables that are an orientation group's bound orientation.
        const Node names = b.at("quaternion");
        const std::vector<std::string> four = names.strings();
        if (four.size() != 4) names.fail("expected the four query variables w, x, y, z");
        if (binding.axis) names.fail("a binding is an angle about an axis or a quaternion, not both");
        std::array<std::string, 4> q;
        for (std::size_t c = 0; c < 4; ++c) {
          if (std::find(metric.query_names.begin(), metric.query_names.end(), four[c]) == metric.query_names.end())
            names.fail("\"" + excerpt(four[c]) + "\" is not one of the query names");
          q[c] = four[c];
        }
        if (q[0] != binding.query) b.at("query").fail("expected the quaternion's first query variable, \"" + excerpt(q[0]) + "\"");
        binding.quaternion = q;
      }
      if (!metric.bindings.empty() && binding.to == QueryBinding::To::start && !binding.orientation())
        for (const QueryBinding& other : metric.bindings)
          if (other.to == QueryBinding::To::start && !other.orientation() && other.transport != binding.transport)
            b.fail("every start binding must have the same transport");
      for (const QueryBinding& other : metric.bindings)
        if (other.dof == binding.dof && other.to == binding.to)
          b.fail("the " + to + " of \"" + excerpt(binding.dof) + "\" is bound twice");
      metric.bindings.push_back(binding);
    }
  }
  if (root.has("record")) metric.provenance = provenance_of_record(root.at("record").json());
  return metric;
}

RecordedMetric load_metric(const std::string& path) { return metric_from_document(load_document(path)); }

}  // namespace tsm
