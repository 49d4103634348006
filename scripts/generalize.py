#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The generalization benchmark's steps (scripts/generalize.mk runs them):

  three-phase  writes the three-sub-task task: 30 noisy demonstrations at random
               queries and 20 held-out queries (a dataset manifest and its CSVs)
  run          scores one method on one task: a CSV of one row per held-out query
  table        the method x task table, a paired bootstrap 95 % interval of tsm
               against the best peer on each task, and the data of the plot

Methods: tsm (the defaults: metric-init, then metric-refine), tsm-segmented
(metric-init --pieces 10, metric-refine, segment), nearest (nearest
neighbour), isotropic (Gaussian kernel, isotropic in standardized units, bandwidth
by leave-one-out), isotropic-ll (local-linear, the same), gp (scikit-learn's
GaussianProcessRegressor, ARD RBF kernel plus white noise, marginal-likelihood
hyperparameters, on the trajectories in normalized time, after Forte et al. 2012),
gp-windows (the same, one GP per tenth of the normalized time axis), and on LASA
tsm-unbound (the defaults with metric-init --no-bind). The methods run by
metric-init all take the query bindings it finds in the data: LASA's start point,
reach's and pour's targets (see lib/tsm/metric/bindings.hpp); the GPs regress the
trajectories as they are.

Every output is written whole or not at all (a temporary file renamed).
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

NODES = 200  # normalized-time samples the GP peers predict and LASA is scored on

C_METHODS = {
    "tsm": [["metric-init"], ["metric-refine"]],
    "tsm-segmented": [["metric-init", "--pieces", "10"], ["metric-refine"], ["segment"]],
    "nearest": [["metric-init", "--kernel", "gaussian", "--matrix", "standardized", "--alpha", "1e9"]],
    "isotropic": [["metric-init", "--kernel", "gaussian", "--matrix", "standardized"]],
    "isotropic-ll": [["metric-init", "--kernel", "local-linear", "--matrix", "standardized"]],
    # LASA only: the defaults without the query bindings metric-init finds (the start point).
    "tsm-unbound": [["metric-init", "--no-bind"], ["metric-refine"]],
}
METHODS = [m for m in C_METHODS if m != "tsm-unbound"] + ["gp", "gp-windows", "tsm-unbound"]
# The timed-phase task: tsm on registered sub-tasks (dmp-fit --segments, then the
# defaults), tsm and tsm-segmented without, the GP on normalized time and gp-dtw.
TIMED_METHODS = ["tsm-aligned", "tsm-chained", "tsm", "tsm-segmented", "gp", "gp-dtw"]


def write_whole(path, text):
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".gen.")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def csv_text(header, rows):
    lines = [",".join(header)] + [",".join(x if isinstance(x, str) else repr(float(x)) for x in r) for r in rows]
    return "\n".join(lines) + "\n"


def tool(bin_dir, args, stdin=None):
    p = subprocess.run([os.path.join(bin_dir, args[0]), *args[1:]], input=stdin, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"generalize: {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")
    return p.stdout


def read_trajectory(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:] if r])
    return names, data[:, 0], data[:, 1:]


def read_trajectory_text(text):
    rows = list(csv.reader(text.strip().split("\n")))
    data = np.array([[float(x) for x in r] for r in rows[1:] if r])
    return rows[0], data[:, 0], data[:, 1:]


def normalized(t, y, nodes=NODES):
    """The trajectory at `nodes` evenly spaced phases of its own duration."""
    s = (t - t[0]) / (t[-1] - t[0])
    grid = np.linspace(0, 1, nodes)
    return np.column_stack([np.interp(grid, s, y[:, d]) for d in range(y.shape[1])])


def read_queries(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:] if r]


# --- the three-sub-task task ------------------------------------------------------
# y(t), t in [0, 6] s, query (a, b, c) in [0, 1]^3; each third of the movement
# depends on one query variable only, nonlinearly:
#   lift   (0-2 s):  (0.5 + a) bump(t; 1)
#   wave   (2-4 s):  (0.3 + b) sin(pi (1 + b) (t - 2)) window(t; 2, 4)
#   place  (4-6 s): -(0.2 + c^2) bump(t; 5)
# bump(t; m) = exp(-(t - m)^2 / (2 0.35^2)); window = sin^2 over [2, 4]. Demonstrations
# carry white teaching noise of 0.01 on every sample.
THREE_PHASE_DURATION = 6.0
THREE_PHASE_STEP = 0.01


def three_phase(t, q):
    a, b, c = q
    bump = lambda m: np.exp(-((t - m) ** 2) / (2 * 0.35**2))
    window = np.where((t >= 2) & (t <= 4), np.sin(np.pi * (t - 2) / 2) ** 2, 0.0)
    return (0.5 + a) * bump(1) + (0.3 + b) * np.sin(np.pi * (1 + b) * (t - 2)) * window - (0.2 + c * c) * bump(5)


def cmd_three_phase(a):
    rng = np.random.RandomState(a.seed)
    t = np.round(np.arange(0, THREE_PHASE_DURATION + 1e-9, THREE_PHASE_STEP), 10)
    demos = []
    folder = os.path.join(a.out, "demos")
    for i in range(a.count):
        q = rng.uniform(0, 1, 3)
        y = three_phase(t, q) + rng.normal(0, a.noise, t.size)
        name = f"d{i:02d}"
        write_whole(os.path.join(folder, name + ".csv"), csv_text(["t", "y"], [[tk, yk] for tk, yk in zip(t, y)]))
        demos.append({"id": name, "query": [float(x) for x in q], "trajectory": name + ".csv"})
    held = rng.uniform(0, 1, (a.held_out, 3))
    write_whole(os.path.join(a.out, "queries.csv"), csv_text(["a", "b", "c"], held))
    manifest = {"format": "tsm-dataset", "version": 1, "query_names": ["a", "b", "c"], "demos": demos}
    write_whole(os.path.join(folder, "dataset.json"), json.dumps(manifest, indent=1) + "\n")


# --- the sub-tasks with timing that varies ----------------------------------------
# The three-sub-task shapes, each sub-task stretched to a duration of its own that
# depends on the query variable of its shape: lift d1 = 1.4 + 1.2 a, wave
# d2 = 1.4 + 1.2 b, place d3 = 1.4 + 1.2 c (so every demonstration changes sub-task at
# other times, from 0.2 to 0.5 of its run for the first change). With --cross the
# durations take the next variable instead (d1 from b, d2 from c, d3 from a):
#   y(t) = three_phase(tau(t), q),  tau piecewise linear through (0, 0), (d1, 2),
#   (d1 + d2, 4), (d1 + d2 + d3, 6).
# Sampled every 0.01 s, with the same teaching noise. The generator also writes the
# true sub-task boundaries as a segmentation file (segments.json), as a person who
# marked them would; truth.csv holds each held-out query's true boundaries.
TIMED_CROSS = False


def timed_durations(q):
    a, b, c = q
    return 1.4 + 1.2 * (np.array([b, c, a]) if TIMED_CROSS else np.array([a, b, c]))


def timed_phase(t, q):
    d = timed_durations(q)
    knots = np.concatenate([[0], np.cumsum(d)])
    return three_phase(np.interp(t, knots, [0, 2, 4, 6]), q)


def timed_grid(q):
    total = float(timed_durations(q).sum())
    return np.linspace(0, total, int(round(total / THREE_PHASE_STEP)) + 1)


def cmd_timed_phase(a):
    global TIMED_CROSS
    TIMED_CROSS = a.cross
    rng = np.random.RandomState(a.seed)
    demos, cuts = [], []
    folder = os.path.join(a.out, "demos")
    for i in range(a.count):
        q = rng.uniform(0, 1, 3)
        t = timed_grid(q)
        y = timed_phase(t, q) + rng.normal(0, a.noise, t.size)
        name = f"d{i:02d}"
        write_whole(os.path.join(folder, name + ".csv"), csv_text(["t", "y"], [[tk, yk] for tk, yk in zip(t, y)]))
        demos.append({"id": name, "query": [float(x) for x in q], "trajectory": name + ".csv"})
        cuts.append({"id": name, "boundaries": [float(x) for x in np.cumsum(timed_durations(q))[:2]], "labels": [0, 1, 2]})
    held = rng.uniform(0, 1, (a.held_out, 3))
    write_whole(os.path.join(a.out, "queries.csv"), csv_text(["a", "b", "c"], held))
    write_whole(os.path.join(a.out, "truth.csv"), csv_text(
        ["boundary1", "boundary2", "duration"], [np.cumsum(timed_durations(q)) for q in held]))
    write_whole(os.path.join(a.out, "timing.json"), json.dumps({"cross": a.cross}) + "\n")
    manifest = {"format": "tsm-dataset", "version": 1, "query_names": ["a", "b", "c"], "demos": demos}
    write_whole(os.path.join(folder, "dataset.json"), json.dumps(manifest, indent=1) + "\n")
    segmentation = {"format": "tsm-segmentation", "version": 1, "demos": cuts,
                    "record": {"made_by": "scripts/generalize.py timed-phase", "mode": "the generator's true boundaries"}}
    write_whole(os.path.join(a.out, "segments.json"), json.dumps(segmentation, indent=1) + "\n")


def dtw_path(a, b):
    """Dynamic time warping of the rows of a (n x f) onto those of b (m x f): the
    matched index pairs, with the steps (1, 0), (0, 1), (1, 1) and the squared
    Euclidean cost."""
    n, m = len(a), len(b)
    cost = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0
    for i in range(1, n + 1):
        row, prev = acc[i], acc[i - 1]
        for j in range(1, m + 1):
            row[j] = cost[i - 1, j - 1] + min(prev[j], row[j - 1], prev[j - 1])
    i, j, path = n, m, []
    while i > 0 and j > 0:
        path.append((i - 1, j - 1))
        k = int(np.argmin([acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1]]))
        i, j = (i - 1, j - 1) if k == 0 else (i - 1, j) if k == 1 else (i, j - 1)
    return path[::-1]


def gp_dtw_predict(demos, queries, reference_boundaries=None):
    """The GP on DTW-aligned time (after Forte et al. 2012): every demonstration is
    warped onto a reference (the medoid in normalized time) by DTW on its standardized
    positions and velocities; one GP regresses the aligned shapes and another the
    warps (each reference node's time in the demonstration) on the query. Returns
    (t, y) per query, and with reference_boundaries (seconds in the reference) the
    predicted boundary times."""
    shapes = np.array([normalized(d[1], d[2]) for d in demos])  # n x NODES x dofs
    n = len(demos)
    flat = shapes.reshape(n, -1)
    ref = int(np.argmin([np.sum((flat - f) ** 2) for f in flat]))
    feats = []
    for s in shapes:
        v = np.gradient(s, axis=0) * NODES
        feats.append(np.column_stack([s, v]))
    scale = np.concatenate(feats).std(axis=0)
    scale[scale == 0] = 1
    nodes = np.arange(NODES)
    aligned, times = [], []
    for (q, t, y), s, f in zip(demos, shapes, feats):
        path = np.array(dtw_path(f / scale, feats[ref] / scale))
        warp = np.array([path[path[:, 1] == j, 0].mean() for j in nodes])
        warp = np.maximum.accumulate(warp)
        aligned.append(np.column_stack([np.interp(warp, nodes, s[:, k]) for k in range(s.shape[1])]))
        times.append(t[0] + warp / (NODES - 1) * (t[-1] - t[0]))
    x = np.array([d[0] for d in demos])
    dofs = shapes.shape[2]
    shape_pred = gp_fit_predict(x, np.array([a_.T.ravel() for a_ in aligned]), queries, 1)
    time_pred = gp_fit_predict(x, np.array(times), queries, 1)
    out, ends = [], []
    ref_t = demos[ref][1]
    for sp, tp in zip(shape_pred, time_pred):
        tp = np.maximum.accumulate(tp)
        tp = tp + np.arange(NODES) * 1e-9  # strictly increasing for the CSV
        out.append((tp, sp.reshape(dofs, NODES).T))
        if reference_boundaries is not None:
            where = (np.asarray(reference_boundaries[ref]) / (ref_t[-1] - ref_t[0])) * (NODES - 1)
            ends.append(np.interp(where, nodes, tp) - tp[0])
    return out, ends


def split_at_boundaries(t, y, boundaries):
    """The trajectory cut at `boundaries` (seconds from its first sample) into one
    piece per sub-task, each from time 0; the state at a boundary (linear
    interpolation) ends one piece and starts the next."""
    edges = np.concatenate([[t[0]], t[0] + np.asarray(boundaries, float), [t[-1]]])
    tol = 1e-6 * float(np.median(np.diff(t)))
    pieces = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (t > lo + tol) & (t < hi - tol)
        tk = np.concatenate([[lo], t[inside], [hi]])
        yk = np.column_stack([np.interp(tk, t, y[:, d]) for d in range(y.shape[1])])
        pieces.append((tk - lo, yk))
    return pieces


def chained_predict(a, work, manifest, demos, cuts, queries):
    """One DMP set per sub-task, chained (the issue's second alternative to
    registration): every demonstration cut at its marked boundaries, each sub-task's
    pieces fitted (dmp-fit, with the basis functions per second of the whole
    demonstrations' fit in `a.dmps`: dmp-fit's own default count on the shorter pieces
    is about 4 times as dense and fits more of the noise) with their own metric
    (metric-init, metric-refine) and
    blended at the query with its duration (blend: the weighted mean of the pieces'
    durations). Consecutive sub-tasks are joined by eq. 3: sub-task k + 1 starts with
    the weights sub-task k ended with, w(t) = w_next + (w_end - w_next) exp(-alpha t),
    so the position does not jump; alpha is the blend's own rule, max(3 / T, 0.4 v / g),
    v the fastest demonstration speed within 0.1 s of the change and g the gap.
    Returns (t, y, boundaries) per query."""
    ids = [d["id"] for d in manifest["demos"]]
    with open(a.dmps) as f:
        whole_basis = len(json.load(f)["demos"][0]["weights"][0])
    split = [split_at_boundaries(t, y, cuts[i]) for i, (_, t, y, _) in zip(ids, demos)]
    names = demos[0][3]
    parts = []  # per sub-task: (dmps, metric, rollouts as (phase, y) per demo)
    for k in range(len(split[0])):
        folder = os.path.join(work, f"subtask{k}")
        entries = []
        for i, (q, _, _, _), pieces in zip(ids, demos, split):
            tk, yk = pieces[k]
            write_whole(os.path.join(folder, i + ".csv"), csv_text(names, [[x, *row] for x, row in zip(tk, yk)]))
            entries.append({"id": i, "query": q, "trajectory": i + ".csv"})
        sub = dict(manifest, demos=entries)
        write_whole(os.path.join(folder, "dataset.json"), json.dumps(sub, indent=1) + "\n")
        dmps = os.path.join(folder, "dmps.json")
        share = np.mean([p[k][0][-1] / sum(x[0][-1] for x in p) for p in split])
        basis = max(1, int(round(whole_basis * share)))
        tool(a.bin, ["dmp-fit", os.path.join(folder, "dataset.json"), "--basis", str(basis), "-o", dmps, "-q"])
        metric = None
        for j, step in enumerate(C_METHODS["tsm"]):
            out = os.path.join(folder, f"metric{j}.json")
            tool(a.bin, [step[0], dmps] + (["--metric", metric] if metric else []) + step[1:] + ["-o", out, "-q"])
            metric = out
        rollouts = []
        for i in ids:
            _, tr, yr = read_trajectory_text(tool(a.bin, ["dmp-rollout", dmps, "--demo", i]))
            rollouts.append(((tr - tr[0]) / (tr[-1] - tr[0]), yr))
        parts.append((dmps, metric, rollouts))
    results = []
    for q in queries:
        blends = []
        for dmps, metric, _ in parts:
            w_path = os.path.join(work, "weights.csv")
            text = tool(a.bin, ["blend", dmps, "--metric", metric, "--query", ",".join(repr(x) for x in q),
                                "--weights-out", w_path, "-q"])
            _, t, y = read_trajectory_text(text)
            _, _, w = read_trajectory_text(open(w_path).read())
            blends.append((t - t[0], y, w))
        total = sum(t[-1] for t, _, _ in blends)
        t_all, y_all, ends, offset = [blends[0][0]], [blends[0][1]], [], blends[0][0][-1]
        for k in range(1, len(blends)):
            t, y, w = blends[k]
            delta = blends[k - 1][2][-1] - w[0]
            s = t / t[-1]
            demo_y = np.array([np.column_stack([np.interp(s, ph, yr[:, d]) for d in range(yr.shape[1])])
                               for ph, yr in parts[k][2]])  # demos x samples x dofs
            shift = np.tensordot(delta, demo_y, axes=1)  # samples x dofs
            gap = np.abs(shift[0])
            near = t <= 0.1
            speed = np.abs(np.gradient(demo_y, t, axis=1))[:, near, :].max(axis=(0, 1))
            with np.errstate(divide="ignore"):
                rate = max(3 / total, float(np.min(np.where(gap > 0, 0.4 * speed / gap, np.inf))))
            if np.isfinite(rate):
                y = y + np.exp(-rate * t)[:, None] * shift
            ends.append(offset)
            t_all.append(offset + t[1:])
            y_all.append(y[1:])
            offset += t[-1]
        results.append((np.concatenate(t_all), np.vstack(y_all), ends))
    return results


def run_timed(a, work):
    """Scores one method on the timed-phase task: RMSE in time, RMSE in normalized time
    (the path, whatever the timing), and each boundary's timing error."""
    global TIMED_CROSS
    _, queries = read_queries(a.queries)
    with open(os.path.join(os.path.dirname(a.queries), "timing.json")) as f:
        TIMED_CROSS = json.load(f)["cross"]
    with open(os.path.join(os.path.dirname(a.queries), "truth.csv"), newline="") as f:
        truth = [[float(r["boundary1"]), float(r["boundary2"])] for r in csv.DictReader(f)]
    with open(a.segments) as f:
        cuts = {d["id"]: d["boundaries"] for d in json.load(f)["demos"]}
    d, demos = load_demos(a.manifest)
    ids = [x["id"] for x in d["demos"]]
    phases = np.mean([np.array(cuts[i]) / (x[1][-1] - x[1][0]) for i, x in zip(ids, demos)], axis=0)
    results = []  # (t, y, boundaries)
    if a.method in C_METHODS or a.method == "tsm-aligned":
        dmps = a.dmps
        steps = C_METHODS["tsm" if a.method == "tsm-aligned" else a.method]
        if a.method == "tsm-aligned":
            dmps = os.path.join(work, "aligned.dmps.json")
            tool(a.bin, ["dmp-fit", a.manifest, "--segments", a.segments, "-o", dmps, "-q"])
        metric = None
        for k, step in enumerate(steps):
            out = os.path.join(work, f"metric{k}.json")
            tool(a.bin, [step[0], dmps] + (["--metric", metric] if metric else []) + step[1:] + ["-o", out, "-q"])
            metric = out
        for q in queries:
            run = subprocess.run([os.path.join(a.bin, "blend"), dmps, "--metric", metric, "--query",
                                  ",".join(repr(x) for x in q)], capture_output=True, text=True, check=True)
            _, t, y = read_trajectory_text(run.stdout)
            ends = [line for line in run.stderr.splitlines() if line.startswith("blend: sub-tasks end at t = ")]
            if ends:
                b = [float(x) for x in ends[0].split("= ")[1].rstrip(" s").split(", ")][:2]
            else:
                b = list(phases * (t[-1] - t[0]))
            results.append((t, y, b))
    elif a.method == "tsm-chained":
        results = chained_predict(a, work, d, demos, cuts, queries)
    elif a.method == "gp-dtw":
        demos3 = [(x[0], x[1], x[2]) for x in demos]
        preds, ends = gp_dtw_predict(demos3, queries, [cuts[i] for i in ids])
        results = [(t, y, list(e)) for (t, y), e in zip(preds, ends)]
    else:
        for t, y in gp_predict(a.method, [(x[0], x[1], x[2]) for x in demos], queries):
            results.append((t, y, list(phases * (t[-1] - t[0]))))
    header = ["query", "rmse", "rmse_normalized", "boundary1_error", "boundary2_error"]
    rows = []
    for q, (t, y, b), tb in zip(queries, results, truth):
        tt = timed_grid(q)
        got = np.interp(tt, t - t[0], y[:, 0])
        rmse = float(np.sqrt(np.mean((got - timed_phase(tt, q)) ** 2)))
        shape = normalized(t, y)[:, 0] - normalized(tt, timed_phase(tt, q)[:, None])[:, 0]
        rows.append([";".join(repr(x) for x in q), rmse, float(np.sqrt(np.mean(shape ** 2))),
                     abs(b[0] - tb[0]), abs(b[1] - tb[1])])
    return header, rows


# --- the methods ------------------------------------------------------------------
def make_metric(bin_dir, method, dmps, work):
    """Runs the method's tools on the DMP set; returns the metric file."""
    metric = None
    for k, step in enumerate(C_METHODS[method]):
        out = os.path.join(work, f"metric{k}.json")
        args = [step[0], dmps] + (["--metric", metric] if metric else []) + step[1:] + ["-o", out, "-q"]
        tool(bin_dir, args)
        metric = out
    return metric


def c_predict(bin_dir, method, dmps, queries, work):
    """The method's blend at each query, as the trajectory CSV text `blend --query`
    writes, from one `blend --queries` (the same trajectories)."""
    metric = make_metric(bin_dir, method, dmps, work)
    with open(dmps) as f:
        names = json.load(f)["query_names"]
    listed = os.path.join(work, "queries.csv")
    with open(listed, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        w.writerows([repr(x) for x in q] for q in queries)
    lines = tool(bin_dir, ["blend", dmps, "--metric", metric, "--queries", listed, "-q"]).splitlines()
    texts = [[lines[0].split(",", 1)[1]] for _ in queries]
    for line in lines[1:]:
        index, row = line.split(",", 1)
        texts[int(index)].append(row)
    return ["\n".join(t) + "\n" for t in texts]


def gp_fit_predict(x, outputs, queries, windows):
    """GP regression of `outputs` (n x m) on `x` (n x q) at `queries`, with the
    columns cut into `windows` groups (each its own GP); scikit-learn."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    warnings.filterwarnings("ignore", category=ConvergenceWarning)  # a length scale at its bound: a variable that does not matter
    mean, scale = x.mean(axis=0), x.std(axis=0)
    scale[scale == 0] = 1
    xs, qs = (x - mean) / scale, (np.asarray(queries) - mean) / scale
    q = x.shape[1]
    out = np.zeros((len(queries), outputs.shape[1]))
    groups = np.array_split(np.arange(outputs.shape[1]), windows)
    for cols in groups:
        kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(q), (1e-2, 1e3)) + WhiteKernel(1e-4, (1e-10, 1e0))
        gp = GaussianProcessRegressor(kernel=kernel, normalize_y=True, n_restarts_optimizer=3, random_state=0)
        gp.fit(xs, outputs[:, cols])
        out[:, cols] = gp.predict(qs).reshape(len(queries), -1)
    return out


def gp_predict(method, demos, queries):
    """demos: list of (query, t, y). Predicts each query's trajectory (normalized
    time, the duration as one more output) and returns CSV texts."""
    x = np.array([d[0] for d in demos])
    dofs = demos[0][2].shape[1]
    outputs = np.array([np.concatenate([[d[1][-1] - d[1][0]], normalized(d[1], d[2]).T.ravel()]) for d in demos])
    t0 = float(np.mean([d[1][0] for d in demos]))
    if method == "gp":
        pred = gp_fit_predict(x, outputs, queries, 1)
    else:
        duration = gp_fit_predict(x, outputs[:, :1], queries, 1)
        shape = gp_fit_predict(x, outputs[:, 1:], queries, 10 * dofs)
        pred = np.column_stack([duration, shape])
    texts = []
    for p in pred:
        t = t0 + np.linspace(0, max(p[0], 1e-3), NODES)
        y = p[1:].reshape(dofs, NODES).T
        texts.append((t, y))
    return texts


def load_demos(manifest):
    with open(manifest) as f:
        d = json.load(f)
    folder = os.path.dirname(os.path.abspath(manifest))
    out = []
    for demo in d["demos"]:
        names, t, y = read_trajectory(os.path.join(folder, demo["trajectory"]))
        out.append((demo["query"], t, y, names))
    return d, out


def score_sim(bin_dir, task, trajectory_csv, q):
    report = json.loads(tool(bin_dir, ["simulate-lwr", "run", task, "-", "--query", ",".join(repr(x) for x in q)],
                             stdin=trajectory_csv))
    return report


def trajectory_csv(names, t, y):
    return csv_text(names, [[tk, *yk] for tk, yk in zip(t, y)])


def cmd_run(a):
    header, rows = None, []
    with tempfile.TemporaryDirectory() as work:
        if a.kind == "timed-phase":
            header, rows = run_timed(a, work)
        elif a.kind == "lasa":
            header = ["shape", "demo", "relative_rmse"]
            for shape in sorted(os.listdir(a.data)):
                manifest = os.path.join(a.data, shape, "dataset.json")
                if not os.path.isfile(manifest):
                    continue
                d, demos = load_demos(manifest)
                dmps = os.path.join(work, shape + ".dmps.json")
                if a.method in C_METHODS:
                    tool(a.bin, ["dmp-fit", manifest, "-o", dmps, "-q"])
                    with open(dmps) as f:
                        full = json.load(f)
                for i, (q, t, y, names) in enumerate(demos):
                    truth = normalized(t, y)
                    if a.method in C_METHODS:
                        fold = dict(full, demos=[x for k, x in enumerate(full["demos"]) if k != i])
                        fold_path = os.path.join(work, "fold.dmps.json")
                        with open(fold_path, "w") as f:
                            json.dump(fold, f)
                        text = c_predict(a.bin, a.method, fold_path, [q], work)[0]
                        _, bt, by = read_trajectory_text(text)
                        got = normalized(bt, by)
                    else:
                        others = [(x[0], x[1], x[2]) for k, x in enumerate(demos) if k != i]
                        got = normalized(*gp_predict(a.method, others, [q])[0])
                    diagonal = float(np.linalg.norm(y.max(axis=0) - y.min(axis=0)))
                    rmse = float(np.sqrt(np.mean(np.sum((got - truth) ** 2, axis=1))))
                    rows.append([shape, str(i), rmse / diagonal])
        else:
            _, queries = read_queries(a.queries)
            if a.method in C_METHODS:
                texts = c_predict(a.bin, a.method, a.dmps, queries, work)
            else:
                d, demos = load_demos(a.manifest)
                names = demos[0][3]
                texts = [trajectory_csv(names, t, y)
                         for t, y in gp_predict(a.method, [(x[0], x[1], x[2]) for x in demos], queries)]
            for q, text in zip(queries, texts):
                if a.kind == "three-phase":
                    _, t, y = read_trajectory_text(text)
                    e = y[:, 0] - three_phase(t, q)
                    parts = [float(np.sqrt(np.mean(e[m] ** 2))) for m in (t <= 2, (t > 2) & (t <= 4), t > 4)]
                    header = ["query", "rmse", "rmse_lift", "rmse_wave", "rmse_place"]
                    rows.append([";".join(repr(x) for x in q), float(np.sqrt(np.mean(e**2))), *parts])
                else:
                    r = score_sim(a.bin, a.task, text, q)
                    m = r.get("measures", {})
                    header = ["query", "cost", "success"] + sorted(k for k in m if isinstance(m[k], (int, float)))
                    rows.append([";".join(repr(x) for x in q), float(r["cost"]), "1" if r["success"] else "0",
                                 *[float(m[k]) for k in header[3:]]])
    write_whole(a.output, csv_text(header, rows))


# --- the table --------------------------------------------------------------------
TASKS = [  # name, measure column, how to show it, lower is better
    ("paper", "rmse_t_le_3", "RMSE t <= 3"),
    ("paper", "rmse_t_gt_3", "RMSE t > 3"),
    ("lasa", "relative_rmse", "mean RMSE / bbox diagonal"),
    ("three-phase", "rmse", "RMSE"),
    ("reach", "cost", "mean cost"),
    ("obstacle-reach", "cost", "mean cost"),
    ("pour", "cost", "mean cost"),
    ("place", "cost", "mean cost"),
    ("place", "final_orientation_error", "final orientation error (rad)"),
]
SUCCESS_TASKS = ["reach", "obstacle-reach", "pour", "place"]


def read_column(path, column):
    with open(path, newline="") as f:
        return np.array([float(r[column]) for r in csv.DictReader(f)])


def bootstrap(diff, rounds=10000, seed=0):
    rng = np.random.RandomState(seed)
    idx = rng.randint(0, diff.size, (rounds, diff.size))
    means = diff[idx].mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def fmt(x):
    return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


TIMED_MEASURES = [("rmse", "RMSE in time"), ("rmse_normalized", "RMSE in normalized time"),
                  ("boundary1_error", "boundary 1 timing error (s)"), ("boundary2_error", "boundary 2 timing error (s)")]


def timed_table(out):
    """The timed-phase task's own table: its methods, and tsm-aligned against each
    of the others (paired bootstrap of the RMSE in time)."""
    have = {m: os.path.join(out, "timed-phase", m + ".csv") for m in TIMED_METHODS}
    have = {m: p for m, p in have.items() if os.path.isfile(p)}
    if "tsm-aligned" not in have:
        return []
    lines = ["", "## Sub-tasks whose timing varies (timed-phase)", "",
             "30 demonstrations, 20 held-out queries; the truth in time. tsm-aligned: dmp-fit --segments",
             "(the generator's boundaries), metric-init, metric-refine.", "",
             "| method | " + " | ".join(label for _, label in TIMED_MEASURES) + " |",
             "|" + " --- |" * (1 + len(TIMED_MEASURES))]
    for m, p in have.items():
        lines.append(f"| {m} | " + " | ".join(fmt(read_column(p, c).mean()) for c, _ in TIMED_MEASURES) + " |")
    mine = read_column(have["tsm-aligned"], "rmse")
    lines += ["", "| tsm-aligned - method, RMSE in time | mean difference [95 % interval] | ratio |", "| --- | --- | --- |"]
    for m, p in have.items():
        if m == "tsm-aligned":
            continue
        other = read_column(p, "rmse")
        lo, hi = bootstrap(mine - other)
        lines.append(f"| {m} | {fmt((mine - other).mean())} [{fmt(lo)}, {fmt(hi)}] | {fmt(mine.mean() / other.mean())} |")
    return lines


def band_lines(path):
    """band_eval.py's bands (its first table) for table.md: one row per method, the
    95 % coverage and the interval score per task, tsm's beside the peers'."""
    with open(path) as f:
        rows = [[c.strip() for c in r.split("|")[1:-1]] for r in f.read().split("\n\n")[0].splitlines()[2:]]
    tasks = list(dict.fromkeys(r[0] for r in rows))
    methods = list(dict.fromkeys(r[1] for r in rows))
    cell = {(r[0], r[1]): (r[3], r[6]) for r in rows}
    lines = ["", "## Predictive bands (band/band.md: scripts/band_eval.py)", "",
             "Share of the held-out samples within the 95 % band and the interval score at 95 %",
             "(Gneiting and Raftery 2007; lower is better) on band_eval.py's held-out queries; gp: the",
             "GP's predictive intervals, ideal: the known noise plus the blend's own error.", "",
             "| method | " + " | ".join(f"{t} within 95 % | {t} IS95" for t in tasks) + " |",
             "|" + " --- |" * (1 + 2 * len(tasks))]
    for m in methods:
        lines.append(f"| {m} | " + " | ".join(" | ".join(cell.get((t, m), ("-", "-"))) for t in tasks) + " |")
    return lines


def cmd_table(a):
    lines = ["# Generalization: tsm and its peers on the same held-out queries", "",
             "Mean over the held-out queries (LASA: over 210 leave-one-out folds); lower is better.",
             "Success: runs that met the task's tolerance. tsm - best peer (and tsm-segmented -",
             "best peer): the mean paired difference with a paired bootstrap 95 % interval",
             "(10,000 resamples); negative means tsm is better.", ""]
    shown = [task for task in TASKS if task[0] not in a.skip]
    head = "| method | " + " | ".join(f"{t} {label}" for t, _, label in shown) + " | " + \
           " | ".join(f"{t} success" for t in SUCCESS_TASKS) + " |"
    lines += [head, "|" + " --- |" * (1 + len(shown) + len(SUCCESS_TASKS))]
    values = {}
    for m in METHODS:
        cells = []
        for t, col, _ in shown:
            path = os.path.join(a.out, t, m + ".csv")
            v = read_column(path, col) if os.path.isfile(path) else None
            values[(m, t, col)] = v
            cells.append(fmt(v.mean()) if v is not None else "-")
        for t in SUCCESS_TASKS:
            path = os.path.join(a.out, t, m + ".csv")
            cells.append(f"{int(read_column(path, 'success').sum())} / {len(read_column(path, 'success'))}"
                         if os.path.isfile(path) else "-")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    peers = [m for m in METHODS if not m.startswith("tsm")]
    plot = []
    for ours in ("tsm", "tsm-segmented"):
        cells = []
        for t, col, label in shown:
            mine = values[(ours, t, col)]
            have = [(values[(p, t, col)].mean(), p) for p in peers if values[(p, t, col)] is not None]
            if mine is None or not have:
                cells.append("-")
                continue
            best_value, best = min(have)
            lo, hi = bootstrap(mine - values[(best, t, col)])
            cells.append(f"{fmt(mine.mean() - best_value)} [{fmt(lo)}, {fmt(hi)}] vs {best}")
            if ours == "tsm":
                for m in METHODS:
                    if values[(m, t, col)] is not None:
                        plot.append([f"{t} {label}", m, values[(m, t, col)].mean() / max(best_value, 1e-300)])
        lines.append(f"| {ours} - best peer | " + " | ".join(cells) + " |" + " |" * len(SUCCESS_TASKS))
    lines += timed_table(a.out)
    if a.band:
        lines += band_lines(a.band)
    write_whole(a.output, "\n".join(lines) + "\n")
    if a.plot_data:
        tasks = list(dict.fromkeys(p[0] for p in plot))
        rows = []
        for m in METHODS:
            rows.append([m] + [next((fmt(p[2]) for p in plot if p[0] == t and p[1] == m), "nan") for t in tasks])
        write_whole(a.plot_data, "\t".join(["method"] + ['"' + t + '"' for t in tasks]) + "\n" +
                    "\n".join("\t".join(r) for r in rows) + "\n")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("three-phase")
    s.add_argument("--out", required=True)
    s.add_argument("--count", type=int, default=30)
    s.add_argument("--held-out", type=int, default=20)
    s.add_argument("--noise", type=float, default=0.01)
    s.add_argument("--seed", type=int, default=1)
    s = sub.add_parser("timed-phase")
    s.add_argument("--out", required=True)
    s.add_argument("--cross", action="store_true", help="each duration from another query variable than its shape's")
    s.add_argument("--count", type=int, default=30)
    s.add_argument("--held-out", type=int, default=20)
    s.add_argument("--noise", type=float, default=0.01)
    s.add_argument("--seed", type=int, default=1)
    s = sub.add_parser("run")
    s.add_argument("--kind", choices=["sim", "lasa", "three-phase", "timed-phase"], required=True)
    s.add_argument("--method", choices=METHODS + TIMED_METHODS[:2] + ["gp-dtw"], required=True)
    s.add_argument("--segments", help="timed-phase: the segmentation file")
    s.add_argument("--bin", required=True)
    s.add_argument("--task")
    s.add_argument("--manifest")
    s.add_argument("--dmps")
    s.add_argument("--queries")
    s.add_argument("--data", help="LASA: the folder of shapes")
    s.add_argument("-o", "--output", required=True)
    s = sub.add_parser("table")
    s.add_argument("--out", required=True)
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--plot-data")
    s.add_argument("--band", help="band_eval.py's band.md: its bands beside the table, tsm's and the GP's")
    s.add_argument("--skip", nargs="*", default=[], choices=[t for t, _, _ in TASKS],
                   help="tasks left out of the table (scripts/generalize.mk quick: lasa)")
    a = p.parse_args()
    {"three-phase": cmd_three_phase, "timed-phase": cmd_timed_phase, "run": cmd_run, "table": cmd_table}[a.command](a)


if __name__ == "__main__":
    sys.exit(main())
