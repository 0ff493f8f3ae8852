"""Sweeps of task placements into labelled energy maps, and single trajectories.

The sweep streams over placements in chunks: a chunk's trajectories go
through the motion law, the robot's compiled dynamics kernel and the compiled
energy kernel, and only the per-placement results are kept, so peak memory is
the result arrays plus one chunk whatever the grid size.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .energy import BREAKDOWN_DOC, BREAKDOWN_TERMS
from .errors import InputError
from .robots.base import RobotModel
from .pipeline import run_pipeline
from .tasks import PLACEMENT_VARIABLES, SegmentTask, check_placement

#: Order of the map dimensions when several placement variables vary.
DIM_ORDER = ("phi", "z", "d", "theta")

#: Placements per chunk: ~10 MB of per-sample buffers at 150 samples.
DEFAULT_CHUNK = 256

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
    [J, N m]; breakdown : dict of (n,) [J] (or empty); feasible : (n,) bool.
    """

    energy: np.ndarray
    E_c: np.ndarray
    E_e: np.ndarray
    E_r: np.ndarray
    E_c_motor: np.ndarray
    peak_torque: np.ndarray
    breakdown: dict[str, np.ndarray]
    feasible: np.ndarray


def evaluate_placements(
    robot: RobotModel,
    task: SegmentTask,
    placement: Callable[[int, int], tuple[np.ndarray, ...]],
    n: int,
    *,
    breakdown: bool = False,
    chunk: int = DEFAULT_CHUNK,
    progress: Callable[[int], None] | None = None,
) -> PlacementResults:
    """Energy of ``n`` placements, streamed in chunks.

    ``placement(start, stop)`` returns the (d, phi, theta, z) arrays, shape
    (stop - start,), of placements ``start`` to ``stop``; ``progress(k)`` is
    called after each chunk with the number of placements done in it.
    """
    n_j = robot.n_joints
    out = PlacementResults(
        energy=np.empty(n), E_c=np.empty(n), E_e=np.empty(n), E_r=np.empty(n),
        E_c_motor=np.empty((n, n_j)), peak_torque=np.empty((n, n_j)),
        breakdown={k: np.empty(n) for k in BREAKDOWN_TERMS} if breakdown else {},
        feasible=np.empty(n, dtype=bool),
    )  # fmt: skip
    mode = robot.regeneration
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        e = run_pipeline(robot, task, *placement(start, stop)).energy
        s = slice(start, stop)
        out.energy[s] = e.drawn(mode)
        out.E_c[s] = e.E_c.sum(axis=1)
        out.E_e[s] = e.E_e.sum(axis=1)
        out.E_r[s] = e.E_r.sum(axis=1)
        out.E_c_motor[s] = e.E_c
        out.peak_torque[s] = e.peak_torque
        out.feasible[s] = e.feasible
        if breakdown:
            for k, v in e.breakdown_of(mode).items():
                out.breakdown[k][s] = v
        if progress is not None:
            progress(stop - start)
    return out


def _grid_axes(coords: dict[str, float | np.ndarray]) -> tuple[list[str], dict[str, np.ndarray]]:
    missing = [k for k in PLACEMENT_VARIABLES if k not in coords]
    if missing:
        raise InputError(f"placement needs {missing} as well (values or arrays)")
    check_placement(**coords)
    dims = [k for k in DIM_ORDER if np.ndim(coords[k]) == 1]
    for k in dims:
        if len(coords[k]) == 0:
            raise InputError(f"placement.{k}: the grid needs at least one value")
    return dims, {k: np.asarray(v, dtype=float) for k, v in coords.items()}


def energy_map(
    robot: RobotModel,
    task: SegmentTask,
    *,
    d: float | np.ndarray,
    phi: float | np.ndarray,
    theta: float | np.ndarray,
    z: float | np.ndarray,
    breakdown: bool = False,
    chunk: int = DEFAULT_CHUNK,
    progress: Callable[[int], None] | None = None,
) -> xr.Dataset:
    """Energy map over a grid of placements (Par4 paper, Section 5, Figs. 8-10).

    Each of ``d`` [m], ``phi`` [rad], ``theta`` [rad], ``z`` [m] is a scalar
    or a 1-D array; the arrays become the map's dimensions, in the order
    (phi, z, d, theta).  Unreachable or singular placements are NaN, flagged
    in ``feasible`` and counted in the attribute ``n_infeasible``.

    Returns
    -------
    xarray.Dataset with variables energy, E_c, E_e, E_r (dims of the grid),
    E_c_motor and peak_torque (grid + motor), feasible, and with
    ``breakdown=True`` one ``breakdown_<term>`` per energy term.
    """
    dims, values = _grid_axes({"d": d, "phi": phi, "theta": theta, "z": z})
    shape = tuple(len(values[k]) for k in dims)
    n = int(np.prod(shape))

    def placement(start: int, stop: int) -> tuple[np.ndarray, ...]:
        idx = np.unravel_index(np.arange(start, stop), shape)
        pos = dict(zip(dims, idx))
        return tuple(
            values[k][pos[k]] if k in pos else np.full(stop - start, values[k])
            for k in ("d", "phi", "theta", "z")
        )

    res = evaluate_placements(
        robot, task, placement, n, breakdown=breakdown, chunk=chunk, progress=progress
    )
    motor_dims = dims + ["motor"]
    data = {
        name: (dims, getattr(res, name).reshape(shape), {"units": "J", "long_name": doc})
        for name, doc in ENERGY_DOC.items()
    }
    data["E_c_motor"] = (motor_dims, res.E_c_motor.reshape(shape + (-1,)),
                         {"units": "J", "long_name": "consumed energy per motor"})  # fmt: skip
    data["peak_torque"] = (motor_dims, res.peak_torque.reshape(shape + (-1,)),
                           {"units": "N m", "long_name": "peak |joint torque| per motor"})  # fmt: skip
    data["feasible"] = (dims, res.feasible.reshape(shape),
                        {"long_name": "every sample reachable and non-singular"})  # fmt: skip
    for k, v in res.breakdown.items():
        data[f"breakdown_{k}"] = (dims, v.reshape(shape), {"units": "J", "long_name": BREAKDOWN_DOC[k]})
    coords = {k: (k, values[k], {"units": PLACEMENT_VARIABLES[k][0]}) for k in dims}
    coords |= {k: ((), float(values[k]), {"units": PLACEMENT_VARIABLES[k][0]})
               for k in PLACEMENT_VARIABLES if k not in dims}  # fmt: skip
    coords["motor"] = ("motor", list(robot.joint_names))
    law = task.law
    attrs = {
        "robot": robot.name,
        "variant": robot.variant or "default",
        "regeneration": robot.regeneration,
        "L": task.L,
        "T": law.T,
        "t1": law.accel_fraction * law.T,
        "t3": law.decel_fraction * law.T,
        "law": law.kind,
        "n_samples": task.n_samples,
        "n_points": n,
        "n_infeasible": int(n - res.feasible.sum()),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


@dataclass
class TrajectoryResult:
    """One task executed once: time histories and energies.

    t : (n,) [s]; p, pd, pdd : (n, 3) [m, m/s, m/s^2]; q, qd, qdd, tau,
    current, power : (n, n_joints) [rad, rad/s, rad/s^2, N m, A, W] with power
    the electric power P_e of each motor; E_c, E_e, E_r, energy : [J] totals;
    E_c_motor : (n_joints,) [J]; breakdown : {term: J}; feasible : bool.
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


def simulate(
    robot: RobotModel, task: SegmentTask, *, d: float, phi: float, theta: float, z: float
) -> TrajectoryResult:
    """Execute one placed task (Par4 paper, Figs. 6-7) and return its histories and energies."""
    check_placement(d=d, phi=phi, theta=theta, z=z)
    res = run_pipeline(robot, task, d, phi, theta, z, history=True)
    e, h, mode = res.energy, res.history, robot.regeneration
    s, sd, sdd = task.law.profile(task.time_grid())
    delta = res.B[0] - res.A[0]
    return TrajectoryResult(
        t=task.time_grid(), p=res.A[0] + s[:, None] * delta, pd=sd[:, None] * delta,
        pdd=sdd[:, None] * delta, q=h["q"][0], qd=h["qd"][0], qdd=h["qdd"][0], tau=h["tau"][0],
        current=h["current"][0], power=h["power"][0],
        E_c=float(e.E_c.sum()), E_e=float(e.E_e.sum()), E_r=float(e.E_r.sum()),
        energy=float(e.drawn(mode)[0]), E_c_motor=e.E_c[0],
        breakdown={k: float(v[0]) for k, v in e.breakdown_of(mode).items()},
        regeneration=mode, feasible=bool(e.feasible[0]),
    )  # fmt: skip
