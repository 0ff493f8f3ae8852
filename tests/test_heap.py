"""Freed memory kept for the next map (:mod:`taskenergy.heap`): what it is for is that a
process making map after map stops faulting in fresh pages."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

_SCRIPT = """
import resource, sys
import numpy as np
from taskenergy import heap
if sys.argv[1] == "keep":
    assert heap.keep_freed() and heap.keep_freed() and heap.is_kept()
def churn():  # a map's arrays: 3.5 MB in blocks of 80 and 240 kB, allocated, written and freed
    arrays = [np.zeros(n) for n in (30_000,) * 12 + (10_000,) * 8]
    for a in arrays:
        a[:] = 1.0
for _ in range(5):
    churn()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    churn()
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 20)
"""


def _faults_per_round(mode: str) -> float:
    return float(subprocess.run([sys.executable, "-c", _SCRIPT, mode], capture_output=True, text=True,
                                check=True).stdout)  # fmt: skip


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the policy is glibc's")
def test_kept_memory_is_reused_without_page_faults():
    """3.5 MB allocated and freed per round: ~500 minor page faults a round with glibc's own
    policy (the memory goes back to the kernel), none to speak of once freed memory is kept."""
    assert _faults_per_round("default") > 200
    assert _faults_per_round("keep") < 5
