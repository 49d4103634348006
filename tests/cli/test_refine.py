# SPDX-License-Identifier: BSD-3-Clause
"""metric-refine on the paper's demonstrations: every cost, a shell script as the
cost and each way it fails, the learning curve, and byte-identical outputs for 1
and 2 threads."""
import csv
import json
import os
import stat
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import BIN, PaperDmpsTest, run, SOURCE, TASK  # noqa: E402

PREVIOUS = "previous result\n"
# Under the sanitizers (scripts/test's second pass) the ten-piece segmentations take
# 90 s of its 7 minutes; the unit tests run the same library code there
# (tests/segment/test_segment.cpp: ten pieces refined and segmented at t = 3).
SANITIZED = os.environ.get("TSM_SANITIZED") == "1"
HEAVY = "a ten-piece segmentation: under the sanitizers the unit tests run its code (tests/segment)"


class Refine(PaperDmpsTest):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.m3 = os.path.join(cls.folder, "m3.json")
        # The scaling's matrices: the ones refinement refines (see test_chosen_standardized_pieces_are_kept).
        assert run("metric-init", cls.dmps, "-o", cls.m3, "--times", "1,2.5,4", "--matrix", "mds", "-q")[0] == 0

    def refine(self, *args, env=None):
        code, out, err = run("metric-refine", self.dmps, "--metric", self.m3, *args, env=env)
        self.assertEqual(code, 0, err)
        return err

    def test_chosen_standardized_pieces_are_kept(self):
        m = self.path("chosen.json")
        code, _, err = run("metric-init", self.dmps, "-o", m, "-q")
        self.assertEqual(code, 0, err)
        code, _, err = run("metric-refine", self.dmps, "--metric", m, "-o", self.path("kept.json"),
                           "--log", self.path("kept.csv"))
        self.assertEqual(code, 0, err)
        # Said first, with how to force it; the log holds the initial cost as iteration 0,
        # which the plot draws as a flat curve.
        self.assertTrue(err.startswith("metric-refine: nothing to refine: metric-init chose every piece's "
                                       "standardized matrix by nested leave-one-out, and those are kept as they are; "
                                       "--refine-all refines them\n"), err)
        self.assertIn("metric-refine: every piece kept as it was: nothing to refine", err)
        with open(self.path("kept.csv")) as f:
            log = list(csv.reader(f))
        self.assertEqual(log[0][:4], ["iteration", "evaluations", "mean_cost", "best_cost"])
        self.assertEqual(len(log), 2)
        self.assertEqual(log[1][:2], ["0", "0"])
        self.assertAlmostEqual(float(log[1][3]), 0.001284, places=6)
        code, _, plot_err = run(os.path.join(SOURCE, "scripts", "plot"), "curves", self.path("kept.csv"),
                                "-o", self.path("kept.svg"))
        self.assertEqual(code, 0, plot_err)
        with open(self.path("kept.svg")) as f:
            self.assertIn("nothing refined: the initial cost", f.read())
        self.assertIn("piece 0: cost 0.001284 -> 0.001284 (kept: metric-init chose its standardized matrix", err)
        with open(self.path("kept.json")) as f:
            kept = json.load(f)
        with open(m) as f:
            initial = json.load(f)
        self.assertEqual(kept["pieces"], initial["pieces"])
        self.assertEqual(kept["record"]["kept_pieces"], [0])
        code, _, err = run("metric-refine", self.dmps, "--metric", m, "--refine-all", "-o", self.path("all.json"))
        self.assertEqual(code, 0, err)
        self.assertIn("converged", err)
        with open(self.path("all.json")) as f:
            refined = json.load(f)
        self.assertNotIn("kept_pieces", refined["record"])
        self.assertNotEqual(refined["pieces"][0]["M"], initial["pieces"][0]["M"])

    def test_one_recording_listed_twice_is_said_in_the_datas_terms(self):
        # Identical demonstrations (one trajectory under two queries): metric-init gives
        # every piece alpha 0, and refinement and segmentation keep them, saying why,
        # where the L-BFGS search had failed on its non-finite starting point.
        demo = os.path.join(self.folder, "demos", "h3-v1.csv")
        m = self.write("twice.yaml", "format: tsm-dataset\nversion: 1\nquery_names: [q]\ndemos:\n"
                       f"  - {{id: a, query: [0], trajectory: {demo}}}\n  - {{id: b, query: [1], trajectory: {demo}}}\n")
        dmps, metric = self.path("twice-dmps.json"), self.path("twice-metric.json")
        for argv in (["dmp-fit", m, "-o", dmps, "-q"], ["metric-init", dmps, "--split", "extrema", "-o", metric, "-q"]):
            code, _, err = run(*argv)
            self.assertEqual(code, 0, err)
        code, _, err = run("metric-refine", dmps, "--metric", metric, "-o", self.path("twice-refined.json"))
        self.assertEqual(code, 0, err)
        self.assertIn("metric-refine: nothing to refine: every piece has alpha 0 (every demonstration weighs the same", err)
        self.assertIn("0 -> 0 (no error to lower)", err)
        self.assertNotIn("nan", err)
        code, _, err = run("segment", dmps, "--metric", metric, "-o", self.path("twice-segments.json"))
        self.assertEqual(code, 0, err)
        self.assertIn("segment: one segment", err)

    def test_loo_lbfgs_converges_and_logs(self):
        err = self.refine("-o", self.path("r.json"), "--log", self.path("curve.csv"))
        self.assertIn("lbfgs on the loo cost", err)
        self.assertIn("converged", err)
        with open(self.path("r.json")) as f:
            m = json.load(f)
        self.assertEqual(m["record"]["made_by"], "metric-refine")
        self.assertLess(m["record"]["final_cost"], m["record"]["initial_cost"])
        with open(self.path("curve.csv")) as f:
            header = f.readline().strip()
        self.assertEqual(header, "iteration,evaluations,mean_cost,best_cost,piece_0,piece_1,piece_2")

    def test_progress_into_a_log_file(self):
        # stderr is a pipe here, not a terminal: no progress unless asked for; with
        # --progress one line per update (at most one a second, and the last), and the
        # same output; --no-progress and -q keep it quiet.
        for tool, args in (("metric-init", ["--pieces", "3"]), ("metric-refine", ["--metric", self.m3]),
                           ("segment", ["--metric", self.m3, "--no-relearn"])):
            code, _, plain = run(tool, self.dmps, *args, "-o", self.path(tool + "-plain.json"), "-q")
            self.assertEqual(code, 0, plain)
            self.assertEqual(plain, "")
            code, _, err = run(tool, self.dmps, *args, "-o", self.path(tool + "-progress.json"), "-q", "--progress")
            self.assertEqual(code, 0, err)
            lines = err.splitlines()
            self.assertTrue(lines, tool)
            for line in lines:
                self.assertRegex(line, rf"^{tool}: \d+(\.\d)? s: ")
            self.assertNotIn("\r", err)
            self.assertEqual(self.read(tool + "-progress.json"), self.read(tool + "-plain.json"))
            code, _, err = run(tool, self.dmps, *args, "-o", self.path(tool + "-off.json"), "--no-progress", "-q")
            self.assertEqual((code, err), (0, ""))
        code, _, err = run("segment", self.dmps, "--metric", self.m3, "--progress", "--no-progress")
        self.assertEqual(code, 2)
        self.assertIn("excludes", err)

    def test_same_seed_same_bytes_for_1_and_2_threads(self):
        for algorithm in ("power", "cmaes"):
            for threads in ("1", "2"):
                self.refine("-o", self.path(f"{algorithm}-{threads}.json"), "--algorithm", algorithm,
                            "--iterations", "10", "--seed", "4", "--threads", threads,
                            "--log", self.path(f"{algorithm}-{threads}.csv"), "-q")
            self.assertEqual(self.read(f"{algorithm}-1.json"), self.read(f"{algorithm}-2.json"))
            self.assertEqual(self.read(f"{algorithm}-1.csv"), self.read(f"{algorithm}-2.csv"))

    def test_truth_and_task_costs(self):
        self.write("q.csv", "v,h\n2.5,6\n1.5,4\n")
        for cost in ("truth", "task"):
            err = self.refine("-o", self.path(f"{cost}.json"), "--cost", cost, "--task", TASK,
                              "--queries", self.path("q.csv"), "--iterations", "5")
            self.assertIn(f"cmaes on the {cost} cost", err)

    def script(self, name, body):
        path = self.write(name, "#!/bin/sh\n" + body)
        os.chmod(path, os.stat(path).st_mode | stat.S_IEXEC)
        return path

    def test_cost_command(self):
        # The cost is the mean |y - 1| of the blended CSV: computed by awk in a shell script.
        script = self.script("cost.sh", 'test -f "$1" || exit 9\ntest "$2" = "6,2.5" || exit 8\n'
                                        'echo "scoring $1"\n'
                                        'awk -F, \'NR > 1 { s += ($2 > 1 ? $2 - 1 : 1 - $2); n++ } '
                                        'END { print s / n }\' "$1"\n')
        # Its own temporary folder: other runs of metric-refine (other tests, another
        # checkout's suite) may have their CSVs in /tmp at the same moment.
        private = self.path("tmp")
        os.mkdir(private)
        err = self.refine("-o", self.path("c.json"), "--cost-command", script, "--query", "6,2.5",
                          "--iterations", "3", "--rollouts", "4", "--threads", "2", env={"TMPDIR": private})
        self.assertIn("cmaes on the command cost", err)
        self.assertEqual(os.listdir(private), [])

    def expect_failure(self, code, text, *args):
        self.write("out.json", PREVIOUS)
        got, _, err = run("metric-refine", self.dmps, "--metric", self.m3, "-o", self.path("out.json"), *args)
        self.assertEqual(got, code, err)
        # The command's own stderr passes through before tsm's message.
        self.assertRegex(err, r"(^|\n)metric-refine: error: ", err)
        self.assertIn(text, err)
        self.assertEqual(self.read("out.json").decode(), PREVIOUS)

    def test_cost_command_failures(self):
        few = ("--query", "6,2.5", "--iterations", "1", "--rollouts", "2")
        self.expect_failure(1, "failed with exit status 4", "--cost-command", self.script("f.sh", "exit 4\n"), *few)
        self.expect_failure(1, "printed no number", "--cost-command", self.script("n.sh", "echo none\n"), *few)
        self.expect_failure(1, "timed out after 0.3 s", "--cost-command", self.script("s.sh", "sleep 10\n"),
                            "--cost-timeout", "0.3", *few)
        self.expect_failure(1, "exit status 127", "--cost-command", self.path("missing.sh"), *few)
        self.expect_failure(2, "needs --queries", "--cost-command", self.script("ok.sh", "echo 1\n"))

    @unittest.skipIf(SANITIZED, HEAVY)
    def test_the_default_pipeline_segments_the_paper_task_at_3(self):
        # metric-init's defaults choose the standardized matrix for some of the ten
        # pieces (they would all compare at distance 0); segment compares those by the
        # scaling's matrix and finds the sub-task boundary of the paper's task.
        m10, r10 = self.path("d10.json"), self.path("d10r.json")
        self.assertEqual(run("metric-init", self.dmps, "-o", m10, "--pieces", "10", "-q")[0], 0)
        with open(m10) as f:
            matrices = json.load(f)["record"]["matrix"]
        self.assertIn("standardized", matrices)
        self.assertEqual(run("metric-refine", self.dmps, "--metric", m10, "-o", r10, "-q")[0], 0)
        code, _, err = run("segment", self.dmps, "--metric", r10, "-o", self.path("d10s.json"))
        self.assertEqual(code, 0, err)
        # --auto, which older scripts pass, is the default.
        self.assertEqual(run("segment", self.dmps, "--metric", r10, "-o", self.path("d10a.json"), "--auto", "-q")[0], 0)
        self.assertEqual(self.read("d10a.json"), self.read("d10s.json"))
        with open(self.path("d10s.json")) as f:
            record = json.load(f)["record"]
        # Merged at the grid's 3.0, then searched: where the pieces either side explain
        # the demonstrations best (the v term grows from 0 at t = 3).
        self.assertEqual(record["merged_boundaries"], [3.0])
        self.assertEqual(len(record["boundaries"]), 1)
        self.assertGreaterEqual(record["boundaries"][0], 3.0)
        self.assertLessEqual(record["boundaries"][0], 3.15)
        self.assertIn("boundaries searched: 3 -> ", err)
        self.assertEqual(record["segments"], [[0, 1, 2, 3, 4, 5], [6, 7, 8, 9]])

    @unittest.skipIf(SANITIZED, HEAVY)
    def test_segment(self):
        m10 = self.path("m10.json")
        self.assertEqual(run("metric-init", self.dmps, "-o", m10, "--pieces", "10", "-q")[0], 0)
        code, _, err = run("segment", self.dmps, "--metric", m10, "-o", self.path("s.json"), "--widest-gap",
                           "--log", self.path("s.csv"))
        self.assertEqual(code, 0, err)
        self.assertIn("threshold", err)
        with open(self.path("s.json")) as f:
            record = json.load(f)["record"]
        self.assertEqual(record["made_by"], "segment")
        self.assertEqual(len(record["adjacent_distances"]), 9)
        self.assertEqual(sum(len(s) for s in record["segments"]), 10)
        # --log: one row per decision, as the record has them.
        with open(self.path("s.csv")) as f:
            rows = list(csv.DictReader(f))
        merges = [r for r in rows if r["kind"] in ("threshold", "meaningless")]
        self.assertEqual([float(r["boundary"]) for r in merges], [m["boundary_removed"] for m in record["merges"]])
        self.assertEqual([float(r["distance"]) for r in merges], [m["distance"] for m in record["merges"]])
        evidence = [r for r in rows if r["kind"] == "evidence"]
        self.assertEqual([float(r["boundary"]) for r in evidence], record["boundaries"])
        self.assertEqual([float(r["p"]) for r in evidence], [e["merged_p"] for e in record["boundary_evidence"]])
        self.assertEqual(list(rows[0].keys()), ["step", "kind", "boundary", "distance", "rmse_increase", "p", "merged"])

    def test_segment_usage_errors(self):
        self.write("out.json", PREVIOUS)
        for args, text in ((["--threshold", "0.1", "--auto"], "excludes"), (["--auto", "--widest-gap"], "excludes"),
                           (["--threshold", "0.1", "--widest-gap"], "excludes"),
                           (["--auto", "--alpha", "wide"], "--alpha"),
                           (["--auto", "--heldout-merge", "--no-relearn"], "--heldout-merge needs")):
            code, _, err = run("segment", self.dmps, "--metric", self.m3, "-o", self.path("out.json"), *args)
            self.assertEqual(code, 2, err)
            self.assertIn(text, err)
        self.assertEqual(self.read("out.json").decode(), PREVIOUS)

    def test_killed_midway_leaves_the_previous_output(self):
        import signal
        import time
        out = self.write("kept.json", PREVIOUS)
        proc = subprocess.Popen([os.path.join(BIN, "metric-refine"), self.dmps, "--metric", self.m3, "-o", out,
                                 "--cost", "truth", "--task", TASK, "--query", "6,2.5", "--iterations", "100000",
                                 "--threads", "1", "-q"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(1.0)
        self.assertIsNone(proc.poll(), "finished before it could be killed")
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        self.assertEqual(self.read("kept.json").decode(), PREVIOUS)
        self.assertEqual([f for f in os.listdir(self.dir) if ".tmp." in f], [])

    def test_usage_errors(self):
        self.expect_failure(2, "unknown algorithm", "--algorithm", "sgd")
        self.expect_failure(2, "lbfgs needs a cost with a gradient", "--algorithm", "lbfgs", "--cost", "truth",
                            "--task", TASK, "--query", "6,2.5")
        self.expect_failure(2, "needs --task", "--cost", "truth", "--query", "6,2.5")
        self.expect_failure(2, "--cost: expected", "--cost", "magic")
        self.expect_failure(2, "--query: expected 2 values", "--cost", "truth", "--task", TASK, "--query", "6")


if __name__ == "__main__":
    unittest.main(verbosity=2)
