"""The scenarios and published results of the papers, loaded from ``paper/*.toml``.

A :class:`Case` is one scenario of a paper (e.g. the Par4 paper's Table 3):
a task and the ranges of the placement variables it sweeps.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from .errors import InputError
from .motion import MotionLaw
from .tasks import PLACEMENT_VARIABLES, SegmentTask


@dataclass(frozen=True)
class Case:
    """One paper scenario.

    values : placement variable -> a fixed value, or a (low, high) range.
    panels : the ranged variable that gets one map per value (or None), with
        ``n_panels`` values; every other range gets ``points`` values (an int,
        or a dict variable -> int).
    """

    name: str
    description: str
    L: float
    T: float
    values: dict[str, float | tuple[float, float]]
    panels: str | None
    n_panels: int
    points: int | dict[str, int]
    table: str | None
    reverse: bool = False
    law: str = "trapezoidal"
    space: str = "operational"
    samples: int = 150
    summary: str = "extrema"

    def task(
        self, n_samples: int | None = None, law: str | None = None, space: str | None = None
    ) -> SegmentTask:
        """The case's task; the motion law, planning space and samples may be overridden."""
        return SegmentTask(
            L=self.L, law=MotionLaw(kind=law if law is not None else self.law, T=self.T),
            n_samples=n_samples if n_samples is not None else self.samples, reverse=self.reverse,
            space=space if space is not None else self.space,
        )  # fmt: skip

    def grid(self, points: int | None = None) -> dict[str, float | np.ndarray]:
        """Placement values for :func:`taskenergy.sweep.energy_map`.

        ``points`` overrides the number of values of each non-panel range.
        """
        if points is not None and points < 2:
            raise InputError(f"grid points = {points}: must be >= 2")
        out: dict[str, float | np.ndarray] = {}
        for name, v in self.values.items():
            if isinstance(v, tuple):
                own = self.points[name] if isinstance(self.points, dict) else self.points
                n = self.n_panels if name == self.panels else (points or own)
                out[name] = np.linspace(v[0], v[1], n)
            else:
                out[name] = float(v)
        return out


@dataclass(frozen=True)
class Paper:
    """A paper's scenarios and published tables (``paper/<key>.toml``)."""

    key: str
    robot: str
    title: str
    variant: str | None
    cases: dict[str, Case]
    tables: dict[str, list[dict[str, Any]]] = field(default_factory=dict)


def available_papers() -> list[str]:
    """Keys of the papers shipped with the package, e.g. ``["par4"]``."""
    folder = resources.files("taskenergy.paper")
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def load_paper(key: str) -> Paper:
    """Load ``paper/<key>.toml``; raises ``InputError`` for an unknown key."""
    if key not in available_papers():
        raise InputError(f"unknown paper {key!r}; allowed: {available_papers()}")
    raw = tomllib.loads(resources.files("taskenergy.paper").joinpath(f"{key}.toml").read_text())
    cases = {name: parse_case(name, c, key) for name, c in raw["cases"].items()}
    meta = raw["paper"]
    return Paper(meta["key"], meta["robot"], meta["title"], meta.get("variant"), cases, raw.get("tables", {}))


def parse_case(name: str, c: dict[str, Any], where: str) -> Case:
    """One ``[cases.NAME]`` table of a paper file or a robot card."""
    missing = [k for k in ("description", "L", "T", "points", *PLACEMENT_VARIABLES) if k not in c]
    if missing:
        raise InputError(f"{where}.cases.{name}: missing {missing}")
    values = {k: tuple(c[k]) if isinstance(c[k], list) else float(c[k]) for k in PLACEMENT_VARIABLES}
    return Case(
        name=name, description=c["description"], L=c["L"], T=c["T"], values=values,
        panels=c.get("panels"), n_panels=c.get("n_panels", 1), points=c["points"],
        table=c.get("table"), reverse=c.get("reverse", False),
        **{k: c[k] for k in ("law", "space", "samples", "summary") if k in c},
    )  # fmt: skip


def cases_for(robot: str) -> dict[str, Case]:
    """All named cases of the papers about ``robot``, or of the robot card ``robot``."""
    from .robots import ROBOTS
    from .robots.card import Card, is_card

    if robot not in ROBOTS and is_card(robot):
        card = Card.load(robot)
        return {name: parse_case(name, c, card.name) for name, c in card.cases.items()}
    out: dict[str, Case] = {}
    for key in available_papers():
        paper = load_paper(key)
        if paper.robot == robot:
            out.update(paper.cases)
    return out
