"""The kernels Python calls keep the code of the functions they call private
(:func:`taskenergy._jit.entry`): a process that compiled them and one that loaded them from the
disk cache, after loading other code, get the same bits."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pytest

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
    # them with: one compiled version each in the cache (the drive chain one per robot kind, for
    # its vector width), not a second from the kernels' compile
    for routine, versions in (("_trajectory_energy", 3), ("_store_history", 1), ("_mark_infeasible", 1)):
        assert len(list((tmp_path / "cache").rglob(f"pipeline.{routine}-*.nbc"))) == versions, routine


def test_threads_that_ask_for_work_ahead_at_once_start_one_builder(monkeypatch, tmp_path):
    """Threads of one process (a Dask worker's) may reach a first compile together: each asks
    for the work ahead, and the builder thread is started once, not once per asker."""
    import threading
    import time

    from taskenergy import _jit
    from taskenergy.pipeline import _copy_rows

    starts, release = [], threading.Event()

    class Builder(threading.Thread):
        def start(self):
            starts.append(1)
            super().start()

    builder = Builder(target=release.wait, args=(5,), daemon=True)  # serves until released
    monkeypatch.setattr(_jit, "_AHEAD_THREAD", builder)
    monkeypatch.setattr(_jit, "_AHEAD_QUEUE", _jit.queue.SimpleQueue())
    monkeypatch.setattr(_jit, "_ahead_seen", set())

    def slow_marker(name, signature):  # the cache lookup takes a while: the askers overlap
        time.sleep(0.05)
        return tmp_path / "not-built"

    monkeypatch.setattr(_jit, "_marker", slow_marker)
    gate, errors = threading.Barrier(6), []

    def ask(i):
        gate.wait()
        try:
            _jit.prebuild(_copy_rows, (i,))  # any compiled function: only the bookkeeping runs
        except RuntimeError as exc:  # "threads can only be started once"
            errors.append(exc)

    askers = [threading.Thread(target=ask, args=(i,)) for i in range(6)]
    for t in askers:
        t.start()
    for t in askers:
        t.join()
    release.set()
    builder.join(timeout=5)
    assert errors == [] and starts == [1] and _jit._AHEAD_QUEUE.qsize() == 6


def test_wide_vectors_only_on_cpus_that_run_them_at_full_clock():
    """512-bit vectors are preferred on an Ice Lake or later Intel CPU with AVX-512F (and AMD
    Zen 4, 5), never on Skylake-SP, whose clock drops under them, nor on a CPU without AVX-512F."""
    from taskenergy._jit import wide_vectors

    avx512 = "+avx2,+avx512f,+avx512vl,+fma"
    assert wide_vectors("rocketlake", avx512) and wide_vectors("znver4", avx512)
    assert not wide_vectors("skylake-avx512", avx512) and not wide_vectors("cascadelake", avx512)
    assert not wide_vectors("rocketlake", "+avx2,-avx512f,+avx512fp16,+fma")  # fp16 is not F


def test_wide_vectors_are_the_kernels_own():
    """Where the host prefers them, a loop of taskenergy's code runs 8 doubles per instruction
    (zmm registers), one of the serial arms' modules keeps LLVM's 4 (no zmm), and numba's
    process-wide CPU settings are left as they were (other code a process compiles keeps them)."""
    import numba
    import numpy as np
    from numba import njit

    import taskenergy.robots.serial  # noqa: F401  (the module the narrow loop claims)
    from taskenergy import _jit

    def loop(x, out):
        for k in range(x.shape[0]):
            out[k] = 2.0 * x[k] + 1.0

    def narrow_loop(x, out):
        for k in range(x.shape[0]):
            out[k] = 2.0 * x[k] + 1.0

    narrow_loop.__module__ = "taskenergy.robots.serial"  # numba takes the module from the function
    asm = {}
    for f in (loop, narrow_loop):
        compiled = njit(pipeline_class=_jit._KernelCompiler)(f)
        compiled(np.ones(64), np.empty(64))
        asm[f.__name__] = compiled.inspect_asm(compiled.signatures[0])
    assert numba.config.CPU_FEATURES == (os.environ.get("NUMBA_CPU_FEATURES") or None)
    assert ("%zmm" in asm["loop"]) == _jit.WIDE_VECTORS
    assert re.search(r"\t\w+pd\t", asm["narrow_loop"]) and "%zmm" not in asm["narrow_loop"]  # packed, not 8-wide


def _down(n: int) -> int:
    return _down(n - 1) if n else 0


def _frame_stack_faults() -> int:
    """Minor page faults of calls whose depth crosses, at some depth below 400, the end of CPython's
    frame-stack chunk (16 KiB, at most ~170 frames of ``_down``), five times each."""
    import resource

    who = getattr(resource, "RUSAGE_THREAD", resource.RUSAGE_SELF)  # this thread's, where the OS counts it
    before = resource.getrusage(who).ru_minflt
    for depth in range(1, 400):
        for _ in range(5):
            _down(depth)
    return resource.getrusage(who).ru_minflt - before


def test_in_room_keeps_the_frame_stack_from_mapping_a_chunk_per_call():
    """Outside :func:`~taskenergy._jit.in_room` (CPython 3.11, 3.12) every call past the chunk's
    end maps a fresh chunk and faults it in; inside, the frames fit in the room and fault nothing."""
    from taskenergy import _jit

    outside = _frame_stack_faults()
    if outside < 500:
        pytest.skip(f"this CPython keeps a spare frame-stack chunk ({outside} faults outside the room)")
    inside = _jit.in_room(_frame_stack_faults)
    assert inside < 50 < 500 <= outside


def test_an_entry_compiles_in_the_room():
    """The compile of an :func:`~taskenergy._jit.entry` kernel, and of what it calls, runs inside
    :func:`~taskenergy._jit.in_room`: seen from the typing of a function it calls."""
    from numba import njit
    from numba.extending import overload

    from taskenergy import _jit

    def probe():
        pass

    seen = []

    @overload(probe)
    def _probe():
        frame, codes = sys._getframe(), []
        while frame is not None:
            codes.append(frame.f_code)
            frame = frame.f_back
        seen.append(_jit.in_room.__code__ in codes)
        return lambda: 1.0

    kernel = _jit.entry(njit(lambda x: x + probe()))
    assert kernel(1.0) == 2.0 and seen == [True]
