# SPDX-License-Identifier: BSD-3-Clause
"""Validates the tools' real outputs and the example inputs against schemas/ with
jsonschema, and checks that each schema rejects what it must (so that the test can
fail)."""
import copy
import csv
import glob
import json
import os
import subprocess
import sys
import tempfile
import unittest

import jsonschema
import yaml

SOURCE = os.environ.get("TSM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.environ.get("TSM_BIN", os.path.join(SOURCE, "build", "bin"))
LASA = os.environ.get("TSM_LASA_DIR", os.path.join(SOURCE, "..", "shared", "data", "lasa"))


def schema(name):
    with open(os.path.join(SOURCE, "schemas", name)) as f:
        s = json.load(f)
    jsonschema.Draft202012Validator.check_schema(s)
    return jsonschema.Draft202012Validator(s)


def load(path):
    with open(path) as f:
        return json.load(f) if path.endswith(".json") else yaml.safe_load(f)


def csv_table(path):
    """A trajectory CSV in the form trajectory-csv.schema.json describes."""
    with open(path, newline="") as f:
        lines = [l for l in f if l.strip() and not l.lstrip().startswith("#")]
    rows = list(csv.reader(lines, skipinitialspace=True))
    return {"columns": [c.strip() for c in rows[0]], "rows": [[float(x) for x in r] for r in rows[1:]]}


def tool(*args):
    subprocess.run([os.path.join(BIN, args[0]), *args[1:]], check=True, capture_output=True)


class Schemas(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory(prefix="tsm-schema-")
        cls.dir = cls._tmp.name
        task = os.path.join(SOURCE, "data", "tasks", "paper-synthetic.yaml")
        tool("simulate-lwr", "demos", task, "-o", os.path.join(cls.dir, "demos"))
        tool("simulate-lwr", "truth", task, "--query", "6,2.5", "-o", os.path.join(cls.dir, "truth.csv"))
        for f in ("linear-phase", "ijspeert2013"):
            tool("dmp-fit", os.path.join(cls.dir, "demos", "dataset.json"), "-o", os.path.join(cls.dir, f + ".json"),
                 "--formulation", f, "-q")
        tool("dmp-rollout", os.path.join(cls.dir, "linear-phase.json"), "--demo", "h5-v2", "--dt", "0.02",
             "-o", os.path.join(cls.dir, "rollout.csv"))
        dmps = os.path.join(cls.dir, "linear-phase.json")
        tool("metric-init", dmps, "-o", os.path.join(cls.dir, "m1.json"), "-q")
        tool("metric-init", dmps, "-o", os.path.join(cls.dir, "m3.json"), "--times", "1,2.5,4", "--rho", "3", "-q")
        tool("blend", dmps, "--metric", os.path.join(cls.dir, "m3.json"), "--query", "6,2.5", "-q",
             "-o", os.path.join(cls.dir, "blend.csv"), "--weights-out", os.path.join(cls.dir, "weights.csv"))
        tool("simulate-lwr", "run", task, os.path.join(cls.dir, "blend.csv"), "--query", "6,2.5",
             "-o", os.path.join(cls.dir, "report.json"))

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def test_dataset_manifests(self):
        v = schema("dataset.schema.json")
        v.validate(load(os.path.join(self.dir, "demos", "dataset.json")))
        lasa = sorted(glob.glob(os.path.join(LASA, "*", "dataset.json")))
        for path in lasa:
            v.validate(load(path))
        if not lasa:
            print("LASA manifests not found: validated the generated manifest only", file=sys.stderr)
        bad = load(os.path.join(self.dir, "demos", "dataset.json"))
        bad["format"] = "tsm-dmps"
        self.assertFalse(v.is_valid(bad))

    def test_dmp_sets(self):
        v = schema("dmps.schema.json")
        for f in ("linear-phase", "ijspeert2013"):
            v.validate(load(os.path.join(self.dir, f + ".json")))
        bad = load(os.path.join(self.dir, "linear-phase.json"))
        broken = copy.deepcopy(bad)
        broken["formulation"]["name"] = "spline"
        self.assertFalse(v.is_valid(broken))
        broken = copy.deepcopy(bad)
        del broken["demos"][0]["weights"]
        self.assertFalse(v.is_valid(broken))
        # A set on registered sub-tasks (dmp-fit --segments): boundaries at 0.4 and
        # 0.7 of each demonstration's run, as a segmentation file gives them.
        with open(os.path.join(self.dir, "demos", "dataset.json")) as f:
            manifest = json.load(f)
        dur = {d["id"]: d["duration"] for d in bad["demos"]}
        cut = {"format": "tsm-segmentation", "version": 1,
               "demos": [{"id": d["id"], "boundaries": [0.4 * dur[d["id"]], 0.7 * dur[d["id"]]], "labels": [0, 1, 2]}
                         for d in manifest["demos"]]}
        with open(os.path.join(self.dir, "cut.json"), "w") as f:
            json.dump(cut, f)
        registered = os.path.join(self.dir, "registered.json")
        tool("dmp-fit", os.path.join(self.dir, "demos", "dataset.json"), "--segments", os.path.join(self.dir, "cut.json"),
             "-o", registered, "-q")
        doc = load(registered)
        v.validate(doc)
        self.assertEqual(doc["sub_tasks"]["labels"], [0, 1, 2])
        broken = copy.deepcopy(doc)
        broken["sub_tasks"]["phases"] = [0.7, 1.2]
        self.assertFalse(v.is_valid(broken))

    def test_metric_files(self):
        v = schema("metric.schema.json")
        for name in ("m1.json", "m3.json"):
            v.validate(load(os.path.join(self.dir, name)))
        bad = load(os.path.join(self.dir, "m3.json"))
        bad["pieces"][0]["alpha"] = -1
        self.assertFalse(v.is_valid(bad))
        bad = load(os.path.join(self.dir, "m3.json"))
        bad["normalization"] = "m00"
        self.assertFalse(v.is_valid(bad))

    def test_reports(self):
        v = schema("report.schema.json")
        report = load(os.path.join(self.dir, "report.json"))
        v.validate(report)
        report["cost"] = -1
        self.assertFalse(v.is_valid(report))

    def test_task_files(self):
        v = schema("task.schema.json")
        tasks = glob.glob(os.path.join(SOURCE, "data", "tasks", "*.yaml"))
        self.assertTrue(tasks)
        for path in tasks:
            v.validate(load(path))
        bad = load(tasks[0])
        bad["speed"] = 3
        self.assertFalse(v.is_valid(bad))

    def test_segmentation_files(self):
        v = schema("segmentation.schema.json")
        d = os.path.join(self.dir, "recordings")
        # The paper task's demonstrations as recordings without queries: a rest-free
        # movement still yields a file with one segment per demonstration at least.
        tool("simulate-lwr", "demos", os.path.join(SOURCE, "data", "tasks", "obstacle-reach.yaml"), "-o", d)
        tool("segment", os.path.join(d, "dataset.json"), "-o", os.path.join(self.dir, "segments.json"), "-q")
        good = load(os.path.join(self.dir, "segments.json"))
        v.validate(good)
        self.assertTrue(all(len(x["labels"]) == len(x["boundaries"]) + 1 for x in good["demos"]))
        broken = copy.deepcopy(good)
        broken["demos"][0]["labels"] = [-1]
        self.assertFalse(v.is_valid(broken))
        broken = copy.deepcopy(good)
        broken["demos"][0]["boundaries"] = [0]
        self.assertFalse(v.is_valid(broken))
        broken = copy.deepcopy(good)
        broken["format"] = "tsm-metric"
        self.assertFalse(v.is_valid(broken))

    def test_trajectory_csvs(self):
        v = schema("trajectory-csv.schema.json")
        paths = [os.path.join(self.dir, n) for n in ("truth.csv", "rollout.csv", "blend.csv", "weights.csv")]
        paths += glob.glob(os.path.join(self.dir, "demos", "*.csv"))
        paths += sorted(glob.glob(os.path.join(LASA, "*", "demo0.csv")))
        for path in paths:
            v.validate(csv_table(path))
        self.assertFalse(v.is_valid({"columns": ["time", "x"], "rows": [[0, 1]]}))


if __name__ == "__main__":
    unittest.main(verbosity=2)
