#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""`import tsm` (python/tsm_module.cpp): every step of the pipeline from Python gives
the bytes the tool of the same name writes from the same input (the tools are the
reference), the paper task's truth is its closed form, the Blender steps the offline
blend, and bad data and bad values raise tsm.InputError and tsm.UsageError."""
import json
import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "cli"))
from common import SOURCE, run  # noqa: E402

sys.path.insert(0, os.environ.get("TSM_PYTHON_DIR", os.path.join(SOURCE, "build", "python")))
import numpy as np  # noqa: E402
import tsm  # noqa: E402

TASK = os.path.join(SOURCE, "data", "tasks", "paper-synthetic.yaml")
QUERY = np.array([6.0, 2.5])


class Module(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory(prefix="tsm-python-")
        d = cls.dir = cls._tmp.name
        assert run("simulate-lwr", "demos", TASK, "-o", os.path.join(d, "demos"))[0] == 0
        cls.manifest = os.path.join(d, "demos", "dataset.json")
        cls.tool_dmps = os.path.join(d, "dmps.json")
        assert run("dmp-fit", cls.manifest, "-o", cls.tool_dmps, "-q")[0] == 0
        cls.dmps = tsm.fit(tsm.load_dataset(cls.manifest))

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def path(self, name):
        return os.path.join(self.dir, name)

    def same_bytes(self, a, b):
        with open(a, "rb") as fa, open(b, "rb") as fb:
            self.assertEqual(fa.read(), fb.read(), f"{a} and {b} differ")

    def test_fit_and_load_save(self):
        tsm.save_dmps(self.dmps, self.path("py-dmps.json"))
        self.same_bytes(self.path("py-dmps.json"), self.tool_dmps)
        loaded = tsm.load_dmps(self.tool_dmps)
        self.assertEqual([d.id for d in loaded.dmps], [d.id for d in self.dmps.dmps])
        self.assertEqual(loaded.query_names, ["h", "v"])
        np.testing.assert_array_equal(loaded.dmps[3].weights, self.dmps.dmps[3].weights)

    def test_orientations(self):
        # Exp, Log and the geodesic angle against their closed forms (a turn about z).
        q = tsm.quaternion_exp(np.array([0, 0, 2.0]))
        np.testing.assert_allclose(q, [math.cos(1), 0, 0, math.sin(1)], atol=1e-15)
        np.testing.assert_allclose(tsm.quaternion_log(q), [0, 0, 2.0], atol=1e-14)
        self.assertAlmostEqual(tsm.geodesic_angle(q, -tsm.quaternion_exp(np.array([0, 0, 0.5]))), 1.5, places=14)
        # A dataset with a group: the same rollout bytes as dmp-rollout, unit quaternions.
        folder = self.path("turns")
        os.makedirs(folder, exist_ok=True)
        entries = []
        for i in range(3):
            t = np.linspace(0, 1, 101)
            a = (1 + 0.5 * i) * t
            rows = np.column_stack([t, t * i, np.cos(a / 2), 0 * t, np.sin(a / 2), 0 * t])
            np.savetxt(os.path.join(folder, f"d{i}.csv"), rows, delimiter=",", header="t,x,qw,qx,qy,qz", comments="")
            entries.append({"id": f"d{i}", "query": [i], "trajectory": f"d{i}.csv"})
        with open(os.path.join(folder, "dataset.json"), "w") as f:
            json.dump({"format": "tsm-dataset", "version": 1, "query_names": ["s"], "demos": entries,
                       "orientations": [{"name": "tool", "dofs": ["qw", "qx", "qy", "qz"]}]}, f)
        data = tsm.load_dataset(os.path.join(folder, "dataset.json"))
        self.assertEqual(data.orientations[0].columns, ["qw", "qx", "qy", "qz"])
        dmps = tsm.fit(data)
        self.assertEqual(dmps.dof_names, ["x", "tool.rx", "tool.ry", "tool.rz"])
        self.assertEqual(dmps.output_names(), ["x", "qw", "qx", "qy", "qz"])
        out = tsm.rollout(dmps, "d2", dt=0.05)
        self.assertEqual(out.dof_names, ["x", "qw", "qx", "qy", "qz"])
        np.testing.assert_allclose(np.linalg.norm(out.y[:, 1:], axis=1), 1, atol=1e-14)
        tsm.save_dmps(dmps, self.path("turns.dmps.json"))
        code, _, err = run("dmp-rollout", self.path("turns.dmps.json"), "--demo", "d2", "--dt", "0.05", "-o",
                           self.path("turns-tool.csv"))
        self.assertEqual(code, 0, err)
        tsm.write_trajectory(out, self.path("turns-py.csv"))
        self.same_bytes(self.path("turns-py.csv"), self.path("turns-tool.csv"))

    def test_dataset_and_task(self):
        data = tsm.load_dataset(self.manifest)
        generated = tsm.load_task(TASK).demonstrations()
        self.assertEqual(len(data.demos), 15)
        self.assertEqual([d.id for d in data.demos], [d.id for d in generated.demos])
        # The paper's closed form, y = h exp(-(t-1)^2/1.2) + [t > 3] 0.1 h v (t - 3).
        truth = tsm.load_task(TASK).truth(QUERY)
        h, v = QUERY
        expected = h * np.exp(-(truth.t - 1) ** 2 / 1.2) + np.where(truth.t > 3, 0.1 * h * v * (truth.t - 3), 0)
        np.testing.assert_allclose(truth.y[:, 0], expected, rtol=0, atol=1e-12)
        report = json.loads(tsm.load_task(TASK).run(truth, QUERY))
        self.assertEqual(report["cost"], 0)

    def test_rollout_is_dmp_rollout(self):
        ident = self.dmps.dmps[4].id
        code, _, err = run("dmp-rollout", self.tool_dmps, "--demo", ident, "--dt", "0.05", "-o", self.path("tool.csv"))
        self.assertEqual(code, 0, err)
        tsm.write_trajectory(tsm.rollout(self.dmps, ident, dt=0.05), self.path("py.csv"))
        self.same_bytes(self.path("py.csv"), self.path("tool.csv"))
        back = tsm.read_trajectory(self.path("py.csv"))
        self.assertEqual(back.dof_names, ["y"])
        self.assertAlmostEqual(back.t[-1], self.dmps.dmps[4].duration, places=9)

    def test_pipeline_is_the_tools(self):
        # metric-init at 1, 2.5, 4, metric-refine, segment, blend: each the tool's bytes.
        tool = {k: self.path("tool-" + k) for k in ("m0.json", "m1.json", "s.json", "blend.csv")}
        self.assertEqual(run("metric-init", self.tool_dmps, "--times", "1,2.5,4", "-o", tool["m0.json"], "-q")[0], 0)
        self.assertEqual(run("metric-refine", self.tool_dmps, "--metric", tool["m0.json"], "-o", tool["m1.json"], "-q")[0], 0)
        self.assertEqual(run("segment", self.tool_dmps, "--metric", tool["m1.json"], "-o", tool["s.json"], "-q")[0], 0)
        self.assertEqual(run("blend", self.tool_dmps, "--metric", tool["s.json"], "--query", "6,2.5",
                             "-o", tool["blend.csv"], "-q")[0], 0)
        m0 = tsm.metric_init(self.dmps, times=[1, 2.5, 4])
        tsm.save_metric(m0, self.path("m0.json"))
        self.same_bytes(self.path("m0.json"), tool["m0.json"])
        m1 = tsm.metric_refine(self.dmps, m0)
        tsm.save_metric(m1, self.path("m1.json"))
        self.same_bytes(self.path("m1.json"), tool["m1.json"])
        s = tsm.segment(self.dmps, m1)
        tsm.save_metric(s, self.path("s.json"))
        self.same_bytes(self.path("s.json"), tool["s.json"])
        record = json.loads(s.record)
        self.assertEqual(record["made_by"], "segment")
        self.assertEqual(len(s.pieces), len(record["boundaries"]) + 1)
        trajectory, weights = tsm.blend(self.dmps, s, QUERY)
        with open(tool["blend.csv"]) as f:
            self.assertEqual(trajectory.to_csv(), f.read())
        self.assertEqual(weights.shape, (trajectory.t.size, 15))
        np.testing.assert_allclose(weights.sum(axis=1), 1, atol=1e-12)

    def test_the_blender_steps_the_offline_blend(self):
        metric = tsm.metric_init(self.dmps)
        trajectory, _ = tsm.blend(self.dmps, metric, QUERY)
        blender = tsm.Blender(self.dmps, metric, QUERY)
        self.assertAlmostEqual(blender.duration, trajectory.t[-1], places=12)
        for k in range(1, trajectory.t.size):
            y = blender.step(trajectory.t[k], QUERY)
            self.assertEqual(y[0], trajectory.y[k, 0], f"sample {k}")
        self.assertAlmostEqual(float(blender.weights.sum()), 1.0, places=12)
        # The pieces are numpy in and out: a metric edited in Python blends as edited.
        piece = metric.pieces[0]
        piece.alpha = 0.0
        piece.kernel = "gaussian"
        metric.pieces = [piece]
        flat, weights = tsm.blend(self.dmps, metric, QUERY)
        np.testing.assert_allclose(weights, 1 / 15, atol=1e-12)

    def test_the_band_from_python_is_the_tools(self):
        # blend(..., uncertainty=True) and Blender(..., uncertainty=True) give the band
        # that blend --uncertainty writes (the same metric: metric_init calibrates it).
        metric = tsm.metric_init(self.dmps)
        trajectory, _, band = tsm.blend(self.dmps, metric, QUERY, uncertainty=True)
        self.assertEqual(band.shape, (trajectory.t.size, 1))
        blender = tsm.Blender(self.dmps, metric, QUERY, uncertainty=True)
        self.assertEqual(blender.band_names, ["y_sd"])
        for k in range(1, trajectory.t.size):
            blender.step(trajectory.t[k], QUERY)
            self.assertEqual(blender.band[0], band[k, 0], f"sample {k}")
        self.assertGreater(blender.effective_demos, 1.0)
        self.assertTrue(np.all(band > 0))
        # The calibration is each piece's band, editable as the other fields are.
        piece = metric.pieces[0]
        self.assertEqual(sorted(piece.band), ["distance", "pooling", "scale"])
        piece.band = dict(piece.band, scale=2 * piece.band["scale"])
        metric.pieces = [piece]
        _, _, wider = tsm.blend(self.dmps, metric, QUERY, uncertainty=True)
        self.assertGreater(float(wider.max()), 1.5 * float(band.max()))
        piece.band = None
        metric.pieces = [piece]
        with self.assertRaisesRegex(Exception, "no calibrated band"):
            tsm.blend(self.dmps, metric, QUERY, uncertainty=True)

    def test_the_blender_takes_options_steps_into_an_array_and_reports_events(self):
        metric = tsm.metric_init(self.dmps, times=[1, 2.5, 4])
        trajectory, _ = tsm.blend(self.dmps, metric, QUERY, dt=0.01)
        blender = tsm.Blender(self.dmps, metric, QUERY)
        out = np.zeros(blender.dofs)
        kinds = []
        for k in range(1, trajectory.t.size):
            self.assertIsNone(blender.step(trajectory.t[k], QUERY, out))
            self.assertEqual(out[0], trajectory.y[k, 0], f"sample {k}")  # out= is step() into the caller's array
            kinds.append(blender.last_event.kind)
        # The three pieces' two boundaries, each a transition entering the next piece.
        self.assertEqual(kinds.count(tsm.TransitionKind.boundary), 2)
        self.assertEqual(blender.weight_fallbacks, 0)
        # A fixed eq. 3 rate, as blend --alpha-s; a query change is an event of its own.
        fixed = tsm.Blender(self.dmps, metric, QUERY, alpha_s=10.0)
        fixed.step(0.5, QUERY, out)
        fixed.step(0.51, np.array([9.0, 1.0]), out)
        self.assertEqual(fixed.last_event.kind, tsm.TransitionKind.query)
        self.assertEqual(fixed.last_event.rate, 10.0)
        with self.assertRaises(tsm.UsageError):
            fixed.step(0.6, QUERY, np.zeros(2))  # one value per DOF
        with self.assertRaises(TypeError):
            tsm.Blender(self.dmps, metric, QUERY, 10.0)  # the options are keywords

    def test_a_dataset_without_queries_is_fitted_and_segmented_not_blended(self):
        data = tsm.Dataset()
        data.dof_names = ["x"]
        demos = []
        for ident, scale in (("a", 1.0), ("b", 1.2)):
            # At rest for 1 s, 0.3 m in 0.5 s, at rest for 1 s (100 Hz).
            t = np.arange(0, 2.5 + 1e-9, 0.01)
            demo = tsm.Demonstration()
            demo.id = ident
            demo.query = np.zeros(0)
            demo.trajectory = tsm.Trajectory()
            demo.trajectory.dof_names = ["x"]
            demo.trajectory.t = t * scale
            demo.trajectory.y = (0.3 * np.clip(t - 1, 0, 0.5) / 0.5).reshape(-1, 1)
            demos.append(demo)
        data.demos = demos  # (a list property: appending to data.demos would change a copy)
        dmps = tsm.fit(data)
        self.assertEqual(len(dmps.dmps), 2)
        self.assertEqual(dmps.query_names, [])
        cut = json.loads(tsm.segment_recordings(data))
        self.assertEqual(cut["format"], "tsm-segmentation")
        self.assertEqual([len(d["boundaries"]) for d in cut["demos"]], [2, 2])
        self.assertEqual(cut["demos"][0]["labels"], cut["demos"][1]["labels"])
        with self.assertRaises(tsm.InputError) as e:
            tsm.metric_init(dmps)
        self.assertIn("no query variables", str(e.exception))

    def test_errors(self):
        with self.assertRaises(tsm.InputError) as e:
            tsm.load_dataset(self.path("missing.json"))
        self.assertIn("missing.json", str(e.exception))
        bad = self.path("bad.csv")
        with open(bad, "w") as f:
            f.write("t,y\n0,1\n0.1,x\n")
        with self.assertRaises(tsm.InputError) as e:
            tsm.read_trajectory(bad)
        self.assertIn("bad.csv:3", str(e.exception))
        for call in (lambda: tsm.metric_init(self.dmps, split="corners"),
                     lambda: tsm.metric_init(self.dmps, kernel="box"),
                     lambda: tsm.blend(self.dmps, tsm.metric_init(self.dmps), np.array([1.0])),
                     lambda: self.dmps.find("nobody")):
            with self.assertRaises(tsm.UsageError):
                call()
        self.assertTrue(issubclass(tsm.InputError, ValueError))


if __name__ == "__main__":
    unittest.main(verbosity=2)
