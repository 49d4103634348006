// SPDX-License-Identifier: BSD-3-Clause
// simulate-lwr: the simulated tasks: demonstrations, ground truth.
#include <filesystem>

#include "tool.hpp"
#include "tsm/formats/task_io.hpp"
#include "tsm/formats/logs.hpp"
#include "tsm/formats/dataset.hpp"
#include "tsm/formats/query_csv.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/sim/lwr.hpp"
#include "tsm/formats/report_io.hpp"
#include "tsm/sim/task.hpp"

// The tool's options (CLI11), then one library call per step (Kaldi's layout): its
// length is the options'.
int main(int argc, char** argv) {
  tsm::tool::App app("simulate-lwr",
                      "Simulated tasks (a task file, or one of the installed tasks by name: paper-synthetic, reach, "
                      "obstacle-reach, pour, place, from share/tsm/tasks/): generate demonstrations as a dataset manifest "
                      "plus CSVs, the ground-truth trajectory for a query, or execute and score a trajectory.",
                      "simulate-lwr demos paper-synthetic -o demos/ && "
                      "simulate-lwr truth paper-synthetic --query 6,2.5 -o truth.csv");
  app.require_subcommand(1);

  const char* const kTask = "task file (YAML or JSON), or a task's name (paper-synthetic, reach, obstacle-reach, pour, place)";
  std::string task_path, folder, output = "-", query_text;
  std::uint64_t seed = 1;
  CLI::App* demos = app.add_subcommand("demos", "write the task's demonstrations: DIR/dataset.json and one CSV each");
  demos->add_option("TASK", task_path, kTask)->required();
  demos->add_option("-o,--output", folder, "folder to write into (created if missing)")->required();
  demos->footer("Example:\n  simulate-lwr demos reach -o reach-demos/ --log reach-demos.csv");
  std::string demos_log;
  demos->add_option("--log", demos_log,
                    "CSV of the demonstrations generated, one row each (demo, id, the query, samples, duration, "
                    "path_length, displacement)");
  demos->add_option("--seed", seed, "seed of the demonstrations' teaching noise")
      ->capture_default_str()
      ->check(tsm::tool::seed_number());

  CLI::App* truth = app.add_subcommand("truth", "write the ground-truth trajectory for a query");
  truth->add_option("TASK", task_path, kTask)->required();
  truth->add_option("--query", query_text, "the query, comma-separated (e.g. 6,2.5 for h, v)")->required();
  truth->add_option("-o,--output", output, "trajectory CSV to write, - for stdout")->capture_default_str();
  truth->footer("Example:\n  simulate-lwr truth paper-synthetic --query 6,2.5 -o truth.csv");

  std::string trajectory_path;
  CLI::App* run = app.add_subcommand("run", "execute a trajectory for a query and write the JSON report (cost, success, measures)");
  run->add_option("TASK", task_path, kTask)->required();
  run->add_option("TRAJ", trajectory_path, "trajectory CSV to execute, - for stdin")->required();
  run->add_option("--query", query_text, "the query, comma-separated")->required();
  run->add_option("-o,--output", output, "report to write (JSON), - for stdout")->capture_default_str();
  std::string joints_out, schedule_path;
  run->add_option("--joints", joints_out, "also write the robot's joint trajectory (CSV: t, q1..q7)");
  run->add_option("--schedule", schedule_path, "CSV of situation changes during execution (columns t and the query names)");
  run->footer("Example:\n  simulate-lwr run reach trajectory.csv --query 0.5,0.1,0.2 --joints joints.csv -o report.json");

  int count = 40;
  CLI::App* queries = app.add_subcommand("queries", "draw held-out test queries uniformly from the task's query range");
  queries->add_option("TASK", task_path, kTask)->required();
  queries->add_option("--count", count, "how many")->capture_default_str();
  queries->add_option("--seed", seed, "seed of the draw")->capture_default_str()->check(tsm::tool::seed_number());
  queries->add_option("-o,--output", output, "CSV to write (columns: the query names), - for stdout")
      ->capture_default_str();
  queries->footer("Example:\n  simulate-lwr queries pour --count 20 --seed 1 -o held-out.csv");

  std::string joints_text, position_text, rotation_text, seed_text;
  CLI::App* fk = app.add_subcommand("fk", "KUKA LWR 4+ forward kinematics: the flange pose for joint angles (rad), as JSON");
  fk->add_option("--joints", joints_text, "q1,...,q7 in radians")->required();
  fk->footer("Example:\n  simulate-lwr fk --joints 0,0.5,0,-1.2,0,1,0");
  CLI::App* ik = app.add_subcommand("ik", "KUKA LWR 4+ inverse kinematics (damped least squares), as JSON; exit 1 "
                                          "when the pose cannot be reached");
  ik->add_option("--position", position_text, "flange position x,y,z in metres")->required();
  ik->add_option("--rotation", rotation_text, "flange orientation as a quaternion w,x,y,z (default: position only)");
  ik->add_option("--seed-joints", seed_text, "q1,...,q7 to start from (default: the home pose of the robot tasks)");
  ik->footer("Example:\n  simulate-lwr ik --position 0.5,0.1,0.3");

  // The options every tool has, on every subcommand: -q (simulate-lwr prints warnings
  // only, which -q keeps, as every tool's -q does).
  bool quiet = false;
  for (CLI::App* sub : {demos, truth, run, queries, fk, ik}) sub->add_flag("-q,--quiet", quiet, "print no report (warnings still)");
  return tsm::tool::run(app, argc, argv, [&] {
    if (*fk || *ik) {
      tsm::Json out = tsm::Json::object();
      tsm::lwr::Joints q;
      bool reached = true;
      if (*fk) {
        q = tsm::tool::parse_numbers(joints_text, "--joints", 7);
      } else {
        const Eigen::Vector3d target = tsm::tool::parse_numbers(position_text, "--position", 3);
        const tsm::lwr::Joints seed = seed_text.empty() ? tsm::lwr::home() : tsm::lwr::Joints(tsm::tool::parse_numbers(seed_text, "--seed-joints", 7));
        std::optional<Eigen::Matrix3d> rotation;
        if (!rotation_text.empty()) {
          const Eigen::VectorXd w = tsm::tool::parse_numbers(rotation_text, "--rotation", 4);
          if (!(w.norm() > 0)) throw tsm::UsageError("--rotation: the quaternion must not be zero");
          rotation = Eigen::Quaterniond(w(0), w(1), w(2), w(3)).normalized().toRotationMatrix();
        }
        const tsm::lwr::IkResult r = tsm::lwr::inverse(target, seed, {}, rotation ? &*rotation : nullptr);
        q = r.q;
        reached = r.success;
        out["success"] = r.success;
        out["residual"] = r.residual;
        out["iterations"] = r.iterations;
      }
      const tsm::lwr::Pose pose = tsm::lwr::forward(q);
      const Eigen::Quaterniond quaternion(pose.rotation);
      out["joints"] = std::vector<double>(q.data(), q.data() + 7);
      out["position"] = std::vector<double>{pose.position.x(), pose.position.y(), pose.position.z()};
      out["quaternion"] = std::vector<double>{quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()};
      tsm::Json rows = tsm::Json::array();
      for (int r = 0; r < 3; ++r) rows.push_back(std::vector<double>{pose.rotation(r, 0), pose.rotation(r, 1), pose.rotation(r, 2)});
      out["rotation"] = rows;
      tsm::write_output_file("-", tsm::to_json_text(out));
      if (!reached)
        throw tsm::RunError("inverse kinematics failed: the pose is out of reach within the joint limits (residual " +
                            tsm::format_number(out["residual"].get<double>()) + ")");
      return;
    }
    if (*run) tsm::require_distinct_outputs({{"-o", output}, {"--joints", joints_out}});
    const auto task = tsm::load_task(task_path);
    if (*demos) {
      std::error_code ec;
      std::filesystem::create_directories(folder, ec);
      if (ec) throw tsm::RunError("cannot create folder " + folder + ": " + ec.message());
      const std::vector<tsm::GeneratedDemo> generated = task->demonstrations(seed);
      std::vector<tsm::ManifestEntry> entries;
      tsm::OutputFiles outputs;
      for (const tsm::GeneratedDemo& demo : generated) {
        outputs.add((std::filesystem::path(folder) / demo.entry.trajectory).string(),
                    tsm::format_trajectory_csv(demo.trajectory));
        entries.push_back(demo.entry);
      }
      if (!demos_log.empty()) outputs.add(demos_log, tsm::format_demos_log(task->query_names(), generated));
      // The manifest last: it only ever names CSVs that are complete.
      outputs.add((std::filesystem::path(folder) / "dataset.json").string(),
                  tsm::to_json_text(tsm::dataset_manifest(task->query_names(), entries, task->orientations())));
      outputs.commit();
    } else if (*queries) {
      const std::vector<Eigen::VectorXd> drawn = tsm::draw_queries(*task, count, seed);
      Eigen::MatrixXd rows(static_cast<Eigen::Index>(drawn.size()), static_cast<Eigen::Index>(task->query_names().size()));
      for (std::size_t k = 0; k < drawn.size(); ++k) rows.row(static_cast<Eigen::Index>(k)) = drawn[k].transpose();
      tsm::write_output_file(output, tsm::format_csv_table(task->query_names(), rows));
    } else if (*run) {
      const auto names = task->query_names();
      const Eigen::VectorXd query =
          tsm::tool::parse_numbers(query_text, "--query", static_cast<Eigen::Index>(names.size()));
      const tsm::Trajectory trajectory = tsm::read_trajectory_csv(trajectory_path);
      tsm::Trajectory joints;
      std::optional<tsm::QuerySchedule> schedule;
      if (!schedule_path.empty()) schedule = tsm::read_query_schedule(schedule_path, names);
      const tsm::TaskReport report = task->run(trajectory, query, trajectory_path, joints_out.empty() ? nullptr : &joints,
                                               schedule ? &*schedule : nullptr);
      tsm::OutputFiles outputs;
      if (!joints_out.empty()) outputs.add(joints_out, tsm::format_trajectory_csv(joints));
      outputs.add(output, tsm::to_json_text(tsm::report_to_json(report)));
      outputs.commit();
    } else {
      const auto names = task->query_names();
      const Eigen::VectorXd query =
          tsm::tool::parse_numbers(query_text, "--query", static_cast<Eigen::Index>(names.size()));
      tsm::write_output_file(output, tsm::format_trajectory_csv(task->truth(query)));
    }
  });
}
