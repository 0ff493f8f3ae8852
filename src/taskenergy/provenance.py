"""How a result was made: robot, variant, overrides, task, timing and version, in every output.

One record, written three ways: nested (JSON), flat scalar attributes (NetCDF,
Zarr, figure metadata) and as comment lines (CSV headers).  It carries enough
to replay the result: ``taskenergy trajectory`` with the record's robot,
variant, overrides and task reproduces a placement's energy exactly.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from . import __version__

if TYPE_CHECKING:
    from .cycles import CycleTask
    from .robots.base import RobotModel
    from .tasks import SegmentTask


def direction(reverse: bool) -> str:
    """The direction of travel of a segment task (Par4 paper, Eq. 21: P_A to P_B)."""
    return "P_B -> P_A" if reverse else "P_A -> P_B"


def task_record(task: SegmentTask | CycleTask) -> dict[str, Any]:
    """The task as plain data: a segment's L [m], law (kind, T [s], t1/T, t3/T),
    samples, space and direction of travel; a cycle's whole definition."""
    from .cycles import CycleTask

    if isinstance(task, CycleTask):
        return {"kind": "cycle", **task.model_dump(), "cycle_time": task.duration()}
    return {"kind": "segment", **task.model_dump(), "direction": direction(task.reverse)}


def robot_record(robot: RobotModel) -> dict[str, Any]:
    """Robot name, its model file (a card's path, or the built-in parameter file's
    source), the variant and every parameter that differs from the variant."""
    card = getattr(robot, "card", None)
    return {
        "robot": robot.name,
        "robot_file": str(card.path) if card is not None else f"built-in ({robot.file.source})",
        "variant": robot.variant or "default",
        "overrides": robot.overrides,
        "regeneration": robot.regeneration,
    }


def provenance(robot: RobotModel, task: SegmentTask | CycleTask | None = None, **extra: Any) -> dict[str, Any]:
    """The nested record for JSON outputs: version, robot record, task record, ``extra``."""
    out: dict[str, Any] = {"taskenergy": __version__, **robot_record(robot)}
    if task is not None:
        out["task"] = task_record(task)
    return out | extra


def flat(record: dict[str, Any], prefix: str = "") -> dict[str, str | int | float]:
    """Scalar attributes for NetCDF/Zarr/figure metadata: nested keys joined by '.',
    bools as 0/1, None as "none", lists and the overrides as JSON text."""
    out: dict[str, str | int | float] = {}
    for key, value in record.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and key != "overrides":
            out |= flat(value, f"{name}.")
        elif isinstance(value, bool):
            out[name] = int(value)
        elif isinstance(value, (int, float, str)):
            out[name] = value
        else:
            out[name] = "none" if value is None else json.dumps(value)
    return out


def map_attrs(robot: RobotModel, task: SegmentTask | CycleTask) -> dict[str, str | int | float]:
    """Dataset attributes of a map: the flat robot record, the version and the task
    in short keys (L [m], T [s], t1, t3 [s], accel_fraction, decel_fraction, law,
    space, reverse, direction, n_samples), or a cycle's name, time and definition."""
    from .cycles import CycleTask

    out = {"taskenergy": __version__, **flat(robot_record(robot))}
    if isinstance(task, CycleTask):
        return out | {"cycle": task.name, "cycle_time": task.duration(), "n_samples": task.n_samples,
                      "cycle_definition": json.dumps(task.model_dump())}  # fmt: skip
    law = task.law
    return out | {
        "L": task.L, "T": law.T, "t1": law.accel_fraction * law.T, "t3": law.decel_fraction * law.T,
        "accel_fraction": law.accel_fraction, "decel_fraction": law.decel_fraction,
        "law": law.kind, "space": task.space, "reverse": int(task.reverse),
        "direction": direction(task.reverse), "n_samples": task.n_samples,
    }  # fmt: skip


def comment_lines(record: dict[str, Any]) -> list[str]:
    """CSV header comments, one ``# key: value`` per flat attribute."""
    return [f"# {k}: {v}" for k, v in flat(record).items()]
