# SPDX-License-Identifier: BSD-3-Clause
"""demo-import: logger files in, a dataset manifest out that dmp-fit reads. The
fixtures are written here in the loggers' own layouts (a Qualisys TSV export, a CSV
with a `timestamp [ms]` column and a text column); the real Qualisys recordings of
../shared/data/vmci-pick-and-place are imported too when they are there."""
import csv
import glob
import json
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import SOURCE, ToolTest, run  # noqa: E402

VMCI = os.environ.get("TSM_VMCI_DIR", os.path.join(SOURCE, "..", "shared", "data", "vmci-pick-and-place"))

PREAMBLE = ("NO_OF_FRAMES\t{n}\nNO_OF_CAMERAS\t7\nNO_OF_MARKERS\t2\nFREQUENCY\t60\nNO_OF_ANALOG\t0\n"
            "ANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2015-11-12, 11:51:16\t6281.31358754\n"
            "DATA_INCLUDED\t3D\nMARKER_NAMES\tShoulder\tHand top\t\n")


def qualisys(n, first_frame, shift, nulls=()):
    """A Qualisys TSV export: 10 preamble lines, Frame and Time, X/Y/Z in mm of two
    markers, a trailing tab on every line; `nulls` lists (row, column) cells to blank."""
    lines = [PREAMBLE.format(n=n) + "Frame\tTime\tShoulder X\tShoulder Y\tShoulder Z\tHand top X\tHand top Y\tHand top Z\t"]
    for k in range(n):
        t = (first_frame + k) / 60
        cells = [f"{1000 + k:.3f}", "250.000", "150.000", f"{shift + 10 * k:.3f}", f"{-5.0 * k:.3f}", "-400.000"]
        for r, c in nulls:
            if r == k:
                cells[c] = "null"
        lines.append(f"{first_frame + k}\t{t:.5f}\t" + "\t".join(cells) + "\t")
    return "\n".join(lines) + "\n"


def resting(first_frame, moves):
    """A Qualisys export of a hand that rests 1 s (60 frames), then for each of `moves`
    frames moves 10 mm per frame along X and rests 1 s again."""
    x, xs = 0.0, []
    for m in [0] + list(moves):
        xs += [x + 10 * (k + 1) for k in range(m)] + [x + 10 * m] * 60
        x += 10 * m
    lines = [PREAMBLE.format(n=len(xs)) + "Frame\tTime\tShoulder X\tShoulder Y\tShoulder Z\tHand top X\tHand top Y\tHand top Z\t"]
    for k, v in enumerate(xs):
        lines.append(f"{first_frame + k}\t{(first_frame + k) / 60:.5f}\t1000.000\t250.000\t150.000\t{v:.3f}\t0.000\t-400.000\t")
    return "\n".join(lines) + "\n"


class DemoImport(ToolTest):
    def queries(self, rows, names=("x",)):
        return self.write("queries.csv", "recording," + ",".join(names) + "\n" +
                          "".join(f"{r},{','.join(str(v) for v in q)}\n" for r, q in rows))

    def read_csv(self, path):
        with open(path) as f:
            rows = list(csv.reader(f))
        return rows[0], [[float(x) for x in r] for r in rows[1:]]

    def test_qualisys_export_with_preamble_trailing_tabs_mm_and_null_cells(self):
        self.write("rec/a.tsv", qualisys(60, 690, 0, nulls=[(4, 3), (5, 3)]))
        self.write("rec/b.tsv", qualisys(55, 100, 50))
        q = self.queries([("a", [0.1]), ("b.tsv", [0.2])])
        code, _, err = run("demo-import", self.path("rec"), "--queries", q, "--columns-like", "Hand top *",
                           "--scale", "0.001", "--missing", "interpolate", "-o", self.path("demos"))
        self.assertEqual(code, 0, err)
        # The summary: the time column and its unit, then one row per recording.
        self.assertIn("demo-import: 2 recordings, 3 degrees of freedom, time column `Time`, unit s (assumed (seconds))", err)
        rows = {l.split("\t")[0]: l.split("\t") for l in err.splitlines() if l[:2] in ("a\t", "b\t")}
        # id, rows, duration (59 steps of 1/60 s), rate, DOFs, header line (after 10), cells filled.
        self.assertEqual(rows["a"][:3] + rows["a"][4:], ["a", "60", "0.9833", "3", "11", "2"])
        self.assertEqual(rows["b"][:3] + rows["b"][4:], ["b", "55", "0.9", "3", "11", "0"])
        self.assertAlmostEqual(float(rows["a"][3]), 60, delta=0.1)
        with open(self.path("demos/dataset.json")) as f:
            manifest = json.load(f)
        self.assertEqual(manifest["query_names"], ["x"])
        self.assertEqual([d["id"] for d in manifest["demos"]], ["a", "b"])
        self.assertEqual(manifest["demos"][1]["query"], [0.2])
        names, rows = self.read_csv(self.path("demos/a.csv"))
        self.assertEqual(names, ["t", "Hand top X", "Hand top Y", "Hand top Z"])
        self.assertAlmostEqual(rows[0][0], 690 / 60, places=5)
        self.assertAlmostEqual(rows[3][1], 0.030)   # 30 mm in metres
        # Rows 4 and 5 of Hand top X were null: linear in time between 30 and 60 mm.
        self.assertAlmostEqual(rows[4][1], 0.040, places=5)  # times are rounded to 10 us
        self.assertAlmostEqual(rows[5][1], 0.050, places=5)
        self.assertAlmostEqual(rows[2][2], -0.010)
        # The frame counter is kept beside each trajectory, named in the manifest.
        with open(self.path("demos/dataset.json")) as f:
            entry = json.load(f)["demos"][0]
        self.assertEqual(entry["frames"], "a.frames.csv")
        names, frames = self.read_csv(self.path("demos/a.frames.csv"))
        self.assertEqual(names, ["t", "Frame"])
        self.assertEqual([r[1] for r in frames[:3]], [690, 691, 692])
        self.assertEqual([r[0] for r in frames], [r[0] for r in rows])
        # dmp-fit reads what it wrote.
        code, _, err = run("dmp-fit", self.path("demos/dataset.json"), "-o", self.path("dmps.json"))
        self.assertEqual(code, 0, err)
        self.assertIn("id\tduration_s\trate_hz\trmse\trmse/bbox-diagonal", err)

    def test_null_cells_are_refused_by_default_with_their_line_and_column(self):
        self.write("a.tsv", qualisys(10, 1, 0, nulls=[(3, 3)]))
        q = self.queries([("a", [0])])
        code, _, err = run("demo-import", self.path("a.tsv"), "--queries", q, "-o", self.path("demos"))
        self.assertEqual(code, 1, err)
        self.assertIn("a.tsv:15: column `Hand top X`: a missing value (\"null\"), expected a number", err)
        self.assertIn("(demo-import --missing interpolate)", err)  # the option that accepts them
        self.assertFalse(os.path.exists(self.path("demos/dataset.json")))

    def test_csv_with_a_millisecond_timestamp_a_text_column_and_units_in_the_headers(self):
        text = "timestamp [ms],status,x [mm],y [mm]\n"
        text += "".join(f"{1700000000000 + 10 * k},{'ok' if k % 3 else 'moving'},{k},{2 * k}\n" for k in range(200))
        self.write("logger.csv", text)
        q = self.queries([("logger", [1, 2])], names=("gx", "gy"))
        code, _, err = run("demo-import", self.path("logger.csv"), "--queries", q, "-o", self.path("demos"))
        self.assertEqual(code, 0, err)
        self.assertIn("time column `timestamp [ms]`, unit ms (the column's name); text columns left out: `status`", err)
        self.assertIn("logger\t200\t1.99\t100\t2\t1\t0", err)
        # The epoch start is still far from 0: a warning, not an error.
        self.assertIn("demo-import: warning: demonstration \"logger\"", err)
        self.assertIn("far from 0: an absolute timestamp?", err)
        names, rows = self.read_csv(self.path("demos/logger.csv"))
        self.assertEqual(names, ["t", "x [mm]", "y [mm]"])
        self.assertAlmostEqual(rows[1][0] - rows[0][0], 0.010, places=6)
        # A unit given that the name contradicts is refused.
        code, _, err = run("demo-import", self.path("logger.csv"), "--queries", q, "--time-unit", "s",
                           "-o", self.path("d2"))
        self.assertEqual(code, 2, err)
        self.assertIn("says its unit is ms, but another unit was given", err)
        # With --scale, a unit in a name follows the numbers, or the summary says why not.
        code, _, err = run("demo-import", self.path("logger.csv"), "--queries", q, "--scale", "0.001",
                           "-o", self.path("d3"))
        self.assertEqual(code, 0, err)
        self.assertIn("`x [mm]` is `x [m]` after --scale", err)
        self.assertEqual(self.read_csv(self.path("d3/logger.csv"))[0], ["t", "x [m]", "y [m]"])
        code, _, err = run("demo-import", self.path("logger.csv"), "--queries", q, "--scale", "0.5",
                           "-o", self.path("d4"))
        self.assertEqual(code, 0, err)
        self.assertIn("`x [mm]` scaled by 0.5 is in no unit of mm's kind: its name keeps [mm]", err)

    def test_a_millisecond_time_column_without_a_unit_is_warned_about(self):
        self.write("a.csv", "time,x\n" + "".join(f"{10 * k},{k % 5}\n" for k in range(300)))
        q = self.queries([("a", [1])])
        code, _, err = run("demo-import", self.path("a.csv"), "--queries", q, "-o", self.path("demos"))
        self.assertEqual(code, 0, err)
        self.assertIn("is sampled every 10 s (median step): is its time column in milliseconds?", err)
        code, _, err = run("demo-import", self.path("a.csv"), "--queries", q, "--time-unit", "ms", "-o", self.path("d2"))
        self.assertEqual(code, 0, err)
        self.assertNotIn("warning", err)
        self.assertIn("a\t300\t2.99\t100\t1\t1\t0", err)

    def test_semicolons_trim_and_explicit_columns(self):
        self.write("a.csv", "# exported\nt;x;y;z\n" + "".join(f"{k / 10};{k};{-k};{k * k}\n" for k in range(50)))
        q = self.queries([("a", [1])])
        code, _, err = run("demo-import", self.path("a.csv"), "--queries", q, "--columns", "z,x", "--start", "1",
                           "--end", "2.05", "-o", self.path("demos"))
        self.assertEqual(code, 0, err)
        names, rows = self.read_csv(self.path("demos/a.csv"))
        self.assertEqual(names, ["t", "z", "x"])
        self.assertEqual(len(rows), 11)  # t = 1.0 ... 2.0
        self.assertEqual(rows[0], [1.0, 100.0, 10.0])

    def test_usage_errors_name_the_column_and_suggest_one(self):
        self.write("a.csv", "t,elbow,wrist\n0,1,2\n1,2,3\n")
        q = self.queries([("a", [1])])
        code, _, err = run("demo-import", self.path("a.csv"), "--queries", q, "--columns", "wirst", "-o", self.path("d"))
        self.assertEqual(code, 2, err)
        self.assertIn("no degree-of-freedom column named \"wirst\"; did you mean \"wrist\"?", err)
        code, _, err = run("demo-import", self.path("a.csv"), "--queries", q, "--columns-like", "Hand*", "-o", self.path("d"))
        self.assertEqual(code, 2, err)
        self.assertIn("no column matches \"Hand*\"", err)
        # A recording without a query, and a query without a recording.
        q2 = self.queries([("b", [1])])
        code, _, err = run("demo-import", self.path("a.csv"), "--queries", q2, "-o", self.path("d"))
        self.assertEqual(code, 1, err)
        self.assertIn("no query for the recording \"a\"", err)
        self.write("b.csv", "t,elbow,wrist\n0,1,2\n1,2,3\n")
        q3 = self.queries([("a", [1]), ("b", [2]), ("c", [3])])
        code, _, err = run("demo-import", self.path("a.csv"), self.path("b.csv"), "--queries", q3, "-o", self.path("d"))
        self.assertEqual(code, 0, err)  # a row for a recording not imported is left out, and said
        self.assertIn(f"demo-import: 1 row of {q3} name no recording given, left out: c (line 4)", err)
        with open(self.path("d/dataset.json")) as f:
            self.assertEqual([d["id"] for d in json.load(f)["demos"]], ["a", "b"])

    def test_decimal_commas_with_semicolons(self):
        self.write("a.csv", "time;x;y\n0;0,02;1,5\n0,5;0,04;1,25\n1;-0,06;1\n")
        q = self.write("q.csv", "recording;target\na;0,35\n")  # the queries file in the same style
        code, _, err = run("demo-import", self.path("a.csv"), "--queries", q, "-o", self.path("d"))
        self.assertEqual(code, 0, err)
        self.assertIn("unit s (assumed (seconds)); decimal commas", err)
        names, rows = self.read_csv(self.path("d/a.csv"))
        self.assertEqual(rows, [[0, 0.02, 1.5], [0.5, 0.04, 1.25], [1, -0.06, 1]])
        with open(self.path("d/dataset.json")) as f:
            self.assertEqual(json.load(f)["demos"][0]["query"], [0.35])
        # Separated by commas, a decimal comma cannot be told from a separator: named in the error.
        self.write("b.csv", "time,x\n0,a\n1,b\n")
        code, _, err = run("demo-import", self.path("b.csv"), "--queries", self.queries([("b", [1])]), "-o", self.path("e"))
        self.assertEqual(code, 1, err)
        self.assertIn("numbers with a decimal comma, 0,02, are read when tabs or semicolons separate the fields", err)

    def test_a_queries_file_in_the_recordings_folder_is_not_a_recording(self):
        self.write("rec/a.csv", "t,x\n0,1\n1,2\n")
        self.write("rec/b.csv", "t,x\n0,2\n1,3\n")
        q = self.write("rec/queries.csv", "recording,target\na,1\nb,2\n")
        code, _, err = run("demo-import", self.path("rec"), "--queries", q, "-o", self.path("d"))
        self.assertEqual(code, 0, err)
        self.assertIn("demo-import: 2 recordings", err)
        with open(self.path("d/dataset.json")) as f:
            self.assertEqual([d["query"] for d in json.load(f)["demos"]], [[1], [2]])

    def test_recordings_without_queries_through_every_tool_that_takes_them(self):
        self.write("rec/a.tsv", resting(1, [30, 45]))
        self.write("rec/b.tsv", resting(200, [36, 40]))
        code, _, err = run("demo-import", self.path("rec"), "--columns-like", "Hand top *", "--scale", "0.001",
                           "-o", self.path("demos"))
        self.assertEqual(code, 0, err)
        with open(self.path("demos/dataset.json")) as f:
            manifest = json.load(f)
        self.assertEqual(manifest["query_names"], [])
        self.assertEqual([d["query"] for d in manifest["demos"]], [[], []])
        code, _, err = run("dmp-fit", self.path("demos/dataset.json"), "-o", self.path("dmps.json"), "-q")
        self.assertEqual(code, 0, err)
        code, _, err = run("segment", self.path("demos/dataset.json"), "-o", self.path("segments.json"))
        self.assertEqual(code, 0, err)
        self.assertIn("segment: 2 recordings cut at their rests and speed minima", err)
        with open(self.path("segments.json")) as f:
            segments = json.load(f)
        # Rests of 60 frames around the moves: both ends of each inner one, to two frames
        # of where the hand leaves and arrives (between frames 59 and 60, 89 and 90, ...),
        # the default smoothing moving each by 1.55 sigma, 0.1 s, into the rest (see
        # tests/segment/test_recordings.cpp).
        a = segments["demos"][0]
        self.assertEqual(a["id"], "a")
        expected = [59.5 / 60 - 0.1, 89.5 / 60 + 0.1, 149.5 / 60 - 0.1, 194.5 / 60 + 0.1]
        self.assertEqual(len(a["boundaries"]), 4)
        for got, want in zip(a["boundaries"], expected):
            self.assertAlmostEqual(got, want, delta=2.5 / 60)
        self.assertEqual(a["labels"], [0, 1, 2, 3, 4])
        self.assertEqual(segments["demos"][1]["labels"], a["labels"])
        code, _, err = run(os.path.join(SOURCE, "scripts", "plot"), "demos", self.path("demos/dataset.json"),
                           "--segments", self.path("segments.json"), "-o", self.path("demos.svg"))
        self.assertEqual(code, 0, err)
        # What needs a query refuses, saying how to give one, and writes nothing.
        for tool, args in (("metric-init", ["-o", self.path("m.json")]),
                           ("blend", ["--metric", self.path("m.json"), "--query", "1", "-o", self.path("b.csv")])):
            code, _, err = run(tool, self.path("dmps.json"), *args)
            self.assertEqual(code, 1, err)
            self.assertIn("dmps.json: its demonstrations have no query variables", err)
            self.assertIn("demo-import ... --queries FILE", err)
            self.assertFalse(os.path.exists(self.path("m.json")) or os.path.exists(self.path("b.csv")))
        code, _, err = run("segment", self.path("dmps.json"), "-o", self.path("s.json"))
        self.assertEqual(code, 2, err)
        self.assertIn("--metric is required with", err)

    @unittest.skipUnless(os.path.isdir(VMCI), f"the vMCI recordings are not at {VMCI}")
    def test_the_real_qualisys_recordings(self):
        files = sorted(glob.glob(os.path.join(VMCI, "*.tsv")))
        self.assertEqual(len(files), 15)
        q = self.queries([(os.path.basename(f), [k]) for k, f in enumerate(files)], names=("run",))
        code, _, err = run("demo-import", VMCI, "--queries", q, "--columns-like", "Hand top *", "--scale", "0.001",
                           "--missing", "interpolate", "-o", self.path("demos"))
        self.assertEqual(code, 0, err)
        self.assertIn("demo-import: 15 recordings, 3 degrees of freedom, time column `Time`", err)
        self.assertNotIn("warning", err)
        rows = [l.split("\t") for l in err.splitlines() if l.startswith("subject")]
        self.assertEqual(len(rows), 15)
        for r in rows:
            self.assertAlmostEqual(float(r[3]), 60, delta=0.5)   # Qualisys at 60 Hz
            self.assertEqual(r[5], "11")                          # 10 preamble lines
        # Hand top in metres: an arm's reach, not millimetres.
        names, data = self.read_csv(self.path("demos/subject1_run1.csv"))
        self.assertEqual(names, ["t", "Hand top X", "Hand top Y", "Hand top Z"])
        self.assertTrue(all(math.fabs(v) < 2.5 for r in data for v in r[1:]))
        code, _, err = run("dmp-fit", self.path("demos/dataset.json"), "-o", self.path("dmps.json"))
        self.assertEqual(code, 0, err)


if __name__ == "__main__":
    unittest.main()
