# SPDX-License-Identifier: BSD-3-Clause
"""The generalization benchmark's Makefile on a small scale (the paper task with 6
held-out queries, the three-sub-task task and the one whose sub-tasks' timing
varies, three methods each, no LASA, no plot):
every step runs, a rerun does nothing, the three-sub-task data is what the script
documents, the table has its rows and the bootstrap interval, and the quick target
makes the table without the LASA column from the same results."""
import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import BIN, SANITIZED, SOURCE  # noqa: E402


class GeneralizeMakefile(unittest.TestCase):
    # Under the sanitizers: Make's behaviour is not theirs to check, and every tool and
    # the library code it runs are exercised there by the other suites (74 s of the
    # pass's 325 s; the three-sub-task task's segmentation by tests/segment).
    @unittest.skipIf(SANITIZED, "the generalization benchmark's Makefile end to end: not under the sanitizers")
    def test_pipeline(self):
        with tempfile.TemporaryDirectory(prefix="tsm-generalize-") as out:
            make = ["make", "-f", os.path.join(SOURCE, "scripts", "generalize.mk"), f"BIN={BIN}", f"OUT={out}",
                    "PLOTS=0", "BAND=0", "LASA=/nonexistent", "SIM_TASKS=paper", "HELD_OUT_paper=6",
                    "METHODS=tsm isotropic-ll gp", "TIMED_METHODS=tsm-aligned tsm-chained tsm gp-dtw", "-j2"]
            first = subprocess.run(make, capture_output=True, text=True, timeout=900)
            self.assertEqual(first.returncode, 0, first.stdout + first.stderr)
            again = subprocess.run(make + ["-q"], capture_output=True, text=True, timeout=60)
            self.assertEqual(again.returncode, 0, "a rerun would do something: " + again.stdout)
            with open(os.path.join(out, "three-phase", "demos", "dataset.json")) as f:
                manifest = json.load(f)
            self.assertEqual(len(manifest["demos"]), 30)
            self.assertEqual(manifest["query_names"], ["a", "b", "c"])
            with open(os.path.join(out, "three-phase", "queries.csv")) as f:
                self.assertEqual(len(list(csv.reader(f))), 21)
            with open(os.path.join(out, "paper", "gp.csv")) as f:
                rows = list(csv.DictReader(f))
            self.assertEqual(len(rows), 6)
            # The GP interpolates the noise-free paper task's t <= 3 part (linear in h) closely.
            self.assertLess(max(float(r["rmse_t_le_3"]) for r in rows), 0.01)
            with open(os.path.join(out, "table.md")) as f:
                table = f.read()
            for method in ("tsm", "isotropic-ll", "gp"):
                self.assertIn(f"\n| {method} |", table)
            row = next(l for l in table.splitlines() if l.startswith("| tsm - best peer"))
            self.assertRegex(row, r"\[[-0-9.e]+, [-0-9.e]+\] vs (gp|isotropic-ll)")
            # Sub-tasks whose timing varies: registered, tsm is below the GP on DTW-aligned
            # time and below half of itself without registration (the claim,
            # on this seed's data); each boundary is predicted within 0.05 s on average.
            timed = {m: list(csv.DictReader(open(os.path.join(out, "timed-phase", m + ".csv"))))
                     for m in ("tsm-aligned", "tsm-chained", "tsm", "gp-dtw")}
            mean = lambda m, c: sum(float(r[c]) for r in timed[m]) / len(timed[m])
            self.assertEqual(len(timed["tsm-aligned"]), 20)
            self.assertLess(mean("tsm-aligned", "rmse"), mean("gp-dtw", "rmse"))
            self.assertLess(mean("tsm-aligned", "rmse"), 0.5 * mean("tsm", "rmse"))
            # Registration is kept over one DMP set per sub-task chained by eq. 3: on this
            # seed they measured 0.00370 and 0.00372 (docs/benchmarks.md), so neither
            # may drift 10 % past the other unnoticed.
            self.assertEqual(len(timed["tsm-chained"]), 20)
            self.assertLess(mean("tsm-aligned", "rmse"), 1.1 * mean("tsm-chained", "rmse"))
            self.assertLess(mean("tsm-chained", "rmse"), 1.1 * mean("tsm-aligned", "rmse"))
            self.assertLess(mean("tsm-aligned", "boundary1_error"), 0.05)
            self.assertLess(mean("tsm-aligned", "boundary2_error"), 0.05)
            self.assertIn("| gp-dtw | ", table.split("## Sub-tasks whose timing varies")[1])
            # quick (scripts/demo's): from the same results, the table without the LASA
            # column, and nothing run again.
            quick = subprocess.run(make + ["quick"], capture_output=True, text=True, timeout=120)
            self.assertEqual(quick.returncode, 0, quick.stdout + quick.stderr)
            self.assertNotIn("generalize.py run", quick.stdout)
            with open(os.path.join(out, "table-quick.md")) as f:
                short = f.read()
            self.assertIn("lasa", table.splitlines()[7])
            self.assertNotIn("lasa", short.splitlines()[7])
            self.assertEqual(short.splitlines()[7], table.splitlines()[7].replace(" lasa mean RMSE / bbox diagonal |", ""))
            self.assertEqual(short.splitlines()[9], table.splitlines()[9].replace(" - |", "", 1))  # tsm's row

    @unittest.skipIf(SANITIZED, "the band benchmark's script end to end: not under the sanitizers")
    def test_band_benchmark_on_the_noisy_task(self):
        # scripts/band_eval.py on its task of known noise (40 demonstrations, 200 new
        # draws): its table, and the targets on this seed's data: tsm's
        # coverage within 3 points of nominal, its interval score below the GP's and
        # at most 1.15 times the ideal band's.
        rows = {r[1]: r[2:] for r in self.band_table("noisy") if r[0] == "noisy"}
        self.assertEqual(sorted(rows), ["gp", "ideal", "tsm"])
        number = lambda method, k: float(rows[method][k].rstrip(" %"))
        self.assertLess(abs(number("tsm", 0) - 68.27), 3)
        self.assertLess(abs(number("tsm", 1) - 95), 3)
        self.assertLess(number("tsm", 4), number("gp", 4))
        self.assertLess(number("tsm", 4), 1.15 * number("ideal", 4))
        # table.md's band section: the same cells, one row per method, tsm's first.
        table = {r.split(" | ")[0].lstrip("| "): r for r in self.band_section if r.startswith("| ")}
        self.assertEqual(table["method"], "| method | noisy within 95 % | noisy IS95 |")
        for m in ("tsm", "gp", "ideal"):
            self.assertEqual(table[m], f"| {m} | {rows[m][1]} | {rows[m][4]} |")

    def band_table(self, tasks):
        """scripts/band_eval.py --tasks TASKS: its band.md's rows, cells stripped."""
        with tempfile.TemporaryDirectory(prefix="tsm-band-") as out:
            proc = subprocess.run(["/usr/bin/python3", os.path.join(SOURCE, "scripts", "band_eval.py"), "--bin", BIN,
                                   "--out", out, "--tasks", tasks], capture_output=True, text=True, timeout=600)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            sys.path.insert(0, os.path.join(SOURCE, "scripts"))
            import generalize as g
            self.band_section = g.band_lines(os.path.join(out, "band.md"))  # as table.md shows it
            with open(os.path.join(out, "band.md")) as f:
                return [[c.strip() for c in r.split("|")[1:-1]] for r in f.read().splitlines()[2:] if r.startswith("|")]

    def test_the_chained_peer_cuts_at_the_boundaries(self):
        # generalize.py's split for tsm-chained: the pieces tile the trajectory, each
        # from time 0, the boundary's interpolated state ending one and starting the
        # next; a boundary on a sample is not doubled.
        sys.path.insert(0, os.path.join(SOURCE, "scripts"))
        import numpy as np
        import generalize as g
        t = np.arange(0, 1.0001, 0.1) + 2.0
        y = np.column_stack([t ** 2, -t])
        pieces = g.split_at_boundaries(t, y, [0.25, 0.6])
        self.assertEqual([len(p[0]) for p in pieces], [4, 5, 5])
        np.testing.assert_allclose(pieces[0][0], [0, 0.1, 0.2, 0.25], atol=1e-12)
        np.testing.assert_allclose(pieces[1][0][[0, -1]], [0, 0.35], atol=1e-12)
        np.testing.assert_allclose(pieces[0][1][-1], pieces[1][1][0], atol=1e-12)
        np.testing.assert_allclose(pieces[0][1][-1], [(2.2 ** 2 + 2.3 ** 2) / 2, -2.25], atol=1e-12)
        np.testing.assert_allclose(pieces[2][1][-1], y[-1], atol=1e-12)
        self.assertAlmostEqual(sum(p[0][-1] for p in pieces), 1.0, places=12)

    def test_the_orientation_band_scores(self):
        # band_eval.py's orientation scoring against Monte Carlo: rotation-vector errors
        # drawn isotropically with total variance sd^2 fall within its 68 % and 95 %
        # angles that often; the geodesic angle of two rotations about one axis is their
        # difference, wrapped to [0, pi]; the GP's linearized angle sd matches perturbed quaternions' spread.
        sys.path.insert(0, os.path.join(SOURCE, "scripts"))
        import numpy as np
        import band_eval as be
        rng = np.random.RandomState(3)
        sd = 0.02
        theta = np.linalg.norm(rng.normal(0, sd / np.sqrt(3), (400000, 3)), axis=1)
        s = be.angle_scores([(theta, np.full(theta.shape, sd))])
        self.assertLess(abs(s["cover68"] - 0.6827), 0.003)
        self.assertLess(abs(s["cover95"] - 0.95), 0.002)
        about_z = lambda a: np.column_stack([np.cos(a / 2), 0 * a, 0 * a, np.sin(a / 2)])
        a, b = np.array([0.1, -0.4, 2.0]), np.array([0.3, 0.5, -2.5])
        wrapped = np.minimum(np.abs(a - b), 2 * np.pi - np.abs(a - b))
        np.testing.assert_allclose(be.geodesic(about_z(a), -about_z(b)), wrapped, atol=1e-9)
        m = np.array([0.8, 0.2, -0.4, 0.4])
        m /= np.linalg.norm(m)
        c = np.array([1e-3, 2e-3, 0.5e-3, 1.5e-3])
        draws = m + rng.normal(0, 1, (200000, 4)) * c
        spread = np.sqrt(np.mean(be.geodesic(draws, np.tile(m, (len(draws), 1))) ** 2))
        self.assertLess(abs(spread / (2 * np.sqrt(np.sum(c ** 2 * (1 - m ** 2)))) - 1), 0.01)

    @unittest.skipIf(SANITIZED, "the band benchmark's script end to end: not under the sanitizers")
    def test_band_benchmark_on_the_place_task(self):
        # The pose task: its position and orientation rows for tsm and the GP.
        self.assertEqual([r[:2] for r in self.band_table("place")],
                         [["place position", "tsm"], ["place position", "gp"],
                          ["place orientation (rad)", "tsm"], ["place orientation (rad)", "gp"]])


if __name__ == "__main__":
    unittest.main(verbosity=2)
