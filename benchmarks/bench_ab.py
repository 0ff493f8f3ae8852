"""Before/after in one process: the maps of bench_speed.py with an earlier version of the package
and with this one, their runs taking turns, and the ratio after/before paired round by round.

Run: python benchmarks/bench_ab.py [--before HEAD~1] [--rounds 16] [--maps "par4 case1" ...]
     [--points 100] [--same] [--threads 1]
The earlier version (``--before``, any git revision of this checkout) is taken from git, copied
under the name ``taskenergy_before`` and imported beside ``taskenergy`` (the sources of this
checkout, ``src/``), each with its own compile cache.  This machine's speed drifts by up to 2x
between spells, minutes apart; within a round the two versions run seconds apart, and each
round alternates which goes first.  Per map (warm): the median and least time of each version
[ms] and the median and quartiles of after/before over the rounds; on one thread (the default)
the calling thread's CPU time, which does not count the waits of a shared machine, and with
``--threads N`` > 1 the wall time (the CPU time of the pool's threads is not the caller's).  Two
copies of the same code differ by 2-9 % on the SCARA maps on one thread, the same way in every
run of one machine state (not through the order of the runs, which alternates; likely where the
machine code lands), and by 10-26 % on two threads (2026-12-17): ``--same`` times this checkout
against a copy of itself, the resolution to read ratios against.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable
from datetime import datetime, timezone
from io import BytesIO
from pathlib import Path

import numpy as np
from _common import machine
from bench_speed import MAPS

ROOT = Path(__file__).resolve().parents[1]
BEFORE = "taskenergy_before"


def package_copy(revision: str | None, folder: Path) -> None:
    """``src/taskenergy`` at git ``revision`` (None: this checkout's files) as the package
    ``taskenergy_before`` in ``folder``.

    Its absolute references to itself (package data, the child process that compiles ahead) are
    renamed, so that the copy reads its own files and compiles its own functions."""
    target = folder / BEFORE
    if revision is None:
        shutil.copytree(ROOT / "src" / "taskenergy", target, ignore=shutil.ignore_patterns("__pycache__"))
    else:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "src/taskenergy"],
                                 capture_output=True, check=True).stdout  # fmt: skip
        with tarfile.open(fileobj=BytesIO(archive)) as tar:
            tar.extractall(folder, filter="data")
        (folder / "src" / "taskenergy").rename(target)
    for path in target.rglob("*.py"):
        text = path.read_text()
        renamed = text.replace('"taskenergy.', f'"{BEFORE}.').replace("from taskenergy.", f"from {BEFORE}.")
        if renamed != text:
            path.write_text(renamed)


def map_calls(package: str, names: list[str], points: int, threads: int = 1) -> dict[str, Callable[[], object]]:
    """The energy map (and for a SCARA map its TEI map) of each of ``names`` with ``package``,
    on ``points`` x ``points`` placements of the bench_speed grid, on ``threads`` threads."""
    te = importlib.import_module(package)
    sweep, tasks = (importlib.import_module(f"{package}.{m}") for m in ("sweep", "tasks"))
    importlib.import_module(f"{package}.parallel").set_threads(threads)
    calls = {}
    for name in names:
        robot_name, kw, grid, n = MAPS[name]
        grid = {k: (np.linspace(v[0], v[-1], points) if np.ndim(v) else v) for k, v in grid.items()}
        robot, task = te.get_robot(robot_name), tasks.SegmentTask(n_samples=n, **kw)
        calls[name] = lambda robot=robot, task=task, grid=grid: sweep.energy_map(robot, task, **grid)
        if robot_name == "scara":
            calls[f"{name} TEI"] = lambda robot=robot, task=task, grid=grid: sweep.energy_map(
                robot, task, **grid, energy=False, tei=True)  # fmt: skip
    return calls


def paired(before: dict, after: dict, rounds: int, clock: Callable[[], float]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Times [ms] on ``clock`` of ``rounds`` calls of each map with each version, taking turns."""
    for fn in (*before.values(), *after.values()):  # compile or load, then warm
        fn()
    times = {name: ([], []) for name in before}
    for r in range(rounds):
        for name in before:
            order = ((0, before), (1, after)) if r % 2 else ((1, after), (0, before))
            for side, calls in order:
                t0 = clock()
                calls[name]()
                times[name][side].append(1e3 * (clock() - t0))
    return {name: (np.array(a), np.array(b)) for name, (a, b) in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", default="HEAD", help="git revision of the earlier version (default HEAD)")
    ap.add_argument("--rounds", type=int, default=16)
    ap.add_argument("--maps", nargs="+", default=["par4 case1", "scara poly3 operational", "scara poly3 joint"],
                    choices=sorted(MAPS))  # fmt: skip
    ap.add_argument("--points", type=int, default=100, help="placements per side of each map")
    ap.add_argument("--same", action="store_true", help="this checkout against a copy of itself")
    ap.add_argument("--threads", type=int, default=1, help="threads of the maps (above 1: wall time)")
    ap.add_argument("--warm", help=argparse.SUPPRESS)  # a child: compile the copy in this folder into its cache
    args = ap.parse_args()
    if args.rounds < 1 or args.points < 2 or not 1 <= args.threads <= 4 * (os.cpu_count() or 1):
        ap.error(f"--rounds {args.rounds}, --points {args.points}, --threads {args.threads}: allowed rounds >= 1, "
                 f"points >= 2, threads 1 .. {4 * (os.cpu_count() or 1)}")  # fmt: skip
    label = "this checkout (a copy)"
    if not args.same:
        found = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", "--short",
                                f"{args.before}^{{commit}}"], capture_output=True, text=True)  # fmt: skip
        if found.returncode:
            ap.error(f"--before {args.before}: not a git revision of {ROOT}")
        label = found.stdout.strip()
    sys.path.insert(0, str(ROOT / "src"))
    if args.warm:
        sys.path.insert(0, args.warm)
        for package in (BEFORE, "taskenergy"):
            for fn in map_calls(package, args.maps, args.points).values():
                fn()
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        package_copy(None if args.same else args.before, folder)
        # Both versions compiled afresh by a process of their own into caches of this run, and
        # loaded from there by this one: both run the same way (code compiled in the measuring
        # process itself ran up to 8 % faster than the same code loaded, 2026-12-16).
        os.environ["XDG_CACHE_HOME"] = str(folder / "cache")
        subprocess.run([sys.executable, __file__, "--warm", str(folder), "--points", str(args.points),
                        "--maps", *args.maps], check=True)  # fmt: skip
        sys.path.insert(0, str(folder))
        now = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        threads = "one thread, CPU time" if args.threads == 1 else f"{args.threads} threads, wall time"
        print(f"{machine()}, {now}; {threads}; before: {label}, after: this checkout; "
              f"{args.points}x{args.points} placements, {args.rounds} rounds")  # fmt: skip
        after = map_calls("taskenergy", args.maps, args.points, args.threads)
        before = map_calls(BEFORE, args.maps, args.points, args.threads)
        clock = time.thread_time if args.threads == 1 else time.perf_counter
        for name, (a, b) in paired(before, after, args.rounds, clock).items():
            r = b / a
            q1, med, q3 = np.quantile(r, [0.25, 0.5, 0.75])
            print(f"  {name:32s} before {np.median(a):7.2f} ms (least {a.min():7.2f})  after {np.median(b):7.2f} ms "
                  f"(least {b.min():7.2f})  after/before {med:.3f} ({q1:.3f}-{q3:.3f})")  # fmt: skip


if __name__ == "__main__":
    main()
