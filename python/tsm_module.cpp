// SPDX-License-Identifier: BSD-3-Clause
// `import tsm`: the library from Python (pybind11). Vectors and matrices are numpy
// arrays (pybind11/eigen.h copies them in and out); errors are tsm.InputError (bad
// data: the message names the file and line), tsm.UsageError (a value that cannot be
// right) and tsm.RunError (a run that could not complete). The functions do what the
// tools of the same name do with their defaults, and take the same options as
// keywords; records are JSON text (json.loads gives a dict).
#include <thread>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>

#include "tsm/blend/blend.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/metric/band.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/dmp/fit.hpp"
#include "tsm/dmp/rollout.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/document.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/os/output.hpp"
#include "tsm/formats/trajectory_csv.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/segment/boundaries.hpp"
#include "tsm/segment/segment.hpp"
#include "tsm/formats/metric_io.hpp"
#include "tsm/formats/segmentation_io.hpp"
#include "tsm/formats/report_io.hpp"
#include "tsm/formats/task_io.hpp"
#include "tsm/sim/task.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

tsm::Kernel kernel_of(const std::string& name) { return tsm::kernel_names.parse(name, "kernel"); }

// metric-init's options from keywords (the tool's flags of the same names).
tsm::MetricInitOptions init_options(std::optional<int> pieces, const std::vector<double>& times,
                                    const std::string& split, const std::string& kernel, const std::string& matrix,
                                    std::optional<double> alpha) {
  tsm::MetricInitOptions o;
  o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.pieces = pieces;
  o.times = times;
  if (split != "uniform" && split != "extrema") throw tsm::UsageError("split: expected uniform or extrema");
  if (split == "extrema" && (pieces || !times.empty())) throw tsm::UsageError("split extrema takes no pieces or times");
  o.kernel = tsm::kernel_rule_from_name(kernel, "kernel");
  o.shape = tsm::matrix_rule_from_name(matrix, "matrix");
  if (alpha) {
    if (!(*alpha >= 0)) throw tsm::UsageError("alpha: expected a bandwidth >= 0");
    o.bandwidth = tsm::BandwidthRule::fixed;
    o.alpha = *alpha;
  }
  return o;
}

// metric-refine's defaults: L-BFGS on a differentiable cost (500 iterations), else CMA-ES (50).
tsm::RefineOptions refine_options(bool differentiable, const std::string& algorithm,
                                  std::optional<int> iterations) {
  tsm::RefineOptions o;
  o.algorithm = algorithm.empty() ? tsm::default_algorithm(differentiable) : tsm::algorithm_from_name(algorithm);
  o.search.iterations = iterations.value_or(tsm::default_iterations(o.algorithm));
  o.search.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return o;
}

void save_json(const tsm::Json& json, const std::string& path) { tsm::write_output_file(path, tsm::to_json_text(json)); }

// The library's errors as Python exceptions: InputError and UsageError are ValueErrors,
// RunError a RuntimeError.
void bind_errors(py::module_& m) {
  static py::exception<tsm::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<tsm::UsageError> usage_error(m, "UsageError", PyExc_ValueError);
  static py::exception<tsm::RunError> run_error(m, "RunError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const tsm::InputError& e) {
      input_error(e.what());
    } catch (const tsm::UsageError& e) {
      usage_error(e.what());
    } catch (const tsm::RunError& e) {
      run_error(e.what());
    }
  });
}

// Trajectories and datasets: the CSV and the manifest.
void bind_data(py::module_& m) {
  py::class_<tsm::Trajectory>(m, "Trajectory", "samples: t (seconds), y (samples x DOFs), the DOF names")
      .def(py::init<>())
      .def_readwrite("dof_names", &tsm::Trajectory::dof_names)
      .def_readwrite("t", &tsm::Trajectory::t)
      .def_readwrite("y", &tsm::Trajectory::y)
      .def("to_csv", &tsm::format_trajectory_csv, "the trajectory CSV text (t, then one column per DOF)");
  m.def("read_trajectory", &tsm::read_trajectory_csv, "path"_a, "a trajectory CSV");
  m.def(
      "write_trajectory",
      [](const tsm::Trajectory& t, const std::string& path) { tsm::write_output_file(path, tsm::format_trajectory_csv(t)); },
      "trajectory"_a, "path"_a, "writes a trajectory CSV, whole or not at all");

  py::class_<tsm::Demonstration>(m, "Demonstration")
      .def(py::init<>())
      .def_readwrite("id", &tsm::Demonstration::id)
      .def_readwrite("query", &tsm::Demonstration::query)
      .def_readwrite("trajectory", &tsm::Demonstration::trajectory);
  py::class_<tsm::OrientationGroup>(m, "OrientationGroup",
                                    "four columns that hold one unit quaternion, w first (a manifest's orientations)")
      .def(py::init<>())
      .def(py::init([](const std::string& name, const std::array<std::string, 4>& columns) {
             return tsm::OrientationGroup{name, columns};
           }),
           "name"_a, "columns"_a)
      .def_readwrite("name", &tsm::OrientationGroup::name)
      .def_readwrite("columns", &tsm::OrientationGroup::columns);
  py::class_<tsm::Dataset>(m, "Dataset", "demonstrations with their queries (a dataset manifest)")
      .def(py::init<>())
      .def_readwrite("query_names", &tsm::Dataset::query_names)
      .def_readwrite("dof_names", &tsm::Dataset::dof_names)
      .def_readwrite("demos", &tsm::Dataset::demos)
      .def_readwrite("orientations", &tsm::Dataset::orientations)
      .def_readonly("notes", &tsm::Dataset::notes);
  // Rotation vectors (angle times axis, scipy's as_rotvec) and unit quaternions (w first).
  m.def("quaternion_exp", [](const Eigen::Vector3d& r) { return tsm::quaternion::Quat(tsm::quaternion::exp_map(r)); },
        "rotation_vector"_a, "Exp: the unit quaternion (w, x, y, z) of a rotation vector");
  m.def("quaternion_log", [](const Eigen::Vector4d& q) { return Eigen::Vector3d(tsm::quaternion::log_map(q)); },
        "quaternion"_a, "Log: the rotation vector of a unit quaternion (w, x, y, z), angle in [0, 2 pi]");
  m.def("geodesic_angle", [](const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
          return tsm::quaternion::geodesic_angle(a, b);
        },
        "a"_a, "b"_a, "the rotation angle between two unit quaternions in [0, pi], whatever their signs");
  m.def("load_dataset", &tsm::load_dataset, "path"_a, "a dataset manifest and every trajectory it names");
}

// DMPs: dmp-fit and dmp-rollout, the DMP set file.
void bind_dmps(py::module_& m) {
  py::class_<tsm::Dmp>(m, "Dmp")
      .def_readonly("id", &tsm::Dmp::id)
      .def_readonly("query", &tsm::Dmp::query)
      .def_readonly("t0", &tsm::Dmp::t0)
      .def_readonly("duration", &tsm::Dmp::duration)
      .def_readonly("start", &tsm::Dmp::start)
      .def_readonly("goal", &tsm::Dmp::goal)
      .def_readonly("weights", &tsm::Dmp::weights)
      .def_readonly("rmse", &tsm::Dmp::rmse)
      .def_readonly("orientation_goals", &tsm::Dmp::orientation_goals);
  py::class_<tsm::DmpSet>(m, "DmpSet", "one DMP per demonstration (dmp-fit's output)")
      .def_readonly("dof_names", &tsm::DmpSet::dof_names)
      .def_readonly("query_names", &tsm::DmpSet::query_names)
      .def_readonly("dmps", &tsm::DmpSet::dmps)
      .def_readonly("orientations", &tsm::DmpSet::orientations)
      .def("output_names", &tsm::DmpSet::output_names,
           "the columns a rollout or a blend writes (each orientation group's rows as its quaternion)")
      .def("find", &tsm::DmpSet::find, "id"_a, py::return_value_policy::copy);
  m.def(
      "fit",
      [](const tsm::Dataset& d, double regularization, const std::string& fit, std::optional<int> basis,
         double tolerance, int basis_limit) {
        const std::optional<tsm::FitTarget> target = tsm::fit_target_names.find(fit);
        if (!target) throw tsm::UsageError("unknown fit \"" + fit + "\", expected " + tsm::fit_target_names.list());
        if (!basis) return tsm::fit_for_tolerance(tsm::Formulation{}, regularization, d, *target, tolerance, basis_limit).set;
        tsm::Formulation f;
        f.basis_count = *basis;
        return tsm::fit_dmp_set(f, regularization, d, *target);
      },
      "dataset"_a, "regularization"_a = 1e-9, "fit"_a = "rollout", "basis"_a = py::none(),
      "tolerance"_a = tsm::default_reproduction_tolerance, "basis_limit"_a = tsm::default_basis_limit,
      "dmp-fit: one DMP per demonstration, the default formulation; fit 'rollout' or 'acceleration', basis None: "
      "the fewest basis functions within the reproduction tolerance (dmp-fit --tolerance)");
  m.def("load_dmps", &tsm::load_dmp_set, "path"_a);
  m.def(
      "save_dmps", [](const tsm::DmpSet& s, const std::string& path) { save_json(tsm::dmp_set_to_json(s), path); },
      "dmps"_a, "path"_a);
  m.def(
      "rollout",
      [](const tsm::DmpSet& set, const std::string& id, std::optional<double> dt, std::optional<double> duration,
         std::optional<Eigen::VectorXd> start, std::optional<Eigen::VectorXd> goal) {
        tsm::RolloutOptions o;
        o.dt = dt;
        o.duration = duration;
        o.start = start;
        o.goal = goal;
        return tsm::rollout(set, set.find(id), o);
      },
      "dmps"_a, "id"_a, py::kw_only(), "dt"_a = py::none(), "duration"_a = py::none(), "start"_a = py::none(),
      "goal"_a = py::none(), "dmp-rollout: one DMP integrated, optionally with a new step, duration, start or goal");
}

// Metrics and their files.
void bind_metrics(py::module_& m) {
  py::class_<tsm::MetricPiece>(m, "MetricPiece")
      .def_readwrite("t_begin", &tsm::MetricPiece::t_begin)
      .def_readwrite("t_end", &tsm::MetricPiece::t_end)
      .def_readwrite("M", &tsm::MetricPiece::M)
      .def_readwrite("alpha", &tsm::MetricPiece::alpha)
      .def_readwrite("ridge", &tsm::MetricPiece::ridge)
      .def_readwrite("rho", &tsm::MetricPiece::rho)
      .def_property(
          "kernel", [](const tsm::MetricPiece& p) { return tsm::kernel_name(p.kernel); },
          [](tsm::MetricPiece& p, const std::string& name) { p.kernel = kernel_of(name); })
      .def_property(
          "band",
          [](const tsm::MetricPiece& p) -> py::object {
            if (!p.band) return py::none();
            return py::dict("scale"_a = p.band->scale, "pooling"_a = p.band->pooling, "distance"_a = p.band->distance);
          },
          [](tsm::MetricPiece& p, const std::optional<py::dict>& band) {
            if (!band) {
              p.band.reset();
              return;
            }
            tsm::PieceBand b;
            for (const auto& [key, value] : *band) {
              const std::string name = py::str(key);
              if (name == "scale") b.scale = value.cast<double>();
              else if (name == "pooling") b.pooling = value.cast<double>();
              else if (name == "distance") b.distance = value.cast<double>();
              else throw tsm::UsageError("a band has scale, pooling and distance, not \"" + name + "\"");
            }
            if (!(b.scale > 0) || !(b.pooling >= 0) || !(b.distance >= 0))
              throw tsm::UsageError("a band needs scale > 0, pooling >= 0 and distance >= 0");
            p.band = b;
          },
          "the predictive band's calibration (metric/band.hpp): {scale, pooling, distance}, or None");
  // Python's Metric is the metric with its provenance (the record, formats/metric_io.hpp), as the files hold it.
  py::class_<tsm::RecordedMetric>(m, "Metric", "time-dependent Mahalanobis metric pieces on query space")
      .def_readonly("query_names", &tsm::Metric::query_names)
      .def_readonly("duration", &tsm::Metric::duration)
      .def_readwrite("pieces", &tsm::Metric::pieces)
      .def_property_readonly("record", [](const tsm::RecordedMetric& x) { return tsm::record_json(x.provenance).dump(); },
                             "how it was made, as JSON text");
  m.def("load_metric", &tsm::load_metric, "path"_a);
  m.def(
      "save_metric", [](const tsm::RecordedMetric& x, const std::string& path) { save_json(tsm::metric_to_json(x), path); },
      "metric"_a, "path"_a);
}

// metric-init, metric-refine and segment.
void bind_learning(py::module_& m) {
  m.def(
      "metric_init",
      [](const tsm::DmpSet& set, std::optional<int> pieces, const std::vector<double>& times, const std::string& split,
         const std::string& kernel, const std::string& matrix, std::optional<double> alpha) {
        tsm::require_queries(set, "the DMP set");
        const tsm::MetricInitOptions o = init_options(pieces, times, split, kernel, matrix, alpha);
        tsm::RecordedMetric metric =
            split == "extrema" ? tsm::init_metric_on(set, tsm::extrema_boundaries(set, tsm::mean_duration(set)), o)
                               : tsm::init_metric(set, o);
        tsm::calibrate_bands(set, metric);  // as the tool: the band's calibration (metric/band.hpp)
        return metric;
      },
      "dmps"_a, py::kw_only(), "pieces"_a = py::none(), "times"_a = std::vector<double>{}, "split"_a = "uniform",
      "kernel"_a = "loo", "matrix"_a = "loo", "alpha"_a = py::none(),
      "metric-init: the metric by multidimensional scaling, bandwidth and kernel by leave-one-out");
  m.def(
      "metric_refine",
      [](const tsm::DmpSet& set, const tsm::RecordedMetric& metric, const std::string& algorithm, std::optional<int> iterations,
         bool nested) {
        tsm::require_same_queries(metric, set.query_names, "metric");
        const std::unique_ptr<tsm::MetricCost> cost = tsm::make_cost(tsm::CostSpec{}, set, metric);
        tsm::RecordedMetric out =
            tsm::refine_checked(set, metric, *cost, refine_options(cost->differentiable(), algorithm, iterations), nested).metric;
        tsm::calibrate_bands(set, out);
        return out;
      },
      "dmps"_a, "metric"_a, py::kw_only(), "algorithm"_a = "", "iterations"_a = py::none(), "nested"_a = true,
      "metric-refine on the leave-one-out cost (with its nested check unless nested=False)");
  m.def(
      "segment",
      [](const tsm::DmpSet& set, const tsm::RecordedMetric& metric, std::optional<double> threshold, bool widest_gap,
         bool heldout_merge, bool relearn, bool boundary_search) {
        tsm::require_same_queries(metric, set.query_names, "metric");
        tsm::SegmentOptions o;
        o.threshold = threshold;
        o.widest_gap = widest_gap;
        o.heldout_merge = heldout_merge;
        o.relearn = relearn;
        o.boundary_search = boundary_search;
        tsm::relearn_as_made(metric, o.init);
        o.refine = refine_options(o.cost.differentiable(), "", std::nullopt);
        tsm::RecordedMetric out = tsm::segment(set, metric, o).metric;
        tsm::calibrate_bands(set, out);
        return out;
      },
      "dmps"_a, "metric"_a, py::kw_only(), "threshold"_a = py::none(), "widest_gap"_a = false,
      "heldout_merge"_a = false, "relearn"_a = true, "boundary_search"_a = true,
      "segment: adjacent pieces merged into skills; the record (JSON) explains every boundary and merge");
  m.def(
      "segment_recordings",
      [](const tsm::Dataset& data) { return tsm::segmentation_to_json(tsm::segment_recordings(data)).dump(); },
      "dataset"_a,
      "segment MANIFEST: every demonstration cut at its rests and speed minima, labelled alike across "
      "demonstrations; the segmentation file as JSON text (queries not needed)");
}

// blend and the online Blender.
void bind_blend(py::module_& m) {
  m.def(
      "blend",
      [](const tsm::DmpSet& set, const tsm::RecordedMetric& metric, const Eigen::VectorXd& query, std::optional<double> dt,
         bool uncertainty) {
        tsm::require_queries(set, "the DMP set");
        tsm::require_same_queries(metric, set.query_names, "metric");
        tsm::BlendOptions o;
        o.uncertainty = uncertainty;
        tsm::BlendResult r = tsm::blend(set, metric, query, dt.value_or(tsm::default_blend_step(set)), o);
        if (uncertainty) return py::make_tuple(r.trajectory, r.weights, r.band);
        return py::make_tuple(r.trajectory, r.weights);
      },
      "dmps"_a, "metric"_a, "query"_a, py::kw_only(), "dt"_a = py::none(), "uncertainty"_a = false,
      "blend: the trajectory for a query and the weights over time (samples x demonstrations); with "
      "uncertainty=True also the band (samples x band_names: blend --uncertainty's NAME_sd columns)");

  py::enum_<tsm::TransitionKind>(m, "TransitionKind")
      .value("none", tsm::TransitionKind::none)
      .value("boundary", tsm::TransitionKind::boundary)
      .value("query", tsm::TransitionKind::query);
  py::class_<tsm::TransitionEvent>(m, "TransitionEvent", "the change the last step handled (kind none: none)")
      .def_property_readonly("kind", [](const tsm::TransitionEvent& e) { return e.kind; })
      .def_readonly("time", &tsm::TransitionEvent::time)
      .def_readonly("rate", &tsm::TransitionEvent::rate, "alpha_s in 1/s (inf: an instant switch)")
      .def_readonly("piece", &tsm::TransitionEvent::piece, "the piece entered");
  py::class_<tsm::Blender>(m, "Blender", "the online blend of eq. 1-3, step by step (what a controller embeds)")
      .def(py::init([](const tsm::DmpSet& set, const tsm::RecordedMetric& metric, const Eigen::VectorXd& query,
                       std::optional<double> alpha_s, double grid_step, double speed_window, double speed_factor,
                       bool uncertainty) {
             tsm::require_queries(set, "the DMP set");
             tsm::BlendOptions o;
             o.uncertainty = uncertainty;
             o.alpha_s = alpha_s;
             o.grid_step = grid_step;
             o.speed_window = speed_window;
             o.speed_factor = speed_factor;
             return std::make_unique<tsm::Blender>(set, metric, query, o);
           }),
           "dmps"_a, "metric"_a, "query"_a, py::kw_only(), "alpha_s"_a = py::none(), "grid_step"_a = tsm::BlendOptions{}.grid_step,
           "speed_window"_a = tsm::BlendOptions{}.speed_window, "speed_factor"_a = tsm::BlendOptions{}.speed_factor,
           "uncertainty"_a = false,
           "blend's options (lib/tsm/blend/blender.hpp: BlendOptions): a fixed eq. 3 rate alpha_s (1/s; default "
           "chosen per change), the rollout grid's step, the speed window and factor of the chosen rate, and "
           "uncertainty (the predictive band after each step: band, band_names)")
      .def("reset", &tsm::Blender::reset, "query"_a, "back to t = 0 with this query")
      .def(
          "step",
          [](tsm::Blender& b, double t, const Eigen::Ref<const Eigen::VectorXd>& query,
             std::optional<Eigen::Ref<Eigen::VectorXd>> out)
              -> py::object {
            if (out) {
              if (out->size() != b.dofs())
                throw tsm::UsageError("step: out has " + std::to_string(out->size()) + " values, expected " +
                                      std::to_string(b.dofs()) + " (one per DOF)");
              b.step(t, query, *out);
              return py::none();
            }
            Eigen::VectorXd y(b.dofs());
            b.step(t, query, y);
            return py::cast(y);
          },
          "t"_a, "query"_a, "out"_a = py::none(),
          "the position at time t (t grows), the query as it is now; with out (a float64 array of one value per "
          "DOF), written into it and None returned, allocating no array")
      .def_property_readonly("weights", &tsm::Blender::weights)
      .def_property_readonly("band", &tsm::Blender::band,
                             "with uncertainty=True, the predictive sd after the last step, one per band_names")
      .def_property_readonly("band_names", &tsm::Blender::band_names)
      .def_property_readonly("effective_demos", &tsm::Blender::effective_demos, "1 / sum w_i^2 under the current weights")
      .def_property_readonly("duration", &tsm::Blender::duration)
      .def_property_readonly("dofs", &tsm::Blender::dofs)
      .def_property_readonly("weight_fallbacks", &tsm::Blender::weight_fallbacks,
                             "weight computations so far whose local-linear fit had too few demonstrations with weight")
      .def_property_readonly(
          "last_event", [](const tsm::Blender& b) { return b.last_event(); },
          "the change the last step handled (a copy: it stays as it was after the next step)");
}

// The simulated tasks (simulate-lwr).
void bind_tasks(py::module_& m) {
  py::class_<tsm::SimulatedTask>(m, "Task", "a simulated task (simulate-lwr): demonstrations, truth, execution")
      .def_property_readonly("type", &tsm::SimulatedTask::type)
      .def_property_readonly("query_names", &tsm::SimulatedTask::query_names)
      .def_property_readonly("dof_names", &tsm::SimulatedTask::dof_names)
      .def(
          "demonstrations",
          [](const tsm::SimulatedTask& task, std::uint64_t seed) {
            tsm::Dataset d;
            d.query_names = task.query_names();
            d.dof_names = task.dof_names();
            for (const tsm::GeneratedDemo& g : task.demonstrations(seed)) {
              tsm::Demonstration demo;
              demo.id = g.entry.id;
              demo.query = g.entry.query;
              demo.trajectory = g.trajectory;
              d.demos.push_back(demo);
            }
            return d;
          },
          "seed"_a = 1, "the task file's demonstrations as a dataset")
      .def("truth", &tsm::SimulatedTask::truth, "query"_a)
      .def(
          "run",
          [](const tsm::SimulatedTask& task, const tsm::Trajectory& trajectory, const Eigen::VectorXd& query) {
            return tsm::report_to_json(task.run(trajectory, query, "trajectory")).dump();
          },
          "trajectory"_a, "query"_a, "executes and scores the trajectory: the report as JSON text");
  m.def("load_task", &tsm::load_task, "path"_a, "a task file (YAML or JSON)");
}

}  // namespace

PYBIND11_MODULE(tsm, m) {
  m.doc() = "tsm: learning from demonstration by learned task-specific metrics (Hangl, Ugur, Piater)";
  m.attr("__version__") = TSM_VERSION;
  bind_errors(m);
  bind_data(m);
  bind_dmps(m);
  bind_metrics(m);
  bind_learning(m);
  bind_blend(m);
  bind_tasks(m);
}
