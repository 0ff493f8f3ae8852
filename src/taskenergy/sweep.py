"""Sweeps of task placements into labelled energy maps, and single trajectories.

The sweep streams over placements in chunks: a chunk's trajectories go
through the motion law, the robot's compiled dynamics kernel and the compiled
energy kernel, and only the per-placement results are kept, so peak memory is
the result arrays plus one chunk whatever the grid size.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .energy import BREAKDOWN_DOC, BREAKDOWN_TERMS
from .errors import InputError
from .robots.base import RobotModel, within_limits
from .indexes import LeiForm, trajectory_energy_index
from .cycles import task_energy
from .pipeline import hold_energy, run_pipeline
from .provenance import map_attrs
from .sampling import Refinement, refine
from .tasks import PLACEMENT_VARIABLES, SegmentTask, check_placement, placement_trig

if TYPE_CHECKING:  # imported where a Dataset is made: a trajectory needs no xarray
    import xarray as xr

#: Order of the map dimensions when several placement variables vary.
DIM_ORDER = ("phi", "z", "d", "theta")

#: Placements per chunk: the per-placement buffers are ~0.5 kB each (8 MB a chunk), and the
#: per-sample buffers of a trajectory are reused across the chunk.  A chunk pays ~1 ms of
#: Python (end points, law samples, sums) around its kernels: a 100 x 100 map is one chunk.
DEFAULT_CHUNK = 16384

ENERGY_DOC = {
    "energy": "energy drawn by the drives under the robot's regeneration mode",
    "E_c": "consumed energy, sum over motors of the positive electric power (Eq. 20)",
    "E_e": "net electric energy, sum over motors (Eq. 20)",
    "E_r": "recovered (braking) energy, sum over motors (Eq. 20)",
}


@dataclass
class PlacementResults:
    """Per-placement results of :func:`evaluate_placements`, n placements.

    energy, E_c, E_e, E_r : (n,) [J]; E_c_motor, peak_torque : (n, n_joints)
    [J, N m]; breakdown : dict of (n,) [J] (or empty); feasible : (n,) bool;
    within_limits : (n,) bool, peak torques and currents within the robot's limits;
    torque_index : (n,) [N m] the gravity-aware RMS rigid-body torque (:func:`~taskenergy.energy.torque_index`);
    TEI : (n,) Trajectory Energy Index (or empty);
    coarse : (n, k) [J] E_2h - E_h, every reported energy with twice the time step less with the
    step (:meth:`~taskenergy.energy.EnergyArrays.reported`; or empty).
    """

    energy: np.ndarray
    E_c: np.ndarray
    E_e: np.ndarray
    E_r: np.ndarray
    E_c_motor: np.ndarray
    peak_torque: np.ndarray
    breakdown: dict[str, np.ndarray]
    feasible: np.ndarray
    within_limits: np.ndarray
    torque_index: np.ndarray
    TEI: np.ndarray
    coarse: np.ndarray


def evaluate_placements(
    robot: RobotModel,
    task: SegmentTask,
    placement: Callable[[int, int], tuple[np.ndarray, ...]],
    n: int,
    *,
    energy: bool = True,
    breakdown: bool = False,
    tei: bool = False,
    lei: LeiForm = "sqrt",
    chunk: int = DEFAULT_CHUNK,
    progress: Callable[[int], None] | None = None,
    coarse: bool = False,
    trig: Callable[[int, int], tuple[np.ndarray, ...]] | None = None,
) -> PlacementResults:
    """Energy and/or TEI of ``n`` placements, streamed in chunks.

    ``placement(start, stop)`` returns the (d, phi, theta, z) arrays, shape
    (stop - start,), of placements ``start`` to ``stop``, and ``trig(start, stop)``, if given,
    their :func:`~taskenergy.tasks.placement_trig` (for a segment's end points); ``progress(k)`` is
    called after each chunk with the number of placements done in it;
    ``coarse`` adds how much every reported energy changes with twice the time step (for
    :mod:`taskenergy.sampling`).
    Results not asked for are empty arrays.  A placement is feasible when
    every quantity computed for it is.
    """
    n_j, m = robot.n_joints, n if energy else 0
    out = PlacementResults(
        energy=np.empty(m), E_c=np.empty(m), E_e=np.empty(m), E_r=np.empty(m),
        E_c_motor=np.empty((m, n_j)), peak_torque=np.empty((m, n_j)),
        breakdown={k: np.empty(m) for k in BREAKDOWN_TERMS} if breakdown else {},
        feasible=np.ones(n, dtype=bool), within_limits=np.ones(n, dtype=bool),
        torque_index=np.empty(m), TEI=np.empty(n if tei else 0),
        coarse=np.empty((m if coarse else 0, 4 + n_j + (len(BREAKDOWN_TERMS) if breakdown else 0))),
    )  # fmt: skip
    mode = robot.regeneration
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        s = slice(start, stop)
        where = placement(start, stop)
        angles = trig(start, stop) if trig is not None else None
        if energy:
            e = task_energy(robot, task, *where, coarse=coarse, breakdown=breakdown, trig=angles)
            reported = e.reported(mode)  # the totals first, then what coarse compares
            out.energy[s], out.E_c[s], out.E_e[s], out.E_r[s] = reported[:4]
            out.E_c_motor[s] = e.E_c
            out.peak_torque[s] = e.peak_torque
            out.feasible[s] &= e.feasible
            out.within_limits[s] = within_limits(robot, e.peak_torque, e.peak_current)
            out.torque_index[s] = e.torque_index(task.law.T if isinstance(task, SegmentTask) else task.duration())
            if coarse:
                out.coarse[s] = (e.with_twice_the_step().reported(mode) - reported).T
            for k, v in (e.breakdown_of(mode) if breakdown else {}).items():
                out.breakdown[k][s] = v
        if tei:
            if not isinstance(task, SegmentTask):
                raise InputError("the TEI is defined for single segments, not for cycles")
            out.TEI[s], ok = trajectory_energy_index(robot, task, *task.endpoints(*where, angles), lei)
            out.feasible[s] &= ok
        if progress is not None:
            progress(stop - start)
    if energy and tei:
        for arr in (out.energy, out.E_c, out.E_e, out.E_r, out.torque_index, out.TEI, *out.breakdown.values()):
            arr[~out.feasible] = np.nan
    return out


def result_bytes(n: int, n_joints: int, n_terms: int = 0) -> int:
    """Bytes of the result arrays of a map of ``n`` placements: 9 per-placement
    float64 variables, 2 per motor and ``n_terms`` breakdown terms, twice (the
    Dataset and a NetCDF write may each hold a copy)."""
    return 2 * 8 * n * (9 + 2 * n_joints + n_terms)


def available_memory() -> int | None:
    """Bytes of memory available to new allocations (Linux MemAvailable, else the
    physical memory), or None where neither is known."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


#: Result arrays [bytes] too small to check against the available memory: reading it costs
#: 0.25 ms, 1 % of a 100 x 100 SCARA map, and a machine short of 64 MiB cannot run Python anyway.
UNCHECKED_BYTES = 2**26


def check_memory(n: int, n_joints: int, n_terms: int = 0) -> None:
    """Refuse, before computing, a map whose result arrays would not fit in memory."""
    need = result_bytes(n, n_joints, n_terms)
    have = available_memory() if need > UNCHECKED_BYTES else None
    if have is not None and need > have:
        raise InputError(
            f"grid of {n:,} placements: its results need {need / 2**30:.3g} GiB, "
            f"this machine has {have / 2**30:.3g} GiB available; use a coarser grid"
        )


@dataclass(frozen=True)
class Grid:
    """A grid of placements: the varying dimensions (in :data:`DIM_ORDER`) and all values."""

    dims: list[str]
    values: dict[str, np.ndarray]

    @classmethod
    def build(cls, **coords: float | np.ndarray) -> Grid:
        missing = [k for k in PLACEMENT_VARIABLES if k not in coords]
        if missing:
            raise InputError(f"placement needs {missing} as well (values or arrays)")
        check_placement(**coords)
        dims = [k for k in DIM_ORDER if np.ndim(coords[k]) == 1]
        for k in dims:
            if len(coords[k]) == 0:
                raise InputError(f"placement.{k}: the grid needs at least one value")
        return cls(dims, {k: np.asarray(v, dtype=float) for k, v in coords.items()})

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(self.values[k]) for k in self.dims)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def placement(self, start: int, stop: int) -> tuple[np.ndarray, ...]:
        """(d, phi, theta, z) of the flat grid points start..stop, each (stop - start,)."""
        return self.at(np.arange(start, stop))

    def at(self, flat: np.ndarray) -> tuple[np.ndarray, ...]:
        """(d, phi, theta, z) of the flat grid points ``flat`` (k,), each (k,)."""
        idx = self._index(flat)
        return tuple(
            self.values[k][idx[k]] if k in idx else np.full(flat.size, self.values[k])
            for k in ("d", "phi", "theta", "z")
        )

    def trig(self, start: int, stop: int) -> tuple[np.ndarray, ...]:
        """:func:`~taskenergy.tasks.placement_trig` of the flat grid points start..stop."""
        return self.trig_at(np.arange(start, stop))

    def trig_at(self, flat: np.ndarray) -> tuple[np.ndarray, ...]:
        """:func:`~taskenergy.tasks.placement_trig` of the flat grid points ``flat`` (k,), gathered
        from its values on the phi and theta axes (n_phi x n_theta angles, not k): the same bits,
        0.12 against 0.48 ms for the 10,000 placements of a 100 x 100 map (2026-12-17)."""
        idx = self._index(flat)
        cos_phi, sin_phi, cos_dir, sin_dir = self._trig_table
        i, j = idx.get("phi", 0), idx.get("theta", 0)
        return cos_phi[i], sin_phi[i], cos_dir[i, j], sin_dir[i, j]

    @cached_property
    def _trig_table(self) -> tuple[np.ndarray, ...]:
        """:func:`~taskenergy.tasks.placement_trig` on the axes: (n_phi,) twice, (n_phi, n_theta) twice."""
        phi, theta = np.atleast_1d(self.values["phi"]), np.atleast_1d(self.values["theta"])
        cos_phi, sin_phi, cos_dir, sin_dir = placement_trig(phi[:, None], theta[None, :])
        return cos_phi[:, 0], sin_phi[:, 0], cos_dir, sin_dir

    def _index(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        return dict(zip(self.dims, np.unravel_index(flat, self.shape))) if self.dims else {}

    def coords(self) -> dict[str, tuple]:
        """xarray coordinates with units: the dimensions and the fixed values."""
        out = {k: (k, self.values[k], {"units": PLACEMENT_VARIABLES[k][0]}) for k in self.dims}
        out |= {k: ((), float(self.values[k]), {"units": PLACEMENT_VARIABLES[k][0]})
                for k in PLACEMENT_VARIABLES if k not in self.dims}  # fmt: skip
        return out


def energy_map(
    robot: RobotModel,
    task: SegmentTask,
    *,
    d: float | np.ndarray,
    phi: float | np.ndarray,
    theta: float | np.ndarray,
    z: float | np.ndarray,
    energy: bool = True,
    breakdown: bool = False,
    tei: bool = False,
    lei: LeiForm = "sqrt",
    chunk: int = DEFAULT_CHUNK,
    progress: Callable[[int], None] | None = None,
    rtol: float | None = None,
) -> xr.Dataset:
    """Energy (and TEI) map over a grid of placements (Par4 paper Figs. 8-10, SCARA paper Figs. 6, 8).

    Each of ``d`` [m], ``phi`` [rad], ``theta`` [rad], ``z`` [m] is a scalar
    or a 1-D array; the arrays become the map's dimensions, in the order
    (phi, z, d, theta).  Unreachable or singular placements are NaN, flagged
    in ``feasible`` and counted in the attribute ``n_infeasible``.

    Returns
    -------
    xarray.Dataset with variables energy, E_c, E_e, E_r (dims of the grid),
    E_c_motor and peak_torque (grid + motor), feasible; with ``breakdown=True``
    one ``breakdown_<term>`` per energy term; with ``tei=True`` the Trajectory
    Energy Index ``TEI`` (``energy=False`` computes the TEI alone).

    With ``rtol`` the task's sample count is replaced by the smallest that
    meets it (:mod:`taskenergy.sampling`); attributes ``rtol`` and
    ``error_estimate`` record the choice (else ``rtol`` is "none").
    """
    grid = Grid.build(d=d, phi=phi, theta=theta, z=z)
    dims, shape, n = grid.dims, grid.shape, grid.size
    check_memory(n, robot.n_joints, len(BREAKDOWN_TERMS) if breakdown else 0)
    kw = {"breakdown": breakdown, "tei": tei, "lei": lei, "chunk": chunk, "progress": progress}
    refinement = None
    if rtol is None:
        res = evaluate_placements(robot, task, grid.placement, n, energy=energy, trig=grid.trig, **kw)
    elif not energy:
        raise InputError("rtol: the sample count is chosen by the energies; give n_samples for a TEI-only map")
    else:
        res, refinement = refined_placements(robot, task, grid, rtol, **kw)
    data: dict[str, tuple] = {}
    if energy:
        data = {
            name: (dims, getattr(res, name).reshape(shape), {"units": "J", "long_name": doc})
            for name, doc in ENERGY_DOC.items()
        }
        data["E_c_motor"] = (dims + ["motor"], res.E_c_motor.reshape(shape + (-1,)),
                             {"units": "J", "long_name": "consumed energy per motor"})  # fmt: skip
        data["peak_torque"] = (dims + ["motor"], res.peak_torque.reshape(shape + (-1,)),
                               {"units": "N m", "long_name": "peak |joint torque| per motor"})  # fmt: skip
        data["torque_index"] = (dims, res.torque_index.reshape(shape), {
            "units": "N m",
            "long_name": "gravity-aware index: RMS rigid-body joint torque, sqrt(sum_j int tau_j^2 dt / T)",
        })  # fmt: skip
    for k, v in res.breakdown.items():
        data[f"breakdown_{k}"] = (dims, v.reshape(shape), {"units": "J", "long_name": BREAKDOWN_DOC[k]})
    if tei:
        data["TEI"] = (dims, res.TEI.reshape(shape), {
            "units": "kg^0.5" if lei == "sqrt" else "kg",
            "long_name": "Trajectory Energy Index, time mean of the LEI (SCARA paper, Eq. 7)",
        })  # fmt: skip
    data["feasible"] = (dims, res.feasible.reshape(shape),
                        {"long_name": "every sample reachable and non-singular"})  # fmt: skip
    data["within_limits"] = (dims, res.within_limits.reshape(shape),
                             {"long_name": "peak joint torques and motor currents within the robot's limits"})  # fmt: skip
    coords = grid.coords()
    coords["motor"] = ("motor", list(robot.joint_names))
    if refinement is not None:
        data["n_samples"] = (dims, refinement.n_samples.reshape(shape), {"long_name": "time samples of the kept result"})
        data["error_estimate"] = (dims, refinement.error_estimate.reshape(shape), {
            "units": "1", "long_name": "estimated relative error of the energies (Richardson, taskenergy.sampling)"})  # fmt: skip
    sampling = refinement.summary() if refinement is not None else {"rtol": "none"}
    attrs = map_attrs(robot, task) | sampling | {
        "n_points": n, "n_infeasible": int(n - res.feasible.sum()),
        "n_over_limits": int((res.feasible & ~res.within_limits).sum()),
    }  # fmt: skip
    import xarray as xr

    variables = {name: xr.Variable(*spec) for name, spec in data.items()}
    return xr.Dataset(variables, coords=indexed_coordinates(coords), attrs=attrs)


def indexed_coordinates(coords: dict[str, tuple]) -> xr.Coordinates:
    """xarray Coordinates from (dims, values, attrs) tuples, each dimension's pandas index made
    here: the same Dataset as from the tuples (a test), in about half the time (0.30 against
    0.6 ms for a SCARA map's, 2026-12-17), xarray's own path checking and casting every index."""
    import pandas as pd
    import xarray as xr
    from xarray.indexes import PandasIndex

    variables = {name: xr.Variable(*spec) for name, spec in coords.items()}
    indexes = {name: PandasIndex(pd.Index(spec[1], name=name), name)
               for name, spec in coords.items() if spec[0] == name}  # fmt: skip
    return xr.Coordinates(variables, indexes=indexes)


def refined_placements(
    robot: RobotModel, task: SegmentTask, grid: Grid, rtol: float, **kw: Any
) -> tuple[PlacementResults, Refinement]:
    """:func:`evaluate_placements` of every grid point with its samples chosen by ``rtol``
    (:func:`taskenergy.sampling.refine`); ``kw`` as for :func:`evaluate_placements`,
    whose ``progress`` follows the first pass over all placements."""
    if not isinstance(task, SegmentTask):
        raise InputError("rtol: samples are chosen for single segments; give n_samples for a cycle")
    progress = kw.pop("progress", None)
    kept: list[PlacementResults] = []

    def evaluate(m: int, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, PlacementResults, int]:
        report = progress if not kept else None
        m = task.law.embedded_samples(m)
        r = evaluate_placements(robot, task.model_copy(update={"n_samples": m}), lambda a, b: grid.at(idx[a:b]),
                                idx.size, progress=report, coarse=True, trig=lambda a, b: grid.trig_at(idx[a:b]),
                                **kw)  # fmt: skip
        return r.coarse.T, np.maximum(np.abs(r.energy), np.abs(r.E_c)), r, m

    def keep(idx: np.ndarray, r: PlacementResults) -> None:
        if not kept:
            kept.append(r)  # the first pass covers every placement
            return
        for name, value in vars(kept[0]).items():
            new = getattr(r, name)
            for k, arr in (value.items() if isinstance(value, dict) else [(None, value)]):
                if arr.size:
                    arr[idx] = new[k] if k is not None else new

    refinement = refine(grid.size, rtol, evaluate, keep)
    return kept[0], refinement


@dataclass
class TrajectoryResult:
    """One task executed once: time histories and energies.

    t : (n,) [s]; p, pd, pdd : (n, 3) [m, m/s, m/s^2]; q, qd, qdd, tau,
    current, power : (n, n_joints) [rad, rad/s, rad/s^2, N m, A, W] with power
    the electric power P_e of each motor; E_c, E_e, E_r, energy : [J] totals;
    E_c_motor : (n_joints,) [J]; breakdown : {term: J}; feasible : bool;
    within_limits : bool, peak torques and currents within the robot's limits;
    E_hold : [J] the energy drawn holding the start point at rest for the
    same time T (for a planar SCARA task: the quill held against gravity,
    all of motor 3's energy; a reference, not a term of the breakdown);
    n_samples : the samples used; error_estimate : the estimated relative error
    of the energies when chosen by ``rtol`` (:mod:`taskenergy.sampling`), else NaN.
    """

    t: np.ndarray
    p: np.ndarray
    pd: np.ndarray
    pdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    current: np.ndarray
    power: np.ndarray
    E_c: float
    E_e: float
    E_r: float
    energy: float
    E_c_motor: np.ndarray
    breakdown: dict[str, float]
    regeneration: str
    feasible: bool
    within_limits: bool
    E_hold: float
    n_samples: int
    error_estimate: float


def samples_for(
    robot: RobotModel, task: SegmentTask, where: dict[str, float], rtol: float | None, breakdown: bool = False
) -> tuple[SegmentTask, float]:
    """The task with the sample count ``rtol`` chooses at one placement ``where`` (d, phi, theta, z
    [m, rad]) and its estimated relative error; unchanged and NaN without ``rtol``.  With
    ``breakdown`` the breakdown terms too are within rtol (for a result that reports them)."""
    if rtol is None:
        return task, float("nan")
    _, refinement = refined_placements(robot, task, Grid.build(**where), rtol, breakdown=breakdown)
    return task.model_copy(update={"n_samples": int(refinement.n_samples[0])}), float(refinement.error_estimate[0])


#: Time step [s per s of T] of :func:`tool_rates`' differences: the truncation error falls as its
#: square, the forward kinematics' own error (Par4's Newton: ~1e-13 m) grows as 1 / its square.
RATE_STEP = 1e-4


def tool_rates(
    robot: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: float
) -> tuple[np.ndarray, np.ndarray]:
    """The tool's velocity pd = J(q) qd [m/s] and acceleration pdd = J(q) qdd + Jd(q, qd) qd
    [m/s^2], each (n, 3), of the joint states q, qd, qdd (n, n_joints), from the robot's forward
    kinematics p = f(q) alone (the chain rule; no Jacobian needed, so any robot).

    Both are derivatives at tau' = 0 of f(q + tau' qd + tau'^2 / 2 qdd), the pose one instant
    ``tau`` [s] either side: central differences, exact for a quadratic f and O(tau^2) else,
    sample by sample.  So a sample at rest gives 0 exactly, and a trapezoidal law's jump in
    acceleration stays a jump (its duplicated nodes carry each side's qdd), where differences
    of the path along time round both off.
    """
    ahead, back = (q + sign * tau * qd + 0.5 * tau * tau * qdd for sign in (1.0, -1.0))
    f = robot.forward_kinematics(np.stack((ahead, q, back)))
    return (f[0] - f[2]) / (2.0 * tau), (f[0] - 2.0 * f[1] + f[2]) / (tau * tau)


def simulate(
    robot: RobotModel, task: SegmentTask, *, d: float, phi: float, theta: float, z: float,
    rtol: float | None = None,
) -> TrajectoryResult:
    """Execute one placed task (Par4 paper, Figs. 6-7) and return its histories and energies.

    For joint-space planning the end-effector velocity and acceleration come from the joint
    rates through the forward kinematics (:func:`tool_rates`).  With ``rtol``
    the sample count is the smallest that meets it (:mod:`taskenergy.sampling`);
    ``n_samples`` and ``error_estimate`` of the result say what was used.
    """
    check_placement(d=d, phi=phi, theta=theta, z=z)
    task, error = samples_for(robot, task, dict(d=d, phi=phi, theta=theta, z=z), rtol, breakdown=True)
    res = run_pipeline(robot, task, d, phi, theta, z, history=True)
    e, h, mode = res.energy, res.history, robot.regeneration
    t, s, sd, sdd, _ = task.law.sample(task.n_samples)
    p = h["p"][0]
    if task.space == "operational":
        delta = res.B[0] - res.A[0]
        pd, pdd = sd[:, None] * delta, sdd[:, None] * delta
    else:
        pd, pdd = tool_rates(robot, h["q"][0], h["qd"][0], h["qdd"][0], RATE_STEP * task.law.T)
    return TrajectoryResult(
        t=t, p=p, pd=pd, pdd=pdd, q=h["q"][0], qd=h["qd"][0], qdd=h["qdd"][0], tau=h["tau"][0],
        current=h["current"][0], power=h["power"][0],
        E_c=float(e.E_c.sum()), E_e=float(e.E_e.sum()), E_r=float(e.E_r.sum()),
        energy=float(e.drawn(mode)[0]), E_c_motor=e.E_c[0],
        breakdown={k: float(v[0]) for k, v in e.breakdown_of(mode).items()},
        regeneration=mode, feasible=bool(e.feasible[0]),
        within_limits=bool(within_limits(robot, e.peak_torque, e.peak_current)[0]),
        E_hold=float(hold_energy(robot, res.A, task.law.T, task.space).drawn(mode)[0]),
        n_samples=task.n_samples, error_estimate=error,
    )  # fmt: skip
