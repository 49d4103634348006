#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The core knows no file format: no header or source of the core's layers (every layer
of lib/tsm/ but the ones lib/tsm/CMakeLists.txt names in TSM_FORMAT_LAYERS: formats/
and os/) brings in the JSON or YAML library (nlohmann, yaml-cpp), directly or through
another header. The compiler's own dependency list (-M) of each file is the check, so
an include through any chain of headers is found."""
import concurrent.futures
import os
import re
import subprocess
import sys
import tempfile
import unittest

SOURCE = os.environ.get("TSM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
LIB = os.path.join(SOURCE, "lib")
CXX = os.environ.get("TSM_CXX", "c++")
INCLUDES = [d for d in os.environ.get("TSM_INCLUDES", "/usr/include/eigen3").split(";") if d]
FORMAT_LIBRARIES = ("nlohmann/", "yaml-cpp/")



def format_layers():
    """The layers that may use a format library (TSM_FORMAT_LAYERS)."""
    with open(os.path.join(LIB, "tsm", "CMakeLists.txt")) as f:
        return re.search(r"set\(TSM_FORMAT_LAYERS ([^)]*)\)", f.read()).group(1).split()


def core_files(lib=LIB, allowed=None):
    """The headers and sources of every layer but the format layers."""
    allowed = format_layers() if allowed is None else allowed
    out = []
    for folder in sorted(os.listdir(os.path.join(lib, "tsm"))):
        path = os.path.join(lib, "tsm", folder)
        if os.path.isdir(path) and folder not in allowed:
            out += [f"tsm/{folder}/{n}" for n in sorted(os.listdir(path)) if n.endswith((".hpp", ".cpp"))]
    return out


def format_includes(file, lib=LIB):
    """The format libraries' headers `file` brings in (the compiler's -M list)."""
    command = [CXX, "-std=c++17", "-M", "-x", "c++", "-", "-I", lib] + [f"-I{d}" for d in INCLUDES]
    # A source is read as it is (its own folder first, as the compiler does).
    command += ["-I", os.path.dirname(os.path.join(lib, file))]
    run = subprocess.run(command, input=f'#include "{file}"\n', capture_output=True, text=True)
    if run.returncode != 0:
        raise AssertionError(f"{file} does not compile on its own:\n{run.stderr}")
    deps = run.stdout.replace("\\\n", " ").split()
    return sorted({d for d in deps if any(f in d for f in FORMAT_LIBRARIES)})


def offenders(lib=LIB, allowed=None):
    found = []
    todo = core_files(lib, allowed)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        for file, libs in zip(todo, pool.map(lambda h: format_includes(h, lib), todo)):
            if libs:
                found.append(f"lib/{file} brings in {libs[0]} ({len(libs)} headers of a format library); "
                             "the core knows no file format: read and write it in formats/")
    return found


class Formats(unittest.TestCase):
    maxDiff = None

    def test_the_core_headers_bring_in_no_format_library(self):
        self.assertEqual(offenders(), [])

    def test_the_format_layers_are_layers_above_the_core(self):
        with open(os.path.join(LIB, "tsm", "CMakeLists.txt")) as f:
            order = re.search(r"set\(TSM_LAYERS ([^)]*)\)", f.read()).group(1).split()
        layers = format_layers()
        self.assertEqual(layers, order[-len(layers):], "the format layers come last, above every core layer")
        # And they do use a format library (the list names no folder for nothing).
        self.assertTrue(format_includes("tsm/formats/document.hpp"))

    def test_an_offender_is_found(self):
        # The check itself, on a made-up tree: a blender header that includes the JSON
        # library is reported, one that includes none is not.
        with tempfile.TemporaryDirectory() as lib:
            os.makedirs(os.path.join(lib, "tsm", "blend"))
            with open(os.path.join(lib, "tsm", "blend", "leaky.hpp"), "w") as f:
                f.write("#include <nlohmann/json.hpp>\n")
            with open(os.path.join(lib, "tsm", "blend", "clean.hpp"), "w") as f:
                f.write("#include <vector>\n")
            found = offenders(lib, [])
        self.assertEqual(len(found), 1, found)
        self.assertTrue(found[0].startswith("lib/tsm/blend/leaky.hpp brings in"), found[0])


if __name__ == "__main__":
    unittest.main(verbosity=2)
