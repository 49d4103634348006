# SPDX-License-Identifier: BSD-3-Clause
"""The documentation's examples, run: every `sh` block of the README's "A five-minute
tour" and of docs/tutorial.md's "Worked examples", each file's in order, in an empty
folder with build/bin first on PATH (a `text` block right after one lists lines its
output must contain, in order; `...` skips); every example file of docs/formats.md
read by the tools and valid against its schema; the benchmark table of
docs/benchmarks.md has a row for every benchmark; and every document the README links
to exists. So the documentation cannot drift from the tools."""
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import jsonschema
import yaml

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "cli"))
from common import BIN, LASA, SOURCE  # noqa: E402

VMCI = os.environ.get("TSM_VMCI_DIR", os.path.join(SOURCE, "..", "shared", "data", "vmci-pick-and-place"))

README = os.path.join(SOURCE, "README.md")
TUTORIAL = os.path.join(SOURCE, "docs", "tutorial.md")
FORMATS = os.path.join(SOURCE, "docs", "formats.md")
BENCHMARKS = os.path.join(SOURCE, "docs", "benchmarks.md")
TOOLS = ["simulate-lwr", "dmp-fit", "dmp-rollout", "metric-init", "blend", "metric-refine", "segment", "demo-import"]
SCHEMAS = {"tsm-dataset": "dataset", "tsm-metric": "metric", "tsm-dmps": "dmps", "tsm-task": "task",
           "tsm-segmentation": "segmentation"}


class Block:
    def __init__(self, section, info, line, text, file="README.md"):
        self.section, self.info, self.line, self.text, self.file = section, info, line, text, file

    def where(self):
        return f"{self.file}:{self.line} ({self.section})"


def blocks(path, part):
    """The fenced blocks of the file at `path` under its '## PART' heading, with their
    '###' section."""
    with open(path) as f:
        lines = f.read().split("\n")
    out, inside, section, fence = [], False, "", None
    for number, line in enumerate(lines, 1):
        if fence is not None:
            if line.startswith("```"):
                out.append(Block(section, fence[0], fence[1], "\n".join(fence[2]),
                                 os.path.relpath(path, SOURCE)))
                fence = None
            else:
                fence[2].append(line)
            continue
        if line.startswith("## "):
            inside = line[3:].strip() == part
        elif not inside:
            continue
        elif line.startswith("### "):
            section = line[4:].strip()
        elif line.startswith("```"):
            fence = (line[3:].strip(), number, [])
    return out


def words(line):
    return line.split()


def contains_in_order(output, expected):
    """Every line of EXPECTED but '...' is a line of OUTPUT (whitespace-insensitive), in order."""
    got = [words(l) for l in output.split("\n")]
    i = 0
    for want in expected.split("\n"):
        if want.strip() in ("", "..."):
            continue
        while i < len(got) and got[i] != words(want):
            i += 1
        if i == len(got):
            return want
        i += 1
    return None


class Readme(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="tsm-readme-")
        self.dir = os.path.join(self._tmp.name, "tsm")
        os.makedirs(self.dir)
        os.symlink(os.path.join(os.path.abspath(SOURCE), "data"), os.path.join(self.dir, "data"))
        os.symlink(os.path.join(os.path.abspath(SOURCE), "scripts"), os.path.join(self.dir, "scripts"))
        self.lasa = os.path.isdir(LASA)
        self.vmci = os.path.isdir(VMCI)
        os.makedirs(os.path.join(self._tmp.name, "shared", "data"))
        if self.lasa:
            os.symlink(os.path.abspath(LASA), os.path.join(self._tmp.name, "shared", "data", "lasa"))
        if self.vmci:
            os.symlink(os.path.abspath(VMCI), os.path.join(self._tmp.name, "shared", "data", "vmci-pick-and-place"))
        # The Python module beside the tools (build/python), for the Python example.
        self.python = python = os.path.abspath(os.path.join(BIN, "..", "python"))
        self.env = dict(os.environ, PATH=os.path.abspath(BIN) + os.pathsep + os.environ["PATH"],
                        PYTHONPATH=python + os.pathsep + os.environ.get("PYTHONPATH", ""))

    def tearDown(self):
        self._tmp.cleanup()

    def sh(self, block):
        proc = subprocess.run(["bash", "-euo", "pipefail", "-c", block.text], cwd=self.dir, env=self.env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
        self.assertEqual(proc.returncode, 0, f"{block.where()}: the example failed:\n{block.text}\n{proc.stdout}")
        return proc.stdout

    def run_examples(self, path, part):
        ran, output, skipped = [], None, False
        for block in blocks(path, part):
            if block.info == "sh":
                skipped = False
                absent = [d for d, here in ((LASA, self.lasa), (VMCI, self.vmci))
                          if "../shared/data/" + os.path.basename(os.path.normpath(d)) in block.text and not here]
                if absent:
                    print(f"{block.where()}: skipped: {absent[0]} is absent", file=sys.stderr)
                    output, skipped = None, True
                    continue
                # The sanitizer build makes no Python module (CMakeLists.txt: TSM_PYTHON_MODULE).
                if "import tsm" in block.text and not glob.glob(os.path.join(self.python, "tsm*.so")):
                    print(f"{block.where()}: skipped: no Python module in {self.python}", file=sys.stderr)
                    output, skipped = None, True
                    continue
                output = self.sh(block)
                ran.append(block)
            elif block.info == "text" and skipped:
                continue  # the output of an example that did not run
            elif block.info == "text" and output is not None:
                missing = contains_in_order(output, block.text)
                self.assertIsNone(missing, f"{block.where()}: the output of the example before it lacks\n"
                                  f"  {missing}\nit was:\n{output}")
            else:
                self.fail(f"{block.where()}: a fenced block is `sh` or `text` (after an `sh`), not `{block.info}`")
        return ran

    def test_the_tour_runs(self):
        ran = self.run_examples(README, "A five-minute tour")
        self.assertTrue(ran, "README.md: the tour has no `sh` example")

    def test_examples_run_and_every_tool_has_its_section(self):
        ran = self.run_examples(TUTORIAL, "Worked examples")
        for tool in TOOLS:
            own = [b for b in ran if b.section.startswith(tool + ":")]
            self.assertTrue(own, f"docs/tutorial.md: no section '### {tool}: ...' with an `sh` example")
            calls = [b for b in own if re.search(rf"(^|\|)\s*{re.escape(tool)}\s", b.text, re.M)]
            self.assertTrue(calls, f"docs/tutorial.md: the section of {tool} has no example that runs it")
        # The examples wrote what they say, and it is valid.
        for name, schema in [("dmps.json", "dmps"), ("metric3.json", "metric"), ("refined3.json", "metric"),
                             ("segments.json", "metric"), ("robot-report.json", "report"),
                             ("pour-report.json", "report")]:
            with open(os.path.join(self.dir, name)) as f:
                jsonschema.validate(json.load(f), self.schema(schema))

    def schema(self, name):
        with open(os.path.join(SOURCE, "schemas", f"{name}.schema.json")) as f:
            return json.load(f)

    def test_format_examples_are_valid_and_read_by_the_tools(self):
        self.sh(Block("setup", "sh", 0, "simulate-lwr demos data/tasks/paper-synthetic.yaml -o demos/\n"
                      "dmp-fit demos/dataset.json -o dmps.json -q"))
        seen = set()
        for block in blocks(FORMATS, "File formats"):
            if block.info == "csv":
                with open(os.path.join(self.dir, "demos", "example.csv"), "w") as f:
                    f.write(block.text + "\n")
                # A one-demonstration manifest around it: dmp-fit reads the CSV.
                with open(os.path.join(self.dir, "demos", "example.yaml"), "w") as f:
                    f.write("format: tsm-dataset\nversion: 1\nquery_names: [a]\n"
                            "demos:\n  - {id: example, query: [0], trajectory: example.csv}\n")
                self.sh(Block(block.section, "sh", block.line, "dmp-fit demos/example.yaml --basis 2 -q -o example-check.json"))
                seen.add("csv")
                continue
            self.assertEqual(block.info, "yaml", f"{block.where()}: a format example is `csv` or `yaml`")
            doc = yaml.safe_load(block.text)
            kind = SCHEMAS[doc["format"]]
            try:
                jsonschema.validate(doc, self.schema(kind))
            except jsonschema.ValidationError as e:
                self.fail(f"{block.where()}: the {kind} example is not valid: {e.message}")
            path = os.path.join(self.dir, "demos", f"example-{kind}.yaml")
            with open(path, "w") as f:
                f.write(block.text + "\n")
            command = {"segmentation": None, "dataset": f"dmp-fit {path} -q -o example-check.json",
                       "metric": f"blend dmps.json --metric {path} --query 6,2.5 -o example-check.csv 2>/dev/null"}[kind]
            if command:  # the segmentation file is segment's output; no tool reads it yet
                self.sh(Block(block.section, "sh", block.line, command))
            seen.add(kind)
        self.assertEqual(seen, {"csv", "dataset", "metric", "segmentation"},
                         "docs/formats.md: File formats has its four examples")

    def test_the_benchmark_table_lists_every_benchmark(self):
        bench = os.path.join(BIN, "tsm_bench")
        if not os.path.exists(bench):
            self.skipTest("tsm_bench is not built (-DTSM_BENCH=ON)")
        names = subprocess.run([bench, "--benchmark_list_tests"], capture_output=True, text=True,
                               check=True).stdout.split()
        with open(BENCHMARKS) as f:
            rows = [line.split("|")[1].strip() for line in f if line.startswith("| BM_")]
        self.assertEqual(sorted(rows), sorted(names),
                         "docs/benchmarks.md: the benchmark table is scripts/bench's (out/bench.md), one row per benchmark")

    def test_the_readme_is_a_front_door_whose_links_resolve(self):
        with open(README) as f:
            text = f.read()
        self.assertLessEqual(text.count("\n"), 300, "README.md: the front door stays short; long material goes to docs/")
        for doc in ("docs/tutorial.md", "docs/method.md", "docs/formats.md", "docs/benchmarks.md", "docs/building.md"):
            self.assertIn(f"]({doc})", text, f"README.md links to {doc}")
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
            self.assertTrue(os.path.exists(os.path.join(SOURCE, target)), f"README.md links to {target}, which is missing")
        for name in ("scripts/demo", "scripts/test"):
            self.assertIn(name, text)


class Licence(unittest.TestCase):
    """The licence, the citation and the SPDX identifiers a lab needs to reuse the code."""

    def test_licence_and_citation(self):
        with open(os.path.join(SOURCE, "LICENSE")) as f:
            text = f.read()
        self.assertTrue(text.startswith("BSD 3-Clause License"), "LICENSE: the BSD 3-Clause text")
        self.assertIn("Neither the name of the copyright holder", text)
        with open(os.path.join(SOURCE, "CITATION.cff")) as f:
            cff = yaml.safe_load(f)
        self.assertEqual(cff["cff-version"], "1.2.0")
        self.assertEqual(cff["license"], "BSD-3-Clause")
        paper = cff["preferred-citation"]
        self.assertEqual([a["family-names"] for a in paper["authors"]], ["Hangl", "Ugur", "Piater"])
        self.assertIn("learned task-specific environment metrics", paper["title"])

    def test_every_source_file_names_its_licence(self):
        listed = subprocess.run(["git", "-C", SOURCE, "ls-files"], capture_output=True, text=True)
        if listed.returncode != 0:
            self.skipTest("not a git checkout")
        missing = []
        for path in listed.stdout.split():
            if path.startswith(("tests/golden/", "tests/fuzz/corpus/")):
                continue
            name = os.path.basename(path)
            code = re.search(r"\.(cpp|hpp|py|sh|cmake|mk|gp|in)$", name) or name == "CMakeLists.txt" or \
                path.startswith(("scripts/", ".ci/")) and "." not in name
            if not code or not os.path.isfile(os.path.join(SOURCE, path)):
                continue
            with open(os.path.join(SOURCE, path)) as f:
                head = [f.readline() for _ in range(2)]
            if not any("SPDX-License-Identifier: BSD-3-Clause" in line for line in head):
                missing.append(path)
        self.assertEqual(missing, [], "source files without an SPDX identifier in their first two lines")


if __name__ == "__main__":
    unittest.main(verbosity=2)
