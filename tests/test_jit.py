"""The kernels Python calls keep the code of the functions they call private
(:func:`taskenergy._jit.entry`): a process that compiled them and one that loaded them from the
disk cache, after loading other code, get the same bits."""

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


def test_a_compiling_and_a_loading_process_get_the_same_bits(tmp_path):
    """From an empty cache, a process compiles Par4, SCARA and UR5 maps (energy and TEI, in both
    spaces) and a trajectory; a later process, which has loaded the per-trajectory routines from
    the cache itself first (as compiling code of its own that calls them would), compiles nothing
    and gets the same bits.

    Without private callees the later process's kernels bound their calls to the routines it had
    loaded alone, which the optimiser had shaped otherwise: 105 of 526 SCARA energies 1 ulp apart
    (2026-12-16).  The test fails with ``_jit.entry`` not setting its pipeline.
    """
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    compiled = {}
    for name in ("first", "later"):
        run = subprocess.run([sys.executable, "-c", _SCRIPT, str(tmp_path / f"{name}.npy"), name], env=env,
                             check=True, capture_output=True, text=True)  # fmt: skip
        compiled[name] = run.stdout.split()
    assert {"_operational_kernel", "_joint_kernel", "_tei_joint"} <= set(compiled["first"])
    assert compiled["later"] == [], "the cache did not serve the later process"
    first, later = np.load(tmp_path / "first.npy"), np.load(tmp_path / "later.npy")
    assert np.isfinite(first).sum() > 1000
    assert np.array_equal(first, later, equal_nan=True)
    # the routines compiled ahead (pipeline._prebuild_routines) had the types the kernels call
    # them with: one compiled version each in the cache, not a second from the kernels' compile
    for routine in ("_trajectory_energy", "_store_history", "_mark_infeasible"):
        assert len(list((tmp_path / "cache").rglob(f"pipeline.{routine}-*.nbc"))) == 1, routine
