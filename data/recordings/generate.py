#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the example recordings of data/recordings/: five reaches of a hand marker to
a target on a table, as a Qualisys motion-capture system exports them (10 preamble
lines, tab-separated with a trailing tab, millimetres, `null` where a marker was
occluded), and queries.csv, the target of each (metres). Generated, not recorded: the
hand follows a minimum-jerk path from a rest pose to the target with a lift of
80 mm on the way, sampled at 60 Hz for 2 s, with 0.3 mm of marker noise. Run it from
anywhere; it rewrites the files beside itself byte for byte (fixed seed)."""
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))
TARGETS = [(0.30, -0.10), (0.35, 0.05), (0.40, 0.15), (0.45, -0.05), (0.50, 0.10)]  # metres
RATE, DURATION, START = 60, 2.0, (200.0, 0.0, 250.0)  # Hz, s, mm


def position(s, target):
    """Minimum-jerk blend from START to (target, 50 mm) with a lift, at phase s in [0, 1]."""
    h = 10 * s**3 - 15 * s**4 + 6 * s**5
    x = START[0] + (1000 * target[0] - START[0]) * h
    y = START[1] + (1000 * target[1] - START[1]) * h
    z = START[2] + (50.0 - START[2]) * h + 80.0 * (16 * s * s * (1 - s) * (1 - s))
    return x, y, z


def main():
    rng = random.Random(7)
    rows = int(RATE * DURATION) + 1
    with open(os.path.join(HERE, "queries.csv"), "w", newline="\n") as q:
        q.write("recording,target_x,target_y\n")
        for k, target in enumerate(TARGETS):
            name = f"reach{k + 1}.tsv"
            q.write(f"{name},{target[0]},{target[1]}\n")
            lines = [f"NO_OF_FRAMES\t{rows}", "NO_OF_CAMERAS\t7", "NO_OF_MARKERS\t1", f"FREQUENCY\t{RATE}",
                     "NO_OF_ANALOG\t0", "ANALOG_FREQUENCY\t0", "DESCRIPTION\t--",
                     f"TIME_STAMP\t2026-12-17, 10:0{k}:00\t{1234.5 + 60 * k:.8f}", "DATA_INCLUDED\t3D",
                     "MARKER_NAMES\tHand\t", "Frame\tTime\tHand X\tHand Y\tHand Z\t"]
            occluded = set(range(40 + 5 * k, 43 + 5 * k))  # three frames of one marker lost
            for f in range(rows):
                s = f / (rows - 1)
                cells = [f"{v + rng.gauss(0, 0.3):.3f}" for v in position(s, target)]
                if f in occluded:
                    cells = ["null"] * 3
                lines.append(f"{f + 1}\t{f / RATE:.5f}\t" + "\t".join(cells) + "\t")
            with open(os.path.join(HERE, name), "w", newline="\n") as out:
                out.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
