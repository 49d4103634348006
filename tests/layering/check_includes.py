#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The library's layering in words: every `#include "tsm/LAYER/..."` in lib/tsm/FOLDER/
names FOLDER itself or a layer below it, in the order lib/tsm/CMakeLists.txt declares
(TSM_LAYER_*). The build enforces the same rule (each layer compiles against an
include tree of only the layers it may see); this test says which line breaks it."""
import os
import re
import sys
import unittest

SOURCE = os.environ.get("TSM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
LIB = os.path.join(SOURCE, "lib", "tsm")


def declared_layers():
    with open(os.path.join(LIB, "CMakeLists.txt")) as f:
        text = f.read()
    order = re.search(r"set\(TSM_LAYERS ([^)]*)\)", text).group(1).split()
    below = {}
    for name, deps in re.findall(r"set\(TSM_LAYER_(\w+) ([^)]*)\)", text):
        below[name] = [d for d in deps.replace('""', "").split()]
    return order, below


def violations(order, below, lib=LIB):
    found = []
    include = re.compile(r'^\s*#\s*include\s*"tsm/([^/"]+)/')
    for layer in order:
        folder = os.path.join(lib, layer)
        for name in sorted(os.listdir(folder)):
            path = os.path.join(folder, name)
            with open(path, encoding="utf-8") as f:
                for number, line in enumerate(f, 1):
                    m = include.match(line)
                    if m and m.group(1) != layer and m.group(1) not in below[layer]:
                        found.append(f"lib/tsm/{layer}/{name}:{number}: {layer} includes {m.group(1)}, "
                                     f"which is not below it (it may include: {', '.join(below[layer]) or 'nothing'})")
    return found


class Layering(unittest.TestCase):
    def test_every_include_runs_down_the_layers(self):
        order, below = declared_layers()
        self.assertEqual(violations(order, below), [])

    def test_the_declared_order_is_a_closed_hierarchy(self):
        order, below = declared_layers()
        self.assertEqual(sorted(order), sorted(below))
        # Every folder of lib/tsm/ is a layer, and no source sits outside one.
        folders = sorted(n for n in os.listdir(LIB) if os.path.isdir(os.path.join(LIB, n)))
        self.assertEqual(folders, sorted(order))
        self.assertEqual([n for n in os.listdir(LIB) if os.path.isfile(os.path.join(LIB, n))], ["CMakeLists.txt"])
        for layer in order:
            for dep in below[layer]:
                # Below it in the order, and what it may see is all this layer sees (closed).
                self.assertLess(order.index(dep), order.index(layer), (layer, dep))
                self.assertTrue(set(below[dep]) <= set(below[layer]), (layer, dep))

    def test_a_violation_is_found(self):
        # The check itself, on a made-up tree: metric including formats is reported with
        # its line, dmp including base is not.
        import tempfile
        order, below = declared_layers()
        with tempfile.TemporaryDirectory() as lib:
            for layer in order:
                os.makedirs(os.path.join(lib, layer))
            with open(os.path.join(lib, "metric", "up.cpp"), "w") as f:
                f.write('#include "tsm/metric/metric.hpp"\n#include "tsm/formats/document.hpp"\n')
            with open(os.path.join(lib, "dmp", "down.cpp"), "w") as f:
                f.write('#include "tsm/base/text.hpp"\n')
            found = violations(order, below, lib)
        self.assertEqual(len(found), 1, found)
        self.assertTrue(found[0].startswith("lib/tsm/metric/up.cpp:2: metric includes formats"), found[0])


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--list":
        order, below = declared_layers()
        for layer in order:
            print(f"{layer}: {' '.join(below[layer]) or '-'}")
        sys.exit(0)
    unittest.main(verbosity=2)
