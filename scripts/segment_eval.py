#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Where segment puts its boundaries, on tasks with sub-tasks and on tasks without.

  segment_eval.py --bin build/bin --out /tmp/seg [--segment-args "--widest-gap"] [--lasa DIR]

Each dataset goes through the pipeline a new user runs: dmp-fit, metric-init --pieces 10
(the paper task also from pieces at 1, 2.5 and 4), metric-refine, then segment with its
defaults or the arguments given. Prints one row per dataset: the boundaries, the pieces
metric-init flagged as meaningless, and what the task's truth is.

Datasets (all generated here, except LASA, which is read from --lasa when there):
  paper            simulate-lwr's paper task (15 demonstrations, 501 samples on [0, 5])
  paper-100hz      the same 15 functions sampled at 100 Hz, t = 0, 0.01, ..., 4.99
  paper-times      the paper task from pieces at 1, 2.5 and 4 (one boundary in (2.5, 4))
  three-phase      scripts/generalize.py's three sub-tasks (changes at 2 and 4)
  obstacle-reach   simulate-lwr's obstacle-reach (a pass over the obstacle, then a reach)
  joints7          structure-free: simulate-lwr's reach executed, its 7 joint angles
  structure-free   structure-free: y_d(t) = g(a, b) f_d(t), the segment tests' set
  lasa/NAME        structure-free: one LASA handwriting shape (7 demonstrations)
"""
import argparse
import json
import os
import shlex
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(*args):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"segment_eval: {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def write_set(folder, query_names, demos, dof_names):
    """demos: (id, query list, t array, y array (samples x dofs))."""
    os.makedirs(folder, exist_ok=True)
    manifest = {"format": "tsm-dataset", "version": 1, "query_names": query_names, "demos": []}
    for ident, query, t, y in demos:
        path = os.path.join(folder, ident + ".csv")
        with open(path, "w") as f:
            f.write(",".join(["t"] + dof_names) + "\n")
            for k in range(len(t)):
                f.write(",".join(repr(float(v)) for v in [t[k]] + list(y[k])) + "\n")
        manifest["demos"].append({"id": ident, "query": query, "trajectory": ident + ".csv"})
    with open(os.path.join(folder, "dataset.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    return os.path.join(folder, "dataset.json")


def paper_100hz(folder):
    t = np.arange(500) * 0.01
    demos = []
    for h in [3, 5, 7, 9, 11]:
        for v in [1, 2, 3]:
            y = h * np.exp(-(t - 1) ** 2 / 1.2) + np.where(t > 3, 0.1 * h * v * (t - 3), 0)
            demos.append((f"h{h}-v{v}", [h, v], t, y[:, None]))
    return write_set(folder, ["h", "v"], demos, ["y"])


def structure_free(folder):
    t = np.linspace(0, 4, 201)
    s = t / 4
    demos = []
    for i in range(16):
        a, b = 0.2 * (i % 4) + 0.013 * i, 0.25 * (i // 4) - 0.01 * (i % 3)
        g = 1 + a + 0.5 * b + 0.4 * a * b
        y = np.stack([g * np.sin(np.pi * s) * (1 + s), g * (1 - np.cos(2 * np.pi * s))], axis=1)
        demos.append((f"d{i}", [a, b], t, y))
    return write_set(folder, ["a", "b"], demos, ["x", "y"])


def joints7(b, folder):
    task = os.path.join(ROOT, "data", "tasks", "reach.yaml")
    cart = os.path.join(folder, "cartesian")
    run(b("simulate-lwr"), "demos", task, "-o", cart)
    with open(os.path.join(cart, "dataset.json")) as f:
        manifest = json.load(f)
    demos = []
    for d in manifest["demos"]:
        joints = os.path.join(folder, d["id"] + ".joints.csv")
        run(b("simulate-lwr"), "run", task, os.path.join(cart, d["trajectory"]), "--query",
            ",".join(repr(float(q)) for q in d["query"]), "--joints", joints, "-o", os.devnull)
        data = np.loadtxt(joints, delimiter=",", skiprows=1)
        demos.append((d["id"], d["query"], data[:, 0], data[:, 1:]))
    return write_set(folder, manifest["query_names"], demos, [f"q{j}" for j in range(1, 8)])


def pipeline(b, dataset, folder, segment_args, times=None):
    dmps = os.path.join(folder, "dmps.json")
    run(b("dmp-fit"), dataset, "-o", dmps, "-q")
    m0, m1, s = (os.path.join(folder, n) for n in ("m0.json", "m1.json", "s.json"))
    init = ["--times", times] if times else ["--pieces", "10"]
    run(b("metric-init"), dmps, *init, "-o", m0, "-q")
    run(b("metric-refine"), dmps, "--metric", m0, "-o", m1, "-q")
    r = run(b("segment"), dmps, "--metric", m1, "-o", s, *segment_args)
    with open(s) as f:
        record = json.load(f)["record"]
    flagged = record.get("meaningless_pieces", [])
    return record["boundaries"], flagged, r.stderr


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--bin", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--segment-args", default="", help="arguments for segment (default: none, its defaults)")
    p.add_argument("--lasa", default=os.path.join(ROOT, "..", "shared", "data", "lasa"))
    p.add_argument("--only", default="", help="comma-separated dataset names (default: all)")
    p.add_argument("--verbose", action="store_true", help="print segment's reports")
    a = p.parse_args()
    b = lambda tool: os.path.join(a.bin, tool)
    seg = shlex.split(a.segment_args)
    out = a.out
    sets = {}
    sets["paper"] = lambda f: (run(b("simulate-lwr"), "demos", os.path.join(ROOT, "data", "tasks", "paper-synthetic.yaml"),
                                   "-o", os.path.join(f, "demos")), os.path.join(f, "demos", "dataset.json"))[1]
    sets["paper-100hz"] = lambda f: paper_100hz(os.path.join(f, "demos"))
    sets["paper-times"] = sets["paper"]
    sets["three-phase"] = lambda f: (run(sys.executable, os.path.join(ROOT, "scripts", "generalize.py"), "three-phase",
                                         "--out", f, "--seed", "1"), os.path.join(f, "demos", "dataset.json"))[1]
    sets["obstacle-reach"] = lambda f: (run(b("simulate-lwr"), "demos", os.path.join(ROOT, "data", "tasks", "obstacle-reach.yaml"),
                                            "-o", os.path.join(f, "demos")), os.path.join(f, "demos", "dataset.json"))[1]
    sets["joints7"] = lambda f: joints7(b, os.path.join(f, "demos"))
    sets["structure-free"] = lambda f: structure_free(os.path.join(f, "demos"))
    if os.path.isdir(a.lasa):
        for name in sorted(os.listdir(a.lasa)):
            if os.path.isfile(os.path.join(a.lasa, name, "dataset.json")):
                sets["lasa/" + name] = lambda f, name=name: os.path.join(a.lasa, name, "dataset.json")
    only = set(filter(None, a.only.split(",")))
    for name, make in sets.items():
        if only and name not in only and not (name.startswith("lasa/") and "lasa" in only):
            continue
        folder = os.path.join(out, name)
        os.makedirs(folder, exist_ok=True)
        dataset = make(folder)
        boundaries, flagged, report = pipeline(b, dataset, folder, seg, "1,2.5,4" if name == "paper-times" else None)
        print(f"{name}\t{len(boundaries) + 1}\t{' '.join(f'{x:.3g}' for x in boundaries) or '-'}\t"
              f"{' '.join(map(str, flagged)) or '-'}", flush=True)
        if a.verbose:
            print(report, file=sys.stderr)


if __name__ == "__main__":
    main()
