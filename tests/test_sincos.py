"""The polynomial sincos against numpy: ulp bound, quadrants, limits, and no library call left.

The compiled loop over it runs in a child process: a function that calls ``sincos`` and is
compiled in the test process would give this process a freshly compiled ``sincos`` of its own,
and later kernels loaded from the cache here would be linked to it (their energies then differ
by an ulp from other processes': tests/test_study.py; docs/model-notes.md, Cold start).
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from taskenergy.sincos import LIMIT

_CHILD = """
import re, sys, numpy as np
from numba import njit
from taskenergy.sincos import sincos

@njit
def both(x, s, c):
    for i in range(x.size):
        s[i], c[i] = sincos(x[i])

data = dict(np.load(sys.argv[1]))
out = {}
for name, x in data.items():
    s, c = np.empty_like(x), np.empty_like(x)
    both(x, s, c)
    out[name + "_s"], out[name + "_c"] = s, c
asm = both.inspect_asm(both.signatures[0])
body = asm[: asm.index(".Lfunc_end0")]  # the loop's own function, before the Python wrappers
out["no_call"] = np.array("call" not in body)
out["packed"] = np.array(bool(re.search(r"\\tv\\w+pd\\t.*%ymm", body)))  # 4 doubles per instruction
np.savez(sys.argv[1], **out)
"""

_SPANS = {"1": 1.0, "100": 100.0, "1e4": 1e4, "limit": LIMIT}


@pytest.fixture(scope="module")
def compiled(tmp_path_factory) -> dict[str, np.ndarray]:
    """sin and cos from the compiled loop (in a child) of every input below, and its assembly checks."""
    k = np.arange(-4000, 4001, dtype=float) * math.pi / 4
    inputs = {f"span_{name}": np.random.default_rng(7).uniform(-span, span, 400_000) for name, span in _SPANS.items()}
    inputs["boundaries"] = np.concatenate([k, np.nextafter(k, np.inf), np.nextafter(k, -np.inf)])
    inputs["outside"] = np.array([np.nan, np.inf, -np.inf, np.nextafter(LIMIT, np.inf), -2 * LIMIT])
    inputs["at_limit"] = np.array([LIMIT, -LIMIT])
    path = tmp_path_factory.mktemp("sincos") / "io.npz"
    np.savez(path, **inputs)
    subprocess.run([sys.executable, "-c", _CHILD, str(path)], check=True, env=dict(os.environ))
    return {**inputs, **dict(np.load(path))}


def _ulp(ours: np.ndarray, exact: np.ndarray) -> float:
    return float(np.max(np.abs(ours - exact) / np.spacing(np.abs(exact))))


@pytest.mark.parametrize(("span", "bound"), [("1", 1), ("100", 1), ("1e4", 2), ("limit", 2)])
def test_within_a_few_ulp_of_numpy(compiled, span, bound):
    x = compiled[f"span_{span}"]
    assert _ulp(compiled[f"span_{span}_s"], np.sin(x)) <= bound
    assert _ulp(compiled[f"span_{span}_c"], np.cos(x)) <= bound


def test_near_the_quadrant_boundaries(compiled):
    """Next to multiples of pi/4 (where r changes branch) and of pi/2 (where a result crosses zero)."""
    x = compiled["boundaries"]
    assert _ulp(compiled["boundaries_s"], np.sin(x)) <= 2
    assert _ulp(compiled["boundaries_c"], np.cos(x)) <= 2


def test_outside_the_limit_and_non_finite_are_nan(compiled):
    assert np.isnan(compiled["outside_s"]).all() and np.isnan(compiled["outside_c"]).all()
    assert np.isfinite(compiled["at_limit_s"]).all() and np.isfinite(compiled["at_limit_c"]).all()


def test_a_loop_over_it_vectorises_without_library_calls(compiled):
    """The reason it exists: no call left in the loop, and packed (ymm/xmm) arithmetic."""
    assert compiled["no_call"] and compiled["packed"]
