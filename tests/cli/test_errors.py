# SPDX-License-Identifier: BSD-3-Clause
"""Bad input to the tools: each case checks the exit code, that the message has the
form `TOOL: error: FILE[:LINE]: ...` naming the right file (and line), and that an
output file from an earlier run is left untouched."""
import json
import os
import re
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import ToolTest, run  # noqa: E402

GOOD = "t,x,y\n" + "".join(f"{k / 10},{k},{k * k / 10}\n" for k in range(60))
PREVIOUS = "previous result\n"


def manifest(demos, head="format: tsm-dataset\nversion: 1\n"):
    return head + "query_names: [h, v]\ndemos:\n" + demos


def demo(ident, query="[1, 2]", trajectory="a.csv"):
    return f"  - id: {ident}\n    query: {query}\n    trajectory: {trajectory}\n"


class OptionFrictions(ToolTest):
    """The option cases of the adversarial run: each refused or accepted as its help says."""

    def test_an_option_like_file_name_is_said_with_how_to_pass_it(self):
        code, _, err = run("dmp-fit", "-d.json")
        self.assertEqual(code, 2, err)
        self.assertIn('dmp-fit: error: MANIFEST is required ("-d.json" looks like an option; `-- -d.json` passes it '
                      'as a file name)', err)
        code, _, err = run("dmp-fit", "-q", "--", "-d.json", cwd=self.dir)  # and -- passes it: then it is a file
        self.assertEqual(code, 1, err)
        self.assertIn("-d.json: cannot open", err)

    def test_standard_input_read_once(self):
        for tool, first in (("blend", "DMPS"), ("metric-refine", "DMPS"), ("segment", "INPUT")):
            code, _, err = run(tool, "-", "--metric", "-", "--query", "1,2", stdin="") if tool == "blend" else \
                run(tool, "-", "--metric", "-", stdin="")
            self.assertEqual(code, 2, err)
            self.assertIn(f"{tool}: error: {first} and --metric both read standard input (-): it can be read once", err)

    def test_an_infinite_cost_timeout_is_no_limit(self):
        code, _, err = run("metric-refine", self.path("none.json"), "--metric", self.path("m.json"),
                           "--cost-timeout", "inf")
        self.assertEqual(code, 1, err)  # past the options: the missing file is the error
        self.assertIn("none.json", err)
        code, _, err = run("metric-refine", self.path("none.json"), "--metric", self.path("m.json"),
                           "--cost-timeout", "nan")
        self.assertEqual(code, 2, err)

    def test_every_simulate_lwr_subcommand_takes_the_common_options(self):
        code, _, err = run("simulate-lwr", "demos", "paper-synthetic", "-o", self.path("demos"), "-q")
        self.assertEqual(code, 0, err)
        code, out, err = run("simulate-lwr", "truth", "paper-synthetic", "--query", "6,2.5", "-q")
        self.assertEqual(code, 0, err)
        self.assertTrue(out.startswith("t,y\n"))
        code, _, err = run("simulate-lwr", "fk", "--joints", "0,0,0,0,0,0,0", "--quiet")
        self.assertEqual(code, 0, err)


class BinaryAndDeepInput(ToolTest):
    def test_a_nul_byte_is_said_at_its_line_and_column(self):
        for name, data in (("m.yaml", b"format: tsm-dataset\nversion: 1\nquery_names: [a\x00]\n"),
                           ("m.json", b'{"format": "tsm-dataset",\n "version": 1\x00}')):
            path = os.path.join(self.dir, name)
            with open(path, "wb") as f:
                f.write(data)
            code, _, err = run("dmp-fit", path, "-o", self.path("x.json"))
            self.assertEqual(code, 1, err)
            line, column = (3, 16) if name == "m.yaml" else (2, 14)
            self.assertIn(f"{name}:{line}: binary data (NUL byte) at line {line}, column {column}: expected UTF-8 text", err)
        with open(self.path("a.csv"), "wb") as f:
            f.write(b"t,x\n0,1\n1,\x002\n")
        code, _, err = run("dmp-rollout", self.path("a.csv"), "--demo", "a")
        self.assertEqual(code, 1, err)
        self.assertIn("a.csv:3: binary data (NUL byte) at line 3, column 3", err)

    def test_nesting_beyond_the_limit_is_named_with_its_line(self):
        for name in ("deep.yaml", "deep.json"):
            path = self.write(name, "format: tsm-dataset\nversion: 1\nquery_names: " + "[" * 100000 + "]" * 100000 + "\n"
                              if name.endswith(".yaml") else '{"format": "tsm-dataset",\n"version": ' + "[" * 100000 + "]" * 100000 + "}")
            code, _, err = run("dmp-fit", path, "-o", self.path("x.json"))
            self.assertEqual(code, 1, err)
            line = 3 if name.endswith(".yaml") else 2
            self.assertIn(f"{name}:{line}: nesting deeper than 512 levels (column", err)


class DmpFitSegments(ToolTest):
    """dmp-fit --segments: a segmentation file that does not fit the dataset is refused
    with exit 1, the file named and what was expected, and nothing written."""

    def setUp(self):
        super().setUp()
        self.write("a.csv", GOOD)  # 5.9 s
        self.manifest = self.write("m.yaml", manifest(demo("a") + demo("b", query="[2, 1]")))
        self.out = self.write("out.json", PREVIOUS)

    def fit(self, cuts):
        seg = self.write("s.json", json.dumps({"format": "tsm-segmentation", "version": 1, "demos": cuts}))
        return run("dmp-fit", self.manifest, "--segments", seg, "-o", self.out, "-q") + (seg,)

    def test_a_good_file_registers_and_others_are_refused(self):
        code, _, err, _ = self.fit([{"id": "a", "boundaries": [2.0], "labels": [0, 1]},
                                    {"id": "b", "boundaries": [3.0], "labels": [0, 1]}])
        self.assertEqual(code, 0, err)
        fitted = json.loads(self.read("out.json"))
        self.assertEqual(fitted["sub_tasks"], {"labels": [0, 1], "phases": [2.5 / 5.9]})
        self.assertEqual([d["boundaries"] for d in fitted["demos"]], [[2.0], [3.0]])
        self.write("out.json", PREVIOUS)
        for cuts, text in (
                ([{"id": "a", "boundaries": [2.0], "labels": [0, 1]}], 'has no demonstration "b" of the dataset'),
                ([{"id": "a", "boundaries": [2.0, 3.0], "labels": [0, 1, 0]},
                  {"id": "b", "boundaries": [3.0], "labels": [0, 1]}], "its labels go back (1 then 0)"),
                ([{"id": "a", "boundaries": [2.0], "labels": [0, 1]},
                  {"id": "b", "boundaries": [3.0], "labels": [0, 2]}], "fewer than two sub-tasks in common"),
                ([{"id": "a", "boundaries": [7.0], "labels": [0, 1]},
                  {"id": "b", "boundaries": [3.0], "labels": [0, 1]}], "is not strictly inside its duration")):
            code, _, err, seg = self.fit(cuts)
            self.assertEqual(code, 1, err)
            self.assertRegex(err, r"^dmp-fit: error: " + re.escape(seg) + ": ")
            self.assertIn(text, err)
            self.assertEqual(self.read("out.json").decode(), PREVIOUS)


class DegenerateData(ToolTest):
    """The degenerate class reaches no optimizer's internal state: constant queries,
    identical trajectories, collinear queries, a piece of zero duration and pieces
    shorter than a sample are each refused in the data's terms or handled with a
    warning, through metric-init, metric-refine and segment."""

    CSV = ["t,x\n0,0\n0.5,0.4\n1,1\n1.5,1.2\n2,1\n", "t,x\n0,0\n0.5,0.6\n1,1.3\n1.5,1.1\n2,0.9\n",
           "t,x\n0,0\n0.5,0.5\n1,1.1\n1.5,1.0\n2,1.1\n"]

    def dmps(self, name, queries, same_trajectory=False):
        for k, text in enumerate(self.CSV):
            self.write(f"{k}.csv", text)
        names = ", ".join(["h", "v"][:len(queries[0])])
        demos = "".join(f"  - {{id: d{k}, query: {list(q)}, trajectory: {0 if same_trajectory else k}.csv}}\n"
                        for k, q in enumerate(queries))
        manifest = self.write(name + ".yaml", f"format: tsm-dataset\nversion: 1\nquery_names: [{names}]\ndemos:\n{demos}")
        code, _, err = run("dmp-fit", manifest, "--basis", "5", "-o", self.path(name + ".json"), "-q")
        self.assertEqual(code, 0, err)
        return self.path(name + ".json")

    def chain(self, dmps, *init):
        code, _, err = run("metric-init", dmps, *init, "-o", self.path("m.json"), "-q")
        self.assertEqual(code, 0, err)
        for tool, args in (("metric-refine", ["-o", self.path("r.json")]), ("segment", ["-o", self.path("s.json")])):
            code, _, e = run(tool, dmps, "--metric", self.path("m.json"), "-q", *args)
            self.assertEqual(code, 0, e)
            self.assertNotIn("L-BFGS", e)
        return err

    def test_constant_queries_are_refused_in_the_data_s_terms(self):
        code, _, err = run("metric-init", self.dmps("const", [[1], [1], [1]]), "-o", self.path("m.json"))
        self.assertEqual(code, 1)
        self.assertIn("every demonstration has the same query: no metric can be learned", err)

    def test_identical_trajectories_weigh_the_same_through_every_tool(self):
        dmps = self.dmps("same", [[1], [2], [3]], same_trajectory=True)
        for init in ([], ["--pieces", "4"], ["--split", "extrema"]):
            with self.subTest(init=init):
                err = self.chain(dmps, *init)
                self.assertIn("every trajectory is identical there: all demonstrations weigh the same (alpha 0)", err)

    def test_collinear_queries_are_said_and_regularized(self):
        err = self.chain(self.dmps("collinear", [[1, 1], [2, 2], [3, 3]]), "--pieces", "4")
        self.assertIn("the queries are collinear (they span fewer than 2 dimensions)", err)

    def test_pieces_shorter_than_a_sample_and_a_piece_of_zero_duration(self):
        dmps = self.dmps("two", [[1], [2]])
        self.chain(dmps, "--pieces", "400")
        metric = json.loads(self.read("m.json"))
        p = metric["pieces"][0]
        metric["pieces"] = [dict(p, t_begin=0, t_end=1), dict(p, t_begin=1, t_end=1),
                            dict(p, t_begin=1, t_end=metric["duration"])]
        bad = self.write("zero.json", json.dumps(metric, indent=1))
        for tool in ("blend", "metric-refine", "segment"):
            extra = ["--query", "1.5"] if tool == "blend" else []
            code, _, err = run(tool, dmps, "--metric", bad, *extra, "-o", self.path("out"), "-q")
            self.assertEqual(code, 1, err)
            self.assertRegex(err, re.escape(bad) + r":\d+: `pieces\[1\]\.t_end`: expected t_end > t_begin")


class DmpFitBadInput(ToolTest):
    def setUp(self):
        super().setUp()
        self.write("a.csv", GOOD)
        self.out = self.write("out.json", PREVIOUS)

    def expect_error(self, manifest_text, csv=None, *, file, line=None, text=None, manifest_name="m.yaml"):
        path = self.write(manifest_name, manifest_text)
        if csv is not None:
            self.write("b.csv", csv)
        code, _, err = run("dmp-fit", path, "-o", self.out)
        self.assertEqual(code, 1, err)
        where = re.escape(self.path(file)) + (f":{line}" if line else "")
        self.assertRegex(err, r"^dmp-fit: error: " + where + r": \S", err)
        if text:
            self.assertIn(text, err)
        self.assertEqual(self.read("out.json").decode(), PREVIOUS)
        self.assertEqual([f for f in os.listdir(self.dir) if ".tmp." in f], [])
        return err

    def two(self, csv_b):
        return manifest(demo("a") + demo("b", trajectory="b.csv")), csv_b

    def test_missing_manifest(self):
        code, _, err = run("dmp-fit", self.path("none.yaml"), "-o", self.out)
        self.assertEqual(code, 1)
        self.assertRegex(err, r"^dmp-fit: error: " + re.escape(self.path("none.yaml")) + ": cannot open")
        self.assertEqual(self.read("out.json").decode(), PREVIOUS)

    def test_empty_csv(self):
        self.expect_error(*self.two(""), file="b.csv", text="empty file")

    def test_a_file_that_is_not_csv_is_named_and_not_quoted(self):
        # A manifest may name any readable file: of one whose first line has no comma,
        # nothing is quoted.
        err = self.expect_error(*self.two("root secret words here\nmore\n"), file="b.csv", line=1,
                                text="its first line is not a CSV header (it has no comma)")
        self.assertNotIn("secret", err)

    def test_empty_manifest(self):
        self.expect_error("", file="m.yaml", text="empty document")

    def test_header_only(self):
        self.expect_error(*self.two("t,x,y\n"), file="b.csv", line=1, text="header only")

    def test_ragged_row(self):
        self.expect_error(*self.two("t,x,y\n0,1,2\n1,2\n"), file="b.csv", line=3, text="expected 3 fields")

    def test_not_a_number(self):
        self.expect_error(*self.two("t,x,y\n0,1,2\n1,2,x2\n"), file="b.csv", line=3, text="is not a number")

    def test_nan(self):
        self.expect_error(*self.two("t,x,y\n0,1,2\n1,NaN,3\n"), file="b.csv", line=3, text="NaN or infinity")

    def test_infinity(self):
        self.expect_error(*self.two("t,x,y\n0,1,2\n1,2,inf\n"), file="b.csv", line=3, text="NaN or infinity")

    def test_time_not_increasing(self):
        self.expect_error(*self.two("t,x,y\n0,1,2\n0.5,1,2\n0.5,2,3\n"), file="b.csv", line=4,
                          text="strictly increasing")

    def test_too_few_samples(self):
        self.expect_error(*self.two("t,x,y\n0,1,2\n1,2,3\n2,3,4\n"), file="b.csv", text="needs at least 50")

    def test_dof_names_differ(self):
        self.expect_error(*self.two(GOOD.replace("t,x,y", "t,x,z")), file="m.yaml", line=10,
                          text="degrees of freedom [x, z], expected [x, y]")

    def test_query_length(self):
        self.expect_error(manifest(demo("a") + demo("b", query="[1, 2, 3]")), file="m.yaml", line=9,
                          text="has 3 values, expected 2")

    def test_duplicate_ids(self):
        self.expect_error(manifest(demo("a") + demo("a")), file="m.yaml", line=8,
                          text='duplicate demonstration id "a"')

    def test_trajectory_missing(self):
        self.expect_error(manifest(demo("a") + demo("b", trajectory="gone.csv")), file="m.yaml", line=10,
                          text="does not exist")

    def test_unknown_format(self):
        self.expect_error(manifest(demo("a"), head="format: tsm-datasets\nversion: 1\n"), file="m.yaml", line=1,
                          text='unknown format "tsm-datasets"')

    def test_newer_version(self):
        self.expect_error(manifest(demo("a"), head="format: tsm-dataset\nversion: 2\n"), file="m.yaml", line=2,
                          text="newer")

    def test_yaml_syntax_error(self):
        self.expect_error(manifest(demo("a")) + "  - id: [b\n", file="m.yaml", line=9, text="YAML syntax error")

    def test_json_syntax_error(self):
        text = '{\n  "format": "tsm-dataset",\n  "version": 1,\n  "query_names": ["h", "v"]\n  "demos": []\n}\n'
        self.expect_error(text, file="m.json", line=5, text="JSON syntax error", manifest_name="m.json")


class UsageErrors(ToolTest):
    def setUp(self):
        super().setUp()
        self.write("a.csv", GOOD)
        self.manifest = self.write("m.yaml", manifest(demo("a")))
        self.out = self.write("out.json", PREVIOUS)

    def expect_usage(self, tool, *args):
        code, _, err = run(tool, *args)
        self.assertEqual(code, 2, err)
        self.assertTrue(err.startswith(f"{tool}: error: "), err)
        self.assertEqual(self.read("out.json").decode(), PREVIOUS)

    def test_a_mistyped_option_gets_the_nearest_one(self):
        for tool, args, wrong, right in (
                ("dmp-fit", [self.manifest, "-o", self.out, "--bsais", "20"], "--bsais", "--basis"),
                ("blend", ["d.json", "--metric", "m.json", "--qeury", "1,2"], "--qeury", "--query"),
                ("simulate-lwr", ["queries", "t.yaml", "--cuont", "3"], "--cuont", "--count")):
            with self.subTest(tool=tool):
                code, _, err = run(tool, *args)
                self.assertEqual(code, 2, err)
                self.assertIn(wrong, err)
                self.assertIn(f"(did you mean {right}?)", err)
        # Nothing near: no suggestion.
        code, _, err = run("dmp-fit", self.manifest, "-o", self.out, "--completely-else")
        self.assertEqual(code, 2, err)
        self.assertNotIn("did you mean", err)

    def test_dmp_fit(self):
        self.expect_usage("dmp-fit")
        self.expect_usage("dmp-fit", self.manifest, "-o", self.out, "--bogus")
        self.expect_usage("dmp-fit", self.manifest, "-o", self.out, "--formulation", "spline")
        self.expect_usage("dmp-fit", self.manifest, "-o", self.out, "--basis", "0")
        self.expect_usage("dmp-fit", self.manifest, "-o", self.out, "--regularization", "-1")

    def test_dmp_rollout(self):
        dmps = self.path("d.json")
        self.assertEqual(run("dmp-fit", self.manifest, "-o", dmps, "-q")[0], 0)
        self.expect_usage("dmp-rollout", dmps)
        self.expect_usage("dmp-rollout", dmps, "--demo", "zz", "-o", self.out)
        self.expect_usage("dmp-rollout", dmps, "--demo", "a", "--goal", "1", "-o", self.out)
        self.expect_usage("dmp-rollout", dmps, "--demo", "a", "--goal", "1,x", "-o", self.out)
        self.expect_usage("dmp-rollout", dmps, "--demo", "a", "--dt", "0", "-o", self.out)
        self.expect_usage("dmp-rollout", dmps, "--demo", "a", "--duration", "-2", "-o", self.out)

    def test_simulate_lwr(self):
        task = os.path.join(os.environ.get("TSM_SOURCE_DIR", "."), "data", "tasks", "paper-synthetic.yaml")
        self.expect_usage("simulate-lwr")
        self.expect_usage("simulate-lwr", "fly", task)
        self.expect_usage("simulate-lwr", "truth", task, "--query", "6", "-o", self.out)
        self.expect_usage("simulate-lwr", "truth", task, "--query", "6,nan", "-o", self.out)

    def test_help_and_version_exit_0(self):
        for tool in ("dmp-fit", "dmp-rollout", "simulate-lwr"):
            code, out, _ = run(tool, "--help")
            self.assertEqual(code, 0)
            self.assertIn("Example:", out)
            code, out, _ = run(tool, "--version")
            self.assertEqual(code, 0)
            self.assertIn("(tsm)", out)


class OtherToolsBadData(ToolTest):
    def test_rollout_bad_dmp_set(self):
        self.write("out.csv", PREVIOUS)
        bad = self.write("d.json", '{"format": "tsm-dmps", "version": 1,\n "formulation": 3}\n')
        code, _, err = run("dmp-rollout", bad, "--demo", "a", "-o", self.path("out.csv"))
        self.assertEqual(code, 1)
        self.assertRegex(err, r"^dmp-rollout: error: " + re.escape(bad) + r":2: `formulation`")
        self.assertEqual(self.read("out.csv").decode(), PREVIOUS)

    def test_unknown_task(self):
        task = self.write("t.yaml", "format: tsm-task\nversion: 1\ntask: juggle\n")
        code, _, err = run("simulate-lwr", "truth", task, "--query", "1,2")
        self.assertEqual(code, 1)
        self.assertRegex(err, r"^simulate-lwr: error: " + re.escape(task) + r":3: .*unknown task type")

    def test_unwritable_output(self):
        task = os.path.join(os.environ.get("TSM_SOURCE_DIR", "."), "data", "tasks", "paper-synthetic.yaml")
        code, _, err = run("simulate-lwr", "truth", task, "--query", "1,2", "-o", self.path("no/such/dir/x.csv"))
        self.assertEqual(code, 1)
        self.assertIn("cannot write", err)


if __name__ == "__main__":
    unittest.main(verbosity=2)
