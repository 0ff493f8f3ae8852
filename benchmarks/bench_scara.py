"""Where the time of a SCARA energy map and TEI map goes (issue 9 item 2), one thread, warm.

Run: PYTHONPATH=src python benchmarks/bench_scara.py [--repeat 7]
For the 100 x 100 placements x 200 samples grid of bench_speed.py, in each
planning space: the whole ``energy_map`` and TEI map (energy=False,
tei=True); ``run_segment`` and ``trajectory_energy_index`` on the same end
points (the compiled kernels plus their Python set-up); the robot hook alone
(path + dynamics, no drives); the drive chain and integral alone
(``_trajectory_energy`` on one stored trajectory, repeated); the Python
around the kernels (end points, xarray); and in joint space the TEI's
arithmetic alone (its sin/cos, mass matrix, division and square root per
sample: what a TEI map cannot go below).  Each row: the median wall time
and the least thread CPU time [ms] (the CPU time does not count the waits
of a shared machine), and CPU ns per placement-sample (the drive chain: per
feasible placement-sample).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from datetime import datetime, timezone

import numpy as np
from _common import machine, timed
from taskenergy import get_robot, parallel
from taskenergy._jit import kernel
from taskenergy.indexes import trajectory_energy_index
from taskenergy.motion import MotionLaw
from taskenergy.pipeline import (SCRATCH_ROWS, _trajectory_energy, joint_endpoints, joint_line, operational_line,
                                 result_rows, run_segment, vector_padded)
from taskenergy.robots.base import WORK_ROWS, joint_trajectory, operational_trajectory
from taskenergy.robots.scara import mass_matrix
from taskenergy.sincos import sincos
from taskenergy.sweep import Grid, energy_map
from taskenergy.tasks import SegmentTask

GRID = dict(d=np.linspace(0.1, 0.7, 100), phi=0.0, theta=np.linspace(0, np.pi, 100), z=-0.1)
N_SAMPLES = 200


@kernel
def _operational_hook(robot, A, B, s, sd, sdd, b):
    """The operational hook alone over all placements (the pipeline's path, no drives)."""
    n_t = s.shape[0]
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    path = np.zeros((3, 3, n_t))
    good = 0
    for a in range(A.shape[0]):
        operational_line(A, B, s, sd, sdd, a, path)
        good += operational_trajectory(robot, path[0], path[1], path[2], work, b, False)
    return good


@kernel
def _joint_hook(robot, qA, qB, s, sd, sdd, b):
    """The joint hook alone over all placements (the pipeline's joint line, no drives)."""
    n_t = s.shape[0]
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    path = np.zeros((3, qA.shape[1], n_t))
    p = np.zeros((3, n_t))
    good = 0
    for a in range(qA.shape[0]):
        if joint_line(qA, qB, s, sd, sdd, a, path):
            good += joint_trajectory(robot, path[0], path[1], path[2], work, b, p, False)
    return good


@kernel
def _drives(robot, b, w, w2, dr, res, scratch, n, n_t):
    """The drive chain and integral of one stored trajectory of n_t samples (b padded as in the
    pipeline), n times (no breakdown, like a map)."""
    for _ in range(n):
        _trajectory_energy(robot, b, w, w2, dr, res, scratch, 0, n_t)


@kernel
def _tei_arithmetic(k, qA, qB, s, w, out):
    """The joint-space TEI's arithmetic alone (:func:`~taskenergy.robots.scara.scara_motion_inertia`
    and the time mean): per sample the sin/cos polynomial of theta_2, the mass matrix, one
    division and one square root, nothing stored, no path, no checks."""
    for a in range(qA.shape[0]):
        d1, d2 = qB[a, 0] - qA[a, 0], qB[a, 1] - qA[a, 1]
        d12 = d1 + d2
        acc = 0.0
        for t in range(s.shape[0]):
            _, c2 = sincos(qA[a, 1] + s[t] * d2)
            M11, M12, M22, _ = mass_matrix(c2, k.A11, k.A12, k.A22, k.A33, k.B)
            speed2 = k.a1 * k.a1 * d1 * d1 + k.a2 * k.a2 * d12 * d12 + 2.0 * k.a1 * k.a2 * c2 * d1 * d12
            acc += w[t] * np.sqrt((M11 * d1 * d1 + 2.0 * M12 * d1 * d2 + M22 * d2 * d2) / speed2)
        out[a] = acc


def cpu_seconds(fn: Callable[[], object], repeat: int) -> float:
    """Least thread CPU time [s] of ``repeat`` calls of ``fn`` (warm)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.thread_time()
        fn()
        best = min(best, time.thread_time() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    parallel.set_threads(1)
    print(f"{machine()}, {os.cpu_count()} cores, {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC; one thread")
    robot = get_robot("scara")
    k, dr = robot.kernel_params(), robot.drive().kernel_tuple()
    grid = Grid.build(**GRID)
    n = grid.size
    per = 1e6 / (n * N_SAMPLES)  # ms -> ns per placement-sample
    for space in ("operational", "joint"):
        task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=N_SAMPLES, space=space)
        s, sd, sdd, w = vector_padded(*task.law.sample(N_SAMPLES)[1:])  # as the pipeline pads them
        A, B = task.endpoints(*grid.placement(0, n))
        b = np.zeros((6, 3, s.size))
        if space == "operational":
            hook = lambda: _operational_hook(k, A, B, s, sd, sdd, b)  # noqa: E731
        else:
            qA, qB = joint_endpoints(robot, A, B)
            hook = lambda: _joint_hook(k, qA, qB, s, sd, sdd, b)  # noqa: E731
        feasible = hook()
        res = result_rows(1, robot.n_joints, breakdown=False, coarse=False)
        scratch = np.zeros((SCRATCH_ROWS, s.size))
        rows = {
            "energy_map": lambda: energy_map(robot, task, **GRID),
            "TEI map": lambda: energy_map(robot, task, **GRID, energy=False, tei=True),
            "run_segment": lambda: run_segment(robot, task, A, B),
            "trajectory_energy_index": lambda: trajectory_energy_index(robot, task, A, B),
            "hook alone": hook,
            "drives alone": lambda: _drives(k, b, w, np.zeros(s.size), dr, res, scratch, feasible, N_SAMPLES),
            "end points (Python)": lambda: task.endpoints(*grid.placement(0, n)),
        }
        if space == "joint":
            rows["TEI arithmetic alone"] = lambda: _tei_arithmetic(k, qA, qB, s, w, np.empty(n))
        print(f"scara poly3 {space}, 100x100x{N_SAMPLES}, {feasible} feasible: wall median, CPU least")
        cpu = {}
        for name, fn in rows.items():
            wall = 1e3 * timed(fn, args.repeat)[0]
            cpu[name] = 1e3 * cpu_seconds(fn, args.repeat)
            scale = per * n / feasible if name.startswith("drives") else per
            print(f"  {name:28s} {wall:7.2f} ms  {cpu[name]:7.2f} ms  {cpu[name] * scale:6.2f} ns/sample")
        print(f"  energy map / TEI map (CPU) {cpu['energy_map'] / cpu['TEI map']:.2f}")


if __name__ == "__main__":
    main()
