# SPDX-License-Identifier: BSD-3-Clause
"""Bad input that used to hang, explode or lie: YAML alias bombs, a stream time far past
the end, numbers that overflow inside a computation, non-finite option values,
timestamps far from zero, huge or odd text in messages, and repeated warnings. Each
case checks the exit code and the message."""
import json
import os
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import BIN, SOURCE, ToolTest, run  # noqa: E402
from test_outputs import TASK, fixture  # noqa: E402


def bomb(levels=8, width=9):
    """A few hundred bytes of YAML whose aliases expand to width^levels values."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for k in range(1, levels + 1):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def csv(rows, header="t,x"):
    return header + "\n" + "".join(",".join(repr(v) for v in r) + "\n" for r in rows)


class AliasBomb(ToolTest):
    def test_manifest(self):
        text = "format: tsm-dataset\nversion: 1\n" + bomb() + "query_names: [h]\ndemos: *a8\n"
        self.assertLess(len(text), 700)
        path = self.write("bomb.yaml", text)
        started = time.monotonic()
        code, _, err = run("dmp-fit", path, "-o", self.path("out.json"))
        self.assertLess(time.monotonic() - started, 1.0)
        self.assertEqual(code, 1, err)
        self.assertRegex(err, r"^dmp-fit: error: .*bomb\.yaml:\d+: the document expands to more than 1000000 values")
        self.assertIn("aliases", err)

    def test_task_file_under_an_unknown_key(self):
        with open(TASK) as f:
            task = f.read()
        path = self.write("task.yaml", task + "\nnotes:\n" + "".join("  " + l + "\n" for l in bomb().splitlines()))
        started = time.monotonic()
        code, _, err = run("simulate-lwr", "truth", path, "--query", "6,2.5")
        self.assertLess(time.monotonic() - started, 1.0)
        self.assertEqual(code, 1, err)
        self.assertIn("expands to more than 1000000 values", err)


class StreamPastTheEnd(ToolTest):
    def test_one_line_per_input_line_past_the_end(self):
        d = fixture()
        code, out, err = run("blend", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--stream", "--dt", "0.01",
                             stdin="0 6 2.5\n1e12 6 2.5\n2e12 7 2\n")
        self.assertEqual(code, 0, err)
        lines = out.splitlines()
        self.assertEqual(len(lines), 501 + 2)  # t = 0 .. 5 s every 10 ms, then one held line each
        self.assertEqual(float(lines[-2].split()[0]), 1e12)
        self.assertEqual(float(lines[-1].split()[0]), 2e12)
        self.assertEqual(lines[-1].split()[1:], lines[-3].split()[1:], "the last setpoint is held")

    def test_help_says_so(self):
        code, out, _ = run("blend", "--help")
        self.assertEqual(code, 0)
        self.assertIn("after the movement's end", out)


class Overflow(ToolTest):
    """An overflow inside a computation is reported where it happens, naming the input."""

    def manifest(self, rows):
        self.write("a.csv", csv(rows))
        return self.write("m.yaml", "format: tsm-dataset\nversion: 1\nquery_names: [h]\n"
                                    "demos:\n  - {id: a, query: [1], trajectory: a.csv}\n")

    def test_csv_values_near_the_largest_double(self):
        m = self.manifest([(k / 10, 1e306 * (-1) ** k) for k in range(120)])
        code, _, err = run("dmp-fit", m, "-o", self.path("out.json"))
        self.assertEqual(code, 1, err)
        self.assertRegex(err, r"^dmp-fit: error: .*a\.csv: its velocities or accelerations overflow a double")

    def test_a_time_step_of_1e_300(self):
        m = self.manifest([(k * 1e-300, float(k % 3)) for k in range(60)])
        code, _, err = run("dmp-fit", m, "-o", self.path("out.json"))
        self.assertEqual(code, 1, err)
        self.assertRegex(err, r"a\.csv: .*smallest time step 9\.9+\d*e-301 s")

    def edited(self, name, edit):
        d = fixture()
        with open(f"{d}/{name}") as f:
            doc = json.load(f)
        edit(doc)
        return self.write(name, json.dumps(doc, indent=1))

    def test_dmp_weights_of_1e308(self):
        def edit(doc):
            doc["demos"][0]["weights"][0] = [1e308] * len(doc["demos"][0]["weights"][0])
        dmps = self.edited("dmps.json", edit)
        code, _, err = run("blend", dmps, "--metric", f"{fixture()}/m1.json", "--query", "6,2.5", "-q")
        self.assertEqual(code, 1, err)
        self.assertIn("demonstration h3-v1: its rollout overflows a double (largest |weight| 1e+308", err)

    def blend_with_piece(self, alpha, m):
        def edit(doc):
            doc["pieces"][0]["alpha"] = alpha
            doc["pieces"][0]["M"] = m
        metric = self.edited("m1.json", edit)
        code, _, err = run("blend", f"{fixture()}/dmps.json", "--metric", metric, "--query", "6,2.5", "-q")
        self.assertEqual(code, 1, err)
        return err

    def test_alpha_times_trace_overflows(self):
        err = self.blend_with_piece(1e308, [[2, 0], [0, 2]])
        self.assertRegex(err, r"m1\.json:\d+: `pieces\[0\]\.alpha`: the bandwidth alpha x trace\(M\) .* overflows")

    def test_m_of_1e308_times_identity(self):
        err = self.blend_with_piece(1, [[1e308, 0], [0, 1e308]])
        self.assertIn("overflows a double", err)

    def weights_at(self, query):
        d = fixture()
        code, _, err = run("blend", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--query", query, "-q",
                           "-o", self.path("b.csv"), "--weights-out", self.path("w.csv"))
        self.assertEqual(code, 0, err)
        with open(self.path("w.csv")) as f:
            header = f.readline().strip().split(",")[1:]
            first = [float(v) for v in f.readline().split(",")[1:]]
        return dict(zip(header, first))

    def test_a_far_query_is_dominated_by_its_nearest_demonstrations(self):
        # 900 spans out (h spans 3 to 11, v 1 to 3; within the limit of 1000), the v
        # differences vanish beside the h distance: under the default (diagonal,
        # standardized) matrix the three demonstrations of the nearest h share the weight.
        for query, nearest_h in (("7211,2", "h11"), ("-7197,2", "h3")):
            with self.subTest(query=query):
                w = self.weights_at(query)
                near = {k: v for k, v in w.items() if k.startswith(nearest_h + "-")}
                self.assertAlmostEqual(sum(near.values()), 1.0, places=6, msg=w)
                self.assertTrue(all(v >= 0 for v in near.values()), w)

    def test_a_query_beyond_1000_spans_is_refused_whatever_the_kernel(self):
        d = fixture()
        out = self.write("b.csv", "previous\n")
        for metric in ("m1.json", "ll.json"):
            if metric == "ll.json":
                run("metric-init", f"{d}/dmps.json", "--kernel", "local-linear", "-o", self.path("ll.json"), "-q")
                path = self.path("ll.json")
            else:
                path = f"{d}/{metric}"
            for query, text in (("1e200,0", "the query's h = 1e+200 lies 1.25e+199 times the demonstrations' span (3 to 11)"),
                                ("6,-1e154", "the query's v = -1e+154 lies 5e+153 times the demonstrations' span (1 to 3)")):
                with self.subTest(metric=metric, query=query):
                    code, _, err = run("blend", f"{d}/dmps.json", "--metric", path, "--query", query, "-o", out)
                    self.assertEqual(code, 1, err)
                    self.assertIn("blend: error: " + text + " outside them: a blend that far out says nothing, "
                                  "and is refused (the limit is 1000 times)", err)
                    self.assertEqual(self.read("b.csv").decode(), "previous\n")

    def test_a_cost_command_that_prints_1e308(self):
        d = fixture()
        script = self.write("score.sh", "#!/bin/sh\necho 1e308\n")
        os.chmod(script, 0o755)
        code, _, err = run("metric-refine", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--cost-command", script,
                           "--query", "6,2.5", "--iterations", "1", "-q", "-o", self.path("r.json"),
                           env={"TMPDIR": self.dir})
        self.assertEqual(code, 1, err)
        self.assertIn("printed 1e+308, beyond the usable range", err)
        self.assertEqual([n for n in os.listdir(self.dir) if n.startswith("tsm-cost-")], [])


class NonFiniteOptions(ToolTest):
    def test_each_is_a_usage_error_at_parse_time(self):
        d = fixture()
        refine = ["metric-refine", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "-q"]
        cases = [
            (["metric-init", f"{d}/dmps.json", "--rho", "inf"], "--rho"),
            (refine + ["--sigma", "inf"], "--sigma"),
            (refine + ["--anchor", "nan"], "--anchor"),
            (["segment", f"{d}/dmps.json", "--metric", f"{d}/m3.json", "--threshold", "inf"], "--threshold"),
            (refine + ["--cost-timeout", "nan"], "--cost-timeout"),  # (inf is accepted: no limit)
            (refine + ["--cost-timeout", "1e400"], "--cost-timeout"),
            (refine + ["--seed", "99999999999999999999"], "--seed"),
            (["simulate-lwr", "queries", TASK, "--seed", "99999999999999999999"], "--seed"),
            (["blend", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--query", "6,2.5", "--dt", "nan"], "--dt"),
            (["dmp-rollout", f"{d}/dmps.json", "--demo", "h3-v1", "--duration", "inf"], "--duration"),
        ]
        for argv, option in cases:
            with self.subTest(argv=argv[-2:]):
                started = time.monotonic()
                code, _, err = run(*argv)
                self.assertEqual(code, 2, err)
                self.assertIn(option, err)
                self.assertLess(time.monotonic() - started, 5)


class FarTimestamps(ToolTest):
    def fit(self, t0):
        rows = [(t0 + k * 10000, (k / 100) ** 2 * (1 - k / 100), k % 7 / 7) for k in range(101)]
        self.write(f"a{t0}.csv", csv(rows, "t,x,y"))
        m = self.write(f"m{t0}.yaml", "format: tsm-dataset\nversion: 1\nquery_names: [h]\n"
                                      f"demos:\n  - {{id: a, query: [1], trajectory: a{t0}.csv}}\n")
        code, _, err = run("dmp-fit", m, "--basis", "30", "-o", self.path(f"d{t0}.json"))
        self.assertEqual(code, 0, err)
        with open(self.path(f"d{t0}.json")) as f:
            return json.load(f)["demos"][0]

    def test_microseconds_since_the_epoch_fit_as_well_as_from_zero(self):
        near, far = self.fit(0), self.fit(10 ** 15)
        self.assertEqual(far["t0"], 1e15)
        self.assertAlmostEqual(far["rmse"], near["rmse"], delta=1e-9 + 1e-6 * near["rmse"])

    def test_rollout_with_t0_of_1e308_is_refused(self):
        d = fixture()
        with open(f"{d}/dmps.json") as f:
            doc = json.load(f)
        doc["demos"][0]["t0"] = 1e308
        path = self.write("dmps.json", json.dumps(doc))
        code, out, err = run("dmp-rollout", path, "--demo", "h3-v1")
        self.assertEqual(code, 1, err)
        self.assertIn("the time column would not increase", err)
        self.assertEqual(out, "")


class Messages(ToolTest):
    def manifest_for(self, text, name="b.csv"):
        with open(self.path(name), "wb") as f:
            f.write(text)
        return self.write("m.yaml", "format: tsm-dataset\nversion: 1\nquery_names: [h]\n"
                                    f"demos:\n  - {{id: a, query: [1], trajectory: {name}}}\n")

    def test_a_10_mb_field_is_quoted_short(self):
        m = self.manifest_for(b"t,x\n0,1\n1," + b"9" * 10_000_000 + b"x\n")
        code, _, err = run("dmp-fit", m, "-o", self.path("out.json"))
        self.assertEqual(code, 1)
        self.assertLess(len(err), 400, err[:400])
        self.assertIn("(10000001 bytes)", err)

    def test_a_utf8_byte_order_mark_is_accepted(self):
        rows = "".join(f"{k / 10},{k % 5}\n" for k in range(60))
        m = self.manifest_for(b"\xef\xbb\xbft,x\n" + rows.encode())
        code, _, err = run("dmp-fit", m, "-q", "-o", self.path("out.json"))
        self.assertEqual(code, 0, err)

    def test_utf16_is_named(self):
        m = self.manifest_for("t,x\n0,1\n".encode("utf-16"))
        code, _, err = run("dmp-fit", m, "-o", self.path("out.json"))
        self.assertEqual(code, 1)
        self.assertIn("is UTF-16 text", err)

    def test_a_byte_order_mark_inside_the_text_is_named(self):
        m = self.manifest_for("t,x\n0,1\n1,\ufeff2\n".encode())
        code, _, err = run("dmp-fit", m, "-o", self.path("out.json"))
        self.assertEqual(code, 1)
        self.assertIn("<byte-order mark>2", err)

    def test_a_secret_file_named_as_a_trajectory_is_not_echoed(self):
        secret = self.write("secret.txt", "user:" + "S3CRET" * 40 + "\nsecond line: more secret\n")
        m = self.write("m.yaml", "format: tsm-dataset\nversion: 1\nquery_names: [h]\n"
                                 f"demos:\n  - {{id: a, query: [1], trajectory: {secret}}}\n")
        code, _, err = run("dmp-fit", m, "-o", self.path("out.json"))
        self.assertEqual(code, 1)
        self.assertNotIn("second line", err)
        self.assertLess(err.count("S3CRET"), 15)

    def test_absolute_and_parent_paths_in_a_manifest(self):
        rows = "".join(f"{k / 10},{k % 5}\n" for k in range(60))
        self.write("data/a.csv", "t,x\n" + rows)
        self.write("sets/m.yaml", "format: tsm-dataset\nversion: 1\nquery_names: [h]\ndemos:\n"
                                  "  - {id: a, query: [1], trajectory: ../data/a.csv}\n"
                                  f"  - {{id: b, query: [2], trajectory: {self.path('data/a.csv')}}}\n")
        code, _, err = run("dmp-fit", self.path("sets/m.yaml"), "-q", "-o", self.path("out.json"))
        self.assertEqual(code, 0, err)

    def test_shared_queries_are_warned_once(self):
        d = fixture()
        with open(f"{d}/dmps.json") as f:
            doc = json.load(f)
        first = doc["demos"][0]
        for k in range(300):
            doc["demos"].append(dict(first, id=f"copy{k}"))
        path = self.write("dmps.json", json.dumps(doc))
        code, _, err = run("metric-init", path, "-q", "--alpha", "nearest", "-o", self.path("m.json"))
        self.assertEqual(code, 0, err)
        warnings = [l for l in err.splitlines() if "warning" in l]
        self.assertEqual(len(warnings), 1, err[:2000])
        self.assertIn("301 demonstrations share 1 queries with others (first: h3-v1 and copy0 and 299 more)",
                      warnings[0])

    def test_metric_init_shows_progress_on_a_terminal_only(self):
        # 400 demonstrations: the leave-one-out's factor form (above 256).
        grid = ", ".join(str(3 + 8 * k / 19) for k in range(20)), ", ".join(str(1 + 2 * k / 19) for k in range(20))
        task = self.write("grid.yaml", "format: tsm-task\nversion: 1\ntask: paper-synthetic\nduration: 5\n"
                                       f"sampling_step: 0.01\ngrid:\n  h: [{grid[0]}]\n  v: [{grid[1]}]\n")
        for tool, *args in [("simulate-lwr", "demos", task, "-o", self.path("demos")),
                            ("dmp-fit", self.path("demos/dataset.json"), "-q", "-o", self.path("dmps.json"))]:
            code, _, err = run(tool, *args)
            self.assertEqual(code, 0, err)
        code, _, err = run("metric-init", self.path("dmps.json"), "-o", self.path("plain.json"))
        self.assertEqual(code, 0, err)
        self.assertNotIn("\r", err)
        self.assertNotIn("bandwidth search", err)
        import pty
        master, slave = pty.openpty()
        proc = subprocess.Popen([os.path.join(BIN, "metric-init"), self.path("dmps.json"), "-o", self.path("tty.json")],
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave)
        os.close(slave)
        seen = b""
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # EIO: the child closed its end
                break
            if not chunk:
                break
            seen += chunk
        os.close(master)
        proc.wait(timeout=120)
        proc.stdout.close()
        self.assertEqual(proc.returncode, 0, seen[-2000:])
        text = seen.decode()
        for step in ("loading ", "rolling out 400 demonstrations", "piece 1/1: scaling 400 demonstrations",
                     "piece 1/1: bandwidth search, evaluation 1 of at most 28", "evaluation 20 of at most 28", "done"):
            self.assertIn(step, text)
        self.assertEqual(self.read("tty.json"), self.read("plain.json"))
        code, _, err = run("metric-init", self.path("dmps.json"), "-q", "-o", self.path("quiet.json"))
        self.assertEqual((code, err), (0, ""))


if __name__ == "__main__":
    unittest.main(verbosity=2)
