"""The polynomial sincos and atan2 against numpy: ulp bounds, quadrants and octants, limits, and no
library call left."""

import math
import re

import numpy as np
import pytest
from numba import njit

from taskenergy.sincos import LIMIT, atan2, sincos


@njit
def _both(x, s, c):
    for i in range(x.size):
        s[i], c[i] = sincos(x[i])


@njit
def _angles(y, x, out):
    for i in range(y.size):
        out[i] = atan2(y[i], x[i])


def _atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.empty_like(y)
    _angles(y, x, out)
    return out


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


@pytest.mark.parametrize("scale", [1.0, 1e3, 1e-300, 1e300])
def test_atan2_within_2_ulp_of_numpy(scale):
    rng = np.random.default_rng(11)
    y, x = rng.uniform(-1, 1, (2, 400_000)) * scale
    assert _ulp(_atan2(y, x), np.arctan2(y, x)) <= 2


def test_atan2_near_the_octant_boundaries():
    """Next to multiples of pi/8 (where the reduction to |t| <= tan(pi/8) changes branch, and the
    octant), on the unit circle and on the axes."""
    k = np.arange(-16, 17, dtype=float) * math.pi / 8
    theta = np.concatenate([k, *(np.nextafter(k, d) for d in (np.inf, -np.inf)),
                            np.linspace(-math.pi, math.pi, 100_001)])  # fmt: skip
    y, x = np.sin(theta), np.cos(theta)
    assert _ulp(_atan2(y, x), np.arctan2(y, x)) <= 2
    y, x = np.array([0.0, 1.0, -1.0, 0.0, 0.0, 5e-324]), np.array([0.0, 0.0, 0.0, 1.0, -1.0, 5e-324])
    np.testing.assert_array_equal(_atan2(y, x), [0.0, math.pi / 2, -math.pi / 2, 0.0, math.pi, math.pi / 4])
    assert np.isnan(_atan2(np.array([np.nan, 1.0]), np.array([1.0, np.nan]))).all()


def test_a_loop_over_atan2_vectorises_without_library_calls():
    """As for sincos: LLVM inlines atan2 only while it is small enough, and a loop that calls it stays
    scalar."""
    y = np.linspace(-3.0, 3.0, 64)
    _atan2(y, y[::-1].copy())
    asm = _angles.inspect_asm(_angles.signatures[0])
    body = asm[: asm.index(".Lfunc_end0")]
    assert "call" not in body
    assert re.search(r"\tv\w+pd\t.*%[yz]mm", body)
