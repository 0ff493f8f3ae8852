"""The one compilation policy of every taskenergy kernel.

``cache=True`` keeps the compiled machine code on disk between runs;
``error_model="numpy"`` makes a division by zero give inf/NaN (which the
kernels mask) instead of raising inside the hot loop.
"""

from numba import njit

kernel = njit(cache=True, error_model="numpy", nogil=True, inline="always")
