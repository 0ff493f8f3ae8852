"""The one compilation policy of every taskenergy kernel.

``cache=True`` keeps the compiled machine code on disk between runs;
``error_model="numpy"`` makes a division by zero give inf/NaN (which the
kernels mask) instead of raising inside the hot loop; ``inline="always"``
lets the per-equation functions dissolve into the loops that call them.

The compiled pipeline inlines each robot's code, but numba keys its disk
cache on the source file of the outer kernel only.  So the cache lives in a
folder named after a hash of all of taskenergy's sources: any edit to any
module compiles afresh instead of running stale code.  An explicit
``NUMBA_CACHE_DIR`` is respected.

``fastmath`` allows contraction into FMAs, reciprocal division, reassociation
and signed-zero freedom, but not ``nnan``/``ninf``: the kernels mark
unreachable samples with NaN and must keep seeing them.

The kernels that Python calls are marked :func:`entry`: the code of the
functions they call is private to each, so the same inputs give the same bits in
every process, whatever it compiled or loaded before.  Their compiles run
:func:`in_room`, clear of CPython 3.11's frame-stack chunk churn.  On a first run
a child process compiles the per-trajectory routines ahead, on another core
(:func:`prebuild`).
"""

import hashlib
import importlib
import os
import pickle
import queue
import re
import subprocess
import sys
import threading
from pathlib import Path

import llvmlite.binding as llvm
import numba
from numba import njit
from numba.core import cgutils
from numba.core.codegen import JITCodeLibrary
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import LoweringPass, register_pass
from numba.core.typed_passes import AnnotateTypes


def _cache_dir() -> Path:
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.read_bytes())
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "taskenergy" / f"numba-{digest.hexdigest()[:16]}"


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(_cache_dir())


def cache_folder() -> Path:
    """Where the compiled kernels are kept between runs."""
    return Path(numba.config.CACHE_DIR)


def is_cached(module: str) -> bool:
    """Whether the disk cache holds compiled kernels of ``module`` (e.g. "scara")."""
    return any(cache_folder().rglob(f"{module}.*.nbi"))

# LLVM vectorises a loop only if it needs at most 8 runtime checks that its
# arrays do not overlap (the default); a robot hook reads 9 path rows and
# writes 18 joint rows, far more.  The checks run once per loop entry (one
# trajectory), not per sample, so a higher limit costs nothing measurable and
# lets the per-sample loops run 4 samples per instruction (AVX2).
# Without ``-hoist-runtime-checks=false`` LLVM widens the checks of a loop over
# samples nested in a loop over joints to the rows of all joints at once:
# rows j and j + 1 of two buffers then "overlap", the check fails on every
# trajectory and the scalar copy of the loop runs (the Par4 hook: 2.5x slower).
for _option in (
    "-runtime-memory-check-threshold=512",
    "-vectorize-memory-check-threshold=512",
    "-hoist-runtime-checks=false",
):
    llvm.set_option("taskenergy", _option)

#: CPUs whose 512-bit vector instructions cost no clock speed worth counting (Intel from Ice Lake
#: on, AMD from Zen 4), by LLVM's names.  LLVM still prefers 256-bit vectors on every Intel CPU
#: (its tuning for the first AVX-512 parts, Skylake-SP, whose clock dropped under 512-bit code).
WIDE_VECTOR_CPUS = frozenset({
    "icelake-client", "icelake-server", "tigerlake", "rocketlake", "sapphirerapids",
    "emeraldrapids", "graniterapids", "graniterapids-d", "diamondrapids", "znver4", "znver5",
})  # fmt: skip

#: Modules whose loops run over a few joints, not over time samples: 8-wide vectors fit them
#: worse than 4-wide ones (a UR5 map 1.05-1.10x the time with 512-bit vectors, 2026-12-17), so
#: their code keeps LLVM's preference.
NARROW_MODULES = ("taskenergy.robots.chain", "taskenergy.robots.serial")


def wide_vectors(cpu: str, features: str) -> bool:
    """Whether the kernels prefer 512-bit vectors on CPU ``cpu`` (LLVM's name) with ``features``
    (LLVM's "+avx2,-sse4a,..." list): on a CPU of :data:`WIDE_VECTOR_CPUS` that has AVX-512F.

    Measured on a Rocket Lake KVM guest, one thread (2026-12-17, docs/model-notes.md): the
    SCARA operational hook 7.2 -> 5.4 ms, its drive chain 4.9 -> 4.2 ms, its map 17.2 -> 15.6
    ms; the Par4 map within the noise.
    """
    return cpu in WIDE_VECTOR_CPUS and "+avx512f" in features.split(",")


def _host_wide_vectors() -> bool:
    """:func:`wide_vectors` for the CPU numba compiles for (``NUMBA_CPU_NAME`` and
    ``NUMBA_CPU_FEATURES`` if the user set them, else this host)."""
    from numba.core.codegen import get_host_cpu_features

    cpu = numba.config.CPU_NAME or llvm.get_host_cpu_name()
    return wide_vectors(cpu, numba.config.CPU_FEATURES or get_host_cpu_features())


#: Whether this process compiles the kernels for 512-bit vectors (:class:`_KernelLibrary`).
WIDE_VECTORS = _host_wide_vectors()

_DEFINE = re.compile(r"^(define [^\n]*)$", re.MULTILINE)


class _KernelLibrary(JITCodeLibrary):
    """The machine code of a taskenergy function: its functions prefer 512-bit vectors where
    :data:`WIDE_VECTORS` (LLVM's ``"prefer-vector-width"`` function attribute, which overrides the
    CPU's tuning for that function alone), except the code of :data:`NARROW_MODULES`.

    Per function, not for the process (numba's ``CPU_FEATURES``): other code a user's process
    compiles with numba keeps numba's defaults, and so do the serial arms.
    """

    def __init__(self, codegen, name, wide):
        super().__init__(codegen, name)
        self._wide = wide

    def add_ir_module(self, ir_module):
        if not self._wide:
            return super().add_ir_module(ir_module)
        # numba's own add_ir_module, with the attribute written into each definition's line
        text = _DEFINE.sub(r'\1 "prefer-vector-width"="512"', cgutils.normalize_ir_text(str(ir_module)))
        module = llvm.parse_assembly(text)
        module.name = ir_module.name
        module.verify()
        self.add_llvm_module(module)


def _is_narrow(state) -> bool:
    """Whether the function the compile state holds is code of :data:`NARROW_MODULES`, or is
    compiled for an argument whose type is (a serial arm's kernel parameters: the kernel's
    final optimisation inlines that arm's code into it and vectorises it again)."""
    classes = (getattr(t, "instance_class", None) for t in state.args)
    modules = [state.func_id.modname] + [getattr(c, "__module__", "") for c in classes]
    return any(m.startswith(NARROW_MODULES) for m in modules)


def _library(state, cls):
    """A :class:`_KernelLibrary` (or ``cls``, a subclass) for the function the compile state holds."""
    library = cls(state.targetctx.codegen(), state.func_id.func_qualname, WIDE_VECTORS and not _is_narrow(state))
    library.enable_object_caching()
    return library


class _OwnLibrary(LoweringPass):
    """Lower the function into a library of ``library_class`` (numba's lowering uses the library
    it finds in the compile state)."""

    library_class: type = _KernelLibrary

    def __init__(self):  # numba's passes declare it abstract
        LoweringPass.__init__(self)

    def run_pass(self, state):
        if state.library is None:
            state.library = _library(state, self.library_class)
        return False  # the IR is untouched


@register_pass(mutates_CFG=False, analysis_only=False)
class _KernelCode(_OwnLibrary):
    _name = "taskenergy_kernel_code"


def _pipeline(lowering: type[LoweringPass], noalias: bool = False) -> type[CompilerBase]:
    """numba's nopython pipeline with the ``lowering`` pass's library made before lowering and,
    with ``noalias``, every pointer argument marked ``noalias`` (numba's own flag, which its
    decorators do not expose)."""

    class Pipeline(CompilerBase):
        def define_pipelines(self):
            self.state.flags.noalias = noalias
            pm = DefaultPassBuilder.define_nopython_pipeline(self.state)
            pm.add_pass_after(lowering, AnnotateTypes)
            pm.finalize()
            return [pm]

    Pipeline.__qualname__ = Pipeline.__name__ = f"{lowering.__name__}{'NoAlias' if noalias else ''}Pipeline"
    return Pipeline


#: numba's nopython pipeline, lowering into a :class:`_KernelLibrary`.
_KernelCompiler = _pipeline(_KernelCode)

_FASTMATH = {"contract", "arcp", "reassoc", "nsz"}

kernel = njit(cache=True, error_model="numpy", nogil=True, inline="always", fastmath=_FASTMATH,
              pipeline_class=_KernelCompiler)

#: The same policy without numba-level inlining, for large per-trajectory
#: routines (the serial-arm hooks): inlining them into every caller's IR
#: multiplies compile time for a call that happens once per trajectory.
routine = njit(cache=True, error_model="numpy", nogil=True, fastmath=_FASTMATH, pipeline_class=_KernelCompiler)

#: The same as ``routine`` without numba's reference counting (its runtime, NRT), for loops that
#: allocate nothing: every array they touch belongs to the caller, which outlives the call, so no
#: reference needs counting.  Numba otherwise emits an atomic incref/decref pair per array read
#: from a tuple field, and its pruner keeps them inside branches: half of the serial-arm
#: operational hook's time (2165 -> 1263 ns per UR5 sample, 2026-12-16).
uncounted = njit(cache=True, error_model="numpy", nogil=True, fastmath=_FASTMATH, _nrt=False,
                 pipeline_class=_KernelCompiler)


#: The pipeline of :data:`HOOK_OPTIONS`: every pointer argument ``noalias``, into a :class:`_KernelLibrary`.
_NoAliasCompiler = _pipeline(_KernelCode, noalias=True)


#: The policy of a robot hook whose loops over samples are its own (the ``jit_options`` of its
#: overload): compiled once and called per trajectory, without reference counting (like
#: ``uncounted``: it allocates nothing), and its array arguments marked ``noalias``, so that LLVM
#: vectorises them without runtime overlap checks.  The caller's promise: no memory that the hook
#: writes is reached through two of its arguments (rows of one buffer may be passed apart, as
#: ``out`` and its rows ``q, qd, qdd`` are, when the hook only reads what they share).  Maps on one
#: thread, the code before in the same process (2026-12-16): Par4 Case 1 0.85-0.87x the time,
#: SCARA operational 0.93-0.94x, joint 0.95-1.0x (docs/model-notes.md, "The hooks' arrays are
#: `noalias`").
HOOK_OPTIONS = {"cache": True, "error_model": "numpy", "pipeline_class": _NoAliasCompiler, "_nrt": False}

#: The policy of a hook overload that only calls a ``routine`` (the serial arms'): the routine
#: allocates, which a caller without reference counting cannot compile.
FORWARD_OPTIONS = {"cache": True, "error_model": "numpy"}


# --------------------------------------------------------------------------
# Kernels called from Python: their callees private to them
# --------------------------------------------------------------------------

class _PrivateCalleesLibrary(_KernelLibrary):
    """The machine code of an entry, with the functions it calls made private to it.

    Numba links the code of every function a kernel calls (a robot's hook, the routines,
    ``sincos``) into the kernel's module as ``linkonce_odr``: a weak symbol of the object file,
    named after the function and its types.  The process's linker binds a weak symbol to the
    first definition of that name it has loaded.  So a kernel loaded from the cache ran the copy
    of ``_trajectory_energy`` that another kernel, or a function compiled in the process itself,
    had brought in first, which the optimiser had shaped otherwise: 105 of 526 energies of a
    SCARA joint map 1 ulp apart after the process had merely loaded the routine alone
    (2026-12-16; tests/test_jit.py).  Made internal once the module is optimised (the code is the
    same), every call binds within the kernel's own object file.
    """

    def _finalize_final_module(self):
        for function in self._final_module.functions:
            if not function.is_declaration and function.linkage == llvm.Linkage.linkonce_odr:
                function.linkage = llvm.Linkage.internal
        super()._finalize_final_module()


@register_pass(mutates_CFG=False, analysis_only=False)
class _PrivateCallees(_OwnLibrary):
    """Lower the entry into a :class:`_PrivateCalleesLibrary`."""

    _name = "taskenergy_private_callees"
    library_class = _PrivateCalleesLibrary


#: numba's nopython pipeline, with the entry's own library made before lowering.
_EntryCompiler = _pipeline(_PrivateCallees)


#: Words of CPython's frame stack kept free above a compile (:func:`in_room`): 512 KiB.
ROOM_WORDS = 1 << 16


def in_room(fn, *args):
    """``fn(*args)`` with :data:`ROOM_WORDS` of CPython's frame stack free above it, in one chunk.

    CPython 3.11 and 3.12 keep the frames of a thread in 16 KiB chunks and free a chunk as soon
    as the frames return out of it: code whose call depth goes back and forth across a chunk's
    end maps and unmaps a chunk each time (CPython issue gh-142183; releases of 3.13 and 3.14
    since March 2026 keep one spare chunk).  Numba's compiler, deeply recursive Python, does so:
    the first ``taskenergy trajectory par4`` from an empty cache made 229,000 mmap/munmap pairs
    of 16 KiB, and its 2.0-2.4 s of system time were mostly their page faults (2026-12-17,
    docs/model-notes.md, "Cold start").  This frame is declared with a deep evaluation stack
    (``co_stacksize``, an upper bound that CPython only reserves, never touches), so it gets a
    chunk of 1 MiB of its own, whose untouched half holds the frames called from here.
    """
    return fn(*args)


in_room.__code__ = in_room.__code__.replace(co_stacksize=in_room.__code__.co_stacksize + ROOM_WORDS)


def entry(dispatcher):
    """Mark a compiled kernel (any policy above) as one that Python calls: the code of the
    functions it calls is private to its machine code (:class:`_PrivateCalleesLibrary`), and its
    compiles, with those of everything it calls, run :func:`in_room`.

    So the kernel runs the same code whatever the process has loaded or compiled before it: the
    same inputs give the same bits in every process, whether it compiled the kernel or loaded it
    from the disk cache (tests/test_jit.py).
    """
    dispatcher._compiler.pipeline_class = _EntryCompiler
    compile_ = dispatcher.compile
    dispatcher.compile = lambda signature: in_room(compile_, signature)
    return dispatcher


def prebuild(dispatcher, signature: tuple) -> None:
    """Have a child process compile ``dispatcher`` (a function an entry's kernel calls) for
    ``signature`` into the cache, in the background, unless the cache holds it.

    This process, compiling the entry, then loads it from the cache when its compile reaches
    the call, if the child is done by then (else it compiles it too).  On two cores the two
    compiles overlap.  A kernel linked with the routine so loaded and one linked with the
    routine compiled with it have the same code (the SCARA kernels' ``_trajectory_energy``,
    instruction by instruction, 2026-12-16).
    """
    name = _name(dispatcher)
    with _AHEAD_LOCK:  # threads of one process (a Dask worker's, a user's) may reach a first run at once
        if (name, signature) in _ahead_seen:
            return
        _ahead_seen.add((name, signature))
        if not _marker(name, signature).exists():
            _AHEAD_QUEUE.put((name, signature))
            if not _AHEAD_THREAD.is_alive():
                _AHEAD_THREAD.start()


def _name(dispatcher) -> str:
    return f"{dispatcher.py_func.__module__}:{dispatcher.py_func.__qualname__}"


def _marker(name: str, signature: tuple) -> Path:
    """The file that says the cache holds ``name`` compiled for ``signature`` on this CPU."""
    cpu = llvm.get_host_cpu_name(), llvm.get_host_cpu_features().flatten()
    key = repr((name, signature, numba.__version__, cpu))
    return cache_folder() / "built" / hashlib.sha256(key.encode()).hexdigest()[:32]


class _Builder:
    """The one child Python of this process that compiles functions into the disk cache on request.

    It is started at the first build and kept: a second function then costs no new interpreter,
    imports and compiler set-up (1-1.5 s each, 2026-12-16).  It ends when this process does
    (its stdin closes).
    """

    def __init__(self) -> None:
        self._child: subprocess.Popen | None = None

    def build(self, name: str, signature: tuple) -> None:
        """Have the child compile ``name`` for ``signature`` into the cache and wait for it; if it
        fails (its answer False, or no child), whoever needs the function compiles it."""
        if self._child is None or self._child.poll() is not None:
            package_root = str(Path(__file__).resolve().parents[1])
            path = os.pathsep.join(filter(None, (package_root, os.environ.get("PYTHONPATH"))))
            try:
                self._child = subprocess.Popen(
                    [sys.executable, "-c", "from taskenergy._jit import serve; serve()"],
                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                    env={**os.environ, "NUMBA_CACHE_DIR": str(cache_folder()), "PYTHONPATH": path},
                )  # fmt: skip
            except OSError:
                return
        try:
            pickle.dump((name, signature), self._child.stdin)
            self._child.stdin.flush()
            pickle.load(self._child.stdout)
        except Exception:  # noqa: BLE001 - a type that does not pickle, a dead child: compiled where needed
            self._child.kill()


_AHEAD = _Builder()
_AHEAD_QUEUE: queue.SimpleQueue = queue.SimpleQueue()
_AHEAD_LOCK = threading.Lock()
_ahead_seen: set[tuple] = set()


def _work_ahead() -> None:
    while True:
        _AHEAD.build(*_AHEAD_QUEUE.get())


#: A daemon: a process that has its answers does not wait for work ahead (the child finishes
#: the compile it is in, then sees its stdin close).
_AHEAD_THREAD = threading.Thread(target=_work_ahead, name="taskenergy-prebuild", daemon=True)


def serve() -> None:
    """The child: compile each (kernel name, signature) read from stdin into the disk cache, leave
    its marker and answer whether it did, until stdin closes."""
    answers, sys.stdout = sys.stdout.buffer, sys.stderr  # stray prints must not reach the answers
    while True:
        try:
            name, signature = pickle.load(sys.stdin.buffer)
        except EOFError:
            return
        module, qualname = name.split(":")
        try:
            in_room(getattr(importlib.import_module(module), qualname).compile, signature)
            marker = _marker(name, signature)
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.touch()
            done = True
        except Exception:  # noqa: BLE001 - any failure: compiled where needed, which shows why
            done = False
        pickle.dump(done, answers)
        answers.flush()
