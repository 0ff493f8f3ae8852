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

kernel = njit(
    cache=True,
    error_model="numpy",
    nogil=True,
    inline="always",
    fastmath={"contract", "arcp", "reassoc", "nsz"},
)
