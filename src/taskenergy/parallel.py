"""Placements in parallel: contiguous blocks of a batch, taken by the calling thread and a pool.

The compiled kernels release the GIL (``nogil=True``, see :mod:`taskenergy._jit`),
so threads run them truly in parallel.  A batch of n placements is cut into up to
BLOCKS_PER_THREAD x :func:`threads` contiguous blocks, which the calling thread and
threads() - 1 pool threads take in turn; each block is one kernel call writing its
own rows of the result arrays.  Every placement is computed by the same
arithmetic whatever the block it falls in, so results are bitwise identical for
any thread count.  Memory grows by one block's scratch per thread.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable, Hashable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from .errors import InputError

#: Fewest placements worth a thread of their own (below, one call does it all).
MIN_BLOCK = 8
#: Fewest trajectory samples (placements x time samples) worth a block of their own: a block
#: costs ~0.1 ms of Python under the GIL.  SCARA operational batches, 1 thread against 2 at
#: 2**16 / 2**13 / 2**12 (2026-12-17, medians of 30; docs/model-notes.md, "Small batches"):
#: 812 x 157 samples 2.79 against 2.78 / 1.88 / 1.89 ms, 575 x 191 2.43 against 2.42 / 1.74 /
#: 1.72, 111 x 381 1.04 against 1.02 / 0.82 / 0.88, 50 x 200 0.34 against 0.33 / 0.33 / 0.40.
MIN_BLOCK_SAMPLES = 2**13
#: Least compute [s] worth a block of its own, once the cost of a kind of work is known
#: (:func:`for_blocks`): about the ~0.1 ms of Python a block pays.  A robot's sample can cost
#: 200x another's (a SCARA operational map ~9 ns, a UR5 operational population ~1.7 us,
#: 2026-12-25), so a count of samples alone kept a UR5 optimisation's populations of 30
#: candidates on one thread.
#: At the SCARA's 9 ns this is ~11,000 samples, where the batches above split as they did.
MIN_BLOCK_SECONDS = 1e-4
#: Blocks per thread of a batch: see :func:`for_blocks`.  Each block pays ~0.1 ms of Python under
#: the GIL (slices, typing the call, the end points' IK); with 8, a 10,000-placement SCARA TEI map
#: on 2 threads took 6.3-7.6 ms, with 4 4.9-5.9 ms, its energy maps 3-12 % less, a Par4 map 3 % more
#: (2026-12-16).
BLOCKS_PER_THREAD = 4


def default_threads() -> int:
    """numba's own thread count (``NUMBA_NUM_THREADS``, default: the cores)."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


_state = {"threads": 0}
_pools: dict[int, ThreadPoolExecutor] = {}
#: Compute [s] per trajectory sample of each kind of work (:func:`for_blocks`' ``kind``), as the
#: last block of that kind took.
_per_sample: dict[Hashable, float] = {}


def threads() -> int:
    """The number of threads a batch is spread over."""
    return _state["threads"] or default_threads()


def set_threads(n: int | None) -> None:
    """Use ``n`` threads (1 .. 4 x the cores); None restores the default."""
    limit = 4 * (os.cpu_count() or 1)
    if n is not None and not 1 <= n <= limit:
        raise InputError(f"threads = {n}: allowed 1 .. {limit} (4 x the {os.cpu_count()} cores)")
    _state["threads"] = n or 0


@contextmanager
def using_threads(n: int | None) -> Iterator[None]:
    """``n`` threads (:func:`set_threads`; None changes nothing) inside the ``with``, the setting
    before it afterwards."""
    before = _state["threads"]
    if n is not None:
        set_threads(n)
    try:
        yield
    finally:
        _state["threads"] = before


def for_blocks(n: int, run: Callable[[slice], None], samples: int, kind: Hashable | None = None) -> None:
    """Call ``run(rows)`` for contiguous row blocks covering range(n), in parallel; each row is
    one trajectory of ``samples`` time samples.

    With k threads the rows are cut into up to BLOCKS_PER_THREAD x k blocks, which the calling
    thread and k - 1 pool threads take in turn as they finish: the cost of a placement varies
    (an unreachable one costs almost nothing), and with one block per thread the thread with the
    reachable half of a map worked while the other waited.  The caller works too (:class:`_Blocks`).
    A block holds at least MIN_BLOCK rows and as many trajectory samples as take
    MIN_BLOCK_SECONDS at the cost per sample of the last block of the same ``kind`` of work
    (MIN_BLOCK_SAMPLES while none has run, or without a ``kind``); a smaller batch runs in the
    caller's thread.  The blocks change no result, only who computes it.  An error in any block
    is raised here once every block begun has ended.
    """
    cost = _per_sample.get(kind) if kind is not None else None
    least = MIN_BLOCK_SECONDS / cost if cost else MIN_BLOCK_SAMPLES
    rows = max(MIN_BLOCK, math.ceil(least / max(samples, 1)))
    if kind is not None:
        run = _timed(run, samples, kind)
    k = min(threads(), max(1, n // rows))
    if k == 1:
        run(slice(0, n))
        return
    m = min(BLOCKS_PER_THREAD * k, n // rows)
    m = k if m < 2 * k else m  # too few for the threads to balance by taking turns: one each
    bounds = _bounds(n, m, rows)
    blocks = _Blocks([slice(a, b) for a, b in zip(bounds, bounds[1:])], run)
    pool = _pools.get(k - 1) or _pools.setdefault(k - 1, ThreadPoolExecutor(k - 1, thread_name_prefix="taskenergy"))
    for _ in range(k - 1):
        pool.submit(blocks.work)
    blocks.work()
    blocks.wait()


def _timed(run: Callable[[slice], None], samples: int, kind: Hashable) -> Callable[[slice], None]:
    """``run`` that keeps its cost per trajectory sample for ``kind`` (:data:`_per_sample`)."""

    def timed(rows: slice) -> None:
        start = time.perf_counter()
        run(rows)
        work = (rows.stop - rows.start) * samples
        if work > 0:
            _per_sample[kind] = (time.perf_counter() - start) / work

    return timed


def _bounds(n: int, m: int, rows: int) -> list[int]:
    """Bounds of m blocks covering range(n), their sizes in the ratio m : m - 1 : ... : 1 when the
    smallest still holds ``rows`` rows, else equal.

    The threads take the blocks in order, so the last ones taken are the smallest, and a thread
    that draws a costly one near the end keeps the others waiting less: 2 threads, the two
    layouts taking turns map by map in one process (2026-12-17 04:08 UTC, 8 rounds), SCARA maps
    0.973-0.984x the time with shrinking blocks, the Par4 Case-1 map (every placement alike)
    1.003x (docs/model-notes.md, "Later blocks smaller").
    """
    total = m * (m + 1) // 2
    if n // total < rows:
        return [n * i // m for i in range(m + 1)]
    return [n * (j * m - j * (j - 1) // 2) // total for j in range(m + 1)]


class _Blocks:
    """The blocks of one batch, taken in turn by whichever thread asks first.

    The caller takes blocks as well, instead of sleeping until a pool finishes them: one thread
    fewer, and a caller never waits on a pool busy with another caller's blocks.  It waits only
    for the blocks begun elsewhere, not for the pool's threads: one that wakes after the last
    block was taken finds none and ends (docs/model-notes.md, "The caller takes blocks too").
    """

    def __init__(self, blocks: list[slice], run: Callable[[slice], None]) -> None:
        self._next = iter(blocks)
        self._run = run
        self._left = len(blocks)
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._error: BaseException | None = None

    def _take(self) -> slice | None:
        with self._lock:
            return next(self._next, None)

    def _finish(self, error: BaseException | None) -> None:
        with self._lock:
            self._left -= 1
            if error is not None and self._error is None:
                self._error = error
                self._left -= sum(1 for _ in self._next)  # the blocks no thread will take now
            if self._left == 0:
                self._done.set()

    def work(self) -> None:
        """Run blocks until none is left (or one failed)."""
        while (rows := self._take()) is not None:
            try:
                self._run(rows)
            except BaseException as error:  # raised by wait(), in the caller's thread
                self._finish(error)
            else:
                self._finish(None)

    def wait(self) -> None:
        """Return when every block begun has ended; raise the first error of any."""
        self._done.wait()
        if self._error is not None:
            raise self._error
