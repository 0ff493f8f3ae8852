"""Warm speed of energy maps, one line per map kind; JIT compile time separately.

Run: python benchmarks/bench_speed.py [--repeat 5]
Each map is timed warm (compiled code cached on disk and loaded), the median
of ``--repeat`` runs on one core (the kernels are single-threaded).  The
compile time is measured in a fresh process with an empty numba cache.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

#: name -> (task length L [m], placement grid); 100 x 100 placements each.
MAPS = {
    "par4 case1": (0.15, dict(d=np.linspace(0, 0.65, 100), phi=0.314, theta=np.linspace(0, np.pi, 100), z=-0.80)),
    "par4 case2": (0.15, dict(d=np.linspace(0, 0.35, 100), phi=0.0, theta=np.linspace(0, np.pi, 100), z=-1.03)),
    "par4 case3": (0.35, dict(d=0.0, phi=0.0, theta=np.linspace(0, np.pi, 100), z=np.linspace(-0.73, -1.23, 100))),
}


def compile_seconds() -> float:
    """Seconds of the first small map in a fresh process with an empty JIT cache."""
    code = (
        "import time, numpy as np; t = time.perf_counter();"
        "from taskenergy import get_robot; from taskenergy.sweep import energy_map;"
        "from taskenergy.tasks import SegmentTask; t_imp = time.perf_counter() - t;"
        "energy_map(get_robot('par4'), SegmentTask(n_samples=10), d=np.array([0.1]), phi=0.0, theta=0.0, z=-0.8);"
        "print(time.perf_counter() - t - t_imp)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        return float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                    text=True, check=True).stdout)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--samples", type=int, default=150)
    args = ap.parse_args()

    from taskenergy import get_robot
    from taskenergy.sweep import energy_map
    from taskenergy.tasks import SegmentTask

    print(f"JIT compile (fresh cache): {compile_seconds():.1f} s")
    robot = get_robot("par4")
    for name, (L, grid) in MAPS.items():
        task = SegmentTask(L=L, n_samples=args.samples)
        energy_map(robot, task, **grid)  # load the compiled code
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            ds = energy_map(robot, task, **grid)
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        shape = "x".join(str(ds.sizes[k]) for k in ds.energy.dims)
        samples = ds.attrs["n_points"] * args.samples
        print(f"{name} {shape}x{args.samples}: {t:.3f} s, {samples / t / 1e6:.1f}e6 samples/s "
              f"(min {min(times):.3f} s, max {max(times):.3f} s)")  # fmt: skip


if __name__ == "__main__":
    main()
