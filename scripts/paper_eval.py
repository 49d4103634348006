#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Scores one metric on the paper task: its blend at the test query and at every
held-out query, each executed by `simulate-lwr run`. Writes a CSV (query, the RMSE
for t <= 3, t > 3 and overall), the test query first, whole or not at all."""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile


def main():
    p = argparse.ArgumentParser(description=__doc__)
    for name in ("bin", "task", "dmps", "metric", "query", "queries"):
        p.add_argument("--" + name, required=True)
    p.add_argument("-o", "--output", required=True)
    a = p.parse_args()
    with open(a.queries, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    queries = [("test", a.query)] + [("held-out", ",".join(r)) for r in rows[1:]]
    # Every query blended by one `blend --queries` (the same trajectories as one
    # `--query` each), then each executed by `simulate-lwr run`.
    with tempfile.TemporaryDirectory(prefix="tsm-paper-eval-") as tmp:
        listed = os.path.join(tmp, "queries.csv")
        with open(listed, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(names)
            w.writerows(q.split(",") for _, q in queries)
        blended = subprocess.run([os.path.join(a.bin, "blend"), a.dmps, "--metric", a.metric, "--queries", listed,
                                  "-q"], capture_output=True, text=True, check=True).stdout.splitlines()
    header = blended[0].split(",", 1)[1]
    trajectories = [[header] for _ in queries]
    for line in blended[1:]:
        index, row = line.split(",", 1)
        trajectories[int(index)].append(row)
    out = []
    for (kind, q), trajectory in zip(queries, trajectories):
        report = subprocess.run([os.path.join(a.bin, "simulate-lwr"), "run", a.task, "-", "--query", q],
                                input="\n".join(trajectory) + "\n", capture_output=True, text=True,
                                check=True).stdout
        m = json.loads(report)["measures"]
        out.append([kind, *q.split(","), repr(m["rmse_t_le_3"]), repr(m["rmse_t_gt_3"]), repr(m["rmse"])])
    folder = os.path.dirname(os.path.abspath(a.output))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".eval.")
    with os.fdopen(fd, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["kind", *names, "rmse_t_le_3", "rmse_t_gt_3", "rmse"])
        w.writerows(out)
    os.replace(tmp, a.output)


if __name__ == "__main__":
    sys.exit(main())
