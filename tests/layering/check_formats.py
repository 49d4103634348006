#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The core types know no file format: a header of lib/tsm/ that brings in the JSON or
YAML library (nlohmann, yaml-cpp), directly or through another, is one that reads,
writes or records a format, and is named below with why. Every other header (the
trajectory, the DMP, the metric, the blender a controller embeds, the robot) must stay
free of them: the compiler's own dependency list (-M) of each header is the check."""
import concurrent.futures
import os
import subprocess
import sys
import tempfile
import unittest

SOURCE = os.environ.get("TSM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
LIB = os.path.join(SOURCE, "lib")
CXX = os.environ.get("TSM_CXX", "c++")
INCLUDES = [d for d in os.environ.get("TSM_INCLUDES", "/usr/include/eigen3").split(";") if d]
FORMAT_LIBRARIES = ("nlohmann/", "yaml-cpp/")

# The headers that may: each says what format it handles.
FORMAT_AWARE = {
    "tsm/io/document.hpp": "the JSON and YAML documents, with each value's line",
    "tsm/io/dataset.hpp": "the dataset manifest",
    "tsm/dmp/dmp_set_io.hpp": "the DMP set file",
    "tsm/metric/metric_io.hpp": "the metric file, and the metric with its record",
    "tsm/metric/bandwidth.hpp": "reads the rules a metric was made with from its record",
    "tsm/metric/metric_init.hpp": "metric-init: returns the metric with its record",
    "tsm/refine/refine.hpp": "metric-refine: writes the record",
    "tsm/segment/segment.hpp": "segment: writes the record",
    "tsm/sim/report_io.hpp": "the task report file",
    "tsm/sim/task.hpp": "the task file, read into a task",
    "tsm/sim/task_fields.hpp": "the task file's checked fields",
    "tsm/sim/paper_synthetic.hpp": "a task read from its task file",
    "tsm/sim/reach.hpp": "a task read from its task file",
    "tsm/sim/obstacle_reach.hpp": "a task read from its task file",
    "tsm/sim/pour.hpp": "a task read from its task file",
}


def headers(lib=LIB):
    out = []
    for folder in sorted(os.listdir(os.path.join(lib, "tsm"))):
        path = os.path.join(lib, "tsm", folder)
        if os.path.isdir(path):
            out += [f"tsm/{folder}/{n}" for n in sorted(os.listdir(path)) if n.endswith(".hpp")]
    return out


def format_includes(header, lib=LIB):
    """The format libraries' headers `header` brings in (the compiler's -M list)."""
    command = [CXX, "-std=c++17", "-M", "-x", "c++", "-", "-I", lib] + [f"-I{d}" for d in INCLUDES]
    run = subprocess.run(command, input=f'#include "{header}"\n', capture_output=True, text=True)
    if run.returncode != 0:
        raise AssertionError(f"{header} does not compile on its own:\n{run.stderr}")
    deps = run.stdout.replace("\\\n", " ").split()
    return sorted({d for d in deps if any(f in d for f in FORMAT_LIBRARIES)})


def offenders(lib=LIB, allowed=FORMAT_AWARE):
    found = []
    todo = [h for h in headers(lib) if h not in allowed]
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        for header, libs in zip(todo, pool.map(lambda h: format_includes(h, lib), todo)):
            if libs:
                found.append(f"lib/{header} brings in {libs[0]} ({len(libs)} headers of a format library); "
                             "the core types know no file format: convert in an *_io header")
    return found


class Formats(unittest.TestCase):
    maxDiff = None

    def test_the_core_headers_bring_in_no_format_library(self):
        self.assertEqual(offenders(), [])

    def test_every_format_aware_header_exists_and_needs_to_be(self):
        # No stale entry: each one named exists and does bring a format library in.
        for header in FORMAT_AWARE:
            self.assertTrue(os.path.isfile(os.path.join(LIB, header)), header)
            self.assertTrue(format_includes(header), f"{header} needs no format library: drop it from the list")

    def test_an_offender_is_found(self):
        # The check itself, on a made-up tree: a blender header that includes the JSON
        # document is reported, the metric it includes is not.
        with tempfile.TemporaryDirectory() as lib:
            os.makedirs(os.path.join(lib, "tsm", "blend"))
            with open(os.path.join(lib, "tsm", "blend", "leaky.hpp"), "w") as f:
                f.write("#include <nlohmann/json.hpp>\n")
            with open(os.path.join(lib, "tsm", "blend", "clean.hpp"), "w") as f:
                f.write("#include <vector>\n")
            found = offenders(lib, {})
        self.assertEqual(len(found), 1, found)
        self.assertTrue(found[0].startswith("lib/tsm/blend/leaky.hpp brings in"), found[0])


if __name__ == "__main__":
    unittest.main(verbosity=2)
