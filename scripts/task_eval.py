#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The robot tasks' evaluation: for each task, demonstrations on its grid, DMPs, the
MDS metric, a nearest-demonstration metric (bandwidth 1e9) and a metric refined with
the task's own cost on training queries; then each metric's blend at held-out
queries executed by `simulate-lwr run`. Prints a Markdown table of success rate and
mean cost, and the pour with the target cup moved mid-pour.

    scripts/task_eval.py --bin build/bin --out out/tasks
"""
import argparse
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def tool(bin_dir, *args, stdin=None):
    return subprocess.run([os.path.join(bin_dir, args[0]), *args[1:]], input=stdin, capture_output=True,
                          text=True, check=True).stdout


def queries(path):
    with open(path, newline="") as f:
        return [",".join(r) for r in list(csv.reader(f))[1:]]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    p.add_argument("--out", default=os.path.join(ROOT, "out", "tasks"))
    p.add_argument("--held-out", type=int, default=20)
    p.add_argument("--train", type=int, default=10)
    p.add_argument("--iterations", type=int, default=20)
    a = p.parse_args()
    b = a.bin
    print("| task | metric | success | mean cost |")
    print("| --- | --- | --- | --- |")
    for task in ("reach", "obstacle-reach", "pour"):
        spec = os.path.join(ROOT, "data", "tasks", task + ".yaml")
        d = os.path.join(a.out, task)
        os.makedirs(d, exist_ok=True)
        tool(b, "simulate-lwr", "demos", spec, "-o", os.path.join(d, "demos"), "--seed", "1")
        dmps = os.path.join(d, "dmps.json")
        tool(b, "dmp-fit", os.path.join(d, "demos", "dataset.json"), "-o", dmps, "-q")
        tool(b, "simulate-lwr", "queries", spec, "--count", str(a.held_out), "--seed", "5", "-o", os.path.join(d, "held-out.csv"))
        tool(b, "simulate-lwr", "queries", spec, "--count", str(a.train), "--seed", "6", "-o", os.path.join(d, "train.csv"))
        metrics = {"MDS": os.path.join(d, "mds.json"), "nearest demonstration": os.path.join(d, "nearest.json"),
                   "refined (task cost)": os.path.join(d, "refined.json")}
        tool(b, "metric-init", dmps, "-o", metrics["MDS"], "-q")
        tool(b, "metric-init", dmps, "-o", metrics["nearest demonstration"], "--alpha", "1e9", "-q")
        tool(b, "metric-refine", dmps, "--metric", metrics["MDS"], "-o", metrics["refined (task cost)"], "--cost", "task",
             "--task", spec, "--queries", os.path.join(d, "train.csv"), "--iterations", str(a.iterations), "--seed", "1", "-q")
        for name, metric in metrics.items():
            results = []
            for q in queries(os.path.join(d, "held-out.csv")):
                blend = tool(b, "blend", dmps, "--metric", metric, "--query", q, "-q")
                results.append(json.loads(tool(b, "simulate-lwr", "run", spec, "-", "--query", q, stdin=blend)))
            ok = sum(r["success"] for r in results)
            cost = sum(r["cost"] for r in results) / len(results)
            print(f"| {task} | {name} | {ok}/{len(results)} | {cost:.4f} |")
        if task == "pour":
            schedule = os.path.join(d, "cup-moves.csv")
            with open(schedule, "w") as f:
                f.write("t,x,y\n0,0.52,-0.05\n3.2,0.6,0.07\n")
            print()
            print("Pour, target cup moved at 3.2 s from (0.52, -0.05) to (0.60, 0.07), MDS metric:")
            print()
            print("| blend | spilled | poured |")
            print("| --- | --- | --- |")
            for name, args in (("not adapted (--query)", ["--query", "0.52,-0.05"]),
                               ("--schedule, default rate", ["--schedule", schedule]),
                               ("--schedule --alpha-s 10", ["--schedule", schedule, "--alpha-s", "10"])):
                blend = tool(b, "blend", dmps, "--metric", metrics["MDS"], *args, "-q")
                m = json.loads(tool(b, "simulate-lwr", "run", spec, "-", "--query", "0.52,-0.05", "--schedule", schedule,
                                    stdin=blend))["measures"]
                print(f"| {name} | {m['spilled_fraction']:.4f} | {m['poured_fraction']:.4f} |")


if __name__ == "__main__":
    sys.exit(main())
