#!/usr/bin/env python3
"""Golden files of the paper pipeline: demonstrations -> dmp-fit -> metric-init
(pieces at 1, 2.5, 4) -> metric-refine (lbfgs, loo) -> segment -> blend at
(6, 2.5). Each output is compared with tests/golden/paper/: the same structure,
strings and integers exactly, and every real number to 1e-9 relative (so that a
sanitizer or debug build, which may round differently, passes too).

    pipeline.py            compare (a test)
    pipeline.py --update   regenerate the golden files after an intended change
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("TSM_SOURCE_DIR", os.path.join(HERE, "..", ".."))
BIN = os.environ.get("TSM_BIN", os.path.join(SOURCE, "build", "bin"))
GOLDEN = os.path.join(HERE, "paper")
OUTPUTS = ["dataset.json", "dmps.json", "metric.json", "refined.json", "segments.json", "blend.csv", "weights.csv"]


def tool(*args):
    subprocess.run([os.path.join(BIN, args[0]), *args[1:]], check=True, capture_output=True)


def produce(d):
    task = os.path.join(SOURCE, "data", "tasks", "paper-synthetic.yaml")
    tool("simulate-lwr", "demos", task, "-o", os.path.join(d, "demos"))
    shutil.copy(os.path.join(d, "demos", "dataset.json"), os.path.join(d, "dataset.json"))
    j = lambda n: os.path.join(d, n)
    tool("dmp-fit", j("demos/dataset.json"), "-o", j("dmps.json"), "-q")
    tool("metric-init", j("dmps.json"), "-o", j("metric.json"), "--times", "1,2.5,4", "-q")
    tool("metric-refine", j("dmps.json"), "--metric", j("metric.json"), "-o", j("refined.json"), "-q")
    tool("segment", j("dmps.json"), "--metric", j("refined.json"), "-o", j("segments.json"), "-q")
    tool("blend", j("dmps.json"), "--metric", j("segments.json"), "--query", "6,2.5", "-o", j("blend.csv"),
         "--weights-out", j("weights.csv"), "-q")


def close(a, b, where, errors):
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or a is None:
        if a != b:
            errors.append(f"{where}: {a!r} != {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12):
            errors.append(f"{where}: {a!r} != {b!r}")
    elif isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            errors.append(f"{where}: keys {list(a)} != {list(b)}")
        else:
            for k in a:
                close(a[k], b[k], f"{where}.{k}", errors)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            errors.append(f"{where}: length {len(a)} != {len(b)}")
        else:
            for i, (x, y) in enumerate(zip(a, b)):
                close(x, y, f"{where}[{i}]", errors)
    else:
        errors.append(f"{where}: {type(a).__name__} != {type(b).__name__}")


def load(path):
    if path.endswith(".json"):
        with open(path) as f:
            return json.load(f)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return [rows[0]] + [[float(x) for x in r] for r in rows[1:]]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--update", action="store_true")
    a = p.parse_args()
    with tempfile.TemporaryDirectory(prefix="tsm-golden-") as d:
        produce(d)
        if a.update:
            os.makedirs(GOLDEN, exist_ok=True)
            for name in OUTPUTS:
                shutil.copy(os.path.join(d, name), os.path.join(GOLDEN, name))
            print(f"updated {len(OUTPUTS)} golden files in {GOLDEN}")
            return 0
        failed = 0
        for name in OUTPUTS:
            errors = []
            close(load(os.path.join(d, name)), load(os.path.join(GOLDEN, name)), name, errors)
            failed += bool(errors)
            print(f"{name}: {'ok' if not errors else f'{len(errors)} differences'}")
            for e in errors[:5]:
                print("  " + e)
        print(f"golden files: {len(OUTPUTS) - failed} match, {failed} differ "
              "(after an intended change: tests/golden/pipeline.py --update)")
        return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
