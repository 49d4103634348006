# SPDX-License-Identifier: BSD-3-Clause
"""metric-init and blend on the paper's demonstrations: outputs, the schedule, the
weights file, streaming (one setpoint per update, flushed at once), errors and
byte-identical reruns."""
import csv
import io
import json
import math
import os
import re
import select
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import BIN, ok, PaperDmpsTest, paper_truth, run, SOURCE, table, TASK  # noqa: E402

PREVIOUS = "previous result\n"


class Paper(PaperDmpsTest):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        d = cls.folder
        cls.m1 = os.path.join(d, "m1.json")
        cls.m3 = os.path.join(d, "m3.json")
        code, _, cls.init_report = run("metric-init", cls.dmps, "-o", cls.m1)
        assert code == 0, cls.init_report
        code, _, cls.init3_report = run("metric-init", cls.dmps, "-o", cls.m3, "--times", "1,2.5,4")
        assert code == 0, cls.init3_report

    def test_metric_init_report_and_file(self):
        self.assertIn("fit residual", self.init_report)
        self.assertIn("||M_1 - M_2||_F", self.init3_report)
        with open(self.m3) as f:
            m = json.load(f)
        self.assertEqual([p["t_begin"] for p in m["pieces"]], [0, 1.75, 3.25])
        self.assertEqual(m["pieces"][-1]["t_end"], 5)
        for p in m["pieces"]:
            self.assertAlmostEqual(p["M"][0][0] + p["M"][1][1], 1.0, places=12)

    def test_blend_near_truth_before_the_reach(self):
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--query", "6,2.5")
        self.assertEqual(code, 0, err)
        header, rows = table(out)
        self.assertEqual(header, ["t", "y"])
        self.assertEqual(len(rows), 501)
        self.assertEqual(rows[-1][0], 5.0)
        err_early = math.sqrt(sum((y - paper_truth(t, 6, 2.5)) ** 2 for t, y in rows if t <= 3) / 301)
        self.assertLess(err_early, 0.1)

    def test_uncertainty_band_in_every_output(self):
        # metric-init calibrated the band (its report says so); blend --uncertainty adds
        # y_sd after the trajectory, the same in --queries, --stream and beside the weights.
        self.assertRegex(self.init_report, r"metric-init: band of piece 0: scale [0-9.e+-]+, pooling [0-9.e+-]+, distance exponent [0-9.]+; "
                                           r"held-out coverage [0-9.]+ % \(68 %\), 9[0-9.]+ % \(95 %\)")
        with open(self.m1) as f:
            self.assertIn("band", json.load(f)["pieces"][0])
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--query", "6,2.5", "--uncertainty", "-q")
        self.assertEqual(code, 0, err)
        header, rows = table(out)
        self.assertEqual(header, ["t", "y", "y_sd"])
        _, plain = table(run("blend", self.dmps, "--metric", self.m1, "--query", "6,2.5", "-q")[1])
        self.assertEqual([r[:2] for r in rows], plain)  # the band changes nothing of the blend
        self.assertTrue(all(r[2] > 0 for r in rows))
        weights = os.path.join(self.folder, "w-band.csv")
        code, _, err = run("blend", self.dmps, "--metric", self.m1, "--query", "6,2.5", "--uncertainty", "-q",
                           "-o", os.path.join(self.folder, "b.csv"), "--weights-out", weights)
        self.assertEqual(code, 0, err)
        with open(weights) as f:
            w = list(csv.reader(f))
        self.assertEqual(w[0][-1], "effective_demos")
        self.assertAlmostEqual(float(w[1][-1]), 1 / sum(float(x) ** 2 for x in w[1][1:-1]), places=9)
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--stream", "--uncertainty", "--dt", "0.01",
                             "-q", stdin="0 6 2.5\n")
        self.assertEqual(code, 0, err)
        first = [float(x) for x in out.splitlines()[0].split()]
        self.assertEqual(first, [0.0, rows[0][1], rows[0][2]])
        queries = self.write("band-queries.csv", "h,v\n6,2.5\n")
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--queries", queries, "--uncertainty", "-q")
        self.assertEqual(code, 0, err)
        self.assertEqual(table(out)[0], ["query", "t", "y", "y_sd"])

    def test_uncertainty_needs_a_calibrated_metric(self):
        with open(self.m1) as f:
            m = json.load(f)
        for p in m["pieces"]:
            del p["band"]
        bare = self.write("bare.json", json.dumps(m))
        code, out, err = run("blend", self.dmps, "--metric", bare, "--query", "6,2.5", "--uncertainty")
        self.assertEqual((code, out), (2, ""))
        self.assertIn("the metric's piece 1 has no calibrated band, which the uncertainty needs", err)
        m["pieces"][0]["band"] = {"scale": -1}
        code, _, err = run("blend", self.dmps, "--metric", self.write("neg.json", json.dumps(m, indent=1)),
                           "--query", "6,2.5")
        self.assertEqual(code, 1)
        self.assertIn("expected a band scale > 0", err)

    def test_many_queries_in_one_call(self):
        # Columns in another order than the metric's query names; one table, the query's
        # row first, each part the trajectory that a blend of that query alone writes.
        queries = self.write("queries.csv", "v,h\n2.5,6\n1,3.5\n")
        code, out, err = run("blend", self.dmps, "--metric", self.m3, "--queries", queries)
        self.assertEqual(code, 0, err)
        self.assertIn("blend: 2 queries blended, 1002 rows", err)
        header, rows = table(out)
        self.assertEqual(header, ["query", "t", "y"])
        for k, q in enumerate(("6,2.5", "3.5,1")):
            single = table(ok("blend", self.dmps, "--metric", self.m3, "--query", q, "-q"))[1]
            self.assertEqual([r[1:] for r in rows if r[0] == k], single)
        code, _, err = run("blend", self.dmps, "--metric", self.m3, "--queries", queries, "--query", "6,2.5")
        self.assertEqual(code, 2, err)
        code, _, err = run("blend", self.dmps, "--metric", self.m3, "--queries", queries, "--stream")
        self.assertEqual(code, 2, err)
        self.assertIn("--queries blends each row from t = 0", err)
        bad = self.write("bad.csv", "h,w\n6,2\n")
        code, _, err = run("blend", self.dmps, "--metric", self.m3, "--queries", bad)
        self.assertEqual(code, 1, err)
        self.assertIn("bad.csv", err)

    def test_local_linear_fallback_is_said(self):
        # A local-linear piece so narrow that at (6, 1.5), between four demonstrations,
        # only the nearest has a weight that is not 0: no line through one point.
        with open(self.m1) as f:
            m = json.load(f)
        m["pieces"][0]["kernel"] = "local-linear"
        m["pieces"][0]["ridge"] = 0  # with a ridge the slopes are determined (shrunk to 0)
        m["pieces"][0]["alpha"] = 1e6
        narrow = os.path.join(self.folder, "narrow.json")
        with open(narrow, "w") as f:
            json.dump(m, f)
        code, out, err = run("blend", self.dmps, "--metric", narrow, "--query", "6.1,1.5", "-q")
        self.assertEqual(code, 0, err)
        self.assertIn("blend: warning:", err)
        self.assertIn("minimum-norm fit", err)
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--query", "6.1,1.5", "-q")
        self.assertEqual(code, 0, err)
        self.assertNotIn("warning", err)

    def test_weights_out_and_transitions(self):
        code, out, err = run("blend", self.dmps, "--metric", self.m3, "--query", "4.2,1.3", "--weights-out",
                             self.path("w.csv"), "-o", self.path("b.csv"))
        self.assertEqual(code, 0, err)
        self.assertEqual(err.count("piece boundary"), 2)
        with open(self.path("w.csv")) as f:
            header, rows = table(f.read())
        self.assertEqual(header[0], "t")
        self.assertEqual(len(header), 16)
        for r in rows:
            self.assertAlmostEqual(sum(r[1:]), 1.0, places=12)

    def test_schedule(self):
        self.write("s.csv", "t,v,h\n0,2.5,6\n2,1,9\n")
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--schedule", self.path("s.csv"),
                             "--alpha-s", "20")
        self.assertEqual(code, 0, err)
        self.assertIn("query change at t = 2 s", err)
        _, moved = table(out)
        _, fixed = table(run("blend", self.dmps, "--metric", self.m1, "--query", "6,2.5")[1])
        self.assertEqual(moved[:200], fixed[:200])  # identical before the change
        _, target = table(run("blend", self.dmps, "--metric", self.m1, "--query", "9,1")[1])
        # 3 s after the change at 20 /s, the weights are those of the new query.
        self.assertAlmostEqual(moved[-1][1], target[-1][1], delta=1e-9)
        self.assertGreater(abs(moved[-1][1] - fixed[-1][1]), 0.1)

    def test_stream_matches_offline_and_flushes_each_line(self):
        _, offline = table(run("blend", self.dmps, "--metric", self.m3, "--query", "6,2.5", "--dt", "0.01")[1])
        proc = subprocess.Popen([os.path.join(BIN, "blend"), self.dmps, "--metric", self.m3, "--stream", "--dt", "0.01"],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            for k in range(5):
                proc.stdin.write(f"{k * 0.01:.2f} 6 2.5\n")
                proc.stdin.flush()
                ready, _, _ = select.select([proc.stdout], [], [], 10)
                self.assertTrue(ready, "no setpoint within 10 s: not flushed")
                t, y = map(float, proc.stdout.readline().split())
                self.assertAlmostEqual(t, k * 0.01, places=12)
                self.assertAlmostEqual(y, offline[k][1], delta=1e-9)
            proc.stdin.close()
            rest = proc.stdout.read().split("\n")
        finally:
            proc.wait(timeout=30)
            proc.stdout.close()
            proc.stderr.close()
        self.assertEqual(proc.returncode, 0)
        last = [float(x) for x in rest[-2].split()]
        self.assertAlmostEqual(last[0], 5.0, places=9)
        self.assertAlmostEqual(last[1], offline[-1][1], delta=1e-9)

    def test_stream_bad_line(self):
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--stream", stdin="0 6 2.5\n0.1 6\n")
        self.assertEqual(code, 1)
        self.assertIn("blend: error: stdin:2: expected 3 numbers", err)
        code, out, err = run("blend", self.dmps, "--metric", self.m1, "--stream", stdin="0.5 6 2.5\n0.1 6 2\n")
        self.assertEqual(code, 1)
        self.assertIn("stdin:2: time went backwards", err)

    def test_the_local_quadratic_kernel_end_to_end(self):
        # The third kernel of the kernel table, named: metric-init chooses its ridge, the
        # metric file carries it, and the blend at (6, 2.5) follows the bilinear reach
        # after t = 3 that the local-linear kernel cannot reproduce (paper task, 3 pieces).
        m = self.path("lq.json")
        ok("metric-init", self.dmps, "-o", m, "--times", "1,2.5,4", "--kernel", "local-quadratic", "-q")
        with open(m) as f:
            doc = json.load(f)
        self.assertEqual([p["kernel"] for p in doc["pieces"]], ["local-quadratic"] * 3)
        self.assertTrue(all(p["ridge"] >= 0 for p in doc["pieces"]))
        self.assertEqual(doc["record"]["kernel"], "local-quadratic")
        header, rows = table(ok("blend", self.dmps, "--metric", m, "--query", "6,2.5", "-q"))
        errors = [abs(r[1] - paper_truth(r[0], 6, 2.5)) for r in rows if r[0] > 3.2]
        self.assertLess(max(errors), 0.01)
        # --ridge needs a kernel that takes one.
        code, _, err = run("metric-init", self.dmps, "--kernel", "gaussian", "--ridge", "1", "-o", self.path("g.json"))
        self.assertEqual(code, 2)
        self.assertIn("--ridge needs a kernel that takes one", err)

    def test_same_inputs_same_bytes(self):
        ok("metric-init", self.dmps, "-o", self.path("a.json"), "--times", "1,2.5,4", "-q")
        with open(self.m3, "rb") as f:
            self.assertEqual(self.read("a.json"), f.read())
        a = ok("blend", self.dmps, "--metric", self.m3, "--query", "7.7,1.1", "-q")
        b = ok("blend", self.dmps, "--metric", self.m3, "--query", "7.7,1.1", "-q")
        self.assertEqual(a, b)

    def expect(self, code, *args, text=None):
        self.write("out.csv", PREVIOUS)
        got, _, err = run(*args, "-o", self.path("out.csv"))
        self.assertEqual(got, code, err)
        self.assertTrue(err.startswith(args[0] + ": error: "), err)
        if text:
            self.assertRegex(err, text)
        self.assertEqual(self.read("out.csv").decode(), PREVIOUS)

    def test_errors(self):
        self.expect(2, "blend", self.dmps, "--metric", self.m1, "--query", "6")
        self.expect(2, "blend", self.dmps, "--metric", self.m1)
        self.expect(2, "blend", self.dmps, "--metric", self.m1, "--query", "6,2.5", "--alpha-s", "0")
        bad = self.write("bad.yaml", "format: tsm-metric\nversion: 1\nquery_names: [h, v]\nduration: 5\npieces:\n"
                                     "  - {t_begin: 0, t_end: 5, M: [[1, 0], [0]]}\n")
        self.expect(1, "blend", self.dmps, "--metric", bad, "--query", "6,2.5", text=r"bad\.yaml:6: .*square")
        other = self.write("other.yaml", "format: tsm-metric\nversion: 1\nquery_names: [a, b]\nduration: 5\npieces:\n"
                                         "  - {t_begin: 0, t_end: 5, M: [[1, 0], [0, 1]]}\n")
        self.expect(1, "blend", self.dmps, "--metric", other, "--query", "6,2.5", text=r"other\.yaml: query names")
        self.write("s.csv", "t,h\n0,1\n")
        self.expect(1, "blend", self.dmps, "--metric", self.m1, "--schedule", self.path("s.csv"),
                    text=r"s\.csv: no column for the query variable `v`")
        self.write("s2.csv", "t,h,v\n0,1,2\n0,2,2\n")
        self.expect(1, "blend", self.dmps, "--metric", self.m1, "--schedule", self.path("s2.csv"),
                    text=r"s2\.csv:3: expected strictly increasing")
        self.expect(2, "metric-init", self.dmps, "--times", "1,9")
        self.expect(2, "metric-init", self.dmps, "--pieces", "2", "--times", "1")
        self.expect(2, "metric-init", self.dmps, "--alpha", "wide")

    def test_too_few_demonstrations(self):
        self.write("demos/a.csv", "t,y\n" + "".join(f"{k / 100},{k}\n" for k in range(60)))
        self.write("demos/m.yaml", "format: tsm-dataset\nversion: 1\nquery_names: [h, v]\ndemos:\n"
                                   "  - {id: a, query: [1, 2], trajectory: a.csv}\n"
                                   "  - {id: b, query: [2, 2], trajectory: a.csv}\n")
        self.assertEqual(run("dmp-fit", self.path("demos/m.yaml"), "-o", self.path("d.json"), "-q")[0], 0)
        self.write("out.json", PREVIOUS)
        code, _, err = run("metric-init", self.path("d.json"), "-o", self.path("out.json"))
        self.assertEqual(code, 1)
        self.assertIn("needs at least 3 demonstrations for 2 query variables", err)
        self.assertEqual(self.read("out.json").decode(), PREVIOUS)


class Extrapolation(PaperDmpsTest):
    """The extrapolation warning on the paper task (a 5 x 3 grid of h in [3, 11], v in
    [1, 3]): its ratio against the closed form and a plain numpy reimplementation
    (tsm::QuerySupport), silent on the 40 held-out queries inside the grid, and firing
    on the 200 queries outside exactly when the ratio passes 1.1; --refuse-extrapolation
    exits 1 and writes nothing, and the stream warns at the update's time."""

    RATE = re.compile(r"^blend: warning: extrapolation: row (\d+): the query .* lies ([0-9.e+-]+) times as far out")

    def test_inside_silent_outside_at_the_threshold(self):
        import numpy as np
        metric = self.path("m.json")
        self.assertEqual(run("metric-init", self.dmps, "-o", metric, "-q")[0], 0)
        # The closed form: the grid's centroid (7, 2), variances 8 and 2/3, the corner at
        # sqrt(16 / 8 + 1 / (2 / 3)) = sqrt(3.5); (13, 2) at sqrt(36 / 8) = sqrt(4.5).
        code, _, err = run("blend", self.dmps, "--metric", metric, "--query", "13,2", "-o", self.path("b.csv"), "-q")
        self.assertEqual(code, 0, err)
        self.assertEqual(err, "blend: warning: extrapolation: the query h = 13, v = 2 lies "
                         f"{math.sqrt(4.5 / 3.5):.4g} times as far out as the farthest demonstration "
                         "(piece 0's metric; the limit is 1.1)\n")
        rng = np.random.RandomState(3)
        inside = np.column_stack([rng.uniform(3, 11, 40), rng.uniform(1, 3, 40)])
        # Outside: a random direction from the centre, out to 0.05 to 2 half-ranges past the box.
        angle = rng.uniform(0, 2 * np.pi, 200)
        u = np.column_stack([np.cos(angle), np.sin(angle)])
        to_box = 1 / np.max(np.abs(u) / [4, 1], axis=1)
        beyond = rng.uniform(0.05, 2, 200)
        outside = np.array([7, 2]) + u * (to_box * (1 + beyond))[:, None]
        grid = np.array([[h, v] for h in (3, 5, 7, 9, 11) for v in (1, 2, 3)], float)
        centred = grid - grid.mean(axis=0)
        s_inv = np.linalg.inv(centred.T @ centred / len(grid))
        d = lambda q: np.sqrt(np.einsum("ij,jk,ik->i", q - grid.mean(axis=0), s_inv, q - grid.mean(axis=0)))
        farthest = d(grid).max()
        fired = {}
        for name, qs in (("inside", inside), ("outside", outside)):
            path = self.write(name + ".csv", "h,v\n" + "".join(f"{a!r},{b!r}\n" for a, b in qs))
            code, _, err = run("blend", self.dmps, "--metric", metric, "--queries", path, "-o", self.path("o.csv"), "-q")
            self.assertEqual(code, 0, err)
            rows = {int(m.group(1)): float(m.group(2)) for m in map(self.RATE.match, err.splitlines()) if m}
            fired[name] = rows
            expect = d(qs) / farthest
            for k in range(len(qs)):
                self.assertEqual(k in rows, expect[k] > 1.1, (name, k, qs[k], expect[k]))
                if k in rows:
                    self.assertAlmostEqual(rows[k], expect[k], delta=1e-3 * expect[k])
        self.assertEqual(fired["inside"], {})
        # By distance past the box (half-ranges): the share that fires, for the closing note.
        for lo, hi in ((0.05, 0.25), (0.25, 0.5), (0.5, 1), (1, 2)):
            sel = [k for k in range(200) if lo <= beyond[k] < hi]
            share = sum(k in fired["outside"] for k in sel) / max(1, len(sel))
            print(f"outside by {lo}-{hi} half-ranges: {len(sel)} queries, warned {share:.2f}", file=sys.stderr)

    def test_refusal_and_the_stream(self):
        metric = self.path("m.json")
        self.assertEqual(run("metric-init", self.dmps, "-o", metric, "-q")[0], 0)
        out = self.write("b.csv", "previous\n")
        code, _, err = run("blend", self.dmps, "--metric", metric, "--query", "20,2", "-o", out, "-q",
                           "--refuse-extrapolation")
        self.assertEqual(code, 1)
        self.assertRegex(err, r"^blend: error: extrapolation: the query h = 20, v = 2 lies [0-9.]+ times as far out "
                              r"as the farthest demonstration \(piece 0's metric; the limit is 1\.1\); "
                              r"--refuse-extrapolation\n$")
        self.assertEqual(self.read("b.csv").decode(), "previous\n")
        code, text, err = run("blend", self.dmps, "--metric", metric, "--stream", "--dt", "0.1", "-q",
                              stdin="0 6 2.5\n1 30 2.5\n2 6 2.5\n")
        self.assertEqual(code, 0, err)
        self.assertRegex(err, r"^blend: warning: extrapolation: at t = 1 s, the query h = 30, v = 2\.5 lies ")
        self.assertEqual(len(err.splitlines()), 1)
        code, text, err = run("blend", self.dmps, "--metric", metric, "--stream", "--dt", "0.1", "-q",
                              "--refuse-extrapolation", stdin="0 6 2.5\n1 30 2.5\n")
        self.assertEqual(code, 1)
        self.assertIn("blend: error: extrapolation: at t = 1 s, the query h = 30", err)


if __name__ == "__main__":
    unittest.main(verbosity=2)
