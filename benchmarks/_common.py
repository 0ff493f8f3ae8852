"""Helpers shared by the benchmark scripts: the machine's name and warm timings.

Importing it keeps freed memory in the process (:func:`taskenergy.heap.keep_freed`), as the
command line and the study's workers do: the benchmarks time what they run.
"""

from __future__ import annotations

import statistics
import subprocess
import time
from collections.abc import Callable

from taskenergy import heap

heap.keep_freed()


def machine() -> str:
    """CPU model name from ``lscpu`` ("unknown" if it cannot be read), the vectors the kernels
    prefer (:data:`taskenergy._jit.WIDE_VECTORS`) and whether freed memory is kept."""
    name = "unknown"
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        out = ""
    for line in out.splitlines():
        if line.startswith("Model name:"):
            name = line.split(":", 1)[1].strip()
    from taskenergy._jit import WIDE_VECTORS as wide

    return f"{name} ({'512' if wide else '256'}-bit vectors, freed memory {'kept' if heap.is_kept() else 'returned'})"


def timed(fn: Callable[[], object], repeat: int, warm_up: bool = True) -> tuple[float, float, float]:
    """Median, min and max wall time [s] of ``repeat`` calls of ``fn``, after one warm-up call."""
    if warm_up:
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), max(times)


def timed_in_turn(fns: dict[str, Callable[[], object]], repeat: int) -> dict[str, tuple[float, float, float]]:
    """:func:`timed` of several functions whose calls take turns (one call of each per round, after
    a warm-up call of each), so that a drift of the machine's speed hits them alike."""
    for fn in fns.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    return {name: (statistics.median(t), min(t), max(t)) for name, t in times.items()}
