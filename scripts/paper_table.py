#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The results table of the paper experiment (scripts/paper.mk), in Markdown."""
import argparse
import csv
import glob
import json
import math
import os
import re
import statistics
import tempfile

PAPER = {  # Hangl, Ugur, Piater, section IV: the refined metrics, M[0][0] = 1 form
    "M_1.0": [[1, 0.9589], [0.9589, 0.9449]],
    "M_2.5": [[1, 0.9051], [0.9051, 0.8893]],
    "M_4.0": [[1, 0.7364], [0.7364, 4.1484]],
}


def load(out, name):
    with open(os.path.join(out, name + ".json")) as f:
        return json.load(f)


def paper_form(m):
    return [[x / m[0][0] for x in row] for row in m] if m[0][0] > 0 else m


def fmt_matrix(m):
    return "((" + "), (".join(", ".join(f"{x:.4f}" for x in row) for row in m) + "))"


def frobenius(a, b):
    return math.sqrt(sum((x - y) ** 2 for ra, rb in zip(a, b) for x, y in zip(ra, rb)))


def scores(out, name):
    with open(os.path.join(out, "eval", name + ".csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    test = rows[0]
    held = rows[1:]
    mean = lambda key: statistics.fmean(float(r[key]) for r in held)
    return (float(test["rmse_t_le_3"]), float(test["rmse_t_gt_3"]), mean("rmse_t_le_3"), mean("rmse_t_gt_3"),
            len(held))


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--out", required=True)
    p.add_argument("-o", "--output", required=True)
    a = p.parse_args()
    out = a.out
    lines = ["# The paper's simulated experiment, reproduced by tsm", ""]

    lines += ["## Metrics at t = 1, 2.5, 4 (M / M[0][0], the paper's form)", "",
              "| piece | paper (refined) | a: MDS | a: refined (PoWER, truth at (6, 2.5)) | b: MDS | b: refined (L-BFGS, loo) |",
              "| --- | --- | --- | --- | --- | --- |"]
    pieces = {k: load(out, k)["pieces"] for k in ("a-3-init", "a-3-refined", "b-3-init", "b-3-refined")}
    for i, name in enumerate(PAPER):
        cells = [fmt_matrix(paper_form(pieces[k][i]["M"])) for k in pieces]
        lines.append(f"| {name} | {fmt_matrix(PAPER[name])} | " + " | ".join(cells) + " |")
    lines.append("")

    lines += ["## Adjacent Frobenius distances (paper eq. 5)", "",
              "| metric | d(M_1.0, M_2.5) | d(M_2.5, M_4.0) | form |", "| --- | --- | --- | --- |"]
    p1 = list(PAPER.values())
    lines.append(f"| paper | {frobenius(p1[0], p1[1]):.4f} | {frobenius(p1[1], p1[2]):.4f} | M / M[0][0] |")
    for k in pieces:
        ms = [piece["M"] for piece in pieces[k]]
        pf = [paper_form(m) for m in ms]
        lines.append(f"| {k} | {frobenius(pf[0], pf[1]):.4f} | {frobenius(pf[1], pf[2]):.4f} | M / M[0][0] |")
        lines.append(f"| {k} | {frobenius(ms[0], ms[1]):.4f} | {frobenius(ms[1], ms[2]):.4f} | unit trace (what segment uses) |")
    lines.append("")

    lines += ["## Segmentation (`segment`; setting a with `--widest-gap`)", "",
              "| input | pieces in | adjacent distances (unit trace) | threshold | boundaries found | segments |",
              "| --- | --- | --- | --- | --- | --- |"]
    for k in ("a-3-segmented", "b-3-segmented", "b-10-segmented", "b-ext-segmented"):
        r = load(out, k)["record"]
        dist = ", ".join(f"{d:.3g}" for d in r["adjacent_distances"])
        bounds = ", ".join(f"{b:.3g}" for b in r["boundaries"]) or "none"
        segs = " ".join("{" + ",".join(map(str, s)) + "}" for s in r["segments"])
        lines.append(f"| {k.replace('-segmented', '-refined')} | {len(r['adjacent_distances']) + 1} | {dist} | "
                     f"{r['threshold']:.3g} ({r['threshold_rule']}) | {bounds} | {segs} |")
    lines.append("")

    lines += ["## Blend against the ground truth (RMSE)", "",
              "| setting | metric | (6, 2.5) t <= 3 | (6, 2.5) t > 3 | held-out mean t <= 3 | held-out mean t > 3 |",
              "| --- | --- | --- | --- | --- | --- |"]
    held = 0
    for k in ("a-1-init", "a-1-refined", "a-3-init", "a-3-refined", "a-3-segmented", "b-1-init", "b-1-refined",
              "b-3-init", "b-3-refined", "b-3-segmented", "b-10-refined", "b-10-segmented", "b-ext-refined",
              "b-ext-segmented", "c-1-init", "c-1-refined", "c-3-init", "c-3-refined"):
        s = scores(out, k)
        held = s[4]
        setting, pieces_name, stage = k.split("-")
        lines.append(f"| {setting} | {pieces_name} piece(s), {stage} | {s[0]:.4f} | {s[1]:.4f} | {s[2]:.4f} | {s[3]:.4f} |")
    lines += ["", f"Held-out: {held} queries drawn uniformly from h in [3, 11] x v in [1, 3] "
              "(`simulate-lwr queries`, fixed seed).", ""]

    lines += ["## Refinement algorithms on the leave-one-out cost (setting b)", "",
              "| pieces | algorithm | initial cost | final cost | cost evaluations | wall time |",
              "| --- | --- | --- | --- | --- | --- |"]
    pattern = re.compile(r"(\w+) on the loo cost: ([\d.e+-]+) -> ([\d.e+-]+) .*?, (\d+) cost evaluations, ([\d.]+) s")
    for path in sorted(glob.glob(os.path.join(out, "curves", "b-*.txt"))):
        with open(path) as f:
            m = pattern.search(f.read())
        if m:
            n = os.path.basename(path).split("-")[1]
            lines.append(f"| {n} | {m.group(1)} | {float(m.group(2)):.6g} | {float(m.group(3)):.6g} | {m.group(4)} | "
                         f"{float(m.group(5)) * 1000:.0f} ms |")
    lines.append("")
    folder = os.path.dirname(os.path.abspath(a.output))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".results.")
    with os.fdopen(fd, "w") as f:
        f.write("\n".join(lines))
    os.replace(tmp, a.output)


if __name__ == "__main__":
    main()
