"""sin, cos and atan2 without a library call, so that loops over samples vectorise.

The PyPI build of llvmlite has no vector math library (SVML), so a loop that
calls ``math.sin`` or ``np.cos`` per sample runs one sample per instruction
and pays a libm call each time; numpy's own ``arctan2`` is libm's too where the
CPU has no AVX-512 (41 ns a value on the AMD EPYC VM, 2026-12-17).
:func:`sincos` and :func:`atan2` are straight-line arithmetic that LLVM
inlines and vectorises (4 values per AVX2 instruction).

:func:`sincos`:

1. Range reduction (Cody and Waite, 1980): x = k pi/2 + r with k the nearest
   integer to 2x/pi and |r| <= pi/4.  pi/2 is split into three parts,
   P1 + P2 + P3, the first two with 33 significant bits, so that k P1 and
   k P2 are exact for |k| <= 2^20 and r keeps about 119 bits of pi/2.
2. sin r and cos r by the minimax polynomials of fdlibm's ``k_sin``/``k_cos``
   (Sun Microsystems, 1993; degree 13 and 14, error below 2^-58 on [-pi/4,
   pi/4]); cos r as w + ((1 - w) - r^2/2 + r^4 p(r^2)) with w = 1 - r^2/2,
   which keeps the rounding of the large term exact.
3. The quadrant k mod 4 by selects on floats (no float-to-integer conversion,
   which AVX2 lacks for doubles).  So k is ``np.floor``, a float: numba's
   ``math.floor`` returns an int64, and its conversions to and from double took
   4.0 ns a value against 1.9 ns, the same bits (2026-12-17, AMD EPYC, AVX2).

Accuracy: within 2 ulp of numpy's sin and cos for |x| <= 2^20 pi/2 (about
1.6e6 rad; 1 ulp for |x| <= 100; tested).  sin(-0.0) is +0.0 (the sign of zero
is not kept).  Beyond that, and for non-finite x,
both results are NaN: no joint angle of a real robot is that large, and NaN
is what the kernels mask and count.

The function is compiled without the ``reassoc`` fast-math flag of the other
kernels: reassociation would fold the three-part reduction back into one
product and lose the low bits of r.  Its instructions keep their own flags
when LLVM inlines them into a caller.

:func:`atan2`: with a = min(|x|, |y|), b = max(|x|, |y|), atan(a/b) in [0, pi/4]
is p = atan(t) with t = a/b, or pi/4 + atan(t) with t = (a - b)/(a + b) when
a > tan(pi/8) b (a - b exact by Sterbenz's lemma), so |t| <= tan(pi/8) and one
division either way.  atan t = t + t^3 P(t^2) with P of degree 10, a minimax
fit of our own (Remez exchange in 50-digit arithmetic with mpmath, relative
error weight; 1.7e-18 of atan t on |t| <= 0.42, 0.016 ulp).  The octant then
gives atan2 = j pi/4 + sigma p with j in 0..4 and sigma = +-1, and the sign
of y its sign; pi/4 is split in two parts, the first with 33 significant
bits, so that j pi/4 is exact.  Within 2 ulp of numpy's arctan2 (tested).
The sign of a zero is not kept (atan2(0, -0) is 0, not pi); a NaN argument gives
NaN, an infinite one the limit, except atan2(+-inf, +-inf), NaN.  No test for
those beyond what the arithmetic does: LLVM inlines a function only below a
size, and with one more select it no longer inlined this one, whose loops then
stayed scalar (tested).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: |x| [rad] up to which the reduction is exact enough (2^20 pi/2).
LIMIT = 2.0**20 * math.pi / 2.0

_TWO_OVER_PI = 2.0 / math.pi
# pi/2 = _P1 + _P2 + _P3: 33 + 33 + 53 significant bits (fdlibm's pio2_1, pio2_2, pio2_2t)
_P1 = 1.57079632673412561417e00
_P2 = 6.07710050630396597660e-11
_P3 = 2.02226624879595063154e-21
# sin r = r + r^3 (S1 + r^2 (S2 + ... + r^2 S6)), |r| <= pi/4 (fdlibm k_sin.c)
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
# cos r = 1 - r^2/2 + r^4 (C1 + r^2 (C2 + ... + r^2 C6)), |r| <= pi/4 (fdlibm k_cos.c)
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
# pi/4 = _Q1 + _Q2, the first with 33 significant bits (j _Q1 exact for j <= 4)
_Q1, _Q2 = 0.5 * _P1, 0.5 * (_P2 + _P3)
_TAN_PI_8 = 0.41421356237309503  # tan(pi/8) = sqrt(2) - 1
# atan t = t + t^3 (A0 + t^2 (A1 + ... + t^2 A10)), |t| <= 0.42 (our minimax fit, module notes)
_A0, _A1, _A2 = -0.33333333333333154, 0.19999999999939788, -0.14285714278762834
_A3, _A4, _A5 = 0.11111110710060688, -0.09090895607744727, 0.07692021410039204
_A6, _A7, _A8 = -0.06662657833224005, 0.05844612724260699, -0.050244345702243946
_A9, _A10 = 0.03768465125797201, -0.017489423773112536


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "nsz", "arcp"})
def sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x) of an angle x [rad], within 2 ulp for |x| <= :data:`LIMIT`, else (NaN, NaN)."""
    k = np.floor(x * _TWO_OVER_PI + 0.5)  # a float: numba's math.floor gives an int64
    r = ((x - k * _P1) - k * _P2) - k * _P3
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    quadrant = k - 4.0 * np.floor(0.25 * k)  # 0, 1, 2 or 3
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    sin_x = c if odd else s
    cos_x = s if odd else c
    sin_x = -sin_x if quadrant >= 2.0 else sin_x
    cos_x = -cos_x if (quadrant == 1.0) | (quadrant == 2.0) else cos_x
    inside = abs(x) <= LIMIT  # False for NaN
    return (sin_x if inside else math.nan), (cos_x if inside else math.nan)


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "nsz"})
def atan2(y: float, x: float) -> float:
    """The angle [rad] of the point (x, y), in [-pi, pi], within 2 ulp of ``np.arctan2`` for
    |x|, |y| < 2^1022 (beyond, a + b can overflow); NaN for NaN (module notes)."""
    ay, ax = abs(y), abs(x)
    swap = ay > ax
    a = ax if swap else ay
    b = ay if swap else ax
    half = a > _TAN_PI_8 * b  # atan(a/b) = pi/4 + atan((a - b)/(a + b))
    t = ((a - b) if half else a) / ((a + b) if half else b)
    t = 0.0 if b == 0.0 else t  # the origin: 0 / 0 (a NaN stays)
    z = t * t
    p = t + t * z * (_A0 + z * (_A1 + z * (_A2 + z * (_A3 + z * (_A4 + z * (_A5 + z * (
        _A6 + z * (_A7 + z * (_A8 + z * (_A9 + z * _A10))))))))))  # fmt: skip
    j = 1.0 if half else 0.0  # atan(a/b) = j pi/4 + p
    j = 2.0 - j if swap else j  # pi/2 - atan(a/b)
    sigma = -1.0 if swap else 1.0
    j = 4.0 - j if x < 0.0 else j  # pi - ...
    sigma = -sigma if x < 0.0 else sigma
    angle = j * _Q1 + (j * _Q2 + sigma * p)
    return -angle if y < 0.0 else angle
