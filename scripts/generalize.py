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
    metric = make_metric(bin_dir, method, dmps, work)
    return [tool(bin_dir, ["blend", dmps, "--metric", metric, "--query", ",".join(repr(x) for x in q), "-q"])
            for q in queries]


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
        if a.kind == "lasa":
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
]
SUCCESS_TASKS = ["reach", "obstacle-reach", "pour"]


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


def cmd_table(a):
    lines = ["# Generalization: tsm and its peers on the same held-out queries", "",
             "Mean over the held-out queries (LASA: over 210 leave-one-out folds); lower is better.",
             "Success: runs that met the task's tolerance. tsm - best peer (and tsm-segmented -",
             "best peer): the mean paired difference with a paired bootstrap 95 % interval",
             "(10,000 resamples); negative means tsm is better.", ""]
    head = "| method | " + " | ".join(f"{t} {label}" for t, _, label in TASKS) + " | " + \
           " | ".join(f"{t} success" for t in SUCCESS_TASKS) + " |"
    lines += [head, "|" + " --- |" * (1 + len(TASKS) + len(SUCCESS_TASKS))]
    values = {}
    for m in METHODS:
        cells = []
        for t, col, _ in TASKS:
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
        for t, col, label in TASKS:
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
    s = sub.add_parser("run")
    s.add_argument("--kind", choices=["sim", "lasa", "three-phase"], required=True)
    s.add_argument("--method", choices=METHODS, required=True)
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
    a = p.parse_args()
    {"three-phase": cmd_three_phase, "run": cmd_run, "table": cmd_table}[a.command](a)


if __name__ == "__main__":
    sys.exit(main())
