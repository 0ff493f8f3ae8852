"""The one interface every robot model implements.

A robot plugs into taskenergy by subclassing :class:`RobotModel` and
implementing its abstract methods; the task, motion-law, drive, energy, sweep,
plotting and CLI code never look inside a robot.  Parameters are frozen
pydantic models loaded once from a TOML file shipped in ``robots/data`` and
handed to the compiled kernels as plain floats and arrays.

Array conventions (batch first): positions ``p`` have shape ``(..., 3)`` [m]
in the robot base frame (z up); joint arrays have shape ``(..., n_joints)``
[rad or m]; trajectories have shape ``(n_placements, n_samples, ...)``.
"""

from __future__ import annotations

import functools
import tomllib
from abc import ABC, abstractmethod
from dataclasses import dataclass
from importlib import resources
from typing import Any, ClassVar, Literal, Self, TypeVar

import numpy as np
from pydantic import Field, PositiveFloat, ValidationError

from .._jit import entry, kernel
from ..drives import DriveArrays
from ..errors import InputError, StrictInput, describe_validation_error

Regeneration = Literal["none", "per_axis", "shared_bus"]


#: A per-joint limit: one value for every joint, one per joint, or None (not given).
Limit = PositiveFloat | tuple[PositiveFloat, ...] | None


class Parameters(StrictInput):
    """Base of every robot's parameter set: frozen, no unknown fields, finite numbers.

    Each field carries ``json_schema_extra={"symbol": ..., "unit": ...}`` with
    the paper's symbol and SI unit, used by ``taskenergy show``.
    """

    regeneration: Regeneration = Field(
        "none",
        description="braking energy: none (dumped), per_axis (each drive regenerates), "
        "shared_bus (motor powers summed on one DC bus)",
    )
    tau_max: Limit = Field(
        None, description="joint torque limit, per joint or one for all (not given: unchecked)",
        json_schema_extra={"symbol": "tau_max", "unit": "N m (N prismatic)"},
    )  # fmt: skip
    i_max: Limit = Field(
        None, description="peak motor current, per motor or one for all (not given: unchecked)",
        json_schema_extra={"symbol": "i_max", "unit": "A"},
    )  # fmt: skip

    def table(self) -> list[dict[str, Any]]:
        """Every parameter as ``{name, symbol, value, unit, description}``."""
        rows = []
        for name, field in type(self).model_fields.items():
            extra = field.json_schema_extra or {}
            rows.append(
                {
                    "name": name,
                    "symbol": extra.get("symbol", name),
                    "value": getattr(self, name),
                    "unit": extra.get("unit", "-"),
                    "description": field.description or "",
                }
            )
        return rows


P = TypeVar("P", bound=Parameters)


@dataclass(frozen=True)
class ModelFile:
    """The content of one robot parameter file ``robots/data/<name>.toml``."""

    name: str
    title: str
    source: str
    parameters: dict[str, Any]
    variants: dict[str, dict[str, Any]]

    @classmethod
    def load(cls, name: str) -> ModelFile:
        text = resources.files("taskenergy.robots").joinpath(f"data/{name}.toml").read_text()
        raw = tomllib.loads(text)
        return cls(
            name=raw["model"]["name"],
            title=raw["model"]["title"],
            source=raw["model"]["source"],
            parameters=raw["parameters"],
            variants=raw.get("variants", {}),
        )


def build_parameters(
    cls: type[P],
    file: ModelFile,
    variant: str | None = None,
    overrides: dict[str, Any] | None = None,
) -> P:
    """Validate the parameter file, a named variant and user overrides into ``cls``.

    Later sources win: file < variant < overrides.  Any bad or unknown value
    raises :class:`InputError` naming the field and the rule it broke.
    """
    values = dict(file.parameters)
    if variant is not None:
        if variant not in file.variants:
            raise InputError(
                f"unknown variant {variant!r} of robot {file.name!r}; "
                f"allowed: {sorted(file.variants)}"
            )
        values.update({k: v for k, v in file.variants[variant].items() if k != "description"})
    for key, value in (overrides or {}).items():
        _apply_override(cls, values, key, value, file.name)
    try:
        return cls(**values)
    except ValidationError as exc:
        raise describe_validation_error(exc, file.name) from None


def _apply_override(cls: type[Parameters], values: dict[str, Any], key: str, value: Any, where: str) -> None:
    """Set ``values[key] = value``; per-joint fields (tuples) take ``NAME=VALUE``
    for every joint or ``NAME[i]=VALUE`` for joint i (1-based, as in the papers)."""
    name, _, index = key.partition("[")
    if name not in cls.model_fields:
        raise InputError(f"{where}.{name}: unknown parameter; allowed: {sorted(cls.model_fields)}")
    current = values.get(name, cls.model_fields[name].default)
    per_joint = isinstance(current, (list, tuple))
    if index:
        if not per_joint or not index.endswith("]") or not index[:-1].isdigit():
            raise InputError(f"{where}.{key}: NAME[i] works only for per-joint parameters, i = 1..n")
        i = int(index[:-1])
        if not 1 <= i <= len(current):
            raise InputError(f"{where}.{key}: joint index must be in 1..{len(current)}")
        values[name] = tuple(value if j == i - 1 else v for j, v in enumerate(current))
    elif per_joint and not isinstance(value, (list, tuple)):
        values[name] = tuple(value for _ in current)
    else:
        values[name] = value


@dataclass(frozen=True)
class JointTrajectory:
    """Joint-space motion and torques of a batch of trajectories.

    Attributes
    ----------
    q, qd, qdd : array, shape (n_placements, n_samples, n_joints) [rad, rad/s, rad/s^2]
    tau : array, same shape [N m] — total joint torque (or force [N]) at the
        gearbox output: the load the drive chain carries (rotor inertia and
        motor-shaft friction are added on the motor side, see ``drive()``).
    tau_gravity, tau_friction : array, same shape — the gravity and friction
        parts of ``tau`` (the rest is inertial), used for the energy breakdown.
    feasible : bool array, shape (n_placements,) — every sample reachable and
        away from singularities; infeasible rows are NaN.
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tau_gravity: np.ndarray
    tau_friction: np.ndarray
    feasible: np.ndarray


def operational_trajectory(robot, p, pd, pdd, work, out, full):
    """Inverse kinematics and dynamics along one operational-space trajectory (the robot hook).

    Each robot registers a compiled implementation with
    ``numba.extending.overload(operational_trajectory)`` for its own
    ``kernel_params()`` NamedTuple type, with ``jit_options=HOOK_OPTIONS`` (or
    ``FORWARD_OPTIONS`` for one that only calls a routine, :mod:`taskenergy._jit`); the
    compiled pipeline calls it once per placed task.  The arrays passed share no memory
    that the hook writes: under ``HOOK_OPTIONS`` they are ``noalias``.

    Parameters
    ----------
    robot : the robot's kernel NamedTuple.
    p, pd, pdd : float arrays (3, n_samples), end-effector position [m],
        velocity [m/s] and acceleration [m/s^2] in the base frame (x, y, z rows).
    work : float array (WORK_ROWS, n_samples), scratch space the robot may use.
    out : float array (6, n_joints, n_samples), written: joint position,
        speed, acceleration, torque, and the torque's gravity and friction parts.
    full : bool; when False the robot may skip what the energy does not need
        (the joint positions, row 0).

    Returns
    -------
    bool : False when any sample is unreachable or singular (``out`` undefined).
    """
    raise NotImplementedError("called outside compiled code")


def joint_trajectory(robot, q, qd, qdd, work, out, pos, full):
    """Inverse dynamics along one joint-space trajectory (the robot hook for joint planning).

    Registered per robot like :func:`operational_trajectory`.

    Parameters
    ----------
    robot : the robot's kernel NamedTuple.
    q, qd, qdd : float arrays (n_joints, n_samples) [rad or m, /s, /s^2]: rows 0-2 of ``out``
        (``out[0]``, ``out[1]``, ``out[2]``), where the caller puts the path.
    work : float array (WORK_ROWS, n_samples), scratch.
    out : float array (6, n_joints, n_samples): rows 0-2 the path, left as they are (the hook
        reads them through ``q, qd, qdd`` and never writes them: the arguments may be
        ``noalias``, :data:`~taskenergy._jit.HOOK_OPTIONS`); rows 3-5 written as in
        :func:`operational_trajectory`.  The path in place saves the hook copying six rows
        (a SCARA joint-space map 10 % of its time, 2026-12-16).
    pos : float array (3, n_samples), written: the end-effector position [m]
        (the robot may skip it when ``full`` is False).
    full : bool, as in :func:`operational_trajectory`.

    Returns
    -------
    bool : False when any sample leaves the workspace or is singular.
    """
    raise NotImplementedError("called outside compiled code")


def tool_path(robot, q, qd, work, pos):
    """Forward kinematics along one joint-space path (the robot hook of the joint-space TEI).

    The positions-only part of :func:`joint_trajectory`, for what needs the
    tool path and not the dynamics.  Registered per robot like
    :func:`operational_trajectory`.

    Parameters
    ----------
    robot : the robot's kernel NamedTuple.
    q, qd : float arrays (n_joints, n_samples) [rad or m, /s].
    work : float array (WORK_ROWS, n_samples), scratch.
    pos : float array (3, n_samples), written: the end-effector position [m].

    Returns
    -------
    bool : False when any sample breaks the joint limits :func:`joint_trajectory`
    checks or has no tool position (out of reach); singular configurations
    are left to :func:`task_inertia`.
    """
    raise NotImplementedError("called outside compiled code")


def task_inertia(robot, p, q, have_q, work, G):
    """Operational-space inertia in the plane of the task along one path (the LEI hook).

    G = J^-T M J^-1 (SCARA paper, Eq. 3) restricted to the x and y
    directions, the plane of the paper's tasks; the kinetic energy of an
    end-effector velocity v in that plane is 1/2 v^T G v.  Registered per
    robot like :func:`operational_trajectory`.

    Parameters
    ----------
    robot : the robot's kernel NamedTuple.
    p : float array (3, n_samples) [m], end-effector positions.
    q : float array (n_joints, n_samples); the joint positions if ``have_q``,
        otherwise scratch the robot may use (e.g. for inverse kinematics).
    work : float array (WORK_ROWS, n_samples), scratch.
    G : float array (3, n_samples), written: G_xx, G_xy, G_yy [kg].

    Returns
    -------
    bool : False when any sample is unreachable or singular.
    """
    raise NotImplementedError("called outside compiled code")


def motion_inertia(robot, q, qd, dq, work, aux, m):
    """The task inertia along the direction of motion of one straight joint-space path (the TEI hook).

    m = u^T G u [kg] at every sample, with G the planar inertia of
    :func:`task_inertia` and u the unit x-y direction of the tool's velocity
    J(q) dq (exact, also at the rest end points, where the speed is zero and
    the direction is the limit's); sqrt(m) is the LEI of the motion (SCARA
    paper, Eq. 6).  A robot registers it like :func:`operational_trajectory`,
    with its own closed form or :func:`motion_inertia_from_tool_path`.

    Parameters
    ----------
    robot : the robot's kernel NamedTuple.
    q, qd : float arrays (n_joints, n_samples) [rad or m, /s], the path q = qA + s(t) dq.
    dq : float array (n_joints,), qB - qA [rad or m].
    work : float array (WORK_ROWS, n_samples), scratch.
    aux : float array (AUX_ROWS + n_joints, n_samples), scratch.
    m : float array (n_samples,), written [kg].

    Returns
    -------
    bool : False when any sample breaks the joint limits, is out of reach or
    singular, or the tool does not move in the plane.
    """
    raise NotImplementedError("called outside compiled code")


def direction_inertia(robot, p, ux, uy, work, aux, m):
    """The task inertia along a fixed direction of motion u along one operational path (the TEI hook).

    m = u^T G u [kg] at every sample, with G the planar inertia of
    :func:`task_inertia` and (ux, uy) the unit x-y direction of a straight
    move; sqrt(m) is its LEI (SCARA paper, Eq. 6).  A robot registers it
    like :func:`operational_trajectory`, with its own closed form or
    :func:`direction_inertia_from_task_inertia`.

    Parameters
    ----------
    robot : the robot's kernel NamedTuple.
    p : float array (3, n_samples) [m], end-effector positions.
    ux, uy : the unit direction (ux^2 + uy^2 = 1).
    work : float array (WORK_ROWS, n_samples), scratch.
    aux : float array (AUX_ROWS + n_joints, n_samples), scratch.
    m : float array (n_samples,), written [kg].

    Returns
    -------
    bool : False when any sample is unreachable or singular.
    """
    raise NotImplementedError("called outside compiled code")


#: Rows of the per-trajectory scratch buffer handed to a robot.
WORK_ROWS = 48
#: Rows of :func:`motion_inertia`'s and :func:`direction_inertia`'s scratch besides n_joints more.
AUX_ROWS = 12
#: Largest joint step [rad or m] of the central difference in :func:`motion_inertia_from_tool_path`.
TANGENT_STEP = 1e-6


@kernel
def lei_square(Gxx, Gxy, Gyy, ux, uy):
    """u^T G u [kg] for a unit direction u: the square of the Local Energy Index, SCARA paper, Eq. 6.

    LEI = 1/|P - E| with E = u / sqrt(u^T G u) where u meets the ellipse
    v^T G v = 1; this is Eq. 11 without the trigonometry.  Here, beside the
    hook whose result it is, so that the robots' hooks and
    :mod:`taskenergy.indexes` share it.
    """
    return Gxx * ux * ux + 2.0 * Gxy * ux * uy + Gyy * uy * uy


@kernel
def motion_inertia_from_tool_path(robot, q, qd, dq, work, aux, m):
    """:func:`motion_inertia` from a robot's :func:`tool_path` and :func:`task_inertia` hooks.

    The direction of J(q) dq is the central difference of the tool path
    between q + h dq and q - h dq, h = TANGENT_STEP / max |dq| (error
    O(h^2) and the rounding of the positions over 2 h |J dq|: ~1e-10 of the
    direction); m = u^T G u at each sample.  ``aux`` rows: the tool path,
    the two shifted paths, G, then the shifted joint path.
    """
    n_j, n = q.shape
    P, Pp, Pm, G, qs = aux[0:3], aux[3:6], aux[6:9], aux[9:12], aux[12:12 + n_j]
    big = 0.0
    for j in range(n_j):
        big = max(big, abs(dq[j]))
    if not big > 0.0:
        return False
    h = TANGENT_STEP / big
    for sign, out in ((1.0, Pp), (-1.0, Pm)):
        for j in range(n_j):
            for t in range(n):
                qs[j, t] = q[j, t] + sign * h * dq[j]
        if not tool_path(robot, qs, qd, work, out):
            return False
    if not (tool_path(robot, q, qd, work, P) and task_inertia(robot, P, q, True, work, G)):
        return False
    for t in range(n):
        dx, dy = Pp[0, t] - Pm[0, t], Pp[1, t] - Pm[1, t]
        norm = np.sqrt(dx * dx + dy * dy)
        if not norm > 0.0:
            return False
        m[t] = lei_square(G[0, t], G[1, t], G[2, t], dx / norm, dy / norm)
    return True


@kernel
def direction_inertia_from_task_inertia(robot, p, ux, uy, work, aux, m):
    """:func:`direction_inertia` from a robot's :func:`task_inertia` hook: G along the path, then
    m = u^T G u at each sample.  ``aux`` rows: G, then from row AUX_ROWS the joint positions of
    the inverse kinematics."""
    G = aux[0:3]
    if not task_inertia(robot, p, aux[AUX_ROWS:], False, work, G):
        return False
    for t in range(p.shape[1]):
        m[t] = lei_square(G[0, t], G[1, t], G[2, t], ux, uy)
    return True


@entry
@kernel
def _batch_operational(robot, p, pd, pdd, out, ok):
    n_p, _, n_t = p.shape
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    for a in range(n_p):
        ok[a] = operational_trajectory(robot, p[a], pd[a], pdd[a], work, out[a], True)
        if not ok[a]:
            out[a] = np.nan


@entry
@kernel
def _batch_joint(robot, out, pos, ok):
    n_p, n_t = out.shape[0], out.shape[3]
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    for a in range(n_p):
        path = out[a]
        ok[a] = joint_trajectory(robot, path[0], path[1], path[2], work, path, pos[a], True)
        if not ok[a]:
            out[a] = np.nan
            pos[a] = np.nan


@entry
@kernel
def _batch_inertia(robot, p, q, have_q, G, ok):
    n_p, _, n_t = p.shape
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    for a in range(n_p):
        ok[a] = task_inertia(robot, p[a], q[a], have_q, work, G[a])
        if not ok[a]:
            G[a] = np.nan


def within_limits(robot: RobotModel, peak_torque: np.ndarray, peak_current: np.ndarray) -> np.ndarray:
    """(n,) bool: every joint's peak |tau| and motor's peak |i| (n, n_joints) within the robot's
    limits (True where the robot gives none; NaN peaks of infeasible placements count as within)."""
    ok = np.ones(peak_torque.shape[0], dtype=bool)
    for peak, key in ((peak_torque, "tau_max"), (peak_current, "i_max")):
        limit = robot.limits()[key]
        for j in range(peak.shape[1] if limit is not None else 0):  # by column: see energy.motor_sum
            ok &= ~(peak[:, j] > limit[j])
    return ok


def per_joint_limit(value: float | tuple[float, ...] | None, joints: tuple[str, ...], name: str) -> np.ndarray | None:
    """A limit as (n_joints,) array: one value broadcast, one per joint checked, None kept."""
    if value is None:
        return None
    arr = np.broadcast_to(np.asarray(value, dtype=float), (len(joints),)) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if arr.shape != (len(joints),):
        raise InputError(f"{name}: {arr.size} values, expected 1 or {len(joints)} (joints {', '.join(joints)})")
    return arr


class RobotModel(ABC):
    """A robot: kinematics, dynamics and drives behind one small interface.

    Subclasses set the class attributes and implement the abstract methods.
    Construct a built-in robot with :func:`taskenergy.robots.get_robot`.
    """

    name: ClassVar[str]
    parameters_class: ClassVar[type[Parameters]]
    joint_names: ClassVar[tuple[str, ...]]

    def __init__(
        self, variant: str | None = None, overrides: dict[str, Any] | None = None
    ) -> None:
        self.file = ModelFile.load(self.name)
        self.variant = variant
        self.params = build_parameters(self.parameters_class, self.file, variant, overrides)
        self.limits()  # a wrong number of per-joint limits is an input error now, not later

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def prismatic(self) -> tuple[bool, ...]:
        """Per joint: True for a prismatic joint (units m, m/s, N), False for a
        revolute one (rad, rad/s, N m)."""
        return (False,) * self.n_joints

    def joint_units(self, quantity: str) -> tuple[str, ...]:
        """Per-joint unit of ``quantity``: one of q, qd, qdd, tau."""
        units = {"q": ("rad", "m"), "qd": ("rad/s", "m/s"), "qdd": ("rad/s^2", "m/s^2"), "tau": ("N m", "N")}
        if quantity not in units:
            raise InputError(f"joint quantity {quantity!r}: allowed {sorted(units)}")
        return tuple(units[quantity][p] for p in self.prismatic)

    @property
    def regeneration(self) -> Regeneration:
        """How the drives handle braking energy (see ``energy.drawn_energy``)."""
        return self.params.regeneration

    def with_overrides(self, **overrides: Any) -> Self:
        """A copy of this robot with some parameters changed (what-if studies)."""
        merged = {**self.overrides, **overrides}
        return type(self)(self.variant, merged)

    @functools.cached_property
    def overrides(self) -> dict[str, Any]:
        """Every parameter that differs from the parameter file with its variant (the parameters
        are frozen: found once, by validating the file again)."""
        base = build_parameters(self.parameters_class, self.file, self.variant)
        return {
            k: v for k, v in self.params.model_dump().items() if getattr(base, k) != v
        }

    @abstractmethod
    def drive(self) -> DriveArrays:
        """Per-joint drive constants for the electro-mechanical model."""

    @abstractmethod
    def kernel_params(self) -> tuple:
        """The model as a NamedTuple of floats and arrays, the type that selects
        this robot's compiled :func:`operational_trajectory`."""

    @functools.cached_property
    def kernel_inputs(self) -> tuple[tuple, tuple[np.ndarray, ...]]:
        """(:meth:`kernel_params`, :meth:`drive`'s :meth:`~taskenergy.drives.DriveArrays.kernel_tuple`),
        made once per robot: the parameters are frozen, and making them again took ~50 us of a
        call of the compiled pipeline, a quarter of a one-placement call (2026-12-17).  Shared by
        every call: the kernels read these arrays and nothing writes them."""
        return self.kernel_params(), self.drive().kernel_tuple()

    @abstractmethod
    def inverse_kinematics(self, p: np.ndarray) -> np.ndarray:
        """Joint positions for end-effector positions.

        p : array, shape (..., 3) [m]  ->  q : array, shape (..., n_joints);
        NaN where the point is unreachable.
        """

    @abstractmethod
    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """End-effector positions for joint positions: (..., n_joints) -> (..., 3) [m]."""

    def dynamics_operational(
        self, p: np.ndarray, pd: np.ndarray, pdd: np.ndarray
    ) -> JointTrajectory:
        """Inverse kinematics and inverse dynamics along operational-space trajectories.

        p, pd, pdd : array, shape (n_placements, n_samples, 3) [m, m/s, m/s^2].
        """
        p, pd, pdd = (np.ascontiguousarray(np.swapaxes(a, 1, 2), dtype=float) for a in (p, pd, pdd))
        n, _, n_t = p.shape
        out = np.empty((n, 6, self.n_joints, n_t))
        ok = np.zeros(n, dtype=np.bool_)
        _batch_operational(self.kernel_params(), p, pd, pdd, out, ok)
        return JointTrajectory(*(out[:, m].transpose(0, 2, 1) for m in range(6)), feasible=ok)

    def dynamics_joint(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[JointTrajectory, np.ndarray]:
        """Inverse dynamics along joint-space trajectories.

        q, qd, qdd : array, shape (n_placements, n_samples, n_joints).
        Returns the JointTrajectory and the end-effector positions (n, n_samples, 3) [m].
        """
        n, n_t = np.shape(q)[:2]
        out = np.empty((n, 6, self.n_joints, n_t))
        for row, a in enumerate((q, qd, qdd)):  # the path in rows 0-2 (joint_trajectory)
            out[:, row] = np.swapaxes(a, 1, 2)
        pos = np.empty((n, 3, n_t))
        ok = np.zeros(n, dtype=np.bool_)
        _batch_joint(self.kernel_params(), out, pos, ok)
        joint = JointTrajectory(*(out[:, m].transpose(0, 2, 1) for m in range(6)), feasible=ok)
        return joint, pos.transpose(0, 2, 1)

    def task_inertia(self, p: np.ndarray, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Operational-space inertia in the x-y plane (SCARA paper, Eq. 3) along paths.

        p : (n, n_samples, 3) [m]; q : (n, n_samples, n_joints) or None (then
        solved by inverse kinematics).  Returns G (n, n_samples, 2, 2) [kg] and
        feasible (n,).
        """
        p = np.ascontiguousarray(np.swapaxes(np.asarray(p, float), 1, 2))
        n, _, n_t = p.shape
        have_q = q is not None
        qa = (np.ascontiguousarray(np.swapaxes(np.asarray(q, float), 1, 2)) if have_q
              else np.zeros((n, self.n_joints, n_t)))  # fmt: skip
        G3 = np.empty((n, 3, n_t))
        ok = np.zeros(n, dtype=np.bool_)
        _batch_inertia(self.kernel_params(), p, qa, have_q, G3, ok)
        G = np.empty((n, n_t, 2, 2))
        G[..., 0, 0], G[..., 0, 1], G[..., 1, 0], G[..., 1, 1] = G3[:, 0], G3[:, 1], G3[:, 1], G3[:, 2]
        return G, ok

    def limits(self) -> dict[str, np.ndarray | None]:
        """Joint torque [N m] and motor current [A] limits, each (n_joints,) or None (not given).

        The parameters ``tau_max`` and ``i_max`` (the papers give neither; a user
        sets them with ``--set``).  A trajectory whose peak |tau| or |i| exceeds
        them is flagged, not masked: see :func:`within_limits`.
        """
        return {key: per_joint_limit(getattr(self.params, key), self.joint_names, f"{self.name}.{key}")
                for key in ("tau_max", "i_max")}  # fmt: skip

    @abstractmethod
    def potential_energy(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Gravitational potential energy [J] of configurations (..., n_joints), (..., 3)."""

    @abstractmethod
    def kinetic_energy(
        self, q: np.ndarray, qd: np.ndarray, p: np.ndarray, pd: np.ndarray
    ) -> np.ndarray:
        """Kinetic energy [J] of the moving masses, as the dynamics model has them."""
