# SPDX-License-Identifier: BSD-3-Clause
"""Orientation groups through the tools: demo-import --quaternion, dmp-fit, dmp-rollout
and blend write unit quaternions whatever the recordings' signs, bad quaternions are
refused at their line, and the turning-tool benchmark (scripts/orientation-benchmark)
meets the issue's targets with the local-quadratic kernel and shows the component-wise
blend failing under sign switches."""
import json
import math
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import BIN, SANITIZED, SOURCE, ToolTest, ok, run, table  # noqa: E402


def turning(shift, negate_from=None):
    """A recording: t, x in mm, and a tool turning by 1.5 + 0.5 shift rad about z over 1 s,
    with w >= 0 except from row `negate_from` on (a tracker's hemisphere switch)."""
    lines = ["t,x,qw,qx,qy,qz"]
    for k in range(101):
        t = k / 100
        a = (1.5 + 0.5 * shift) * t
        q = [math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]
        if negate_from is not None and k >= negate_from:
            q = [-c for c in q]
        lines.append(f"{t:.2f},{1000 * shift * t:.6f}," + ",".join(f"{c:.12f}" for c in q))
    return "\n".join(lines) + "\n"


class DemoImportQuaternion(ToolTest):
    def import_set(self, negate):
        for i in range(4):
            self.write(f"rec/r{i}.csv", turning(i, 50 if negate and i % 2 else None))
        self.write("q.csv", "recording,s\n" + "".join(f"r{i},{i}\n" for i in range(4)))
        out = self.path("negated" if negate else "plain")
        ok("demo-import", self.path("rec"), "--queries", self.path("q.csv"), "--scale", "0.001",
           "--quaternion", "tool=qw,qx,qy,qz", "-o", out, "-q")
        return out

    def test_import_fit_rollout_blend_unit_and_sign_free(self):
        plain = self.import_set(False)
        with open(os.path.join(plain, "dataset.json")) as f:
            manifest = json.load(f)
        self.assertEqual(manifest["orientations"], [{"name": "tool", "dofs": ["qw", "qx", "qy", "qz"]}])
        # --scale applied to x (mm to m), not to the quaternion
        with open(os.path.join(plain, "r2.csv")) as f:
            header, rows = table(f.read())
        self.assertAlmostEqual(rows[-1][header.index("x")], 2.0, places=9)
        self.assertAlmostEqual(rows[0][header.index("qw")], 1.0, places=12)
        negated = self.import_set(True)
        outputs = {}
        for name, folder in (("plain", plain), ("negated", negated)):
            ok("dmp-fit", os.path.join(folder, "dataset.json"), "-o", self.path(name + ".dmps.json"), "-q")
            ok("metric-init", self.path(name + ".dmps.json"), "-o", self.path(name + ".metric.json"), "-q")
            outputs[name] = ok("blend", self.path(name + ".dmps.json"), "--metric", self.path(name + ".metric.json"),
                               "--query", "1.5", "--dt", "0.01", "-q")
        # demo-import made each recording's signs continuous, and the blend does not
        # depend on any recording's sign: the same bytes.
        self.assertEqual(outputs["plain"], outputs["negated"])
        header, rows = table(outputs["plain"])
        self.assertEqual(header, ["t", "x", "qw", "qx", "qy", "qz"])
        cols = [header.index(c) for c in ("qw", "qx", "qy", "qz")]
        for r in rows:
            self.assertLess(abs(math.sqrt(sum(r[c] ** 2 for c in cols)) - 1), 1e-12)
        # At s = 1.5 the turn is 2.25 rad about z (the demonstrations' angles are linear in s).
        end = rows[-1]
        angle = 2 * math.atan2(abs(end[cols[3]]), abs(end[cols[0]]))
        self.assertAlmostEqual(angle, 2.25, delta=2e-3)
        # dmp-rollout: unit quaternions, and a new goal quaternion in the columns.
        out = ok("dmp-rollout", self.path("plain.dmps.json"), "--demo", "r1", "--dt", "0.05",
                 "--goal", "1,0,1,0,0")
        header, rows = table(out)
        for r in rows:
            self.assertLess(abs(math.sqrt(sum(r[c] ** 2 for c in cols)) - 1), 1e-12)
        self.assertAlmostEqual(abs(rows[-1][cols[1]]), 1.0, places=3)  # (0, 1, 0, 0): a half turn about x
        self.assertAlmostEqual(rows[-1][header.index("x")], 1.0, places=3)

    def test_plot_draws_an_orientation_as_rotation_vector_panels(self):
        plain = self.import_set(False)
        ok("dmp-fit", os.path.join(plain, "dataset.json"), "-o", self.path("d.json"), "-q")
        ok("metric-init", self.path("d.json"), "-o", self.path("m.json"), "-q")
        ok("blend", self.path("d.json"), "--metric", self.path("m.json"), "--query", "1.5", "-o", self.path("b.csv"),
           "-q")
        proc = subprocess.run(["/usr/bin/python3", os.path.join(SOURCE, "scripts", "plot"), "demos",
                               os.path.join(plain, "dataset.json"), "--blend", self.path("b.csv"), "-o",
                               self.path("p.svg")], capture_output=True, text=True, timeout=120)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(self.path("p.svg")) as f:
            svg = f.read()
        for axis in "xyz":
            self.assertIn(f"tool r{axis} [deg]", svg)
        self.assertNotIn(">qw<", svg)
        # The module's own conversion: a turn by 90 degrees about z is (0, 0, 90).
        import importlib.machinery
        import importlib.util
        import numpy as np
        loader = importlib.machinery.SourceFileLoader("tsm_plot", os.path.join(SOURCE, "scripts", "plot"))
        spec = importlib.util.spec_from_loader("tsm_plot", loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        c = math.cos(math.pi / 4)
        names, data = module.as_rotation_vectors(
            ["t", "qw", "qx", "qy", "qz"], np.array([[0, c, 0, 0, c], [1, -c, 0, 0, -c]]),
            [{"name": "g", "dofs": ["qw", "qx", "qy", "qz"]}], {"g": np.array([1.0, 0, 0, 0])})
        self.assertEqual(names, ["t", "g rx [deg]", "g ry [deg]", "g rz [deg]"])
        self.assertTrue(np.allclose(data[:, 1:], [[0, 0, 90], [0, 0, 90]]))

    def test_a_quaternion_off_unit_is_refused_at_its_line_with_its_columns(self):
        text = turning(0).splitlines()
        text[4] = "0.03,0,1.5,0,0,0"
        self.write("d/a.csv", "\n".join(text) + "\n")
        self.write("d/dataset.json", json.dumps({
            "format": "tsm-dataset", "version": 1, "query_names": ["s"],
            "demos": [{"id": "a", "query": [0], "trajectory": "a.csv"}],
            "orientations": [{"name": "tool", "dofs": ["qw", "qx", "qy", "qz"]}]}))
        code, _, err = run("dmp-fit", self.path("d/dataset.json"), "-o", self.path("x.json"))
        self.assertEqual(code, 1)
        self.assertIn("a.csv:5: columns qw, qx, qy, qz (orientation group \"tool\"): |q| = 1.5, "
                      "expected a unit quaternion (within 0.01 of 1)", err)
        self.assertFalse(os.path.exists(self.path("x.json")))
        code, _, err = run("demo-import", self.path("d/a.csv"), "--quaternion", "tool=qw,qx,qy", "-o", self.path("o"))
        self.assertEqual(code, 2)
        self.assertIn("expected NAME=W,X,Y,Z", err)
        # demo-import applies the manifest reader's check: the same line and columns
        code, _, err = run("demo-import", self.path("d/a.csv"), "--quaternion", "tool=qw,qx,qy,qz", "-o", self.path("o"))
        self.assertEqual(code, 1)
        self.assertIn("a.csv:5: columns qw, qx, qy, qz (orientation group \"tool\"): |q| = 1.5", err)
        self.assertFalse(os.path.exists(self.path("o/dataset.json")))
        code, _, err = run("demo-import", self.path("d/a.csv"), "--quaternion", "tool=qw,qx,qy,qv", "-o", self.path("o"))
        self.assertEqual(code, 2)
        self.assertIn("orientation group \"tool\": no column \"qv\" among the degrees of freedom", err)


class PlaceTask(ToolTest):
    """simulate-lwr place end to end: the yaw found as an angle binding (or given), the
    blend executed by 6-D inverse kinematics ends on the target's pose, outside the
    demonstrations' yaws too; a binding to a group's row is a usage error."""

    def test_bound_yaw_blend_reaches_the_target_pose(self):
        demos = self.path("demos")
        ok("simulate-lwr", "demos", "place", "-o", demos, "-q")
        ok("dmp-fit", os.path.join(demos, "dataset.json"), "-o", self.path("dmps.json"), "-q")
        ok("metric-init", self.path("dmps.json"), "-o", self.path("found.json"), "-q")
        ok("metric-init", self.path("dmps.json"), "--bind-goal", "x=x,y=y,tool=yaw", "-o", self.path("given.json"), "-q")
        with open(self.path("found.json")) as f:
            found = json.load(f)["bindings"]
        with open(self.path("given.json")) as f:
            given = json.load(f)["bindings"]
        angle = [b for b in found if b["dof"] == "tool"]
        self.assertEqual(len(angle), 1)
        self.assertEqual(angle[0]["query"], "yaw")
        self.assertAlmostEqual(abs(angle[0]["axis"][2]), 1.0, places=9)
        self.assertEqual([b for b in given if b["dof"] == "tool"], angle)
        for query in ("0.6,-0.1,0.6", "0.5,0.1,1.3"):  # inside the demonstrations' yaws, and 0.3 rad beyond
            ok("blend", self.path("dmps.json"), "--metric", self.path("found.json"), "--query", query,
               "-o", self.path("b.csv"), "-q")
            report = json.loads(ok("simulate-lwr", "run", "place", self.path("b.csv"), "--query", query))
            self.assertTrue(report["success"], report)
            self.assertLess(report["measures"]["final_orientation_error"], 1e-3)
        # The target's orientation given as a quaternion query (w, x, y, z) instead of the
        # yaw, in every other demonstration negated: found, and given as GROUP=W/X/Y/Z.
        with open(os.path.join(demos, "dataset.json")) as f:
            manifest = json.load(f)
        manifest["query_names"] = ["x", "y", "qw", "qx", "qy", "qz"]
        for i, d in enumerate(manifest["demos"]):
            with open(os.path.join(demos, d["trajectory"])) as f:
                header, rows = table(f.read())
            q = [rows[-1][header.index(c)] for c in ("qw", "qx", "qy", "qz")]
            d["query"] = d["query"][:2] + [-c if i % 2 else c for c in q]
        with open(os.path.join(demos, "quaternion.json"), "w") as f:
            json.dump(manifest, f)
        ok("dmp-fit", os.path.join(demos, "quaternion.json"), "-o", self.path("qdmps.json"), "-q")
        for extra in ([], ["--bind-goal", "x=x,y=y,tool=qw/qx/qy/qz"]):
            ok("metric-init", self.path("qdmps.json"), *extra, "-o", self.path("q.json"), "-q")
            with open(self.path("q.json")) as f:
                bound = [b for b in json.load(f)["bindings"] if b["dof"] == "tool"]
            self.assertEqual(bound, [{"query": "qw", "dof": "tool", "to": "goal", "quaternion": ["qw", "qx", "qy", "qz"]}])
        # Rz(0.5) R0 with the home orientation R0 = (0, 0, 1, 0): (0, -sin 0.25, cos 0.25, 0)
        target = [0.0, -math.sin(0.25), math.cos(0.25), 0.0]
        query = "0.6,-0.1," + ",".join(repr(c) for c in target)
        ok("blend", self.path("qdmps.json"), "--metric", self.path("q.json"), "--query", query, "-o", self.path("q.csv"), "-q")
        report = json.loads(ok("simulate-lwr", "run", "place", self.path("q.csv"), "--query", "0.6,-0.1,0.5"))
        self.assertLess(report["measures"]["final_orientation_error"], 1e-3)
        code, _, err = run("metric-init", self.path("dmps.json"), "--bind-goal", "tool.rz=yaw", "-o", self.path("x.json"))
        self.assertEqual(code, 2)
        self.assertIn("\"tool.rz\" is a row of the orientation group \"tool\": bind the group itself", err)
        self.assertFalse(os.path.exists(self.path("x.json")))


class TurningTool(unittest.TestCase):
    def benchmark(self, *args):
        out = subprocess.run([sys.executable, os.path.join(SOURCE, "scripts", "orientation-benchmark"),
                              "--bin", BIN, *args], capture_output=True, text=True, check=True, timeout=600).stdout
        lines = [l.split("\t") for l in out.splitlines() if "\t" in l][1:]
        return {l[0]: (float(l[1]), float(l[2]), float(l[3])) for l in lines}

    @unittest.skipIf(SANITIZED, "the turning-tool benchmark end to end: not under the sanitizers (the unit tests "
                                "run its library code there)")
    def test_the_targets_and_the_peers(self):
        plain = self.benchmark()
        negated = self.benchmark("--negate", "4")
        # The targets, met by the defaults (whose kernel choice takes
        # local-quadratic here) and by naming it: mean <= 0.5 degrees, largest <= 2,
        # | |q| - 1 | <= 1e-9; the same to 0.01 degrees with signs negated.
        for name in ("tsm", "tsm-local-quadratic"):
            mean, largest, drift = plain[name]
            self.assertLessEqual(mean, 0.5, name)
            self.assertLessEqual(largest, 2.0, name)
        for name in ("tsm", "tsm-local-quadratic"):
            self.assertLessEqual(plain[name][2], 1e-9)
            self.assertAlmostEqual(plain[name][0], negated[name][0], delta=0.01)
            self.assertAlmostEqual(plain[name][1], negated[name][1], delta=0.01)
        # tsm below every peer with the same kernel choice...
        self.assertLess(plain["tsm-local-quadratic"][0], plain["tsm-components-local-quadratic"][0])
        for peer in ("scipy-mean", "scipy-rotvec-ll"):
            self.assertLess(plain["tsm"][0], plain[peer][0])
        # ...and the component-wise blend leaves the sphere, and fails under sign switches.
        self.assertGreater(plain["tsm-components"][2], 1e-3)
        self.assertGreater(negated["tsm-components"][0], 5.0)


VMCI = os.environ.get("TSM_VMCI_DIR", os.path.join(SOURCE, "..", "shared", "data", "vmci-pick-and-place"))


class VmciHandFrame(ToolTest):
    """The real hand's orientation (scripts/vmci-hand-frame): the frame of the three hand
    markers fitted as an orientation DMP and rolled out against the recording."""

    @unittest.skipIf(SANITIZED, "the vMCI hand frame end to end: not under the sanitizers (the unit tests run its "
                                "library code there)")
    def test_the_hand_orientation_is_reproduced(self):
        if not os.path.isdir(VMCI):
            self.skipTest(f"the vMCI recordings are not at {VMCI} (set TSM_VMCI_DIR)")
        out = subprocess.run([sys.executable, os.path.join(SOURCE, "scripts", "vmci-hand-frame"), "--bin", BIN,
                              "--data", VMCI, "--out", self.dir], capture_output=True, text=True, check=True,
                             timeout=600).stdout
        rows = [l.split("\t") for l in out.splitlines()[1:]]
        self.assertEqual(len(rows), 16)  # 15 recordings and "all"
        total = rows[-1]
        self.assertEqual(total[0], "all")
        # 0.74 degrees and 0.57 mm when measured (100 basis functions over 8 to 17 s)
        self.assertLess(float(total[2]), 1.0)
        self.assertLess(float(total[3]), 1.0)
        with open(os.path.join(self.dir, "hand", "dataset.json")) as f:
            self.assertEqual(json.load(f)["orientations"][0]["name"], "hand")


if __name__ == "__main__":
    unittest.main()
