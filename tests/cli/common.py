# SPDX-License-Identifier: BSD-3-Clause
"""Shared helpers for the command-line tests: run a built tool, make temp files."""
import csv
import io
import math
import os
import subprocess
import tempfile
import unittest

BIN = os.environ.get("TSM_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "bin"))
SOURCE = os.environ.get("TSM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
# scripts/test's second pass runs the suites under the sanitizers.
SANITIZED = os.environ.get("TSM_SANITIZED") == "1"
LASA = os.environ.get("TSM_LASA_DIR", os.path.join(SOURCE, "..", "shared", "data", "lasa"))
# The paper's simulated experiment (data/tasks/paper-synthetic.yaml).
TASK = os.path.join(SOURCE, "data", "tasks", "paper-synthetic.yaml")


def table(text):
    """A numeric CSV's header and rows of floats."""
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def paper_truth(t, h, v):
    """The paper task's trajectory at time t for the query (h, v) (sim/paper_synthetic.hpp)."""
    y = h * math.exp(-(t - 1) ** 2 / 1.2)
    return y + 0.1 * h * v * (t - 3) if t > 3 else y


def run(tool, *args, stdin=None, env=None, cwd=None):
    """Runs bin/TOOL with ARGS (and `env` added to the environment, in `cwd`); returns
    (exit code, stdout, stderr)."""
    proc = subprocess.run([os.path.abspath(os.path.join(BIN, tool)), *map(str, args)], input=stdin,
                          capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, **env) if env else None, cwd=cwd)
    return proc.returncode, proc.stdout, proc.stderr


def paper_dmps(folder):
    """The paper task's demonstrations in FOLDER/demos and their DMP set, FOLDER/dmps.json
    (its path)."""
    ok("simulate-lwr", "demos", TASK, "-o", os.path.join(folder, "demos"))
    dmps = os.path.join(folder, "dmps.json")
    ok("dmp-fit", os.path.join(folder, "demos", "dataset.json"), "-o", dmps, "-q")
    return dmps


def ok(tool, *args, **kwargs):
    """run(), for a run that must succeed: its stdout, or an AssertionError with the
    exit code and stderr (so that two failed runs never compare equal as "" == "")."""
    code, out, err = run(tool, *args, **kwargs)
    if code != 0:
        raise AssertionError(f"{tool} {' '.join(map(str, args))}: exit {code}\n{err}")
    return out


class ToolTest(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="tsm-cli-")
        self.dir = self._tmp.name

    def tearDown(self):
        self._tmp.cleanup()

    def path(self, name):
        return os.path.join(self.dir, name)

    def write(self, name, text):
        full = self.path(name)
        os.makedirs(os.path.dirname(full), exist_ok=True)
        with open(full, "w", newline="") as f:
            f.write(text)
        return full

    def read(self, name):
        with open(self.path(name), "rb") as f:
            return f.read()


class PaperDmpsTest(ToolTest):
    """Tests that share one fit of the paper task's demonstrations: cls.folder holds
    them (paper_dmps), cls.dmps is their DMP set."""
    @classmethod
    def setUpClass(cls):
        cls._shared = tempfile.TemporaryDirectory(prefix="tsm-paper-")
        cls.folder = cls._shared.name
        cls.dmps = paper_dmps(cls.folder)

    @classmethod
    def tearDownClass(cls):
        cls._shared.cleanup()
