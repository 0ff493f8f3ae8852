"""The kernels Python calls are compiled in a child process and loaded from the disk cache
(:func:`taskenergy._jit.entry`): no process runs code it compiled itself."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

_SCRIPT = """
import sys, numpy as np
from numba.core import event
from taskenergy import get_robot
from taskenergy.cases import cases_for
from taskenergy.sweep import energy_map, simulate
if sys.argv[2] == "later":  # load the routines into this process itself, as compiling code that calls them would
    from taskenergy import pipeline
    pipeline.prebuild = lambda routine, signature: routine.compile(signature)
out = []
with event.install_recorder("numba:compile") as rec:
    for robot, case, space in (("par4", "1", "operational"), ("scara", "poly3-joint", "joint"),
                               ("ur5", "pick", "operational")):
        c = cases_for(robot)[case]
        task = c.task(40).model_copy(update={"space": space})
        ds = energy_map(get_robot(robot), task, **c.grid(12), tei=True)
        out += [ds.energy.values.ravel(), ds.E_c.values.ravel(), ds.TEI.values.ravel()]
    tr = simulate(get_robot("par4"), cases_for("par4")["1"].task(40), d=0.2, phi=0.3, theta=1.0, z=-0.8)
    out += [tr.power.ravel(), np.array([tr.E_hold])]
compiled = sorted({ev.data["dispatcher"].py_func.__qualname__ for _, ev in rec.buffer if ev.is_start})
np.save(sys.argv[1], np.concatenate(out))
print(" ".join(compiled))
"""


def test_a_process_runs_only_code_loaded_from_the_cache(tmp_path):
    """From an empty cache, the process that asks for Par4, SCARA and UR5 maps (energy and TEI,
    in both spaces) and a trajectory compiles nothing itself, and a later process gets the same
    bits, although it has loaded the per-trajectory routines from the cache first.

    Code a process had just compiled gave energies up to 1 ulp apart from the cached code (348 of
    1524 of a SCARA map, 2026-12-16): the test fails if a kernel Python calls is not an entry.
    A kernel whose calls bound to the routines the process had loaded alone gave 105 of 526
    SCARA energies 1 ulp apart: it fails if an entry's callees are not private to it.
    """
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    for name in ("first", "later"):
        run = subprocess.run([sys.executable, "-c", _SCRIPT, str(tmp_path / f"{name}.npy"), name], env=env,
                             check=True, capture_output=True, text=True)  # fmt: skip
        assert run.stdout.strip() == "", f"compiled in the {name} process itself: {run.stdout}"
    first, later = np.load(tmp_path / "first.npy"), np.load(tmp_path / "later.npy")
    assert np.isfinite(first).sum() > 1000
    assert np.array_equal(first, later, equal_nan=True)
    # the routines compiled ahead (pipeline._prebuild_routines) had the types the kernels call
    # them with: one compiled version each in the cache, not a second from the kernels' compile
    for routine in ("_trajectory_energy", "_store_history", "_mark_infeasible"):
        assert len(list((tmp_path / "cache").rglob(f"pipeline.{routine}-*.nbc"))) == 1, routine
