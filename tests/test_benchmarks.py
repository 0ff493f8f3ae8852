"""The benchmark scripts still run against the package (no timing is checked).

Two of them call the package's private compiled routines with hand-built arguments; a change of
those signatures broke both without any test failing (2026-12-16).  Each script runs here once,
on its smallest settings, in its own process.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"

#: script -> (its smallest arguments, a line its report must contain)
RUNS = {
    # --same: a copy of this checkout, so that the test needs no git history
    "bench_ab.py": (["--same", "--maps", "scara poly3 operational", "--points", "6", "--rounds", "1", "--threads", "2"],
                    "after/before"),
    "bench_par4.py": (["--repeat", "1"], "the hook's roots and divisions alone"),
    "bench_scara.py": (["--repeat", "1"], "drives alone"),
    "bench_chain.py": (["--samples", "200", "--python-samples", "5", "--repeat", "1"], "max |tau - pin.rnea|"),
    "bench_memory.py": (["--points", "10", "--samples", "10"], "the sweep allocates"),
    "bench_serial.py": (["--points", "4", "--samples", "10", "--repeat", "1", "--no-compile", "--python-samples", "5"],
                        "operational map / joint map"),
}  # fmt: skip


@pytest.mark.parametrize("script", sorted(RUNS))
def test_benchmark_runs(script):
    args, expected = RUNS[script]
    run = subprocess.run([sys.executable, str(BENCHMARKS / script), *args], capture_output=True, text=True,
                         cwd=BENCHMARKS, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert expected in run.stdout, run.stdout[-2000:]


def _can_profile() -> bool:
    """perf and objdump present, and perf allowed to sample this user's processes."""
    if shutil.which("perf") is None or shutil.which("objdump") is None:
        return False
    with tempfile.TemporaryDirectory() as tmp:
        run = subprocess.run(["perf", "record", "-q", "-o", str(Path(tmp) / "data"), "true"], capture_output=True)
    return run.returncode == 0


@pytest.mark.skipif(not _can_profile(), reason="needs perf (allowed to sample) and objdump")
def test_profile_loops_runs():
    cmd = [sys.executable, str(BENCHMARKS / "profile_loops.py"), "scara poly3 operational", "--maps", "10"]
    run = subprocess.run(cmd, capture_output=True, text=True, cwd=BENCHMARKS, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    # the drive chain named, and a loop of packed arithmetic found in the code sampled
    assert "_trajectory_energy" in run.stdout, run.stdout
    assert "instructions (ymm)" in run.stdout or "instructions (zmm)" in run.stdout, run.stdout
