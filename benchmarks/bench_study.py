"""A design study (SCARA, 31 x 31 maps of 200-sample moves; 200 designs, or 200 x --scale) on 1 and on 2 Dask workers.

Run: python benchmarks/bench_study.py [--workers 1 2] [--out /tmp/bench_study]

* compute: every block computed in this process (``compute_block``), one
  thread as in a worker, timed block by block before and after the cluster runs, the faster
  of the two kept: the work a block is.
* 1 and 2 workers: LocalClusters (processes, one thread each), started and
  warmed before the clock starts, run in turn ``--repeat`` times, the fastest
  kept; the time of ``run_study`` on a fresh store
  (template, submission, results, every block written by this client).
* overhead per block: (1-worker wall time - the blocks' compute) / blocks,
  against the mean block's compute: what the scheduler, the transfer of
  results and the writes cost a block.
* store: bytes of the files of the finished store, and their count.
"""

from __future__ import annotations

import argparse
import datetime
import os
import shutil
import statistics
import time
from pathlib import Path

from _common import machine

from taskenergy import study as st
from taskenergy._jit import cache_folder

STUDY = """
robot = "scara"
variant = "paper"
[task]
case = "poly3-joint"
[placements]
d = [0.35, 0.65, 31]
theta = [0.0, 3.1416, 31]
phi = 0.0
z = -0.1
[design]
m_p = [0.0, 0.5, 1.0, 1.5, 2.0]
T = [0.6, 0.7, 0.8, 0.9, 1.0]
"k_r[1]" = [0.01, 0.0125, 0.015, 0.02]
[[design.motor]]
name = "paper"
"k_t[1]" = 0.28
"R[1]" = 0.39
[[design.motor]]
name = "high-torque"
"k_t[1]" = 0.40
"R[1]" = 0.55
"""


def block_times(study: st.Study) -> list[float]:
    """Wall time [s] of each block computed in this process on one thread, as a worker
    computes it (NUMBA_NUM_THREADS=1; no scheduler, no writes)."""
    from taskenergy import parallel

    parallel.set_threads(1)
    times = []
    for region in st.plan_blocks(study.shape, st.block_shape(study)):
        t0 = time.perf_counter()
        st.compute_block(study, region)
        times.append(time.perf_counter() - t0)
    parallel.set_threads(None)
    return times


def on_clusters(studies: dict[str, st.Study], workers: list[int], folder: Path, repeat: int) -> tuple[dict, dict]:
    """Wall times [s] of each study on warmed LocalClusters of each worker count, all alive at
    once and run in turn ``repeat`` times (this machine's speed drifts between spells, so the
    counts are compared within one round), the fastest kept; and, for that run, the
    (block, time [s] from the start) of each block written."""
    from contextlib import ExitStack

    from dask.distributed import LocalCluster

    env = {"NUMBA_CACHE_DIR": str(cache_folder()), "NUMBA_NUM_THREADS": "1"}
    walls: dict[int, dict[str, float]] = {n: {} for n in workers}
    stamps: dict[int, dict[str, list]] = {n: {} for n in workers}
    with ExitStack() as stack:
        clusters = {n: stack.enter_context(LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                        dashboard_address=":0", silence_logs=40, env=env))
                    for n in workers}  # fmt: skip
        warm = st.parse_study("block = 1\n" + STUDY.replace(", 31]", ", 2]"))  # every worker gets a block
        for n, cluster in clusters.items():
            st.run_study(warm, folder / f"warm{n}.zarr", scheduler=cluster.scheduler_address, restart=True)
        for _ in range(repeat):
            for name, study in studies.items():
                for n, cluster in clusters.items():
                    out = folder / f"{name}_w{n}.zarr"
                    shutil.rmtree(out, ignore_errors=True)
                    marks: list = []
                    t0 = time.perf_counter()
                    report = st.run_study(study, out, scheduler=cluster.scheduler_address,
                                          progress=lambda k, failure: marks.append((k, time.perf_counter() - t0)))  # fmt: skip
                    wall = time.perf_counter() - t0
                    assert report.computed == report.blocks and not report.failures
                    if wall < walls[n].get(name, float("inf")):
                        walls[n][name], stamps[n][name] = wall, marks
    return walls, stamps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--block", type=int, nargs="*", default=[], help="designs per block besides the automatic size")
    ap.add_argument("--out", type=Path, default=Path("/tmp/bench_study"))
    ap.add_argument("--scale", type=int, default=1, help="payload values x this: 200 x scale designs")
    ap.add_argument("--repeat", type=int, default=3, help="rounds over the worker counts (the fastest kept)")
    args = ap.parse_args()
    text = STUDY.replace("m_p = [0.0, 0.5, 1.0, 1.5, 2.0]", f"m_p = {[round(2 * i / (5 * args.scale - 1), 4) for i in range(5 * args.scale)]}")
    args.out.mkdir(parents=True, exist_ok=True)
    studies = {"auto": st.parse_study(text)} | {f"block{b}": st.parse_study(f"block = {b}\n{text}") for b in args.block}
    first = studies["auto"]
    st.warm_kernels(first)
    print(f"# {datetime.date.today()}, {machine()}, {os.cpu_count()} cores; "
          f"{first.n_designs} designs x 31 x 31 placements x {first.task_for({}).n_samples} samples")  # fmt: skip
    before = {name: block_times(study) for name, study in studies.items()}
    walls, stamps = on_clusters(studies, args.workers, args.out, args.repeat)
    # the best of two in-process timings per block, before and after the cluster runs (a shared machine)
    blocks = {name: [min(a, b) for a, b in zip(before[name], block_times(study))] for name, study in studies.items()}
    for name, study in studies.items():
        times = blocks[name]
        compute, mean = sum(times), statistics.mean(times)
        print(f"{name}: {len(times)} blocks of {st.block_shape(study)} designs; compute in one process "
              f"{compute:.2f} s, per block median {statistics.median(times) * 1e3:.0f} ms, max {max(times) * 1e3:.0f} ms")  # fmt: skip
        for n in args.workers:
            wall = walls[n][name]
            print(f"  {n} worker(s): {wall:.2f} s" + (f", speedup {walls[1][name] / wall:.2f}x" if 1 in walls and n != 1 else ""))
        if 1 in walls:
            per_block = (walls[1][name] - compute) / len(times)
            print(f"  wall - compute, per block (1 worker): {per_block * 1e3:.1f} ms = {100 * per_block / mean:.1f} % "
                  f"of the mean block's {mean * 1e3:.0f} ms (includes the run's fixed costs)")  # fmt: skip
            # one worker computes the blocks one after the other: the gap between two writes is the
            # block's compute plus what the scheduler, the transfer and the write add to it
            marks = stamps[1][name]
            gaps = [(b - a) - times[k] for (_, a), (k, b) in zip(marks, marks[1:])]
            fixed = marks[0][1] - times[marks[0][0]]
            print(f"  per block, between consecutive writes (1 worker): median {statistics.median(gaps) * 1e3:.1f} ms "
                  f"= {100 * statistics.median(gaps) / mean:.1f} % of the mean block; fixed per run (store, client, "
                  f"first dispatch) {fixed:.2f} s")  # fmt: skip
        store = args.out / f"{name}_w{args.workers[-1]}.zarr"
        files = [f for f in store.rglob("*") if f.is_file()]
        print(f"  store: {sum(f.stat().st_size for f in files) / 1e3:.0f} kB in {len(files)} files")


if __name__ == "__main__":
    main()
