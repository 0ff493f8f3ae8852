"""Reproduce a paper's tables: compute its maps and compare with the printed values."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from .cases import Paper, load_paper
from .robots import get_robot
from .summary import extrema, tei_summary
from .sweep import energy_map

#: Keys compared by relative error; all others (locations) by difference.
RELATIVE_KEYS = ("E_min", "E_max", "TEI_min", "E_at_tei")


@dataclass
class Row:
    """One map of a published table: our values beside the paper's."""

    table: str
    map: str
    ours: dict[str, float]
    paper: dict[str, float]
    law: str = "trapezoidal"
    space: str = "operational"

    def rel_error(self, key: str) -> float:
        """(ours - paper) / paper for an energy key."""
        return (self.ours[key] - self.paper[key]) / self.paper[key]

    def difference(self, key: str) -> float:
        """ours - paper for a location key [m or rad]."""
        return self.ours[key] - self.paper[key]


@dataclass
class Reproduction:
    """Result of :func:`reproduce` for one paper and one model variant."""

    paper: Paper
    variant: str
    rows: list[Row]
    maps: dict[str, xr.Dataset] = field(default_factory=dict)

    def mean_abs_rel_error(self, key: str) -> float:
        return float(np.mean([abs(r.rel_error(key)) for r in self.rows]))

    def claims(self) -> list[tuple[str, bool]]:
        """The paper's qualitative findings, each with whether our maps show it."""
        return CLAIMS.get(self.paper.key, lambda rows: [])(self.rows)


def _par4_claims(rows: list[Row]) -> list[tuple[str, bool]]:
    t5 = [r for r in rows if r.table == "5"]
    e_min = [r.ours["E_min"] for r in t5 if r.paper["z"] >= -1.13 - 1e-9]
    t4 = [r for r in rows if r.table == "4"]
    close = sum(abs(r.difference("theta_min")) <= 0.2 for r in t4)
    mean = {k: float(np.mean([abs(r.rel_error(k)) for r in rows])) for k in ("E_min", "E_max")}
    return [
        (f"Tables 4-6: mean |rel. error| of E_min {100 * mean['E_min']:.1f} % and of E_max "
         f"{100 * mean['E_max']:.1f} %, both <= 20 %", max(mean.values()) <= 0.20),
        ("Table 5: E_min falls monotonically with depth, z = -0.73 .. -1.13 m",
         bool(np.all(np.diff(e_min) < 0))),
        (f"Table 4: theta_min within 0.2 rad of the paper in {close} of {len(t4)} maps (>= 4)",
         close >= 4),
    ]  # fmt: skip


def _scara_claims(rows: list[Row]) -> list[tuple[str, bool]]:
    out = []
    for r in rows:
        e_ok = abs(r.rel_error("E_min")) <= 0.05
        loc = abs(r.difference("theta_min")) <= 0.06 and abs(r.difference("d_min")) <= 0.02
        tei = abs(r.difference("theta_tei")) <= 0.08 and abs(r.difference("d_tei")) <= 0.03
        out += [
            (f"{r.map}: E_min within 5 % of Table 2 ({100 * r.rel_error('E_min'):+.1f} %)", e_ok),
            (f"{r.map}: energy minimum within 0.06 rad, 0.02 m of Table 2", loc),
            (f"{r.map}: TEI minimum within 0.08 rad, 0.03 m of Table 2", tei),
            (f"{r.map}: energy at the TEI minimum within 1 % of E_min ({r.ours['excess']:+.2f} %)",
             r.ours["excess"] <= 1.0),
        ]  # fmt: skip
    return out


CLAIMS: dict[str, Callable[[list[Row]], list[tuple[str, bool]]]] = {
    "par4": _par4_claims,
    "scara": _scara_claims,
}


def reproduce(
    key: str,
    variant: str | None = "paper",
    points: int | None = None,
    n_samples: int | None = None,
    progress: Callable[[int], None] | None = None,
    overrides: dict[str, Any] | None = None,
) -> Reproduction:
    """Compute every map of paper ``key`` and pair its extrema with the published tables.

    ``n_samples`` None uses each case's own number of time samples.
    ``variant="paper"`` uses the reading the paper file names (``paper.variant``);
    None uses the robot's default (physically consistent) model; any other
    string names a variant of the robot's parameter file.  ``overrides``
    (parameter or modelling-option name -> value) are applied on top of it.
    """
    paper = load_paper(key)
    name = paper.variant if variant == "paper" else variant
    robot = get_robot(paper.robot, name, overrides)
    rows: list[Row] = []
    maps: dict[str, xr.Dataset] = {}
    for case_name, case in paper.cases.items():
        with_tei = case.summary == "tei"
        ds = energy_map(
            robot, case.task(n_samples), **case.grid(points), tei=with_tei, progress=progress
        )
        ds.attrs["case"] = case_name
        maps[case_name] = ds
        ours_rows = [tei_summary(ds)] if with_tei else extrema(ds, panel=case.panels)
        published_rows = [r for r in paper.tables[case.table] if r.get("case", case_name) == case_name]
        for ours, published in zip(ours_rows, published_rows):
            keep = [k for k in published if k not in ("map", "case")]
            rows.append(Row(
                case.table, published["map"], {**ours, **{k: ours[k] for k in keep}},
                {k: published[k] for k in keep}, case.law, case.space,
            ))  # fmt: skip
    return Reproduction(paper, name or "default", rows, maps)


def to_json(reproductions: list[Reproduction], defaults: dict[str, Reproduction]) -> dict[str, Any]:
    """The ``--json`` document: ``{paper: [{table, map, variant, ours, paper, ours_default}]}``."""
    doc: dict[str, Any] = {}
    for rep in reproductions:
        base = defaults.get(rep.paper.key)
        doc[rep.paper.key] = [
            {
                "table": r.table,
                "map": r.map,
                "law": r.law,
                "space": r.space,
                "variant": rep.variant,
                "ours": r.ours,
                "paper": r.paper,
                **({"ours_default": base.rows[i].ours} if base else {}),
            }
            for i, r in enumerate(rep.rows)
        ]
    return doc
