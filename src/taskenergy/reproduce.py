"""Reproduce a paper's tables: compute its maps and compare with the printed values."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from .cases import Paper, load_paper
from .robots import get_robot
from .summary import extrema, tei_summary
from .sweep import energy_map

#: Keys compared by relative error; all others (locations) by difference.
RELATIVE_KEYS = ("E_min", "E_max", "TEI_min", "E_at_tei")

#: Default tolerance of the verdict on the relative error of every energy
#: quantity and of the reduction (docs/model-notes.md, "Reproduction verdict").
VERDICT_THRESHOLD = 0.10

#: Tolerance of the verdict on the location of an extremum [rad or m], per paper:
#: the issues' (theta 0.2 rad for the Par4; the SCARA's four bounds), and for the
#: Par4's d and z three steps of the paper's 50-point grids (0.65/49, 0.5/49 m),
#: as 0.2 rad is three steps of pi/49.
LOCATION_TOLERANCE: dict[str, dict[str, float]] = {
    "par4": {"theta_min": 0.2, "theta_max": 0.2, "d_min": 0.04, "d_max": 0.04, "z_min": 0.03, "z_max": 0.03},
    "scara": {"theta_min": 0.06, "d_min": 0.02, "theta_tei": 0.08, "d_tei": 0.03},
}

#: The energy-like value of each extremum suffix of a location key.
EXTREMUM_VALUE = {"min": "E_min", "max": "E_max", "tei": "TEI_min"}

#: Units of the compared quantities; a location key takes its variable's (d_min: d).
UNITS = {
    "E_min": "J", "E_max": "J", "E_at_tei": "J", "TEI_min": "kg^0.5", "reduction": "%",
    "d": "m", "z": "m", "theta": "rad",
}  # fmt: skip

_PAR4_MAXIMA = (
    "not explained (model notes, Par4 §8: the paper's maxima, at the workspace edge "
    "d = 0.65 m, theta ~ 0, are higher than ours)"
)
_TIED_MINIMUM = "two cells tie for our minimum to 1e-12 (model notes, Par4 §8)"
_REVERSED = (
    "not explained; theta = 0 and pi are the same segment travelled the other way "
    "(model notes, Par4 §6, direction of travel)"
)
_PAR4_BACK_EMF = (
    "the default is power-consistent (K_e = K_t) and draws ~1.6x the energy of the printed "
    "K_e = 0.61 V s/rad that the paper's numbers follow (model notes, Par4 §8)"
)
_SCARA_HOLDING = (
    "the default's motor 3 does not ride the quill, so the vertical axis holds 1 kg, not 3.5 kg: "
    "~3 J instead of ~37 J of holding current per move (model notes, SCARA §13)"
)
_SCARA_ROTORS = (
    "the default's rotors act on the motor shaft, outside M, so the inertia ellipse G leaves "
    "them out (model notes, Reproduction verdict)"
)

#: What docs/model-notes.md knows of a disagreement: (paper, variant, table, map,
#: quantity) -> reason; map "*" is every map of the table.  Anything else is
#: "not explained".
REASONS: dict[tuple[str, str, str, str, str], str] = {
    ("par4", "paper", "4", "*", "E_max"): _PAR4_MAXIMA,
    **{("par4", v, "4", "*", "reduction"): _PAR4_MAXIMA for v in ("paper", "default")},
    **{("par4", "paper", "5", "e", k): _TIED_MINIMUM for k in ("d_min", "theta_min")},
    **{("par4", v, "5", m, "theta_max"): _REVERSED for v in ("paper", "default") for m in "ef"},
    **{("par4", "default", t, "*", k): _PAR4_BACK_EMF for t in "456" for k in ("E_min", "E_max")},
    **{("scara", "default", "2", "*", k): _SCARA_HOLDING for k in ("E_min", "E_at_tei")},
    **{("scara", "default", "2", "*", k): _SCARA_ROTORS for k in ("TEI_min", "theta_tei", "d_tei")},
}  # fmt: skip


@dataclass
class Row:
    """One map of a published table: our values beside the paper's.

    ``at_paper`` holds our map's value at the paper's location of each extremum
    (nearest cell; key "min", "max" or "tei", value energy or TEI), when the
    map was computed.
    """

    table: str
    map: str
    ours: dict[str, float]
    paper: dict[str, float]
    law: str = "trapezoidal"
    space: str = "operational"
    at_paper: dict[str, float] = field(default_factory=dict)

    def rel_error(self, key: str) -> float:
        """(ours - paper) / paper for an energy key."""
        return (self.ours[key] - self.paper[key]) / self.paper[key]

    def difference(self, key: str) -> float:
        """ours - paper for a location key [m or rad]."""
        return self.ours[key] - self.paper[key]


@dataclass(frozen=True)
class Check:
    """One published quantity of one map against ours, judged by a stated tolerance.

    ``relative``: the tolerance bounds |ours - paper| / |paper| (energies,
    reduction), else |ours - paper| (locations, m or rad).  ``excess_at_paper``:
    for a location, how much our map's value at the paper's location differs
    from our extremum, in % (None when unknown).
    """

    table: str
    map: str
    key: str
    ours: float
    paper: float
    tolerance: float
    relative: bool
    reason: str
    excess_at_paper: float | None = None

    @property
    def error(self) -> float:
        """Relative error, or difference [m or rad]."""
        diff = self.ours - self.paper
        return diff / abs(self.paper) if self.relative else diff

    @property
    def agrees(self) -> bool:
        """|error| within the tolerance (NaN never agrees)."""
        return bool(abs(self.error) <= self.tolerance)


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

    def tolerances(self, threshold: float = VERDICT_THRESHOLD) -> dict[str, float]:
        """The verdict's tolerances: "relative" (energies, reduction) and one per location key."""
        return {"relative": threshold, **LOCATION_TOLERANCE.get(self.paper.key, {})}

    def checks(self, threshold: float = VERDICT_THRESHOLD) -> list[Check]:
        """Every published energy, reduction and location of every map, against ours."""
        tol = self.tolerances(threshold)
        out: list[Check] = []
        for r in self.rows:
            for key in r.paper:
                relative = key in (*RELATIVE_KEYS, "reduction")
                if not relative and key not in tol:
                    continue  # a panel coordinate (phi, z): given, not computed
                kind = key.rpartition("_")[2]
                at = None if relative else r.at_paper.get(kind)
                excess = None if at is None else 100 * (at / r.ours[EXTREMUM_VALUE[kind]] - 1)
                out.append(Check(
                    r.table, r.map, key, r.ours[key], r.paper[key], tol["relative" if relative else key],
                    relative, self._reason(r.table, r.map, key), excess,
                ))  # fmt: skip
        return out

    def _reason(self, table: str, map_name: str, key: str) -> str:
        where = (self.paper.key, self.variant, table)
        return REASONS.get((*where, map_name, key)) or REASONS.get((*where, "*", key)) or "not explained"

    def verdict(self, threshold: float = VERDICT_THRESHOLD) -> list[str]:
        """Printable lines: the tolerances, then per table and quantity whether every
        map agrees, and for each disagreement ours, the paper's, the error and the reason."""
        tol = self.tolerances(threshold)
        lines = [
            f"verdict ({self.variant}), per map, ours/paper: energies and reduction agree when "
            f"|rel. error| <= {100 * threshold:g} %, locations when |ours - paper| <= "
            + ", ".join(f"{k} {v:g} {_unit(k)}" for k, v in tol.items() if k != "relative")
        ]  # fmt: skip
        groups: dict[tuple[str, str], list[Check]] = {}
        for c in self.checks(threshold):
            groups.setdefault((c.table, c.key), []).append(c)
        for (table, key), group in groups.items():
            c0 = group[0]
            bound = f"{100 * c0.tolerance:g} % (relative)" if c0.relative else f"{c0.tolerance:g} {_unit(key)}"
            what = f"Table {table} {key} [{_unit(key)}]"
            bad = [c for c in group if not c.agrees]
            if not bad:
                worst = max(group, key=lambda c: abs(c.error))
                lines.append(f"AGREE: {what}: {len(group)} of {len(group)} maps within {bound}; "
                             f"largest {worst.map} {_error_text(worst)}")  # fmt: skip
                continue
            reasons = [c.reason for c in bad]
            common = max(reasons, key=reasons.count)
            entries = [f"{c.map} {c.ours:.3g}/{c.paper:.3g} ({_error_text(c, there=True)})"
                       + ("" if c.reason == common else f" [{c.reason}]") for c in bad]  # fmt: skip
            lines.append(f"DISAGREE: {what}: {len(bad)} of {len(group)} maps off by more than {bound}: "
                         f"{', '.join(entries)}; reason: {common}")  # fmt: skip
        return lines


def _unit(key: str) -> str:
    return UNITS.get(key) or UNITS.get(key.rpartition("_")[0], "")


def _error_text(c: Check, there: bool = False) -> str:
    """The size of a check's error: % (and points for the reduction), or m / rad and,
    with ``there``, our map's value at the paper's location against our extremum."""
    if c.relative:
        points = f", {c.ours - c.paper:+.1f} points" if c.key == "reduction" else ""
        return f"{100 * c.error:+.1f} %{points}"
    at = ""
    if there and c.excess_at_paper is not None:
        at = f"; ours at the paper's point: {EXTREMUM_VALUE[c.key.rpartition('_')[2]]} {c.excess_at_paper:+.1f} %"
    return f"{c.error:+.3g} {_unit(c.key)}{at}"


def _par4_claims(rows: list[Row]) -> list[tuple[str, bool]]:
    t5 = [r for r in rows if r.table == "5"]
    e_min = [r.ours["E_min"] for r in t5 if r.paper["z"] >= -1.13 - 1e-9]
    t4 = [r for r in rows if r.table == "4"]
    theta_tol = LOCATION_TOLERANCE["par4"]["theta_min"]
    close = sum(abs(r.difference("theta_min")) <= theta_tol for r in t4)
    mean = {k: float(np.mean([abs(r.rel_error(k)) for r in rows])) for k in ("E_min", "E_max")}
    return [
        (f"Tables 4-6: mean |rel. error| of E_min {100 * mean['E_min']:.1f} % and of E_max "
         f"{100 * mean['E_max']:.1f} %, both <= 20 %", max(mean.values()) <= 0.20),
        ("Table 5: E_min falls monotonically with depth, z = -0.73 .. -1.13 m",
         bool(np.all(np.diff(e_min) < 0))),
        (f"Table 4: theta_min within {theta_tol:g} rad of the paper in {close} of {len(t4)} maps (>= 4)",
         close >= 4),
    ]  # fmt: skip


def _scara_claims(rows: list[Row]) -> list[tuple[str, bool]]:
    tol = LOCATION_TOLERANCE["scara"]
    out = []
    for r in rows:
        e_ok = abs(r.rel_error("E_min")) <= 0.05
        loc, tei = (all(abs(r.difference(k)) <= tol[k] for k in (f"theta_{s}", f"d_{s}")) for s in ("min", "tei"))
        out += [
            (f"{r.map}: E_min within 5 % of Table 2 ({100 * r.rel_error('E_min'):+.1f} %)", e_ok),
            (f"{r.map}: energy minimum within {tol['theta_min']:g} rad, {tol['d_min']:g} m of Table 2", loc),
            (f"{r.map}: TEI minimum within {tol['theta_tei']:g} rad, {tol['d_tei']:g} m of Table 2", tei),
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
    progress: Callable[[str, int, int], None] | None = None,
    overrides: dict[str, Any] | None = None,
) -> Reproduction:
    """Compute every map of paper ``key`` and pair its extrema with the published tables.

    ``n_samples`` None uses each case's own number of time samples.
    ``variant="paper"`` uses the reading the paper file names (``paper.variant``);
    None uses the robot's default (physically consistent) model; any other
    string names a variant of the robot's parameter file.  ``overrides``
    (parameter or modelling-option name -> value) are applied on top of it.
    ``progress(label, index, total)``, if given, is called before each sweep
    (one per case of the paper: the Par4's 3, each holding one table's panels,
    the SCARA's 4), with index 1 .. total and a label naming the maps it
    computes, e.g. "Table 4 a-f" or "Table 2 poly3 joint".
    """
    paper = load_paper(key)
    name = paper.variant if variant == "paper" else variant
    robot = get_robot(paper.robot, name, overrides)
    rows: list[Row] = []
    maps: dict[str, xr.Dataset] = {}
    tasks = {case_name: case.task(n_samples) for case_name, case in paper.cases.items()}  # checked before any map
    for index, (case_name, case) in enumerate(paper.cases.items(), 1):
        published_rows = [r for r in paper.tables[case.table] if r.get("case", case_name) == case_name]
        if progress is not None:
            names = [r["map"] for r in published_rows]
            progress(f"Table {case.table} {names[0]}" + (f"-{names[-1]}" if len(names) > 1 else ""),
                     index, len(paper.cases))  # fmt: skip
        with_tei = case.summary == "tei"
        ds = energy_map(robot, tasks[case_name], **case.grid(points), tei=with_tei)
        ds.attrs["case"] = case_name
        maps[case_name] = ds
        ours_rows = [tei_summary(ds)] if with_tei else extrema(ds, panel=case.panels)
        for ours, published in zip(ours_rows, published_rows):
            keep = [k for k in published if k not in ("map", "case")]
            paper_values = {k: published[k] for k in keep}
            rows.append(Row(
                case.table, published["map"], {**ours, **{k: ours[k] for k in keep}},
                paper_values, case.law, case.space, _at_paper(ds, ours, paper_values),
            ))  # fmt: skip
    return Reproduction(paper, name or "default", rows, maps)


def _at_paper(ds: xr.Dataset, ours: dict[str, float], paper: dict[str, float]) -> dict[str, float]:
    """Our map's value at the paper's location of each extremum it gives (nearest cell)."""
    out: dict[str, float] = {}
    for kind in (k for k, value in EXTREMUM_VALUE.items() if value in paper):
        da = ds["TEI" if kind == "tei" else "energy"]
        # the paper's location, in the panel at our panel coordinate (phi, z)
        where = {dim: paper.get(f"{dim}_{kind}", ours.get(dim)) for dim in da.dims}
        if None not in where.values():
            out[kind] = float(da.sel(where, method="nearest"))
    return out


def to_json(
    reproductions: list[Reproduction],
    defaults: dict[str, Reproduction],
    threshold: float = VERDICT_THRESHOLD,
) -> dict[str, Any]:
    """The ``--json`` document: ``{paper: [{table, map, variant, ours, paper, ours_default}],
    "verdict": {paper: {variant: {tolerance, statements, checks}}}}``."""
    doc: dict[str, Any] = {}
    verdicts: dict[str, Any] = {}
    for rep in reproductions:
        base = defaults.get(rep.paper.key)
        verdicts[rep.paper.key] = {
            r.variant: {
                "tolerance": r.tolerances(threshold),
                "statements": r.verdict(threshold),
                "checks": [{**asdict(c), "error": c.error, "agrees": c.agrees} for c in r.checks(threshold)],
            }
            for r in (rep, base) if r is not None
        }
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
    return {**doc, "verdict": verdicts}
