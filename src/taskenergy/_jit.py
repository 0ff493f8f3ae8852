"""The one compilation policy of every taskenergy kernel.

``cache=True`` keeps the compiled machine code on disk between runs;
``error_model="numpy"`` makes a division by zero give inf/NaN (which the
kernels mask) instead of raising inside the hot loop; ``inline="always"``
lets the per-equation functions dissolve into the loops that call them.

The compiled pipeline inlines each robot's code, but numba keys its disk
cache on the source file of the outer kernel only.  So the cache lives in a
folder named after a hash of all of taskenergy's sources: any edit to any
module compiles afresh instead of running stale code.  An explicit
``NUMBA_CACHE_DIR`` is respected.

``fastmath`` allows contraction into FMAs, reciprocal division, reassociation
and signed-zero freedom, but not ``nnan``/``ninf``: the kernels mark
unreachable samples with NaN and must keep seeing them.
"""

import hashlib
import os
from pathlib import Path

import llvmlite.binding as llvm
import numba
from numba import njit


def _cache_dir() -> Path:
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.read_bytes())
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "taskenergy" / f"numba-{digest.hexdigest()[:16]}"


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(_cache_dir())


def cache_folder() -> Path:
    """Where the compiled kernels are kept between runs."""
    return Path(numba.config.CACHE_DIR)


def is_cached(module: str) -> bool:
    """Whether the disk cache holds compiled kernels of ``module`` (e.g. "scara")."""
    return any(cache_folder().rglob(f"{module}.*.nbi"))

# LLVM vectorises a loop only if it needs at most 8 runtime checks that its
# arrays do not overlap (the default); a robot hook reads 9 path rows and
# writes 18 joint rows, far more.  The checks run once per loop entry (one
# trajectory), not per sample, so a higher limit costs nothing measurable and
# lets the per-sample loops run 4 samples per instruction (AVX2).
# Without ``-hoist-runtime-checks=false`` LLVM widens the checks of a loop over
# samples nested in a loop over joints to the rows of all joints at once:
# rows j and j + 1 of two buffers then "overlap", the check fails on every
# trajectory and the scalar copy of the loop runs (the Par4 hook: 2.5x slower).
for _option in (
    "-runtime-memory-check-threshold=512",
    "-vectorize-memory-check-threshold=512",
    "-hoist-runtime-checks=false",
):
    llvm.set_option("taskenergy", _option)

_FASTMATH = {"contract", "arcp", "reassoc", "nsz"}

kernel = njit(cache=True, error_model="numpy", nogil=True, inline="always", fastmath=_FASTMATH)

#: The same policy without numba-level inlining, for large per-trajectory
#: routines (the serial-arm hooks): inlining them into every caller's IR
#: multiplies compile time for a call that happens once per trajectory.
routine = njit(cache=True, error_model="numpy", nogil=True, fastmath=_FASTMATH)

#: The same as ``routine`` without numba's reference counting (its runtime, NRT), for loops that
#: allocate nothing: every array they touch belongs to the caller, which outlives the call, so no
#: reference needs counting.  Numba otherwise emits an atomic incref/decref pair per array read
#: from a tuple field, and its pruner keeps them inside branches: half of the serial-arm
#: operational hook's time (2165 -> 1263 ns per UR5 sample, 2026-12-16).
uncounted = njit(cache=True, error_model="numpy", nogil=True, fastmath=_FASTMATH, _nrt=False)

# The three policies without re-association (``reassoc``), for the code of a function that is
# called, not inlined: the serial arms' hooks and everything they inline (robots/chain.py,
# robots/serial.py).  A called function is linked into its caller and optimised once more there;
# where its sums may be re-associated, that second optimisation chose other orders than the
# first, and the code a process had just compiled and the code a later process loaded from the
# cache gave energies 1 ulp apart (115 of 288 of a UR5 map, 2026-12-16; 0 without reassoc, at
# the same speed).  Numba lowers inlined code with the inlined function's own flags, so the
# policy belongs to every function whose code ends up inside a called one.
_LINKED = _FASTMATH - {"reassoc"}
linked_kernel = njit(cache=True, error_model="numpy", nogil=True, inline="always", fastmath=_LINKED)
linked_routine = njit(cache=True, error_model="numpy", nogil=True, fastmath=_LINKED)
linked_uncounted = njit(cache=True, error_model="numpy", nogil=True, fastmath=_LINKED, _nrt=False)
