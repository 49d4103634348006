# SPDX-License-Identifier: BSD-3-Clause
"""scripts/plot: every kind of picture from the tools' own outputs, in PNG, SVG and PDF,
written whole or not at all; the heat map's order; errors with the file and line."""
import importlib.machinery
import importlib.util
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import run, SOURCE, TASK, ToolTest  # noqa: E402

PLOT = os.path.join(SOURCE, "scripts", "plot")
MAGIC = {".png": b"\x89PNG\r\n\x1a\n", ".pdf": b"%PDF-", ".svg": b"<?xml"}


def plot(*args):
    proc = subprocess.run(["/usr/bin/python3", PLOT, *map(str, args)], capture_output=True, text=True, timeout=120)
    return proc.returncode, proc.stderr


def plot_module():
    loader = importlib.machinery.SourceFileLoader("tsm_plot", PLOT)
    spec = importlib.util.spec_from_loader("tsm_plot", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


class Plot(ToolTest):
    @classmethod
    def setUpClass(cls):
        cls._fixture = tempfile.TemporaryDirectory(prefix="tsm-plot-test-")
        p = cls.fixture
        assert run("simulate-lwr", "demos", TASK, "-o", p("demos"))[0] == 0
        assert run("dmp-fit", p("demos/dataset.json"), "-o", p("dmps.json"), "-q")[0] == 0
        assert run("metric-init", p("dmps.json"), "--pieces", "4", "-o", p("m.json"), "-q")[0] == 0
        assert run("blend", p("dmps.json"), "--metric", p("m.json"), "--query", "6,2.5", "-o", p("b.csv"),
                   "--weights-out", p("w.csv"), "-q")[0] == 0
        assert run("simulate-lwr", "truth", TASK, "--query", "6,2.5", "-o", p("truth.csv"))[0] == 0
        # The MDS matrices (the standardized ones metric-init may choose are kept, not refined).
        assert run("metric-init", p("dmps.json"), "--times", "1,2.5,4", "--matrix", "mds", "-o", p("mds.json"),
                   "-q")[0] == 0
        for seed in (1, 2):
            assert run("metric-refine", p("dmps.json"), "--metric", p("mds.json"), "--algorithm", "cmaes",
                       "--iterations", "5", "--seed", seed, "-o", p(f"r{seed}.json"), "--log", p(f"log{seed}.csv"),
                       "-q")[0] == 0

    @classmethod
    def tearDownClass(cls):
        cls._fixture.cleanup()

    @classmethod
    def fixture(cls, name):
        return os.path.join(cls._fixture.name, name)

    def assert_picture(self, path):
        with open(path, "rb") as f:
            head = f.read(8)
        self.assertTrue(head.startswith(MAGIC[os.path.splitext(path)[1]]), f"{path}: {head!r}")
        self.assertGreater(os.path.getsize(path), 1000)
        self.assertEqual(os.stat(path).st_mode & 0o777, 0o666 & ~current_umask())

    def test_every_kind_in_every_format(self):
        p, f = self.path, self.fixture
        table = self.write("table.md", "| method | paper RMSE t > 3 | reach mean cost |\n| --- | --- | --- |\n"
                           "| tsm | 6.57e-04 | 2.20e-06 |\n| isotropic-ll | 6.57e-04 | 2.20e-06 |\n"
                           "| tsm - best peer | -1.5e-05 [-2.8e-05, -3.3e-06] vs isotropic-ll | 0 [0, 0] vs isotropic-ll |\n")
        kinds = [["demos", f("demos/dataset.json"), "--blend", f("b.csv") + "=four pieces", "--truth", f("truth.csv")],
                 ["weights", f("w.csv")], ["metric", f("m.json")], ["curves", f("log1.csv"), f("log2.csv")],
                 ["table", table]]
        for args in kinds:
            for ext in (".png", ".svg", ".pdf"):
                out = p(f"{args[0]}{ext}")
                code, err = plot(*args, "-o", out)
                self.assertEqual(code, 0, err)
                self.assert_picture(out)
        self.assertEqual([n for n in os.listdir(self.dir) if n.startswith(".")], [])  # no temporaries left

    def test_demos_draw_the_band_of_an_uncertainty_blend(self):
        p, f = self.path, self.fixture
        band = p("band.csv")
        code, _, err = run("blend", f("dmps.json"), "--metric", f("m.json"), "--query", "6,2.5", "--uncertainty",
                           "-o", band, "-q")
        self.assertEqual(code, 0, err)
        out = p("band.svg")
        code, err = plot("demos", f("demos/dataset.json"), "--blend", band + "=tsm", "-o", out)
        self.assertEqual(code, 0, err)
        with open(out) as svg:
            self.assertIn("tsm 95 % band", svg.read())
        # A column after the trajectory's that is no band is refused.
        with open(band) as src:
            lines = src.read().splitlines()
        bad = self.write("bad.csv", "\n".join([lines[0].replace("y_sd", "z")] + lines[1:]) + "\n")
        code, err = plot("demos", f("demos/dataset.json"), "--blend", bad, "-o", p("bad.svg"))
        self.assertEqual(code, 1)
        self.assertIn("and blend --uncertainty's NAME_sd after them", err)

    def test_the_heat_map_order(self):
        import numpy as np
        # Demonstration 2 weighs most first, then 0 (0.6 at sample 1 before 1's 0.5), then 1.
        w = np.array([[0.1, 0.1, 0.8], [0.6, 0.5, 0.0], [0.2, 0.7, 0.1]])
        self.assertEqual(plot_module().weight_order(w), [2, 0, 1])

    def test_errors_leave_the_previous_output(self):
        previous = self.write("kept.png", "previous\n")
        bad = self.write("bad.csv", "t,d0\n0,1\n0.1,heavy\n")
        code, err = plot("weights", bad, "-o", previous)
        self.assertEqual(code, 1)
        self.assertIn("bad.csv:3: expected numbers", err)
        code, err = plot("weights", self.path("missing.csv"), "-o", previous)
        self.assertEqual(code, 1)
        self.assertIn("missing.csv: cannot open", err)
        self.assertEqual(self.read("kept.png"), b"previous\n")
        code, err = plot("weights", self.fixture("w.csv"), "-o", self.path("w.jpeg"))
        self.assertEqual(code, 2)
        self.assertIn(".png, .svg or .pdf", err)
        fifo = self.path("fifo.png")
        os.mkfifo(fifo)
        code, err = plot("weights", self.fixture("w.csv"), "-o", fifo)
        self.assertEqual(code, 2)
        self.assertIn("not a regular file", err)
        code, err = plot("metric", self.fixture("m.json"), "--dims", "h,speed", "-o", self.path("m.png"))
        self.assertEqual(code, 2)
        self.assertIn("no query variable 'speed'", err)


def current_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


if __name__ == "__main__":
    unittest.main(verbosity=2)
