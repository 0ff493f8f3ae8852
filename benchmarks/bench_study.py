"""A design study (SCARA, 31 x 31 maps of 200-sample moves; 200 designs, or 200 x --scale) on 1 and on 2 Dask workers.

Run: python benchmarks/bench_study.py [--workers 1 2] [--out /tmp/bench_study]

* compute: every block computed in this process (``compute_block``), one
  thread as in a worker, timed block by block before and after the cluster runs, the faster
  of the two kept: the work a block is.
* 1 and 2 workers: LocalClusters (processes, one thread each), started and
  warmed before the clock starts, run in turn ``--repeat`` times, the fastest
  kept; the time of ``run_study`` on a fresh store
  (template, submission, results, every block written by this client).
* overhead (1 worker, from Dask's task stream of the same run, so immune to the
  machine's drift): the wall time less the blocks' compute on the worker, per
  block (every cost of the run: store, client, dispatch, transfer, the last
  write), and apart from it the worker's idle time between two blocks (what the
  scheduler, the transfer and the writer cost a block once the run is going).
* machine ceiling: n x (one worker computing a block alone) / (every worker
  computing it at once), per round: what n workers can give on this machine
  with no scheduler, client or writer in the way.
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


def _compute_for(study: st.Study, region: st.Region, times: int) -> float:
    """Seconds to compute a block ``times`` times on one thread (runs on a worker)."""
    t0 = time.perf_counter()
    for _ in range(times):
        st.compute_block(study, region, 1)
    return time.perf_counter() - t0


def ceiling(client, study: st.Study, times: int = 4) -> float:
    """What the machine gives n workers with no scheduler in the way: n x (one worker computing
    the first block ``times`` times alone) / (every worker doing the same at once, the slowest)."""
    workers = list(client.scheduler_info()["workers"])
    region = st.plan_blocks(study.shape, st.block_shape(study))[0]
    alone = client.submit(_compute_for, study, region, times, workers=workers[:1], pure=False).result()
    together = max(client.gather([client.submit(_compute_for, study, region, times, workers=[w], pure=False)
                                  for w in workers]))  # fmt: skip
    return len(workers) * alone / together


def on_clusters(studies: dict[str, st.Study], workers: list[int], folder: Path, repeat: int) -> tuple[dict, dict, list]:
    """Wall times [s] of each study on warmed LocalClusters of each worker count, all alive at
    once and run in turn ``repeat`` times (this machine's speed drifts between spells, so the
    counts are compared within one round), the fastest kept; and, for that run, the blocks'
    (start, stop) of compute on the workers [s, from Dask's task stream], per worker; and
    per round the machine's :func:`ceiling` for the most workers."""
    from contextlib import ExitStack

    from dask.distributed import Client, LocalCluster, get_task_stream

    env = {"NUMBA_CACHE_DIR": str(cache_folder())}
    walls: dict[int, dict[str, float]] = {n: {} for n in workers}
    ceilings: list[float] = []
    streams: dict[int, dict[str, dict]] = {n: {} for n in workers}
    with ExitStack() as stack:
        clusters = {n: stack.enter_context(LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                        dashboard_address=":0", silence_logs=40, env=env))
                    for n in workers}  # fmt: skip
        observers = {n: stack.enter_context(Client(c)) for n, c in clusters.items()}
        warm = st.parse_study("block = 1\n" + STUDY.replace(", 31]", ", 2]"))  # every worker gets a block
        for n, cluster in clusters.items():
            st.run_study(warm, folder / f"warm{n}.zarr", scheduler=cluster.scheduler_address, restart=True)
        for _ in range(repeat):
            ceilings.append(ceiling(observers[max(workers)], studies["auto"]))
            for name, study in studies.items():
                for n, cluster in clusters.items():
                    out = folder / f"{name}_w{n}.zarr"
                    shutil.rmtree(out, ignore_errors=True)
                    with get_task_stream(client=observers[n]) as ts:
                        t0 = time.perf_counter()
                        report = st.run_study(study, out, scheduler=cluster.scheduler_address)
                        wall = time.perf_counter() - t0
                    assert report.computed == report.blocks and not report.failures
                    if wall < walls[n].get(name, float("inf")):
                        walls[n][name] = wall
                        per_worker: dict[str, list] = {}
                        for rec in ts.data:
                            for ss in rec["startstops"]:
                                if ss["action"] == "compute":
                                    per_worker.setdefault(rec["worker"], []).append((ss["start"], ss["stop"]))
                        streams[n][name] = {w: sorted(v) for w, v in per_worker.items()}
    return walls, streams, ceilings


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
    walls, streams, ceilings = on_clusters(studies, args.workers, args.out, args.repeat)
    print(f"machine ceiling for {max(args.workers)} workers (the same block on each at once, no scheduler): "
          f"median {statistics.median(ceilings):.2f}x, range {min(ceilings):.2f}-{max(ceilings):.2f}x")
    # the best of two in-process timings per block, before and after the cluster runs (a shared machine)
    blocks = {name: [min(a, b) for a, b in zip(before[name], block_times(study))] for name, study in studies.items()}
    for name, study in studies.items():
        times = blocks[name]
        compute, mean = sum(times), statistics.mean(times)
        print(f"{name}: {len(times)} blocks of {st.block_shape(study)} designs; compute in one process "
              f"{compute:.2f} s, per block median {statistics.median(times) * 1e3:.0f} ms, max {max(times) * 1e3:.0f} ms")  # fmt: skip
        for n in args.workers:
            wall = walls[n][name]
            on_workers = sum(b - a for runs in streams[n][name].values() for a, b in runs)
            print(f"  {n} worker(s): {wall:.2f} s; the blocks' compute on the workers {on_workers:.2f} s"
                  + (f"; speedup {walls[1][name] / wall:.2f}x" if 1 in walls and n != 1 else ""))  # fmt: skip
        if 1 in walls:
            # one worker computes the blocks one after the other: all of the wall time that is not
            # a block's compute on it (same run, so immune to the machine's drift) is what the
            # study's machinery costs: store, client, dispatch, transfer, the last write
            (runs,) = streams[1][name].values()
            on_worker = sum(b - a for a, b in runs)
            per_block = (walls[1][name] - on_worker) / len(runs)
            gaps = [b0 - a1 for (_, a1), (b0, _) in zip(runs, runs[1:])]
            print(f"  1 worker, wall - the blocks' compute: {per_block * 1e3:.1f} ms per block = "
                  f"{100 * per_block * len(runs) / on_worker:.1f} % of the compute (all costs of the run)")  # fmt: skip
            print(f"  1 worker, idle between two blocks (dispatch): median {statistics.median(gaps) * 1e3:.1f} ms = "
                  f"{100 * statistics.median(gaps) * len(runs) / on_worker:.1f} % of the mean block; before the first "
                  f"and after the last: {(walls[1][name] - on_worker - sum(gaps)):.2f} s")  # fmt: skip
        store = args.out / f"{name}_w{args.workers[-1]}.zarr"
        files = [f for f in store.rglob("*") if f.is_file()]
        print(f"  store: {sum(f.stat().st_size for f in files) / 1e3:.0f} kB in {len(files)} files")


if __name__ == "__main__":
    main()
