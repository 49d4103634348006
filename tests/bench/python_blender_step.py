#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The Python Blender's step at 1 kHz, as BM_BlenderStep_7dof/15 steps the C++ one: 15
demonstrations of 7 DOFs over 2 s at 3-D queries, two metric pieces, one step per
millisecond, back to t = 0 after 2.5 s. Prints the median over 5 runs of 20,000
steps of the time per step, with `out=` (no array made per step) and without.

  PYTHONPATH=build/python /usr/bin/python3 tests/bench/python_blender_step.py
"""
import statistics
import time

import numpy as np

import tsm


def setup():
    rng = np.random.default_rng(1)
    t = np.linspace(0, 2, 201)
    demos = []
    for i in range(15):
        d = tsm.Demonstration()
        d.id = f"d{i}"
        d.query = rng.normal(size=3)
        d.trajectory = tsm.Trajectory()
        d.trajectory.dof_names = [f"j{k}" for k in range(7)]
        d.trajectory.t = t
        # A smooth movement per DOF: start, goal and a bump, all random.
        a, b, c = rng.normal(size=(3, 7))
        s = t / 2
        d.trajectory.y = np.outer(1 - s, a) + np.outer(s, b) + np.outer(np.sin(np.pi * s), c)
        demos.append(d)
    data = tsm.Dataset()
    data.query_names = ["x", "y", "z"]
    data.dof_names = demos[0].trajectory.dof_names
    data.demos = demos
    dmps = tsm.fit(data)
    return dmps, tsm.metric_init(dmps, pieces=2)


def per_step(blender, q, out, steps=20000):
    blender.reset(q)
    t, start = 0.0, time.perf_counter()
    for _ in range(steps):
        t += 1e-3
        if t > 2.5:
            t = 0.0
            blender.reset(q)
        if out is None:
            blender.step(t, q)
        else:
            blender.step(t, q, out)
    return (time.perf_counter() - start) / steps


def main():
    dmps, metric = setup()
    q = np.array([0.1, 0.2, 0.3])
    blender = tsm.Blender(dmps, metric, q)
    out = np.zeros(blender.dofs)
    with_out = statistics.median(per_step(blender, q, out) for _ in range(5))
    without = statistics.median(per_step(blender, q, None) for _ in range(5))
    print(f"python Blender.step(t, q, out): {with_out * 1e6:.3f} us per step")
    print(f"python Blender.step(t, q):      {without * 1e6:.3f} us per step")


if __name__ == "__main__":
    main()
