"""The polynomial sincos against numpy: ulp bound, quadrants, limits, and no library call left."""

import math
import re

import numpy as np
import pytest
from numba import njit

from taskenergy.sincos import LIMIT, sincos


@njit
def _both(x, s, c):
    for i in range(x.size):
        s[i], c[i] = sincos(x[i])


def _sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s, c = np.empty_like(x), np.empty_like(x)
    _both(x, s, c)
    return s, c


def _ulp(ours: np.ndarray, exact: np.ndarray) -> float:
    return float(np.max(np.abs(ours - exact) / np.spacing(np.abs(exact))))


@pytest.mark.parametrize(("span", "bound"), [(1.0, 1), (100.0, 1), (1e4, 2), (LIMIT, 2)])
def test_within_a_few_ulp_of_numpy(span, bound):
    x = np.random.default_rng(7).uniform(-span, span, 400_000)
    s, c = _sincos(x)
    assert _ulp(s, np.sin(x)) <= bound
    assert _ulp(c, np.cos(x)) <= bound


def test_near_the_quadrant_boundaries():
    """Next to multiples of pi/4 (where r changes branch) and of pi/2 (where a result crosses zero)."""
    k = np.arange(-4000, 4001, dtype=float)
    x = np.concatenate([k * math.pi / 4, np.nextafter(k * math.pi / 4, np.inf), np.nextafter(k * math.pi / 4, -np.inf)])
    s, c = _sincos(x)
    assert _ulp(s, np.sin(x)) <= 2
    assert _ulp(c, np.cos(x)) <= 2


def test_outside_the_limit_and_non_finite_are_nan():
    x = np.array([np.nan, np.inf, -np.inf, np.nextafter(LIMIT, np.inf), -2 * LIMIT])
    s, c = _sincos(x)
    assert np.isnan(s).all() and np.isnan(c).all()
    s, c = _sincos(np.array([LIMIT, -LIMIT]))
    assert np.isfinite(s).all() and np.isfinite(c).all()


def test_a_loop_over_it_vectorises_without_library_calls():
    """The reason it exists: no call left in the loop, packed (ymm/zmm) arithmetic, and no
    lane-by-lane conversion between int64 and double (an integer k cost 2x, AVX2 having none)."""
    x = np.linspace(-3.0, 3.0, 64)
    _sincos(x)
    asm = _both.inspect_asm(_both.signatures[0])
    body = asm[: asm.index(".Lfunc_end0")]  # the loop's own function, before the Python wrappers
    assert "call" not in body
    assert re.search(r"\tv\w+pd\t.*%[yz]mm", body)  # packed doubles, 4 or 8 per instruction
    assert not re.search(r"\tv?cvtt?(sd2si|si2sd)", body)  # scalar double <-> integer
