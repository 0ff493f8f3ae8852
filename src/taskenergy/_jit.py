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

The kernels that Python calls are marked :func:`entry`: they are compiled in a
child process and every process runs them as loaded from the disk cache, so
the same inputs give the same bits in every process (:class:`Entry`).
"""

import functools
import hashlib
import importlib
import os
import pickle
import subprocess
import sys
import threading
from pathlib import Path

import llvmlite.binding as llvm
import numba
from numba import njit
from numba.core.typing.typeof import Purpose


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


# --------------------------------------------------------------------------
# Kernels called from Python: compiled in a child process
# --------------------------------------------------------------------------

_BUILD_LOCK = threading.Lock()


class Entry:
    """A compiled kernel that Python calls (a batch over placements), built in a child process.

    The first call with new argument types in a process whose disk cache lacks them runs a
    child Python that compiles them into the cache; this process then loads them from there,
    like every later one.  So no process ever runs code it compiled itself: the code that a
    process has just compiled is linked with the freshly compiled code of the functions it
    calls, which the optimiser may fuse and re-associate otherwise than the cached code, and
    a process that had compiled anything (even another robot's kernel) gave energies up to
    1 ulp apart from one that loaded everything (2026-12-16: 348 of 1524 of a SCARA map,
    3992 of 16200 of a Par4 map; docs/model-notes.md).  A child that fails (no cache folder
    can be written, no process can be started) leaves the compile to this process.
    """

    def __init__(self, dispatcher) -> None:
        self.dispatcher = dispatcher
        functools.update_wrapper(self, dispatcher.py_func)
        self._built: set[tuple] = set()

    def __call__(self, *args):
        signature = tuple(numba.typeof(a, Purpose.argument) for a in args)
        if signature not in self._built:
            with _BUILD_LOCK:  # the threads of one batch wait for one build
                if signature not in self._built:
                    _build(self, signature)
                    self._built.add(signature)
        return self.dispatcher(*args)


def entry(dispatcher) -> Entry:
    """Mark a compiled kernel (any policy above) as one that Python calls: see :class:`Entry`.

    Under ``NUMBA_DISABLE_JIT`` (a plain Python function) it stays as it is.
    """
    return Entry(dispatcher) if hasattr(dispatcher, "py_func") else dispatcher


def _marker(name: str, signature: tuple) -> Path:
    """The file that says the cache holds ``name`` compiled for ``signature`` on this CPU."""
    cpu = llvm.get_host_cpu_name(), llvm.get_host_cpu_features().flatten()
    key = repr((name, signature, numba.__version__, cpu))
    return cache_folder() / "built" / hashlib.sha256(key.encode()).hexdigest()[:32]


def _build(kernel_entry: Entry, signature: tuple) -> None:
    py = kernel_entry.dispatcher.py_func
    name = f"{py.__module__}:{py.__qualname__}"
    if _marker(name, signature).exists():
        return
    package_root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_folder()),
           "PYTHONPATH": os.pathsep.join(filter(None, (package_root, os.environ.get("PYTHONPATH"))))}  # fmt: skip
    try:
        subprocess.run([sys.executable, "-c", "from taskenergy._jit import build_here; build_here()"],
                       input=pickle.dumps((name, signature)), env=env, check=True, capture_output=True)  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        pass  # the call below compiles in this process


def build_here() -> None:
    """The child: compile the kernel named on stdin into the disk cache, then leave the marker."""
    name, signature = pickle.loads(sys.stdin.buffer.read())
    module, qualname = name.split(":")
    kernel_entry = getattr(importlib.import_module(module), qualname)
    kernel_entry.dispatcher.compile(signature)
    marker = _marker(name, signature)
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.touch()
