# SPDX-License-Identifier: BSD-3-Clause
"""What the tools tell a person and what they log: --verbose says the decisions made,
every --log row agrees with the file the run wrote, and one precision rule holds for
what is printed (4 significant digits; files exact)."""
import csv
import glob
import io
import json
import math
import os
import re
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import run, SOURCE, TASK, ToolTest  # noqa: E402



def rows_of(path):
    with open(path) as f:
        return list(csv.DictReader(f))


class Reports(ToolTest):
    def setUp(self):
        super().setUp()
        code, _, err = run("simulate-lwr", "demos", TASK, "-o", self.path("demos"), "--log", self.path("demos.csv"))
        self.assertEqual(code, 0, err)
        code, _, err = run("dmp-fit", self.path("demos/dataset.json"), "-o", self.path("dmps.json"), "-q")
        self.assertEqual(code, 0, err)

    def test_demos_log_is_the_demonstrations_written(self):
        with open(self.path("demos/dataset.json")) as f:
            manifest = json.load(f)
        rows = rows_of(self.path("demos.csv"))
        self.assertEqual([r["id"] for r in rows], [d["id"] for d in manifest["demos"]])
        self.assertEqual([int(r["demo"]) for r in rows], list(range(1, 16)))
        for row, demo in zip(rows, manifest["demos"]):
            self.assertEqual([float(row["h"]), float(row["v"])], demo["query"])
            # The path length and displacement again, from the CSV the run wrote.
            with open(self.path(os.path.join("demos", demo["trajectory"]))) as f:
                table = [[float(x) for x in r] for r in list(csv.reader(f))[1:]]
            path = sum(math.dist(a[1:], b[1:]) for a, b in zip(table, table[1:]))
            self.assertEqual(int(row["samples"]), len(table))
            self.assertAlmostEqual(float(row["duration"]), table[-1][0] - table[0][0], places=12)
            self.assertAlmostEqual(float(row["path_length"]), path, places=9)
            self.assertAlmostEqual(float(row["displacement"]), math.dist(table[-1][1:], table[0][1:]), places=9)
            self.assertGreaterEqual(float(row["path_length"]) + 1e-12, float(row["displacement"]))

    def test_metric_init_verbose_and_log(self):
        code, _, err = run("metric-init", self.path("dmps.json"), "-o", self.path("m.json"), "--pieces", "2",
                           "--verbose", "--log", self.path("log.csv"))
        self.assertEqual(code, 0, err)
        self.assertIn("metric-init: bandwidth rule loo", err)
        self.assertIn("chosen by nested leave-one-out over 15 folds", err)
        self.assertEqual(err.count("  kept: "), 2, err)
        # Fourteen candidates a piece (the Gaussian, four local-linear ridges and two
        # local-quadratic ones, on two matrices), one kept.
        self.assertEqual(len(re.findall(r"^  \* \d+ ", err, re.M)), 2, err)
        self.assertEqual(len(re.findall(r"^ {2}[ *] \d+ (gaussian|local-linear|local-quadratic)", err, re.M)), 28, err)
        with open(self.path("m.json")) as f:
            pieces = json.load(f)["pieces"]
        rows = rows_of(self.path("log.csv"))
        for p, piece in enumerate(pieces):
            mine = [r for r in rows if int(r["piece"]) == p]
            self.assertEqual(len({r["candidate"] for r in mine}), 14)
            chosen = [r for r in mine if r["chosen"] == "1"]
            self.assertEqual(len({r["candidate"] for r in chosen}), 1)
            self.assertEqual(chosen[0]["kernel"], piece["kernel"])
            # The piece's alpha is the chosen search's lowest cost's, exactly (the log is exact).
            best = min(chosen, key=lambda r: float(r["loo_cost"]))
            self.assertEqual(float(best["alpha"]), piece["alpha"])
            # Each search counts its evaluations from 1, at most the 40 + 25 planned.
            for c in {r["candidate"] for r in mine}:
                counts = [int(r["evaluation"]) for r in mine if r["candidate"] == c]
                self.assertEqual(counts, list(range(1, len(counts) + 1)))
        # Without --verbose: no candidates, no decisions; --quiet with it is a usage error.
        code, _, plain = run("metric-init", self.path("dmps.json"), "-o", self.path("m2.json"), "--pieces", "2")
        self.assertEqual(code, 0, plain)
        self.assertNotIn("kept:", plain)
        self.assertNotIn("bandwidth rule", plain)
        code, _, _ = run("metric-init", self.path("dmps.json"), "-o", self.path("m3.json"), "-v", "-q")
        self.assertEqual(code, 2)
        code, _, err = run("metric-init", self.path("dmps.json"), "-o", self.path("m.json"), "--log", self.path("m.json"))
        self.assertEqual(code, 2, err)

    def test_refine_and_segment_verbose(self):
        code, _, err = run("metric-init", self.path("dmps.json"), "-o", self.path("m8.json"), "--pieces", "8", "-q")
        self.assertEqual(code, 0, err)
        code, _, err = run("metric-refine", self.path("dmps.json"), "--metric", self.path("m8.json"), "-o",
                           self.path("r.json"), "-v", "--no-progress")
        self.assertEqual(code, 0, err)
        self.assertIn("metric-refine: algorithm lbfgs (the default for a differentiable cost), at most 500 iterations", err)
        code, _, err = run("segment", self.path("dmps.json"), "--metric", self.path("m8.json"), "-o", self.path("s.json"),
                           "-v", "--log", self.path("seg.csv"), "--no-boundary-search", "--no-progress")
        self.assertEqual(code, 0, err)
        merges = re.findall(r"^segment: merge (\d+): boundary (\S+) s, distance (\S+)", err, re.M)
        rows = [r for r in rows_of(self.path("seg.csv")) if r["kind"] in ("threshold", "meaningless")]
        self.assertEqual(len(merges), len(rows))
        for (step, boundary, distance), row in zip(merges, rows):
            self.assertEqual(int(step), int(row["step"]))
            # Printed to 4 significant digits; the log exact.
            self.assertEqual(boundary, "%.4g" % float(row["boundary"]))
            self.assertEqual(distance, "%.4g" % float(row["distance"]))
        self.assertEqual(len(re.findall(r"^  segment \d+: .*alpha ", err, re.M)), 2, err)


class PrecisionRule(unittest.TestCase):
    def test_tools_print_numbers_through_the_rule(self):
        # A printf conversion of a double in a tool's source bypasses tool::num; only
        # tools/tool.cpp, which defines it, may have one.
        conversion = re.compile(r'%[-+ #0]*\d*(\.\d+)?[gfeGFE]')
        for path in sorted(glob.glob(os.path.join(SOURCE, "tools", "*.cpp"))):
            if os.path.basename(path) == "tool.cpp":
                continue
            with open(path) as f:
                for number, line in enumerate(f, 1):
                    self.assertIsNone(conversion.search(line), f"{path}:{number}: {line.strip()}")

    def test_reports_have_four_significant_digits(self):
        with tempfile.TemporaryDirectory() as d:
            code, _, err = run("simulate-lwr", "demos", TASK, "-o", os.path.join(d, "demos"))
            self.assertEqual(code, 0, err)
            code, _, err = run("dmp-fit", os.path.join(d, "demos", "dataset.json"), "-o", os.path.join(d, "dmps.json"))
            self.assertEqual(code, 0, err)
            code, _, err2 = run("metric-init", os.path.join(d, "dmps.json"), "-o", os.path.join(d, "m.json"),
                                "--times", "1,2.5,4")
            self.assertEqual(code, 0, err2)
        for token in re.findall(r"(?<![\w.])-?\d+\.\d+(?:e[-+]\d+)?", err + err2):
            mantissa = token.lstrip("-").split("e")[0].replace(".", "").lstrip("0")
            self.assertLessEqual(len(mantissa), 4, token)


if __name__ == "__main__":
    unittest.main(verbosity=2)
