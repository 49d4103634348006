# SPDX-License-Identifier: BSD-3-Clause
"""The paper experiment's Makefile end to end (without the plots): every step runs,
a rerun does nothing, and the table reports the segmentation at t = 3."""
import os
import re
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import BIN, SANITIZED, SOURCE  # noqa: E402


class PaperMakefile(unittest.TestCase):
    # Under the sanitizers: Make's behaviour is not theirs to check, and every tool and
    # the library code it runs are exercised there by the other suites (74 s of the
    # pass's 325 s; the three-sub-task task's segmentation by tests/segment).
    @unittest.skipIf(SANITIZED, "the paper experiment's Makefile end to end: not under the sanitizers")
    def test_pipeline(self):
        with tempfile.TemporaryDirectory(prefix="tsm-paper-") as out:
            make = ["make", "-f", os.path.join(SOURCE, "scripts", "paper.mk"), f"BIN={BIN}", f"OUT={out}", "PLOTS=0",
                    "HELD_OUT=8", "-j2"]
            first = subprocess.run(make, capture_output=True, text=True, timeout=600)
            self.assertEqual(first.returncode, 0, first.stdout + first.stderr)
            again = subprocess.run(make + ["-q"], capture_output=True, text=True, timeout=60)
            self.assertEqual(again.returncode, 0, "a rerun would do something: " + again.stdout)
            with open(os.path.join(out, "results.md")) as f:
                table = f.read()
            self.assertIn("## Segmentation", table)
            row = next(l for l in table.splitlines() if l.startswith("| b-10-refined"))
            # Setting b segments at the grid's 3.0; the boundary search may move it,
            # by at most 0.15 s (its 3.09 is not significantly better: 3.0 stays).
            found = re.search(r"\| (3(?:\.\d+)?) \| \{0,1,2,3,4,5\} \{6,7,8,9\} \|", row)
            self.assertIsNotNone(found, row)
            self.assertLessEqual(abs(float(found.group(1)) - 3.0), 0.15, row)
            self.assertIn("Held-out: 8 queries", table)


if __name__ == "__main__":
    unittest.main(verbosity=2)
