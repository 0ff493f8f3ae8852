"""Where the time of a Par4 energy map goes: the robot hook alone, the drive/energy part, the whole map.

Run: python benchmarks/bench_par4.py [--repeat 7]
One thread, warm (the compiled code cached on disk and loaded).  For each
Par4 map of bench_speed.py (100 x 100 placements x 150 samples) in
operational and joint space: the map's wall time (median and min of
``--repeat`` runs) and the process CPU time of the fastest run, which other
processes on a shared machine disturb less.  For Case 1 also the whole
pipeline without the map around it, the operational-space hook alone
(Eqs. 4-15, no drives, on the paths of 100 of its placements, each 100
times) and the drive chain and energy integral alone (Eqs. 16-20 on one
stored trajectory, once per placement), and a floor: the hook's square roots
and divisions alone (one sqrt and two divisions per leg and sample, one
division per sample for J_X^-1), with the CPU time per time sample.
"""

from __future__ import annotations

import argparse
import os
import time
from datetime import datetime, timezone

import numpy as np
from _common import machine
from bench_speed import MAPS

def drivers():
    """The benchmark's compiled drivers: the hook on stored paths (m, 3 = position, velocity,
    acceleration, 3 = x, y, z, n) ``repeat`` times, and the energy integral of one stored
    trajectory repeated for every placement."""
    from taskenergy._jit import routine
    from taskenergy.pipeline import _trajectory_energy
    from taskenergy.robots.base import WORK_ROWS, operational_trajectory

    @routine
    def hook_only(robot, paths, repeat, n_joints):
        n_t = paths.shape[3]
        work = np.zeros((WORK_ROWS, max(n_t, 16)))
        b = np.zeros((6, n_joints, n_t))
        feasible = 0
        for _ in range(repeat):
            for a in range(paths.shape[0]):
                path = paths[a]
                feasible += operational_trajectory(robot, path[0], path[1], path[2], work, b, False)
        return feasible

    @routine
    def energy_only(robot, b, w, w2, dr, res, scratch, n_t):
        for a in range(res[0].shape[0]):
            _trajectory_energy(robot, b, w, w2, dr, res, scratch, a, n_t)

    @routine
    def roots_and_divisions(x, out, repeat):
        # The hook's square roots and divisions and nothing else, in loops of the same shape: per leg
        # and sample the root of Eq. 6's discriminant, 1 / (u^2 + v^2) and 1 / J_q,ii; per sample
        # 1 / det J_X (its regularity test is squared: no root, no division).
        n_t = x.shape[1]
        for _ in range(repeat):
            for i in range(4):
                for t in range(n_t):
                    r = np.sqrt(x[i, t])
                    out[i, t] = 1.0 / (x[i, t] + r)
                    out[4 + i, t] = r / (x[i, t] - 0.5)
            for t in range(n_t):
                out[8, t] = 1.0 / (x[0, t] * x[1, t] - x[2, t] * x[3, t])

    return hook_only, energy_only, roots_and_divisions


def timed_cpu(fn, repeat: int) -> tuple[float, float, float]:
    """Median and min wall time [s] and the CPU time [s] of the fastest of ``repeat`` calls (after a warm-up)."""
    fn()
    runs = []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        fn()
        runs.append((time.perf_counter() - w, time.process_time() - c))
    walls = sorted(r[0] for r in runs)
    return walls[len(walls) // 2], walls[0], min(runs)[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()

    from taskenergy import get_robot, parallel
    from taskenergy.pipeline import SCRATCH_ROWS, result_rows, run_pipeline, vector_padded
    from taskenergy.sweep import Grid, energy_map
    from taskenergy.tasks import SegmentTask

    now = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    print(f"{machine()}, {os.cpu_count()} cores, {now}; one thread")
    parallel.set_threads(1)
    robot = get_robot("par4")
    for name, (robot_name, kw, grid, n) in MAPS.items():
        if robot_name != "par4":
            continue
        for space in ("operational", "joint"):
            task = SegmentTask(n_samples=n, space=space, **kw)
            med, lo, cpu = timed_cpu(lambda: energy_map(robot, task, **grid), args.repeat)
            print(f"{name} {space}: map {med:.4f} s (min {lo:.4f}, CPU {cpu:.4f})")

    kw, grid, n = MAPS["par4 case1"][1:]
    task = SegmentTask(n_samples=n, **kw)
    g = Grid.build(**grid)
    placement = g.placement(0, g.size)
    A, B = task.endpoints(*placement)
    s, sd, sdd, w = vector_padded(*task.law.sample(n)[1:])  # as the pipeline pads them
    m = s.size
    every = 100  # the paths of every 100th placement, each run 100 times: as many trajectories as the map
    dc = (B - A)[::every, :, None]
    paths = np.stack([A[::every, :, None] + s * dc, sd * dc, sdd * dc], axis=1)
    k, dr = robot.kernel_params(), robot.drive().kernel_tuple()
    hook, energy, floor = drivers()
    samples = g.size * n
    parts = {
        "run_pipeline": lambda: run_pipeline(robot, task, *placement),
        "hook alone": lambda: hook(k, paths, every, robot.n_joints),
    }
    one = run_pipeline(robot, task, *(v[:1] for v in placement), history=True)
    b = np.zeros((6, robot.n_joints, m))  # q, qd, qdd, tau of one trajectory; its torque parts zero
    for row, h in enumerate(("q", "qd", "qdd", "tau")):
        b[row, :, :n] = one.history[h][0].T
    b[:, :, n:] = b[:, :, n - 1 : n]  # the padding: the last sample again
    res = result_rows(g.size, robot.n_joints, breakdown=False, coarse=False)  # like a map
    parts["energy alone"] = lambda: energy(k, b, w, np.zeros(m), dr, res, np.zeros((SCRATCH_ROWS, m)), n)
    x = 1.0 + np.random.default_rng(0).random((4, m))
    parts["the hook's roots and divisions alone"] = lambda: floor(x, np.zeros((9, m)), g.size)
    print(f"par4 case1 operational, parts ({g.size} placements x {n} samples):")
    for label, fn in parts.items():
        med, lo, cpu = timed_cpu(fn, args.repeat)
        print(f"  {label}: {med:.4f} s (min {lo:.4f}, CPU {cpu:.4f}); {1e9 * cpu / samples:.1f} ns/sample")


if __name__ == "__main__":
    main()
