"""Peak memory of a 1000 x 1000 energy map (the sweep streams over placements).

Run: python benchmarks/bench_memory.py [--points 1000] [--samples 20]
Prints the process's peak resident memory before and after the sweep.  The
number of time samples does not change the memory (results are per placement),
so a small one keeps the run short.
"""

from __future__ import annotations

import argparse
import resource
import tracemalloc

import numpy as np


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--samples", type=int, default=20)
    args = ap.parse_args()

    from taskenergy import get_robot
    from taskenergy.sweep import energy_map
    from taskenergy.tasks import SegmentTask

    robot = get_robot("par4")
    task = SegmentTask(n_samples=args.samples)
    energy_map(robot, task, d=np.linspace(0, 0.65, 4), phi=0.0, theta=np.linspace(0, np.pi, 4), z=-0.8)
    before = peak_mb()
    n = args.points
    tracemalloc.start()
    ds = energy_map(robot, task, d=np.linspace(0, 0.65, n), phi=0.3, theta=np.linspace(0, np.pi, n), z=-0.8)
    _, traced = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    after = peak_mb()
    result_mb = sum(v.nbytes for v in ds.data_vars.values()) / 2**20
    print(
        f"par4 map {n}x{n}x{args.samples}: the sweep allocates at most {traced / 2**20:.0f} MB "
        f"(result arrays {result_mb:.0f} MB); process peak RSS {after:.0f} MB, "
        f"of which {before:.0f} MB before the sweep (Python, numba/LLVM, xarray, loaded kernels)"
    )


if __name__ == "__main__":
    main()
