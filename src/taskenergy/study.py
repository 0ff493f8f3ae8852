"""Design studies: design axes x placement maps (or optima), on Dask, stored in Zarr, resumable.

A study file (TOML) names a robot, a task, the placements every design is
evaluated over (a grid, or ``optimize = true`` with bounds) and the design
axes: robot parameters (any ``--set`` name, ``K_r[1]``), task options (L, T,
accel, decel, law, space, samples, reverse) or a catalogue (a list of tables
applied together, e.g. motors).  The designs are the Cartesian product of the
axes, in file order.  ``rtol`` in [task] chooses the time samples per
placement by accuracy, as ``taskenergy map --rtol`` does.

The design grid is cut into rectangular blocks (:func:`block_shape`), one
Dask task each.  The client is the only writer: it creates a template store
(metadata and coordinates, :func:`create_store`), then writes each finished
block into its region of every variable and, last, sets the block's cells of
the ``done`` mask.  A rerun on the same store skips the blocks whose cells are
all done.  Every design is computed on its own from the study file alone, so
the values do not depend on the blocking, the scheduler or the order in
which blocks finish.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import logging
import math
import os
import re
import shutil
import signal
import tomllib
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from itertools import product
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import xarray as xr
from pydantic import Field, field_validator

from . import heap, parallel
from ._jit import cache_folder
from .cases import cases_for
from .cycles import CycleTask, task_energy
from .energy import EnergyArrays
from .errors import InputError, ValidatedModel
from .motion import T_MAX, T_MIN, MotionLaw, check_phases
from .optimize import check_bounds, check_fixed, optimize_placement
from .provenance import map_attrs
from .robots import RobotModel, get_robot
from .robots.base import per_joint_limit, within_limits
from .summary import extrema
from .sweep import DIM_ORDER, Grid, energy_map, samples_for
from .tasks import PLACEMENT_VARIABLES, SegmentTask

#: Task options a study's [task] table and design axes may set: name -> (unit, SegmentTask/MotionLaw field).
TASK_OPTIONS = {
    "L": ("m", "L"), "T": ("s", "T"), "accel": ("-", "accel_fraction"), "decel": ("-", "decel_fraction"),
    "law": ("-", "kind"), "space": ("-", "space"), "samples": ("-", "n_samples"), "reverse": ("-", "reverse"),
    "time_scale": ("-", "time_scale"),
}  # fmt: skip

#: The task options that apply to a cycle (each of its moves); the others belong to a single segment.
CYCLE_OPTIONS = ("law", "space", "samples", "time_scale")

#: Trajectory samples (placements x time samples) a block aims at: ~0.4-2 s of compute on one core,
#: far above the ~2 ms a block costs the scheduler and the ~10 ms of the client's write.
BLOCK_WORK = 20_000_000

#: Blocks the automatic block size keeps at least (when there are that many designs), for load
#: balance over the workers; independent of the scheduler, so that every run lays the store out alike.
MIN_BLOCKS = 8

#: Most designs one block holds, whatever the automatic size says.
BLOCK_DESIGNS_MAX = 4096

SCHEDULERS = ("local", "synchronous")

#: How long the client tries to reach a scheduler (a tcp:// address) before giving up.
CONNECT_TIMEOUT = "30s"


class TaskOptions(ValidatedModel):
    """The study's [task] table; every option not given is the robot paper's (or card's) case's."""

    input_name: ClassVar[str] = "study.task"

    case: str | None = Field(None, description="named case whose task gives the defaults")
    L: float | None = Field(None, gt=0, description="path length [m]")
    T: float | None = Field(None, ge=T_MIN, le=T_MAX, description="execution time [s]")
    accel: float | None = Field(None, gt=0, lt=1, description="t1/T (trapezoidal law)")
    decel: float | None = Field(None, gt=0, lt=1, description="t3/T (trapezoidal law)")
    law: Literal["trapezoidal", "poly3", "poly5"] | None = None
    space: Literal["operational", "joint"] | None = None
    samples: int | None = Field(None, ge=3, le=100_000, description="time samples per trajectory")
    rtol: float | None = Field(
        None, ge=1e-8, le=0.1, description="relative tolerance of the energies; time samples chosen per placement"
    )
    reverse: bool | None = None
    cycle: str | None = Field(
        None, description="a built-in cycle name or a cycle TOML file (relative to the study file) instead of one move"
    )
    time_scale: float | None = Field(None, gt=0, le=1e3, description="multiply the cycle's segment times and dwells")

    def given(self) -> dict[str, Any]:
        """The task options given, by their study-file name (not ``case``, ``rtol``, ``cycle``)."""
        return {k: v for k, v in self.model_dump(exclude={"case", "rtol", "cycle"}).items() if v is not None}


class DesignOptions(TaskOptions):
    """The task options of one design-axis entry: typed and ranged as in [task], named by the axis."""

    input_name: ClassVar[str] = "study.design"


class StudyFile(ValidatedModel):
    """A study file as written: types and ranges of its keys (the rest is checked by :func:`load_study`)."""

    input_name: ClassVar[str] = "study"

    robot: str = Field(description="a built-in robot name or a robot card path")
    variant: str | None = None
    task: TaskOptions = TaskOptions()
    placements: dict[str, Any] = Field(
        description="per placement variable: a value, [start, stop, n], or with optimize = true 'LOW:HIGH'"
    )
    reference: dict[str, Any] | None = Field(None, description="a placement whose energy every design reports")
    design: dict[str, list[Any]] = Field(description="design axes: a parameter or task option and its values")
    keep_maps: bool = False
    block: int | None = Field(None, ge=1, le=1_000_000, description="designs per block (default: automatic)")

    @field_validator("design")
    @classmethod
    def _axes_not_empty(cls, design: dict[str, list[Any]]) -> dict[str, list[Any]]:
        if not design:
            raise ValueError("give at least one design axis")
        empty = [k for k, v in design.items() if not v]
        if empty:
            raise ValueError(f"axis {empty[0]!r} has no values")
        return design


@dataclass(frozen=True)
class Axis:
    """One design axis.

    key : as in the study file (``K_r[1]``, ``T``, ``motor``); name : the
    dimension name (``K_r_1``); values : per entry, the settings it applies
    ({key: value}, several for a catalogue entry); labels : the coordinate
    values (numbers, or names for catalogues and words); unit : SI unit.
    """

    key: str
    name: str
    values: tuple[dict[str, Any], ...]
    labels: np.ndarray
    unit: str

    def __len__(self) -> int:
        return len(self.values)


@dataclass(frozen=True)
class Placements:
    """Where each design is evaluated: a grid (``optimize`` False) or bounds and fixed values.

    grid : placement variable -> value or (n,) array [m, rad]; bounds, fixed :
    for ``optimize``, free variable -> (low, high) and held variable -> value.
    """

    optimize: bool
    grid: dict[str, float | np.ndarray] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    fixed: dict[str, float] = field(default_factory=dict)
    seed: int = 0

    @property
    def free(self) -> list[str]:
        """The placement variables each design's minimum is located in, in map order."""
        if self.optimize:
            return [k for k in DIM_ORDER if k in self.bounds]
        return [k for k in DIM_ORDER if np.ndim(self.grid[k]) == 1]


@dataclass(frozen=True)
class Study:
    """A validated study: robot, base task options, placements, design axes.

    ``text`` is the study file itself (stored in the results, and what a
    resumed run must match).
    """

    text: str
    robot: str
    variant: str | None
    task: TaskOptions
    placements: Placements
    reference: dict[str, float] | None
    axes: tuple[Axis, ...]
    keep_maps: bool
    block: int | None
    cycle: CycleTask | None = None

    @property
    def dims(self) -> list[str]:
        return [a.name for a in self.axes]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @property
    def n_designs(self) -> int:
        return math.prod(self.shape)

    def settings(self, index: Sequence[int]) -> dict[str, Any]:
        """The settings of the design at ``index`` (one position per axis): {key: value}."""
        out: dict[str, Any] = {}
        for axis, i in zip(self.axes, index):
            out |= axis.values[i]
        return out

    def robot_for(self, settings: dict[str, Any]) -> RobotModel:
        """The design's robot: the study's robot with its parameter settings as overrides."""
        return get_robot(self.robot, self.variant, {k: v for k, v in settings.items() if k not in TASK_OPTIONS})

    @cached_property
    def base_task(self) -> SegmentTask:
        """The task of the case named in [task] (default: the robot's first case), or the
        default segment for a robot without cases."""
        cases = cases_for(self.robot)
        if self.task.case is not None and self.task.case not in cases:
            raise InputError(f"study.task.case = {self.task.case!r}: allowed {sorted(cases)}")
        if not cases and not {"L", "T"} <= set(self.task.given()):
            raise InputError(f"study.task: robot {self.robot!r} has no case to take defaults from; give L and T")
        return cases[self.task.case or next(iter(cases))].task() if cases else SegmentTask()

    def task_for(self, settings: dict[str, Any]) -> SegmentTask | CycleTask:
        """The design's task: the case's task (or the cycle) with the [task] options, then the design's."""
        options = self.task.given() | {k: v for k, v in settings.items() if k in TASK_OPTIONS}
        if self.cycle is not None:
            return self._cycle_for(options)
        if "time_scale" in options:
            raise InputError("time_scale: scales a cycle; give study.task.cycle, or set T")
        base = self.base_task
        law = base.law.model_dump() | {TASK_OPTIONS[k][1]: v for k, v in options.items()
                                       if k in ("T", "accel", "decel", "law")}  # fmt: skip
        check_phases(law["kind"], [k for k in ("accel", "decel") if k in options])
        top = {TASK_OPTIONS[k][1]: v for k, v in options.items() if k in ("L", "space", "samples", "reverse")}
        return SegmentTask(**(base.model_dump() | top | {"law": MotionLaw(**law)}))


    def _cycle_for(self, options: dict[str, Any]) -> CycleTask:
        """The study's cycle with the options that apply to a cycle (:data:`CYCLE_OPTIONS`)."""
        other = [k for k in options if k not in CYCLE_OPTIONS]
        if other:
            raise InputError(f"{other[0]}: not with a cycle, whose moves set their own; "
                             f"with study.task.cycle give {', '.join(CYCLE_OPTIONS)}")  # fmt: skip
        cycle = self.cycle.with_motion(options.get("law"), options.get("space"))
        if "time_scale" in options:
            cycle = cycle.scaled(options["time_scale"])
        if "samples" in options:
            cycle = CycleTask(**(cycle.model_dump() | {"n_samples": options["samples"]}))
        return cycle


def samples_per_placement(task: SegmentTask | CycleTask) -> int:
    """Time samples of one placement: the segment's, or the cycle's per move times its moves."""
    return task.n_samples * (len(task.moves) if isinstance(task, CycleTask) else 1)


def spaces_of(task: SegmentTask | CycleTask) -> set[str]:
    """The planning spaces a task uses (a cycle: those of its moves)."""
    return {m.space for m in task.moves} if isinstance(task, CycleTask) else {task.space}


# --- reading a study file ---------------------------------------------------------------------------


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; every problem is one :class:`InputError` naming the key."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"study file {path}: is a folder, expected a study TOML file")
    if not path.is_file():
        raise InputError(f"study file {path}: not found")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"study file {path}: not a UTF-8 TOML file") from None
    except OSError as exc:
        raise InputError(f"study file {path}: {exc.strerror or exc}") from None
    return parse_study(text, path.parent)


def parse_study(text: str, folder: Path | None = None) -> Study:
    """Validate study-file text (see :func:`load_study`): types, ranges, and each axis value
    applied alone to the robot and the task, so that bad values fail before any computation.
    A cycle file, and a robot card given by path (ending in .toml or with a folder), are looked
    for relative to ``folder`` (the study file's), else the working folder; the card's path is
    kept resolved."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"study file: not valid TOML: {exc}") from None
    spec = StudyFile(**raw)
    robot = spec.robot
    if robot.endswith(".toml") or "/" in robot or os.sep in robot:
        robot = str(((folder or Path()) / robot).resolve())
    placements = _placements(spec.placements)
    axes = tuple(_axis(key, values) for key, values in spec.design.items())
    _check_names(axes)
    cycle = None
    if spec.task.cycle is not None:
        try:
            cycle = CycleTask.find(spec.task.cycle, folder)
        except InputError as exc:
            raise InputError(f"study.task.cycle: {exc}") from None
    if cycle is not None and spec.task.case is not None:
        raise InputError("study.task.case: a case's task is one move; not with study.task.cycle")
    study = Study(text, robot, spec.variant, spec.task, placements, spec.reference, axes,
                  spec.keep_maps, spec.block, cycle)  # fmt: skip
    _check_robot(study)
    try:
        study.task_for({})
    except InputError as exc:  # the option's own message names it without its table
        raise InputError(str(exc) if str(exc).startswith("study.") else f"study.task.{exc}") from None
    for axis in axes:
        for entry, label in zip(axis.values, axis.labels):
            DesignOptions(**{k: v for k, v in entry.items() if k in TASK_OPTIONS})  # names study.design.KEY
            try:
                study.robot_for(entry)
                study.task_for(entry)
            except InputError as exc:
                raise InputError(f"study.design.{axis.key} = {label}: {exc}") from None
    if spec.reference is not None:
        _check_placement_table(spec.reference, "study.reference", need_all=True)
    if spec.task.rtol is not None:
        clash = "study.task.samples" if spec.task.samples is not None else \
            "study.design.samples" if "samples" in spec.design else \
            "study.placements.optimize" if placements.optimize else \
            "study.task.cycle" if cycle is not None else None  # fmt: skip
        if clash:
            raise InputError(f"study.task.rtol: chooses the samples of single moves over a grid; not with {clash}")
    if spec.keep_maps and placements.optimize:
        raise InputError("study.keep_maps = true: maps exist only for a grid of placements, not with optimize = true")
    return study


def _check_robot(study: Study) -> None:
    """Build the study's robot with its variant: a robot that cannot be built is named
    ``study.robot``, a variant it does not have ``study.variant``."""
    try:
        robot = get_robot(study.robot)
    except InputError as exc:
        raise InputError(f"study.robot: {exc}") from None
    if study.variant is not None and study.variant not in robot.file.variants:
        raise InputError(f"study.variant = {study.variant!r}: robot {robot.name!r} has no such variant; "
                         f"allowed: {sorted(robot.file.variants)}")  # fmt: skip
    study.robot_for({})


def _check_placement_table(values: dict[str, Any], where: str, need_all: bool) -> None:
    unknown = [k for k in values if k not in PLACEMENT_VARIABLES]
    if unknown:
        raise InputError(f"{where}.{unknown[0]}: unknown placement variable; allowed: {list(PLACEMENT_VARIABLES)}")
    missing = [k for k in PLACEMENT_VARIABLES if k not in values]
    if need_all and missing:
        raise InputError(f"{where}: missing {missing} (each a value [m, rad])")
    for name, value in values.items():
        unit, lo, hi = PLACEMENT_VARIABLES[name]
        if not (isinstance(value, (int, float)) and not isinstance(value, bool) and lo <= value <= hi
                and math.isfinite(value)):  # fmt: skip
            raise InputError(f"{where}.{name} = {value!r}: must be a finite number in [{lo}, {hi}] {unit}")


def _placements(raw: dict[str, Any]) -> Placements:
    """The [placements] table: per variable a value or [start, stop, n]; or ``optimize = true``,
    ``seed``, and per variable a value or "LOW:HIGH" bounds."""
    raw = dict(raw)
    optimize = raw.pop("optimize", False)
    seed = raw.pop("seed", 0)
    if not isinstance(optimize, bool):
        raise InputError(f"study.placements.optimize = {optimize!r}: must be true or false")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**32) or (seed and not optimize):
        raise InputError(f"study.placements.seed = {seed!r}: an integer in [0, 2^32), with optimize = true only")
    scalars = {k: v for k, v in raw.items() if not isinstance(v, (list, str))}
    _check_placement_table(scalars, "study.placements", need_all=False)
    missing = [k for k in PLACEMENT_VARIABLES if k not in raw]
    if missing:
        raise InputError(f"study.placements: missing {missing}; each a value, [start, stop, n] or (optimize) 'LOW:HIGH'")
    if optimize:
        bounds, fixed = {}, {k: float(v) for k, v in scalars.items()}
        for name, value in raw.items():
            if isinstance(value, list):
                raise InputError(f"study.placements.{name} = {value!r}: with optimize = true give a value or 'LOW:HIGH'")
            if isinstance(value, str):
                bounds[name] = _bounds(name, value)
        if not bounds:
            raise InputError("study.placements: optimize = true needs at least one variable with 'LOW:HIGH' bounds")
        try:
            check_bounds(bounds)
        except InputError as exc:  # check_bounds names the optimiser's --bounds
            raise InputError(str(exc).replace("bounds.", "study.placements.", 1)) from None
        check_fixed(fixed)
        return Placements(True, bounds=bounds, fixed=fixed, seed=seed)
    grid: dict[str, float | np.ndarray] = {k: float(v) for k, v in scalars.items()}
    for name, value in raw.items():
        if isinstance(value, str):
            raise InputError(f"study.placements.{name} = {value!r}: 'LOW:HIGH' bounds need optimize = true; "
                             "a grid is [start, stop, n]")  # fmt: skip
        if isinstance(value, list):
            ok = len(value) == 3 and isinstance(value[2], int) and not isinstance(value[2], bool) and 2 <= value[2] <= 1_000_000
            if not ok or value[0] == value[1]:
                raise InputError(f"study.placements.{name} = {value!r}: expected [start, stop, n], start and stop "
                                 "finite and different, 2 <= n <= 1000000")  # fmt: skip
            for end in value[:2]:
                _check_placement_table({name: end}, "study.placements", need_all=False)
            grid[name] = np.linspace(float(value[0]), float(value[1]), value[2])
    Grid.build(**grid)
    return Placements(False, grid=grid)


def _bounds(name: str, text: str) -> tuple[float, float]:
    lo, sep, hi = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(lo), float(hi)
    except ValueError:
        raise InputError(f"study.placements.{name} = {text!r}: expected 'LOW:HIGH' (SI units)") from None


def _axis(key: str, values: list[Any]) -> Axis:
    """A design axis from its study-file key and list of values (or of catalogue tables)."""
    name = re.sub(r"\W", "_", key).strip("_")
    if all(isinstance(v, dict) for v in values):
        labels = [str(v.get("name", f"{key} {i + 1}")) for i, v in enumerate(values)]
        entries = tuple({k: x for k, x in v.items() if k != "name"} for v in values)
        if any(not e for e in entries):
            raise InputError(f"study.design.{key}: every catalogue entry needs at least one parameter")
        if len(set(labels)) < len(labels):
            raise InputError(f"study.design.{key}: catalogue names must differ; got {labels}")
        return Axis(key, name, entries, np.array(labels, dtype=object), "-")
    kinds = {type(v) for v in values}
    if not (kinds <= {int, float} or len(kinds) == 1) or kinds & {dict, list}:
        raise InputError(f"study.design.{key} = {values!r}: values must be all numbers, all words, all "
                         "booleans, or all tables (a catalogue)")  # fmt: skip
    if len(set(values)) < len(values):
        raise InputError(f"study.design.{key} = {values!r}: values must differ")
    labels = np.array(values, dtype=object if kinds == {str} else None)
    unit = TASK_OPTIONS[key][0] if key in TASK_OPTIONS else ""
    return Axis(key, name, tuple({key: v} for v in values), labels, unit)


#: Names the design dimensions may not take (result variables and other dimensions).
RESERVED = {"joint", "done", "E_min", "E_max", "E_ref", "feasible_fraction", "within_limits", "peak_torque",
            "peak_current", "tau_max", "i_max", "energy", "feasible", "error_estimate", *PLACEMENT_VARIABLES,
            *(f"{k}_min" for k in PLACEMENT_VARIABLES)}  # fmt: skip


def _check_names(axes: tuple[Axis, ...]) -> None:
    names = [a.name for a in axes]
    for a in axes:
        if not a.name or a.name in RESERVED or names.count(a.name) > 1:
            raise InputError(f"study.design.{a.key}: its dimension name {a.name!r} is empty, taken by a result "
                             "variable or by another axis; rename the axis")  # fmt: skip


# --- one design ---------------------------------------------------------------------------------------


def evaluate_design(study: Study, robot: RobotModel, task: SegmentTask) -> dict[str, Any]:
    """The results of one design.

    Returns E_min, E_max, E_ref [J], ``<var>_min`` [m, rad] for each free
    placement variable, feasible_fraction [-], peak_torque [N m or N] and
    peak_current [A] per joint at the minimum, within_limits (bool), tau_max,
    i_max per joint (NaN: not given); with ``keep_maps`` the map's energy
    [J] and feasible arrays (shape of the grid).  An all-infeasible design
    has NaN values.  E_max and feasible_fraction are NaN with ``optimize``.
    """
    p, free = study.placements, study.placements.free
    out: dict[str, Any] = {}
    if p.optimize:
        try:
            res = optimize_placement(robot, task, p.bounds, p.fixed, seed=p.seed)
            best, e_min = res.optimum, res.energy
        except InputError:  # no feasible placement inside the bounds
            best, e_min = None, np.nan
        out |= {"E_max": np.nan, "feasible_fraction": np.nan}
    else:
        ds = energy_map(robot, task, rtol=study.task.rtol, **p.grid)
        row = extrema(ds)[0]
        e_min = row["E_min"]
        best = {k: row[f"{k}_min"] if k in free else float(p.grid[k]) for k in PLACEMENT_VARIABLES}
        best = None if np.isnan(e_min) else best
        out |= {"E_max": row["E_max"], "feasible_fraction": float(ds.feasible.mean())}
        if study.keep_maps:
            out |= {"energy": ds.energy.values, "feasible": ds.feasible.values}
        if study.task.rtol is not None:
            out["error_estimate"] = float(ds.attrs["error_estimate"])
    out["E_min"] = e_min
    out |= {f"{k}_min": np.nan if best is None else best[k] for k in free}
    nan = np.full(robot.n_joints, np.nan)
    if best is None:
        out |= {"peak_torque": nan, "peak_current": nan, "within_limits": False}
    else:
        e = _energy_at(robot, task, best, study.task.rtol)
        out |= {"peak_torque": e.peak_torque[0], "peak_current": e.peak_current[0],
                "within_limits": bool(within_limits(robot, e.peak_torque[:1], e.peak_current[:1])[0])}  # fmt: skip
    if study.reference is not None:
        out["E_ref"] = float(_energy_at(robot, task, study.reference, study.task.rtol).drawn(robot.regeneration)[0])
    for key, value in robot.limits().items():
        arr = per_joint_limit(value, robot.joint_names, key)
        out[key] = nan if arr is None else arr
    return out


def _energy_at(robot: RobotModel, task: SegmentTask, where: dict[str, float], rtol: float | None) -> EnergyArrays:
    """Energies of the task at one placement (d, phi, theta, z [m, rad]), with the samples ``rtol``
    chooses there when given."""
    task, _ = samples_for(robot, task, where, rtol)
    return task_energy(robot, task, *(np.array([where[k]]) for k in PLACEMENT_VARIABLES))


# --- blocks -------------------------------------------------------------------------------------------


Region = tuple[slice, ...]


def block_shape(study: Study) -> tuple[int, ...]:
    """Designs per block along each axis: trailing axes whole, one axis cut, leading axes 1.

    The block holds ``study.block`` designs if given, else about
    :data:`BLOCK_WORK` trajectory samples but at most 1/:data:`MIN_BLOCKS`
    of the study (load balance) and at least one design.
    """
    if study.block is not None:
        target = study.block
    else:
        per_design = samples_per_placement(study.task_for({})) * (
            1 if study.placements.optimize else math.prod(np.size(v) for v in study.placements.grid.values()))
        target = min(BLOCK_WORK // per_design, -(-study.n_designs // MIN_BLOCKS), BLOCK_DESIGNS_MAX)
    target = max(1, target)
    shape = []
    for n in reversed(study.shape):
        take = min(n, target)
        shape.append(take)
        target = max(1, target // n) if take == n else 1
    return tuple(reversed(shape))


def plan_blocks(shape: tuple[int, ...], block: tuple[int, ...]) -> list[Region]:
    """Every block's region (a slice per axis), in C order of the design grid."""
    starts = [range(0, n, b) for n, b in zip(shape, block)]
    return [tuple(slice(s, min(s + b, n)) for s, b, n in zip(corner, block, shape)) for corner in product(*starts)]


def compute_block(study: Study, region: Region, threads: int | None = None) -> dict[str, np.ndarray]:
    """Evaluate every design of a block (runs on a worker): result name -> array of shape
    (block shape + the variable's own dimensions); designs sharing a robot reuse it.

    ``threads``: the placements' thread count while the block computes (a Dask worker thread
    computes its block on 1, its own core); None keeps the process's.  The values do not
    depend on it.
    """
    heap.keep_freed()  # a worker computes block after block
    indices = list(product(*(range(s.start, s.stop) for s in region)))
    robots: dict[str, RobotModel] = {}
    rows = []
    with parallel.using_threads(threads):
        for index in indices:
            settings = study.settings(index)
            robot_key = repr(sorted((k, v) for k, v in settings.items() if k not in TASK_OPTIONS))
            if robot_key not in robots:
                robots[robot_key] = study.robot_for(settings)
            rows.append(evaluate_design(study, robots[robot_key], study.task_for(settings)))
    shape = tuple(s.stop - s.start for s in region)
    return {k: np.asarray([r[k] for r in rows]).reshape(shape + np.shape(rows[0][k])) for k in rows[0]}


def describe_region(study: Study, region: Region) -> str:
    """The designs of a block as ``name = value`` or ``name = first..last`` per axis."""
    parts = []
    for axis, s in zip(study.axes, region):
        labels = axis.labels[s]
        parts.append(f"{axis.name} = {labels[0]}" if len(labels) == 1 else f"{axis.name} = {labels[0]}..{labels[-1]}")
    return ", ".join(parts)


# --- the store ----------------------------------------------------------------------------------------


#: Result variables: name -> (extra dimensions, dtype, units, long name).
VARIABLES: dict[str, tuple[tuple[str, ...], str, str, str]] = {
    "E_min": ((), "f8", "J", "minimum energy over the placements"),
    "E_max": ((), "f8", "J", "maximum energy over the placements (grid only)"),
    "E_ref": ((), "f8", "J", "energy at the reference placement"),
    "feasible_fraction": ((), "f8", "-", "fraction of the placements that are reachable and non-singular (grid only)"),
    "peak_torque": (("joint",), "f8", "N m (N prismatic)", "peak |joint torque| at the minimum"),
    "peak_current": (("joint",), "f8", "A", "peak |motor current| at the minimum"),
    "tau_max": (("joint",), "f8", "N m (N prismatic)", "the design's joint torque limit (NaN: not given)"),
    "i_max": (("joint",), "f8", "A", "the design's motor current limit (NaN: not given)"),
    "within_limits": ((), "bool", "-", "peak torques and currents at the minimum within the limits"),
    "done": ((), "bool", "-", "the design's block is written (a rerun skips done blocks)"),
}


def result_variables(study: Study) -> dict[str, tuple[tuple[str, ...], str, str, str]]:
    """The study's variables: :data:`VARIABLES` (E_ref with a reference only), ``<var>_min``
    per free placement variable, and with ``keep_maps`` the maps energy and feasible."""
    out = {k: v for k, v in VARIABLES.items() if k != "E_ref" or study.reference is not None}
    if study.task.rtol is not None:
        out["error_estimate"] = ((), "f8", "-", "largest estimated relative error of the design's map energies")
    for k in study.placements.free:
        out[f"{k}_min"] = ((), "f8", PLACEMENT_VARIABLES[k][0], f"{k} of the minimum-energy placement")
    if study.keep_maps:
        dims = tuple(study.placements.free)
        out["energy"] = (dims, "f8", "J", "energy map of the design")
        out["feasible"] = (dims, "bool", "-", "placement reachable and non-singular")
    return out


def robot_definition(robot: RobotModel) -> str:
    """SHA-256 (hex) of what defines the robot's model beyond the study file: a card's file and
    the URDF or MJCF it names (their bytes), or a built-in robot's parameters with its variant."""
    card = getattr(robot, "card", None)
    parts = [card.path.read_bytes(), card.urdf.read_bytes()] if card is not None else \
        [json.dumps(robot.params.model_dump(mode="json"), sort_keys=True).encode()]  # fmt: skip
    return hashlib.sha256(b"\0".join(parts)).hexdigest()


def study_attrs(study: Study) -> dict[str, Any]:
    """Store attributes: the base design's provenance (robot, file, variant, task, version),
    the robot's definition (:func:`robot_definition`), the study file's text and what the axes
    and placements are."""
    robot = study.robot_for({})
    return map_attrs(robot, study.task_for({})) | {
        "robot_definition": robot_definition(robot),
        "study_file": study.text,
        "design_axes": ", ".join(f"{a.name} ({a.key})" for a in study.axes),
        "placements": "optimize" if study.placements.optimize else "grid",
        "rtol": "none" if study.task.rtol is None else study.task.rtol,
    }


def template(study: Study) -> xr.Dataset:
    """The store's layout as a lazy Dataset: coordinates, attributes, and every variable
    filled (NaN, False) with one Zarr chunk per block."""
    import dask.array as da

    robot = study.robot_for({})
    sizes = dict(zip(study.dims, study.shape)) | {"joint": robot.n_joints}
    chunks = dict(zip(study.dims, block_shape(study))) | {"joint": robot.n_joints}
    coords: dict[str, Any] = {
        a.name: (a.name, a.labels, {"units": a.unit, "study_key": a.key,
                                    "settings": repr(list(a.values)) if a.labels.dtype == object else ""})
        for a in study.axes
    }  # fmt: skip
    coords["joint"] = ("joint", np.array(robot.joint_names, dtype=object), {"tau_units": ", ".join(robot.joint_units("tau"))})
    if not study.placements.optimize:
        grid = Grid.build(**study.placements.grid)
        coords |= grid.coords()
        sizes |= dict(zip(grid.dims, grid.shape))
        chunks |= dict(zip(grid.dims, grid.shape))
    data = {}
    for name, (extra, dtype, units, doc) in result_variables(study).items():
        dims = (*study.dims, *extra)
        fill = False if dtype == "bool" else np.nan
        lazy = da.full([sizes[d] for d in dims], fill, dtype=dtype, chunks=[chunks[d] for d in dims])
        data[name] = (dims, lazy, {"units": units, "long_name": doc})
    return xr.Dataset(data, coords=coords, attrs=study_attrs(study))


def create_store(path: Path, study: Study) -> None:
    """Write the template store: metadata and coordinates, no results (Ctrl-C held until it is
    whole, so that a store is either a complete template or not a study store)."""
    ds = template(study)
    # a design's results are a few bytes a chunk: compressing them costs the writer more than it saves
    plain = {name: {"compressors": None} for name, var in ds.data_vars.items() if set(var.dims) <= {*study.dims, "joint"}}
    with _deferred_interrupt():
        ds.to_zarr(path, mode="w-", compute=False, zarr_format=3, consolidated=False, encoding=plain)


def _is_study_store(path: Path) -> bool:
    import zarr

    try:
        return "study_file" in zarr.open_group(path, mode="r").attrs
    except (FileNotFoundError, ValueError, KeyError, OSError):
        return False


#: The store attributes that define a study's results, and what each is made from: a rerun
#: resumes a store only if all of them are the rerun's own.
DEFINITION = {
    "study_file": "the study file's text",
    "cycle_definition": "the cycle",
    "robot_definition": "the robot's model (card, URDF/MJCF, parameters)",
    "taskenergy": "the taskenergy version",
}


def definition(study: Study) -> dict[str, Any]:
    """The study's :data:`DEFINITION` attributes, as its store holds them (None: not applicable)."""
    attrs = study_attrs(study)
    return {key: attrs.get(key) for key in DEFINITION}


def check_complete(path: Path, names: Iterable[str]) -> None:
    """Raise :class:`InputError` unless the study store at ``path`` has every array of ``names``
    with readable metadata, and a readable ``done`` mask (what a resume and the summary read)."""
    import zarr

    group = zarr.open_group(path, mode="r")
    for name in sorted({*names, "done"}):
        if not (path / name / "zarr.json").is_file():
            problem = "is missing"
        else:
            try:
                array = group[name]
                if name == "done":
                    array[...]
            except (LookupError, ValueError, TypeError, OSError) as exc:
                problem = f"is unreadable: {type(exc).__name__}: {exc}"
            else:
                continue
        raise InputError(f"{path}: not a complete taskenergy study store (array {name!r} {problem}); "
                         "rerun `taskenergy study` with --restart to start over")  # fmt: skip


def check_store(path: Path, study: Study, restart: bool = False) -> bool:
    """Whether ``path`` holds a store of ``study`` to resume (True) or a new store is to be made
    there (False; with ``restart`` an old study store is deleted).  Anything else at ``path``, a
    store whose :data:`DEFINITION` differs from the study's (another study file, cycle, robot
    definition or package version) or a damaged store (:func:`check_complete`) is refused with
    an :class:`InputError`."""
    import zarr

    if not path.exists():
        return False
    if not _is_study_store(path):
        raise InputError(f"--out {path}: exists and is not a taskenergy study store; choose another path")
    if restart:
        shutil.rmtree(path)
        return False
    attrs = zarr.open_group(path, mode="r").attrs
    changed = [key for key, value in definition(study).items() if attrs.get(key) != value]
    if changed:
        raise InputError(f"--out {path}: holds a different study: {DEFINITION[changed[0]]} differs (store "
                         f"attribute {changed[0]}); use --restart to start over, or another --out")  # fmt: skip
    check_complete(path, template(study).variables)
    return True


def pending_blocks(path: Path, blocks: list[Region]) -> list[int]:
    """Indices of the blocks not yet all done in the store."""
    import zarr

    done = zarr.open_group(path, mode="r")["done"][...]
    return [k for k, region in enumerate(blocks) if not done[region].all()]


@contextmanager
def _deferred_interrupt() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) until the block inside is written, then raise it; a no-op off
    the main thread."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


@contextmanager
def _event_loop() -> Iterator[asyncio.AbstractEventLoop]:
    """An event loop for the writer's Zarr calls, closed with its file-writing threads."""
    loop = asyncio.new_event_loop()
    try:
        yield loop
    finally:
        loop.run_until_complete(loop.shutdown_default_executor())
        loop.close()


def write_block(arrays: dict[str, Any], region: Region, result: dict[str, np.ndarray],
                loop: asyncio.AbstractEventLoop) -> None:
    """Write a block's results into its region of every variable (``arrays``: name -> Zarr
    array), all at once on ``loop``, then mark it done (last, so that a block interrupted in
    the middle is recomputed, never half-counted)."""

    async def write() -> None:
        await asyncio.gather(*(arrays[name].async_array.setitem(region, values) for name, values in result.items()))
        await arrays["done"].async_array.setitem(region, True)

    with _deferred_interrupt():
        loop.run_until_complete(write())


# --- running ------------------------------------------------------------------------------------------


@dataclass
class Failure:
    """A block that raised: its index, its designs (``name = a..b``) and the error."""

    block: int
    designs: str
    error: str


@dataclass
class StudyRun:
    """What one run did: blocks in the study, skipped (done before), computed, failed."""

    blocks: int
    skipped: int
    computed: int = 0
    failures: list[Failure] = field(default_factory=list)


def warm_kernels(study: Study) -> None:
    """Compile (or load from the disk cache) every kernel the study needs, once, in this
    process, before the workers start: they then load the cached code instead of each
    compiling it."""
    p = study.placements
    where = {k: (lo + hi) / 2 for k, (lo, hi) in p.bounds.items()} | p.fixed if p.optimize else \
        dict(zip(("d", "phi", "theta", "z"), (float(v[0]) for v in Grid.build(**p.grid).placement(0, 1))))
    spaces = set().union(*(spaces_of(study.task_for(entry)) for axis in study.axes for entry in axis.values))
    for space in sorted(spaces | spaces_of(study.task_for({}))):
        task = study.task_for({"space": space, "samples": 9})  # the fewest a trapezoidal law takes
        task_energy(study.robot_for({}), task, *(np.array([where[k]]) for k in ("d", "phi", "theta", "z")))


def dask_setup(worker: Any) -> None:
    """Dask's preload hook, run by each LocalCluster worker process as it starts: the worker
    ignores Ctrl-C (SIGINT).  Ctrl-C reaches every process of the terminal's process group; the
    client alone handles it and closes the cluster, which stops the workers (else each worker
    logs its own traceback of the interrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def _scheduler(
    name: str, workers: int | None, threads: int | None = None
) -> Iterator[Callable[[Study, list[tuple[int, Region]]], Iterator]]:
    """A function that starts the blocks and returns an iterator of ``(k, result, error)``, one
    as each block finishes: in this process (``synchronous``), on a new LocalCluster (``local``: ``workers``
    processes, default one per core, one thread each) or on the cluster at a
    ``tcp://HOST:PORT`` address.  ``threads``: the placements' threads of a block (None: the
    process's own in this process, 1 on a worker)."""
    if name == "synchronous":
        def run(study: Study, todo: list[tuple[int, Region]]) -> Iterator:
            for k, region in todo:
                try:
                    yield k, compute_block(study, region, threads), None
                except Exception as exc:  # reported with the block's designs, the rest goes on
                    yield k, None, exc

        yield run
        return
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if name == "local":
        # the workers load the kernels this process compiled (the same cache folder, even if a
        # source changed since); one thread each, and each block on one thread: one core per
        # worker.  (NUMBA_NUM_THREADS here would not count: a spawned worker re-imports the
        # parent's main module, and with it numba, before the environment is applied.)  The
        # workers preload this module: its dask_setup makes them ignore Ctrl-C.  Their logs are
        # silenced to CRITICAL: the run reports every block itself, and a busy worker closed on
        # Ctrl-C may log its cut-off heartbeat as an ERROR with a traceback (a dask shutdown race).
        env = {"NUMBA_CACHE_DIR": str(cache_folder())}
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL, env=env,
                               preload=[__name__])  # fmt: skip
    try:
        client = Client(cluster if cluster is not None else name, timeout=CONNECT_TIMEOUT)
    except OSError as exc:  # a timeout: nothing answers at the address
        raise InputError(f"--scheduler {name}: no Dask scheduler reached ({exc})") from None

    def run(study: Study, todo: list[tuple[int, Region]]) -> Iterator:
        # keys name the study's definition and the block: two studies on one cluster never share a task;
        # submitted now (not at the first next()), in ``todo``'s order of priority
        digest = hashlib.sha256(json.dumps(definition(study)).encode()).hexdigest()[:16]
        for i, (k, region) in enumerate(todo):
            fut = client.submit(compute_block, study, region, threads or 1, key=f"study-{digest}-block-{k}", pure=False,
                                priority=len(todo) - i)  # fmt: skip
            running[fut] = k
        return _as_finished()

    running: dict = {}  # future -> block index, until its result is taken

    def _as_finished() -> Iterator:
        for fut in as_completed(list(running)):
            k = running.pop(fut)
            if fut.status == "error":
                yield k, None, fut.exception()
            else:
                yield k, fut.result(), None
            fut.release()

    try:
        yield run
    finally:
        client.cancel(list(running))
        client.close()
        if cluster is not None:
            cluster.close()


def check_scheduler(name: str, workers: int | None = None) -> None:
    """Raise :class:`InputError` naming ``--scheduler`` unless it is local, synchronous or
    tcp://HOST:PORT, or naming ``--workers`` if given for another scheduler than local."""
    if name not in SCHEDULERS and not re.fullmatch(r"tcp://[\w.\-\[\]:]+:\d+", name):
        raise InputError(f"--scheduler {name!r}: allowed local, synchronous or tcp://HOST:PORT")
    if workers is not None and name != "local":
        raise InputError(f"--workers {workers}: only for --scheduler local (a cluster has its own workers)")


def run_study(
    study: Study,
    out: str | Path,
    *,
    scheduler: str = "local",
    workers: int | None = None,
    threads: int | None = None,
    restart: bool = False,
    started: Callable[[int, int], None] | None = None,
    progress: Callable[[int, Failure | None], None] | None = None,
) -> StudyRun:
    """Compute the study's pending blocks and write each into the store at ``out``.

    ``threads``: the threads over which a block's placements are spread (None: all cores with
    ``scheduler="synchronous"``, 1 on a Dask worker, which has a core of its own); the results do
    not depend on it.

    ``started(pending, total)`` is called once the blocks to compute are known
    (before any runs; a new store's template is written after they are
    submitted, while the first ones compute); ``progress(k, failure)`` after
    each block is written (failure None) or has failed.  A KeyboardInterrupt stops the run between two block
    writes: the store stays consistent and a rerun resumes it.
    """
    import zarr

    check_scheduler(scheduler, workers)
    out = Path(out)
    resume = check_store(out, study, restart)
    blocks = plan_blocks(study.shape, block_shape(study))
    todo = pending_blocks(out, blocks) if resume else list(range(len(blocks)))
    report = StudyRun(blocks=len(blocks), skipped=len(blocks) - len(todo))
    if started is not None:
        started(len(todo), len(blocks))
    if not todo:
        return report
    warm_kernels(study)
    # the largest blocks first: the last to finish are small ones (load balance over the workers)
    todo.sort(key=lambda k: -math.prod(s.stop - s.start for s in blocks[k]))
    with _scheduler(scheduler, workers, threads) as run, _event_loop() as loop:
        results = run(study, [(k, blocks[k]) for k in todo])
        if not resume:  # the template is written while the workers compute the first blocks
            create_store(out, study)
        group = zarr.open_group(out, mode="r+")
        arrays = {name: group[name] for name in result_variables(study)}
        for k, result, error in results:
            failure = None
            if error is None:
                write_block(arrays, blocks[k], result, loop)
                report.computed += 1
            else:
                failure = Failure(k, describe_region(study, blocks[k]), f"{type(error).__name__}: {error}")
                report.failures.append(failure)
            if progress is not None:
                progress(k, failure)
    return report


def open_study(path: str | Path) -> xr.Dataset:
    """The results of a study store as a Dataset (lazy, Dask-backed); raises :class:`InputError`
    if ``path`` is not a study store."""
    path = Path(path)
    if not _is_study_store(path):
        raise InputError(f"{path}: not a taskenergy study store (made by `taskenergy study`)")
    check_complete(path, [*(p.name for p in path.iterdir() if p.is_dir()), "E_min", "within_limits"])
    return xr.open_zarr(path, consolidated=False)
