"""Warm speed of energy maps, one line per map kind and thread count; JIT compile time separately.

Run: python benchmarks/bench_speed.py [--repeat 5] [--no-compile]
Each map is timed warm (compiled code cached on disk and loaded), the median
of ``--repeat`` runs, on one thread and on all threads (NUMBA_NUM_THREADS),
the runs of the two taking turns (this machine's speed drifts), with the ratio
between them, and beside it the machine's own ceiling for that ratio: as many
processes as threads, started together, each running the one-thread map, their
speeds summed relative to one process alone (no GIL, nothing shared; median and
range of 5, :func:`copies_ceiling`); then the maps with samples chosen by
``rtol=1e-3`` against the paper's fixed counts and against the fewest fixed
samples of :data:`LADDER` that meet 1e-3 (which only a reference computed
beforehand can tell; timed on the same grids), with their largest error on a
40 x 40 grid against a 10,000-sample reference.  The compile time is measured in a fresh
process with an empty numba cache.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from datetime import date

import numpy as np
from _common import machine, timed_in_turn

#: Fixed sample counts tried, fewest first, for the fewest that meets rtol = 1e-3 on a map.
LADDER = (25, 50, 75, 100, 150, 200, 300, 400, 600, 800, 1200, 1600, 2400, 3200)

#: name -> (robot, task keywords, placement grid, samples); 100 x 100 placements each.
SCARA_GRID = dict(d=np.linspace(0.1, 0.7, 100), phi=0.0, theta=np.linspace(0, np.pi, 100), z=-0.1)
MAPS = {
    "par4 case1": ("par4", dict(L=0.15), dict(d=np.linspace(0, 0.65, 100), phi=0.314, theta=np.linspace(0, np.pi, 100), z=-0.80), 150),
    "par4 case2": ("par4", dict(L=0.15), dict(d=np.linspace(0, 0.35, 100), phi=0.0, theta=np.linspace(0, np.pi, 100), z=-1.03), 150),
    "par4 case3": ("par4", dict(L=0.35), dict(d=0.0, phi=0.0, theta=np.linspace(0, np.pi, 100), z=np.linspace(-0.73, -1.23, 100)), 150),
    "scara poly3 operational": ("scara", dict(L=0.28, law=dict(kind="poly3", T=0.8)), SCARA_GRID, 200),
    "scara poly3 joint": ("scara", dict(L=0.28, law=dict(kind="poly3", T=0.8), space="joint"), SCARA_GRID, 200),
}


def on_threads(threads: int, fn):
    """``fn`` run on ``threads`` threads (the setting restored afterwards)."""
    from taskenergy import parallel

    def run():
        parallel.set_threads(threads)
        try:
            return fn()
        finally:
            parallel.set_threads(None)

    return run


def copies_ceiling(name: str, copies: int, repeat: int) -> tuple[float, float, float]:
    """What the machine gives ``copies`` independent workers at once, for map ``name``: the sum
    over ``copies`` processes running it at the same time of (one-thread time of one process
    alone) / (its time beside the others), each the median of ``repeat`` maps; median, min and
    max of 5 such ratios, each from two runs one after the other (the machine drifts).

    The processes start their maps together (each waits, warm, for a "go" on its stdin): their
    imports and warm-up take seconds, the maps a fraction of one, so unsynchronised copies ran
    mostly one after the other and the "ceiling" was the copies count whatever the machine.  The
    sum of throughputs, not copies x the slowest, because the cores of a shared VM are not
    equally fast at a time (one ran at full speed while the other ran 1.3-2.4x slower, 2026-12-16),
    and the threads of a map share its blocks by who finishes first (:mod:`taskenergy.parallel`).
    """

    def run(k: int) -> list[float]:
        cmd = [sys.executable, __file__, "--copy", name, "--repeat", str(repeat)]
        procs = [subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for _ in range(k)]
        for p in procs:
            p.stdout.readline()  # "ready": imported, loaded and warm
        for p in procs:
            p.stdin.write("go\n")
            p.stdin.flush()
        return [float(p.communicate()[0]) for p in procs]

    import statistics

    ratios = []
    for _ in range(5):
        alone = run(1)[0]
        ratios.append(sum(alone / t for t in run(copies)))
    return statistics.median(ratios), min(ratios), max(ratios)


def copy_main(name: str, repeat: int) -> None:
    """One process of :func:`copies_ceiling`: warm up, say "ready", wait for "go" on stdin, then
    print the median one-thread time of ``repeat`` maps ``name``."""
    import statistics
    import time

    from taskenergy import get_robot, parallel
    from taskenergy.motion import MotionLaw
    from taskenergy.sweep import energy_map
    from taskenergy.tasks import SegmentTask

    robot_name, kw, grid, n = MAPS[name]
    kw = dict(kw)
    task = SegmentTask(law=MotionLaw(**kw.pop("law", {})), n_samples=n, **kw)
    robot = get_robot(robot_name)
    parallel.set_threads(1)
    energy_map(robot, task, **grid)
    print("ready", flush=True)
    sys.stdin.readline()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        energy_map(robot, task, **grid)
        times.append(time.perf_counter() - t0)
    print(statistics.median(times))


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
    ap.add_argument("--no-compile", action="store_true", help="skip the fresh-cache compile timing")
    ap.add_argument("--copy", help=argparse.SUPPRESS)  # one process of the ceiling measurement
    args = ap.parse_args()
    if args.copy:
        copy_main(args.copy, args.repeat)
        return

    from taskenergy import get_robot, parallel
    from taskenergy.motion import MotionLaw
    from taskenergy.sweep import energy_map
    from taskenergy.tasks import SegmentTask

    print(f"{machine()}, {os.cpu_count()} cores, {date.today()}; all threads = {parallel.default_threads()}")
    if not args.no_compile:
        print(f"JIT compile (fresh cache): {compile_seconds():.1f} s")
    tasks = {}
    for name, (robot_name, kw, grid, n) in MAPS.items():
        robot = get_robot(robot_name)
        kw = dict(kw)
        law = MotionLaw(**kw.pop("law", {}))
        task = tasks[name] = SegmentTask(law=law, n_samples=n, **kw)
        shape = "x".join(str(np.size(v)) for v in grid.values() if np.size(v) > 1)
        kinds = {"": dict(), " TEI map": dict(energy=False, tei=True)} if robot_name == "scara" else {"": dict()}
        energy_time = None
        for kind, extra in kinds.items():
            times = timed_in_turn({threads: on_threads(threads, lambda: energy_map(robot, task, **grid, **extra))
                                   for threads in (1, parallel.default_threads())}, args.repeat)  # fmt: skip
            (t1, lo1, hi1), (tn, lon, hin) = times[1], times[parallel.default_threads()]
            print(f"{name}{kind} {shape}x{n}: 1 thread {t1:.4f} s (min {lo1:.4f}, max {hi1:.4f}); "
                  f"{parallel.default_threads()} threads {tn:.4f} s (min {lon:.4f}, max {hin:.4f}); "
                  f"speedup {t1 / tn:.2f}" + (f"; energy / TEI time {energy_time / t1:.2f}" if kind else "")
                  + ("" if kind else "; machine ceiling {:.2f} ({:.2f}-{:.2f})".format(
                      *copies_ceiling(name, parallel.default_threads(), 10))))
            energy_time = t1
    print("rtol = 1e-3 against the paper's samples and against the fewest fixed samples (of "
          f"{', '.join(map(str, LADDER))}) that meet 1e-3: largest error on a 40 x 40 grid against 10,000 "
          "samples; time on the 100 x 100 grid, one thread and all threads:")
    for name, (robot_name, _, grid, n) in MAPS.items():
        robot, task = get_robot(robot_name), tasks[name]
        coarse = {k: (np.linspace(v[0], v[-1], 40) if np.size(v) > 1 else v) for k, v in grid.items()}
        reference = energy_map(robot, task.model_copy(update={"n_samples": 10_000}), **coarse)
        scale = np.maximum(np.abs(reference.energy), np.abs(reference.E_c))

        def error(ds) -> float:
            return max(float(np.nanmax(np.abs(ds[v] - reference[v]) / scale)) for v in ("energy", "E_c", "E_e", "E_r"))

        fewest = next(m for m in LADDER if m >= task.law.min_samples()
                      and error(energy_map(robot, task.model_copy(update={"n_samples": m}), **coarse)) <= 1e-3)  # fmt: skip
        runs = {"paper": (task, {}), "rtol": (task, {"rtol": 1e-3}),
                "fewest": (task.model_copy(update={"n_samples": fewest}), {})}  # fmt: skip
        line = []
        for label, kw in ((f"{n} samples", {}), ("rtol 1e-3", {"rtol": 1e-3})):
            ds = energy_map(robot, task, **coarse, **kw)
            chosen = f" (start {ds.attrs['n_samples_start']}, {ds.attrs['n_refined']} of {ds.energy.size} refined)" if kw else ""
            line.append(f"{label}: largest relative error {error(ds):.2g}{chosen}")
        print(f"  {name}: " + "; ".join(line) + f"; fewest fixed samples within 1e-3: {fewest}")
        for threads in (1, parallel.default_threads()):
            times = timed_in_turn({label: on_threads(threads, lambda t=t, kw=kw: energy_map(robot, t, **grid, **kw))
                                   for label, (t, kw) in runs.items()}, args.repeat)  # fmt: skip
            paper, chosen, least = times["paper"][0], times["rtol"][0], times["fewest"][0]
            print(f"    {threads} thread(s): {n} samples {paper:.4f} s, rtol 1e-3 {chosen:.4f} s, "
                  f"{fewest} samples {least:.4f} s; paper time / rtol time {paper / chosen:.2f}, "
                  f"{fewest}-sample time / rtol time {least / chosen:.2f}")


if __name__ == "__main__":
    main()
