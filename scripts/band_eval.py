#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The predictive band's benchmark (docs/benchmarks.md, "Uncertainty"):

  band_eval.py --bin build/bin --out out/band [--lasa ../shared/data/lasa] [--seed 1]

For each task, tsm's defaults (metric-init, then metric-refine) blend every held-out
query with `blend --uncertainty`, and scikit-learn's GP (the benchmark's `gp`: ARD RBF
plus white noise on the trajectories in normalized time, scripts/generalize.py)
predicts with its predictive standard deviation (return_std). Both are scored on
the held-out demonstrations' samples, on 200 nodes of normalized time:

  coverage   the share of the samples within 1 sd (nominal 68.27 %) and 1.96 sd (95 %)
  sd / RMSE  the band's mean sd against the RMSE it describes
  IS95       the interval score at 95 % (Gneiting and Raftery 2007): the width
             u - l plus 2 / 0.05 times each miss beyond the interval, mean per sample

Tasks: noisy (40 demonstrations of a smooth function of the query with known noise:
an offset N(0, 0.05) per demonstration and N(0, 0.01) per sample; 200 held-out draws
of the same process; also scored is the ideal band, the known noise plus the blend's
own squared error against the noise-free truth at each node), three-phase (scripts/
generalize.py's task, white noise 0.01; 200 held-out draws with the same noise), the
simulated paper task, reach, obstacle-reach, pour and place (noise-free ground truth
from simulate-lwr truth; place's position rows as the others, its orientation as an
angle: task_place), and LASA leave-one-out (real handwriting: each demonstration held
out from its shape's other six; skipped when absent).

Then the extrapolation check on the paper task: 40 queries inside the demonstrations'
range and 200 outside it, at a distance delta beyond the box (the L-infinity excess
over the half-span, uniform in (0, 1]), each blended by `blend`: the share that warns,
by delta, and the band's width against delta. Writes OUT/band.md, OUT/width.tsv and
(with gnuplot) OUT/width.svg, the width against delta.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import generalize as g  # noqa: E402

Z95 = 1.959963984540054
NOISY_OFFSET, NOISY_SAMPLE = 0.05, 0.01


def noisy_truth(t, q):
    a, b = q
    return np.column_stack([(0.5 + a) * np.sin(np.pi * t / 2) + 0.3 * b * b * t,
                            np.cos(np.pi * t * (0.5 + 0.5 * a)) * (0.2 + b)])


def noisy_draw(t, q, rng):
    return noisy_truth(t, q) + rng.normal(0, NOISY_OFFSET, (1, 2)) + rng.normal(0, NOISY_SAMPLE, (t.size, 2))


def write_demos(folder, names, query_names, demos):
    entries = []
    for i, (q, t, y) in enumerate(demos):
        name = f"d{i:02d}"
        g.write_whole(os.path.join(folder, name + ".csv"), g.trajectory_csv(["t"] + names, t, y))
        entries.append({"id": name, "query": [float(x) for x in q], "trajectory": name + ".csv"})
    manifest = {"format": "tsm-dataset", "version": 1, "query_names": query_names, "demos": entries}
    g.write_whole(os.path.join(folder, "dataset.json"), json.dumps(manifest, indent=1) + "\n")
    return os.path.join(folder, "dataset.json")


def tsm_metric(bin_dir, dmps, work):
    return g.make_metric(bin_dir, "tsm", dmps, work)


def tsm_band(bin_dir, dmps, metric, q):
    """The blend and its band at q, on NODES of normalized time (dofs columns each)."""
    text = g.tool(bin_dir, ["blend", dmps, "--metric", metric, "--query", ",".join(repr(float(x)) for x in q),
                            "--uncertainty", "-q"])
    names, t, y = g.read_trajectory_text(text)
    half = y.shape[1] // 2
    return g.normalized(t, y[:, :half]), g.normalized(t, y[:, half:])


def gp_band(demos, queries):
    """sklearn's GP (generalize.py's `gp`) with its predictive sd, per query (NODES x dofs)."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    warnings.filterwarnings("ignore", category=ConvergenceWarning)
    x = np.array([d[0] for d in demos], dtype=float)
    dofs = demos[0][2].shape[1]
    outputs = np.array([g.normalized(d[1], d[2]).T.ravel() for d in demos])
    mean, scale = x.mean(axis=0), x.std(axis=0)
    scale[scale == 0] = 1
    xs, qs = (x - mean) / scale, (np.asarray(queries, dtype=float) - mean) / scale
    kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(x.shape[1]), (1e-2, 1e3)) + WhiteKernel(1e-4, (1e-10, 1e0))
    gp = GaussianProcessRegressor(kernel=kernel, normalize_y=True, n_restarts_optimizer=3, random_state=0)
    gp.fit(xs, outputs)
    m, sd = gp.predict(qs, return_std=True)
    sd = np.broadcast_to(sd.reshape(len(queries), -1), m.shape) if sd.ndim == 1 else sd
    return [(mk.reshape(dofs, g.NODES).T, sk.reshape(dofs, g.NODES).T) for mk, sk in zip(m, sd)]


def scores(pairs):
    """pairs: (truth, mean, sd) arrays on the same nodes. Coverage, sd / RMSE, IS95."""
    e = np.concatenate([(t - m).ravel() for t, m, _ in pairs])
    s = np.concatenate([np.broadcast_to(sd, t.shape).ravel() for t, _, sd in pairs])
    s = np.maximum(s, 1e-300)
    z = np.abs(e) / s
    width = 2 * Z95 * s
    miss = np.maximum(np.abs(e) - Z95 * s, 0)
    return {"cover68": float(np.mean(z <= 1)), "cover95": float(np.mean(z <= Z95)),
            "sd": float(np.mean(s)), "rmse": float(np.sqrt(np.mean(e ** 2))),
            "is95": float(np.mean(width + 2 / 0.05 * miss))}


def evaluate(bin_dir, work, names, query_names, demos, held, truth_of, ideal=None):
    """demos: (q, t, y); held: queries; truth_of(k): NODES x dofs. Returns rows by method."""
    manifest = write_demos(os.path.join(work, "demos"), names, query_names, demos)
    dmps = os.path.join(work, "dmps.json")
    g.tool(bin_dir, ["dmp-fit", manifest, "-o", dmps, "-q"])
    metric = tsm_metric(bin_dir, dmps, work)
    truths = [truth_of(k) for k in range(len(held))]
    tsm = [(tr, *tsm_band(bin_dir, dmps, metric, q)) for tr, q in zip(truths, held)]
    gp = [(tr, m, s) for tr, (m, s) in zip(truths, gp_band(demos, held))]
    out = {"tsm": scores(tsm), "gp": scores(gp)}
    if ideal:
        out["ideal"] = scores(ideal(tsm))
    return out


def task_noisy(bin_dir, work, seed):
    rng = np.random.RandomState(seed)
    t = np.round(np.arange(0, 2 + 1e-9, 0.02), 10)
    demos = [(q, t, noisy_draw(t, q, rng)) for q in rng.uniform(0, 1, (40, 2))]
    held = rng.uniform(0, 1, (200, 2))
    draws = [noisy_draw(t, q, rng) for q in held]
    clean = [g.normalized(t, noisy_truth(t, q)) for q in held]

    def ideal(tsm):
        # The known noise plus the blend's own squared error against the noise-free
        # truth, per node and DOF over the held-out queries: a calibrated Gaussian.
        own = np.mean([(m - c) ** 2 for (_, m, _), c in zip(tsm, clean)], axis=0)
        sd = np.sqrt(NOISY_OFFSET ** 2 + NOISY_SAMPLE ** 2 + own)
        return [(tr, m, sd) for tr, m, _ in tsm]

    return evaluate(bin_dir, work, ["y1", "y2"], ["a", "b"], demos, held,
                    lambda k: g.normalized(t, draws[k]), ideal)


def task_three_phase(bin_dir, work, seed):
    rng = np.random.RandomState(seed)
    t = np.round(np.arange(0, g.THREE_PHASE_DURATION + 1e-9, g.THREE_PHASE_STEP), 10)
    noisy = lambda q: (g.three_phase(t, q) + rng.normal(0, 0.01, t.size)).reshape(-1, 1)
    demos = [(q, t, noisy(q)) for q in rng.uniform(0, 1, (30, 3))]
    held = rng.uniform(0, 1, (200, 3))
    draws = [noisy(q) for q in held]
    return evaluate(bin_dir, work, ["y"], ["a", "b", "c"], demos, held, lambda k: g.normalized(t, draws[k]))


def sim_data(bin_dir, work, task, count, seed):
    """A simulated task's demonstrations (in work/sim), `count` held-out queries, and
    the truth at the k-th of them on NODES of normalized time."""
    folder = os.path.join(work, "sim")
    g.tool(bin_dir, ["simulate-lwr", "demos", task, "-o", folder, "-q"])
    d, loaded = g.load_demos(os.path.join(folder, "dataset.json"))
    qpath = os.path.join(work, "queries.csv")
    g.tool(bin_dir, ["simulate-lwr", "queries", task, "--count", str(count), "--seed", str(seed), "-o", qpath])
    _, held = g.read_queries(qpath)

    def truth(k):
        _, t, y = g.read_trajectory_text(
            g.tool(bin_dir, ["simulate-lwr", "truth", task, "--query", ",".join(repr(x) for x in held[k]), "-q"]))
        return g.normalized(t, y)

    return d, loaded, held, truth


def task_sim(bin_dir, work, task, count, seed):
    d, loaded, held, truth = sim_data(bin_dir, work, task, count, seed)
    names = loaded[0][3][1:]
    return evaluate(bin_dir, work, names, d["query_names"], [(x[0], x[1], x[2]) for x in loaded], held, truth)


# The orientation's band is one angle: a rotation-vector error with total variance
# sd^2 spread isotropically over 3 axes has 3 theta^2 / sd^2 ~ chi-square(3), so the
# 68.27 % and 95 % bands are sd times these (scipy.stats.chi2.ppf(p, 3) / 3, rooted).
ANGLE_68, ANGLE_95 = 1.0842417289303647, 1.61397314137619


def angle_scores(pairs):
    """pairs: (angle error, sd) arrays on the same nodes. Coverage of the 3-D bands, sd /
    RMSE, and the interval score of the 95 % upper bound u (u + (theta - u)+ / 0.05,
    proper for the 95 % quantile of a distance)."""
    e = np.concatenate([a.ravel() for a, _ in pairs])
    s = np.maximum(np.concatenate([b.ravel() for _, b in pairs]), 1e-300)
    u = ANGLE_95 * s
    return {"cover68": float(np.mean(e <= ANGLE_68 * s)), "cover95": float(np.mean(e <= u)),
            "sd": float(np.mean(s)), "rmse": float(np.sqrt(np.mean(e ** 2))),
            "is95": float(np.mean(u + np.maximum(e - u, 0) / 0.05))}


def geodesic(q, r):
    """The rotation angle between unit-quaternion rows of q and r (either sign)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    r = r / np.linalg.norm(r, axis=1, keepdims=True)
    return 2 * np.arccos(np.clip(np.abs(np.sum(q * r, axis=1)), 0, 1))


def task_place(bin_dir, work, count, seed):
    """The place task (x, y, z and the tool's quaternion): the positions scored as the
    other tasks, the orientation as an angle. The GP's orientation sd is its
    quaternion components' sd linearized at its mean: sd^2 = 4 sum_c s_c^2 (1 - m_c^2)
    over the unit mean m (the rotation vector of a small quaternion step is twice its
    part orthogonal to m)."""
    _, loaded, held, truth_of = sim_data(bin_dir, work, "place", count, seed)
    demos = [(x[0], x[1], x[2]) for x in loaded]
    dmps = os.path.join(work, "dmps.json")
    g.tool(bin_dir, ["dmp-fit", os.path.join(work, "sim", "dataset.json"), "-o", dmps, "-q"])
    metric = tsm_metric(bin_dir, dmps, work)
    position, orientation = {"tsm": [], "gp": []}, {"tsm": [], "gp": []}
    gp = gp_band(demos, held)
    for k, q in enumerate(held):
        truth = truth_of(k)
        text = g.tool(bin_dir, ["blend", dmps, "--metric", metric, "--query", ",".join(repr(float(x)) for x in q),
                                "--uncertainty", "-q"])
        _, bt, by = g.read_trajectory_text(text)
        blended = g.normalized(bt, by)  # x, y, z, qw, qx, qy, qz, then x_sd, y_sd, z_sd, tool_sd
        position["tsm"].append((truth[:, :3], blended[:, :3], blended[:, 7:10]))
        orientation["tsm"].append((geodesic(truth[:, 3:7], blended[:, 3:7]), blended[:, 10]))
        m, sd = gp[k]
        position["gp"].append((truth[:, :3], m[:, :3], sd[:, :3]))
        unit = m[:, 3:7] / np.linalg.norm(m[:, 3:7], axis=1, keepdims=True)
        angle_sd = 2 * np.sqrt(np.sum(sd[:, 3:7] ** 2 * (1 - unit ** 2), axis=1)) / np.linalg.norm(m[:, 3:7], axis=1)
        orientation["gp"].append((geodesic(truth[:, 3:7], m[:, 3:7]), angle_sd))
    return ({k: scores(v) for k, v in position.items()}, {k: angle_scores(v) for k, v in orientation.items()})


def task_lasa(bin_dir, work, lasa):
    pooled = {"tsm": [], "gp": []}
    for shape in sorted(os.listdir(lasa)):
        manifest = os.path.join(lasa, shape, "dataset.json")
        if not os.path.isfile(manifest):
            continue
        d, demos = g.load_demos(manifest)
        dmps = os.path.join(work, "lasa.dmps.json")
        g.tool(bin_dir, ["dmp-fit", manifest, "-o", dmps, "-q"])
        with open(dmps) as f:
            full = json.load(f)
        for i, (q, t, y, _) in enumerate(demos):
            fold = dict(full, demos=[x for k, x in enumerate(full["demos"]) if k != i])
            fold_path = os.path.join(work, "fold.dmps.json")
            with open(fold_path, "w") as f:
                json.dump(fold, f)
            metric = tsm_metric(bin_dir, fold_path, work)
            truth = g.normalized(t, y)
            m, s = tsm_band(bin_dir, fold_path, metric, q)
            diagonal = float(np.linalg.norm(y.max(axis=0) - y.min(axis=0)))
            pooled["tsm"].append((truth / diagonal, m / diagonal, s / diagonal))
            others = [(x[0], x[1], x[2]) for k, x in enumerate(demos) if k != i]
            gm, gs = gp_band(others, [q])[0]
            pooled["gp"].append((truth / diagonal, gm / diagonal, gs / diagonal))
    return {k: scores(v) for k, v in pooled.items()}


def extrapolation(bin_dir, work, seed):
    """The paper task: warnings and band width against the distance beyond the box."""
    task = "paper-synthetic"
    folder = os.path.join(work, "sim")
    g.tool(bin_dir, ["simulate-lwr", "demos", task, "-o", folder, "-q"])
    dmps = os.path.join(work, "dmps.json")
    g.tool(bin_dir, ["dmp-fit", os.path.join(folder, "dataset.json"), "-o", dmps, "-q"])
    metric = tsm_metric(bin_dir, dmps, work)
    d, loaded = g.load_demos(os.path.join(folder, "dataset.json"))
    x = np.array([l[0] for l in loaded], dtype=float)
    lo, hi = x.min(axis=0), x.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    rng = np.random.RandomState(seed)
    rows = []
    qpath = os.path.join(work, "queries.csv")
    g.tool(bin_dir, ["simulate-lwr", "queries", task, "--count", "40", "--seed", str(seed), "-o", qpath])
    _, inside = g.read_queries(qpath)
    points = [(0.0, np.asarray(q, dtype=float)) for q in inside]
    for _ in range(200):
        u = rng.uniform(-1, 1, x.shape[1])
        u /= np.abs(u).max()  # on the box's boundary (L-infinity unit)
        delta = rng.uniform(0, 1)
        points.append((delta, centre + (1 + delta) * half * u))
    for delta, q in points:
        r = subprocess.run([os.path.join(bin_dir, "blend"), dmps, "--metric", metric, "--query",
                            ",".join(repr(float(v)) for v in q), "--uncertainty", "-q"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            raise SystemExit(r.stderr)
        warned = "blend: warning: extrapolation:" in r.stderr
        _, t, y = g.read_trajectory_text(r.stdout)
        half_cols = y.shape[1] // 2
        rows.append((delta, warned, float(np.mean(y[:, half_cols:]))))
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--lasa", default="")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--tasks", default="noisy,three-phase,paper,reach,obstacle-reach,pour,place,lasa,extrapolation")
    a = p.parse_args()
    wanted = a.tasks.split(",")
    results = {}
    with tempfile.TemporaryDirectory() as work:
        def sub(name):
            path = os.path.join(work, name)
            os.makedirs(path, exist_ok=True)
            return path
        if "noisy" in wanted:
            results["noisy"] = task_noisy(a.bin, sub("noisy"), a.seed)
        if "three-phase" in wanted:
            results["three-phase"] = task_three_phase(a.bin, sub("three"), a.seed)
        if "paper" in wanted:
            results["paper"] = task_sim(a.bin, sub("paper"), "paper-synthetic", 40, a.seed)
        if "reach" in wanted:
            results["reach"] = task_sim(a.bin, sub("reach"), "reach", 20, a.seed)
        if "obstacle-reach" in wanted:
            results["obstacle-reach"] = task_sim(a.bin, sub("obstacle"), "obstacle-reach", 20, a.seed)
        if "pour" in wanted:
            results["pour"] = task_sim(a.bin, sub("pour"), "pour", 20, a.seed)
        if "place" in wanted:
            results["place position"], results["place orientation (rad)"] = task_place(a.bin, sub("place"), 20, a.seed)
        if "lasa" in wanted and a.lasa and os.path.isdir(a.lasa):
            results["lasa"] = task_lasa(a.bin, sub("lasa"), a.lasa)
        extra = extrapolation(a.bin, sub("extrapolation"), a.seed) if "extrapolation" in wanted else []
    lines = ["| task | method | within 1 sd (68.3 %) | within 1.96 sd (95 %) | mean sd | RMSE | IS95 |",
             "|---|---|---|---|---|---|---|"]
    for task, by in results.items():
        for method, s in by.items():
            lines.append(f"| {task} | {method} | {100 * s['cover68']:.1f} % | {100 * s['cover95']:.1f} % | "
                         f"{s['sd']:.4g} | {s['rmse']:.4g} | {s['is95']:.4g} |")
    if extra:
        inside = [w for d, w, _ in extra if d == 0]
        lines += ["", f"Extrapolation (paper task): warned at {sum(inside)} of {len(inside)} inside queries.", "",
                  "| delta beyond the box | queries | warned | mean band sd |", "|---|---|---|---|"]
        edges = [0, 0.2, 0.4, 0.6, 0.8, 1.0]
        for lo_, hi_ in zip(edges[:-1], edges[1:]):
            sel = [(w, s) for d, w, s in extra if lo_ < d <= hi_]
            if sel:
                lines.append(f"| ({lo_}, {hi_}] | {len(sel)} | {100 * np.mean([w for w, _ in sel]):.0f} % | "
                             f"{np.mean([s for _, s in sel]):.4g} |")
        g.write_whole(os.path.join(a.out, "width.tsv"),
                      "delta\twarned\tsd\n" + "".join(f"{d:.6g}\t{int(w)}\t{s:.6g}\n" for d, w, s in extra))
        if shutil.which("gnuplot"):  # the picture of width.tsv (written whole: a temporary, then renamed)
            svg = os.path.join(a.out, "width.svg")
            subprocess.run(["gnuplot", "-e", f"data='{os.path.join(a.out, 'width.tsv')}'; output='{svg}.tmp'",
                            os.path.join(os.path.dirname(os.path.abspath(__file__)), "plots", "band-width.gp")],
                           check=True)
            os.replace(svg + ".tmp", svg)
    g.write_whole(os.path.join(a.out, "band.md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
