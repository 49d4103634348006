# SPDX-License-Identifier: BSD-3-Clause
"""The tools on real files: the paper's demonstrations, fitting, rollout, LASA,
stdin/stdout, and byte-identical outputs for the same inputs."""
import csv
import io
import json
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import LASA, ok, paper_truth, run, SOURCE, table, TASK, ToolTest  # noqa: E402





class PaperPipeline(ToolTest):
    def setUp(self):
        super().setUp()
        code, _, err = run("simulate-lwr", "demos", TASK, "-o", self.path("demos"))
        self.assertEqual(code, 0, err)
        self.manifest = self.path("demos/dataset.json")

    def test_demonstrations_are_the_papers(self):
        with open(self.manifest) as f:
            m = json.load(f)
        self.assertEqual(m["query_names"], ["h", "v"])
        self.assertEqual(len(m["demos"]), 15)
        queries = sorted(tuple(d["query"]) for d in m["demos"])
        self.assertEqual(queries, sorted((h, v) for h in (3, 5, 7, 9, 11) for v in (1, 2, 3)))
        for d in m["demos"]:
            with open(self.path("demos/" + d["trajectory"])) as f:
                header, rows = table(f.read())
            self.assertEqual(header, ["t", "y"])
            self.assertEqual(len(rows), 501)
            for t, y in rows[::50]:
                self.assertAlmostEqual(y, paper_truth(t, *d["query"]), places=12)

    def test_truth_for_any_query(self):
        code, out, err = run("simulate-lwr", "truth", TASK, "--query", "6,2.5")
        self.assertEqual(code, 0, err)
        header, rows = table(out)
        self.assertEqual(header, ["t", "y"])
        self.assertEqual(rows[-1][0], 5.0)
        for t, y in rows:
            self.assertAlmostEqual(y, paper_truth(t, 6, 2.5), places=12)

    def test_run_scores_against_the_truth(self):
        code, out, err = run("simulate-lwr", "truth", TASK, "--query", "6,2.5", "-o", self.path("truth.csv"))
        self.assertEqual(code, 0, err)
        code, out, err = run("simulate-lwr", "run", TASK, self.path("truth.csv"), "--query", "6,2.5")
        self.assertEqual(code, 0, err)
        report = json.loads(out)
        self.assertEqual(report["cost"], 0.0)
        self.assertTrue(report["success"])
        # A trajectory off by 0.1 everywhere after t = 3, and exact before.
        with open(self.path("truth.csv")) as f:
            lines = f.read().splitlines()
        shifted = [lines[0]] + [f"{t},{float(y) + (0.1 if float(t) > 3 else 0)}" for t, y in
                                (l.split(",") for l in lines[1:])]
        self.write("shifted.csv", "\n".join(shifted) + "\n")
        report = json.loads(run("simulate-lwr", "run", TASK, self.path("shifted.csv"), "--query", "6,2.5")[1])
        self.assertAlmostEqual(report["measures"]["rmse_t_gt_3"], 0.1, places=9)
        self.assertAlmostEqual(report["measures"]["rmse_t_le_3"], 0.0, places=12)
        self.write("wrong.csv", "t,x\n0,1\n1,2\n")
        code, _, err = run("simulate-lwr", "run", TASK, self.path("wrong.csv"), "--query", "6,2.5")
        self.assertEqual(code, 1)
        self.assertIn("wrong.csv:1: expected the columns t,y", err)

    def test_fit_then_rollout_reproduces_on_the_own_grid(self):
        dmps = self.path("dmps.json")
        code, _, err = run("dmp-fit", self.manifest, "-o", dmps)
        self.assertEqual(code, 0, err)
        self.assertIn("rmse/bbox-diagonal: median", err)
        with open(dmps) as f:
            s = json.load(f)
        self.assertEqual(s["formulation"]["name"], "linear-phase")
        # The default basis count: the fewest (100, 200, 400) within 2e-5 of each
        # demonstration's bounding-box diagonal; the kink at t = 3 needs 400.
        self.assertEqual(s["formulation"]["basis"]["count"], 400)
        self.assertIn("fit to the rollout, 400 basis functions (the fewest within the tolerance, 0.002 % of", err)
        stored = {d["id"]: d["rmse"] for d in s["demos"]}
        for ident in ("h3-v1", "h11-v3"):
            code, out, err = run("dmp-rollout", dmps, "--demo", ident)
            self.assertEqual(code, 0, err)
            header, rows = table(out)
            with open(self.path(f"demos/{ident}.csv")) as f:
                _, demo = table(f.read())
            self.assertEqual([r[0] for r in rows], [r[0] for r in demo])
            rmse = math.sqrt(sum((a[1] - b[1]) ** 2 for a, b in zip(rows, demo)) / len(rows))
            self.assertAlmostEqual(rmse, stored[ident], delta=1e-12)
            h = float(ident[1:ident.index("-")])
            self.assertLess(rmse, 1e-3 * h)

    def test_rollout_options(self):
        dmps = self.path("dmps.json")
        self.assertEqual(run("dmp-fit", self.manifest, "-o", dmps, "-q")[0], 0)
        code, out, err = run("dmp-rollout", dmps, "--demo", "h5-v2", "--dt", "0.3", "--duration", "2.5",
                             "--goal", "4", "--start", "1")
        self.assertEqual(code, 0, err)
        _, rows = table(out)
        self.assertEqual(rows[0], [0.0, 1.0])
        self.assertEqual(rows[-1][0], 2.5)
        self.assertAlmostEqual(rows[-2][0], 2.4)
        # stdin in, stdout out
        with open(dmps) as f:
            code, out2, err = run("dmp-rollout", "-", "--demo", "h5-v2", "--dt", "0.3", "--duration", "2.5",
                                  "--goal", "4", "--start", "1", stdin=f.read())
        self.assertEqual(code, 0, err)
        self.assertEqual(out2, out)

    def test_same_inputs_same_bytes(self):
        ok("simulate-lwr", "demos", TASK, "-o", self.path("again"))
        for name in os.listdir(self.path("demos")):
            self.assertEqual(self.read("demos/" + name), self.read("again/" + name), name)
        for formulation in ("linear-phase", "ijspeert2013"):
            ok("dmp-fit", self.manifest, "-o", self.path("a.json"), "-q", "--formulation", formulation)
            ok("dmp-fit", self.path("again/dataset.json"), "-o", self.path("b.json"), "-q",
                "--formulation", formulation)
            self.assertEqual(self.read("a.json"), self.read("b.json"))
        first = ok("dmp-rollout", self.path("a.json"), "--demo", "h7-v3", "--dt", "0.007")
        second = ok("dmp-rollout", self.path("b.json"), "--demo", "h7-v3", "--dt", "0.007")
        self.assertEqual(first, second)


class TaskNames(ToolTest):
    def test_a_task_by_name(self):
        # A bare name is the installed (here: the source tree's) task file of that name.
        by_path = run("simulate-lwr", "truth", TASK, "--query", "6,2.5")
        by_name = run("simulate-lwr", "truth", "paper-synthetic", "--query", "6,2.5")
        self.assertEqual(by_path[0], 0, by_path[2])
        self.assertEqual(by_name, by_path)
        code, _, err = run("simulate-lwr", "truth", "paper-synthetc", "--query", "6,2.5")
        self.assertEqual(code, 1)
        self.assertIn("no task of that name", err)
        self.assertIn("did you mean paper-synthetic?", err)
        # $TSM_TASKS first: a lab's own task files by name.
        with open(TASK) as f:
            text = f.read().replace("v: [1, 2, 3]", "v: [1, 3]")
        self.write("lab/mine.yaml", text)
        code, _, err = run("simulate-lwr", "demos", "mine", "-o", self.path("demos"), env={"TSM_TASKS": self.path("lab")})
        self.assertEqual(code, 0, err)
        with open(self.path("demos/dataset.json")) as f:
            self.assertEqual(len(json.load(f)["demos"]), 10)
        # A file in the working folder of that name wins over a task name.
        self.write("reach", "not a task\n")
        code, _, err = run("simulate-lwr", "truth", "reach", "--query", "0.5,0.1,0.2", cwd=self.dir)
        self.assertEqual(code, 1)
        self.assertIn("reach:1", err)


class Robot(ToolTest):
    def test_fk_and_ik(self):
        code, out, err = run("simulate-lwr", "fk", "--joints", "0,0,0,0,0,0,0")
        self.assertEqual(code, 0, err)
        pose = json.loads(out)
        self.assertAlmostEqual(pose["position"][2], 1.1785, places=12)
        code, out, err = run("simulate-lwr", "ik", "--position", "0.5,0.1,0.3")
        self.assertEqual(code, 0, err)
        r = json.loads(out)
        self.assertTrue(r["success"])
        self.assertLess(max(abs(a - b) for a, b in zip(r["position"], (0.5, 0.1, 0.3))), 1e-5)
        # The answer's joints give back the pose by fk.
        back = json.loads(run("simulate-lwr", "fk", "--joints", ",".join(map(repr, r["joints"])))[1])
        self.assertLess(max(abs(a - b) for a, b in zip(back["position"], (0.5, 0.1, 0.3))), 1e-5)
        code, out, err = run("simulate-lwr", "ik", "--position", "0.4,0,0.4", "--rotation", "0,0,1,0")
        self.assertEqual(code, 0, err)
        self.assertLess(abs(abs(json.loads(out)["quaternion"][2]) - 1), 1e-6)
        code, out, err = run("simulate-lwr", "ik", "--position", "2,0,0")
        self.assertEqual(code, 1)
        self.assertFalse(json.loads(out)["success"])
        self.assertIn("out of reach", err)
        self.assertEqual(run("simulate-lwr", "fk", "--joints", "0,0,0")[0], 2)
        self.assertEqual(run("simulate-lwr", "ik", "--position", "1,2")[0], 2)

    def test_reach_run_writes_report_and_joints(self):
        task = os.path.join(SOURCE, "data", "tasks", "reach.yaml")
        self.assertEqual(run("simulate-lwr", "truth", task, "--query", "0.5,0.1,0.15", "-o", self.path("t.csv"))[0], 0)
        code, out, err = run("simulate-lwr", "run", task, self.path("t.csv"), "--query", "0.5,0.1,0.15",
                             "--joints", self.path("q.csv"))
        self.assertEqual(code, 0, err)
        report = json.loads(out)
        self.assertTrue(report["success"])
        self.assertLess(report["measures"]["final_error"], 1e-5)
        with open(self.path("q.csv")) as f:
            header, rows = table(f.read())
        self.assertEqual(header, ["t", "q1", "q2", "q3", "q4", "q5", "q6", "q7"])
        self.assertEqual(len(rows), 301)
        self.write("bad.csv", "t,a,b\n0,1,2\n1,2,3\n")
        code, _, err = run("simulate-lwr", "run", task, self.path("bad.csv"), "--query", "0.5,0.1,0.15")
        self.assertEqual(code, 1)
        self.assertIn("bad.csv:1: no column `x`", err)
        code, _, err = run("simulate-lwr", "run", task, self.path("t.csv"), "--query", "0.5,0.1")
        self.assertEqual(code, 2)


@unittest.skipUnless(os.path.isdir(LASA), f"LASA demonstrations not found at {LASA}")
class Lasa(ToolTest):
    def test_non_uniform_grid_is_kept(self):
        manifest = os.path.join(LASA, "Angle", "dataset.json")
        dmps = self.path("angle.json")
        code, _, err = run("dmp-fit", manifest, "-o", dmps)
        self.assertEqual(code, 0, err)
        code, out, err = run("dmp-rollout", dmps, "--demo", "demo3")
        self.assertEqual(code, 0, err)
        header, rows = table(out)
        self.assertEqual(header, ["t", "x", "y"])
        with open(os.path.join(LASA, "Angle", "demo3.csv")) as f:
            _, demo = table(f.read())
        self.assertEqual([r[0] for r in rows], [r[0] for r in demo])
        diag = math.hypot(*(max(r[c] for r in demo) - min(r[c] for r in demo) for c in (1, 2)))
        err2 = sum((a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2 for a, b in zip(rows, demo)) / (2 * len(rows))
        self.assertLess(math.sqrt(err2), 0.01 * diag)


if __name__ == "__main__":
    unittest.main(verbosity=2)
