"""Multi-segment work cycles: waypoints in a task frame, placed like a single segment.

Both papers name "more complex tasks" and "a task nonaligned with the base"
as future work.  A :class:`CycleTask` is a sequence of waypoints (x, y, z) in
a task frame, joined by rest-to-rest segments, each with its own motion law
and planning space, with optional dwell times at rest.  The frame is placed by
(d, phi, theta, z) exactly as a single segment (Par4 paper, Eq. 21): its origin
at C = d (cos phi, sin phi) and height z, its x axis at angle phi + theta, its
z axis up — so the one-segment cycle from (-L/2, 0, 0) to (L/2, 0, 0) *is* the
segment task.  Segments may climb or descend (z changes).
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from .energy import EnergyArrays
from .errors import InputError, ValidatedModel
from .motion import MotionLaw, check_phases
from .pipeline import hold_energy, run_pipeline, run_segment
from .robots.base import RobotModel
from .tasks import SegmentTask


class Waypoint(ValidatedModel):
    """A point of the cycle in the task frame [m] and the dwell at rest there [s]."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    dwell: float = Field(0.0, ge=0.0, description="time at rest after arriving [s]")


class Segment(ValidatedModel):
    """The motion from one waypoint to the next: law and planning space.

    The law's time T is required (a cycle's times are its own, none is assumed); its
    acceleration fractions only for the trapezoidal law, the one that has phases.
    """

    law: MotionLaw
    space: Literal["operational", "joint"] = "operational"

    @field_validator("law", mode="before")
    @classmethod
    def _timed(cls, law: Any) -> Any:
        if isinstance(law, dict):
            if "T" not in law:
                raise ValueError("T: required, the move's time [s] (none is assumed)")
            check_phases(law.get("kind", MotionLaw.model_fields["kind"].default),
                         [k for k in ("accel_fraction", "decel_fraction") if k in law])  # an InputError: a ValueError
        return law


class CycleTask(ValidatedModel):
    """A cycle of rest-to-rest segments through ``waypoints`` (at least 2).

    ``segments`` has one entry per move (len(waypoints) - 1), or a single
    entry used for every move; ``n_samples`` time samples per move.
    """

    input_name: ClassVar[str] = "cycle"

    name: str = "cycle"
    waypoints: list[Waypoint] = Field(min_length=2)
    segments: list[Segment] = Field(min_length=1)
    n_samples: int = Field(100, ge=3, le=100_000)

    @model_validator(mode="after")
    def _shape(self) -> CycleTask:
        moves = len(self.waypoints) - 1
        if len(self.segments) not in (1, moves):
            raise ValueError(f"segments: need 1 or {moves} entries (one per move), got {len(self.segments)}")
        for k in range(moves):
            a, b = self.waypoints[k], self.waypoints[k + 1]
            if (a.x, a.y, a.z) == (b.x, b.y, b.z):
                raise ValueError(f"waypoints[{k}] and waypoints[{k + 1}]: a move needs two distinct points")
        need = max(s.law.min_samples() for s in self.segments)
        if self.n_samples < need:
            raise ValueError(f"n_samples = {self.n_samples}: need at least {need} for its laws (3 per phase)")
        return self


    @classmethod
    def from_toml(cls, path: str | Path) -> CycleTask:
        """Read a cycle from a TOML file (see ``data/cycles/adept.toml``)."""
        try:
            raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except UnicodeDecodeError:
            raise InputError(f"cycle file {path}: not a UTF-8 text file (a cycle is a TOML file)") from None
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"cycle file {path}: not valid TOML ({exc})") from None
        except OSError as exc:
            raise InputError(f"cycle file {path}: {exc.strerror or exc}") from None
        return cls(**raw)

    @classmethod
    def find(cls, spec: str, folder: Path | None = None) -> CycleTask:
        """A cycle from a TOML file (an existing path, or one ending in .toml; relative paths
        from ``folder`` when given), else the built-in cycle of that name."""
        path = Path(spec) if folder is None else folder / spec
        if path.is_dir():
            raise InputError(f"cycle {spec}: is a folder, expected a cycle TOML file")
        if path.exists() or spec.endswith(".toml"):
            return cls.from_toml(path)
        return cls.builtin(spec)

    @classmethod
    def builtin(cls, name: str) -> CycleTask:
        """A cycle shipped with the package, e.g. ``"adept"``."""
        folder = resources.files("taskenergy").joinpath("data/cycles")
        names = sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))
        if name not in names:
            raise InputError(f"unknown built-in cycle {name!r}; allowed: {names}")
        return cls(**tomllib.loads(folder.joinpath(f"{name}.toml").read_text()))

    def scaled(self, factor: float) -> CycleTask:
        """The same cycle with every segment time and dwell multiplied by ``factor`` > 0."""
        if not factor > 0:
            raise InputError(f"time scale = {factor}: must be > 0")
        segs = [s.model_copy(update={"law": s.law.model_copy(update={"T": s.law.T * factor})}) for s in self.segments]
        wps = [w.model_copy(update={"dwell": w.dwell * factor}) for w in self.waypoints]
        return self.model_copy(update={"segments": segs, "waypoints": wps})

    def with_motion(self, law: str | None = None, space: str | None = None) -> CycleTask:
        """The same cycle with every segment's law kind and/or planning space replaced
        (times and acceleration fractions kept); None keeps the cycle's own."""
        kept = ("kind", "T") if law not in (None, "trapezoidal") else tuple(MotionLaw.model_fields)  # phases: its own
        segs = [
            Segment(law={k: v for k, v in s.law.model_dump().items() if k in kept} | ({"kind": law} if law else {}),
                    space=space if space is not None else s.space)
            for s in self.segments
        ]  # fmt: skip
        return self.model_copy(update={"segments": segs})

    @property
    def moves(self) -> list[Segment]:
        n = len(self.waypoints) - 1
        return self.segments * n if len(self.segments) == 1 else list(self.segments)

    def duration(self) -> float:
        """Cycle time [s]: all moves and dwells."""
        return sum(s.law.T for s in self.moves) + sum(w.dwell for w in self.waypoints)

    def place(self, d, phi, theta, z) -> np.ndarray:
        """World positions (n, n_waypoints, 3) [m] of the waypoints for n placements."""
        d, phi, theta, z = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float)) for v in (d, phi, theta, z)))
        local = np.array([[w.x, w.y, w.z] for w in self.waypoints])
        c, s = np.cos(phi + theta)[:, None], np.sin(phi + theta)[:, None]
        out = np.empty(d.shape + local.shape)
        out[..., 0] = (d * np.cos(phi))[:, None] + c * local[:, 0] - s * local[:, 1]
        out[..., 1] = (d * np.sin(phi))[:, None] + s * local[:, 0] + c * local[:, 1]
        out[..., 2] = z[:, None] + local[:, 2]
        return out


@dataclass
class CycleEnergy:
    """Energy of a cycle for n placements.

    total : energies of the whole cycle (moves and dwells, in sequence);
    moves : one EnergyArrays per move; dwells : one per waypoint (zero where
    the dwell is zero), the holding energy at rest.
    """

    total: EnergyArrays
    moves: list[EnergyArrays]
    dwells: list[EnergyArrays | None]


def cycle_energy(robot: RobotModel, cycle: CycleTask, d, phi, theta, z, breakdown: bool = True) -> CycleEnergy:
    """Energy of ``cycle`` placed at each (d, phi, theta, z) (arrays (n,)).

    Each move is a rest-to-rest run of the compiled pipeline; a dwell is a
    run at rest (A = B) lasting the dwell time, whose energy is the holding
    power (e.g. a vertical axis against gravity) times the dwell.  Without
    ``breakdown`` the energy terms are not integrated.
    """
    P = cycle.place(d, phi, theta, z)
    moves, dwells, parts = [], [], []
    for k, wp in enumerate(cycle.waypoints):
        if wp.dwell > 0:
            e = hold_energy(robot, P[:, k], wp.dwell, cycle.moves[min(k, len(cycle.moves) - 1)].space, breakdown)
            dwells.append(e)
            parts.append(e)
        else:
            dwells.append(None)
        if k < len(cycle.waypoints) - 1:
            seg = cycle.moves[k]
            task = SegmentTask(L=1.0, law=seg.law, n_samples=cycle.n_samples, space=seg.space)
            e = run_segment(robot, task, P[:, k], P[:, k + 1], breakdown=breakdown).energy
            moves.append(e)
            parts.append(e)
    return CycleEnergy(EnergyArrays.in_sequence(parts), moves, dwells)


def task_energy(
    robot: RobotModel, task: SegmentTask | CycleTask, d, phi, theta, z, coarse: bool = False,
    breakdown: bool = True, trig: tuple[np.ndarray, ...] | None = None, laws: Sequence[MotionLaw] | None = None,
) -> EnergyArrays:
    """Energies of a segment task or a whole cycle placed at each (d, phi, theta, z); ``coarse``,
    ``laws`` (segments only) and ``breakdown`` as for :func:`~taskenergy.pipeline.run_segment`,
    ``trig`` (segments only) for :func:`~taskenergy.tasks.segment_endpoints`."""
    if isinstance(task, CycleTask):
        return cycle_energy(robot, task, d, phi, theta, z, breakdown).total
    return run_pipeline(robot, task, d, phi, theta, z, coarse=coarse, breakdown=breakdown, trig=trig,
                        laws=laws).energy  # fmt: skip
