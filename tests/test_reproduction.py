"""The papers' tables, within the tolerances the issues set, and the verdict on them.

Each paper's checkable claims live in ``reproduce.CLAIMS`` (the same list
``taskenergy reproduce`` prints): Par4 (Tables 4-6) mean |rel. error| of
E_min and E_max <= 20 %, E_min monotonic in depth, theta_min within 0.2 rad
in >= 4 of 6 maps; SCARA (Table 2) per law E_min within 5 %, the energy
minimum within 0.06 rad / 0.02 m, the TEI minimum within 0.08 rad / 0.03 m,
and the energy at the TEI minimum within 1 % of E_min.

The verdict (``Reproduction.verdict``) compares every published quantity of
every map; its logic is tested on rows built from the published tables, so
that no map has to be computed for it.
"""

from __future__ import annotations

import json
from collections.abc import Callable

import numpy as np
import pytest

import taskenergy.reproduce as rp
from taskenergy.cases import load_paper
from taskenergy.reproduce import LOCATION_TOLERANCE, Reproduction, Row, reproduce, to_json


@pytest.fixture(scope="module", params=["par4", "scara"])
def published_reproduction(request):
    """The paper's maps under its variant (computed once per module)."""
    return reproduce(request.param)


def test_published_tables_within_the_issue_tolerances(published_reproduction):
    claims = published_reproduction.claims()
    assert len(claims) >= 3
    failed = [text for text, ok in claims if not ok]
    assert not failed, failed


def _rows_like_the_paper(key: str, scale: Callable[[str, float], float] = lambda k, v: v) -> list[Row]:
    """One row per published map whose 'ours' are the paper's numbers passed
    through ``scale(key, value)``, and whose reduction is recomputed from the
    (scaled) energies by its definition 100 (E_max - E_min) / E_max."""
    paper = load_paper(key)
    rows = []
    for table, published in paper.tables.items():
        for p in published:
            values = {k: v for k, v in p.items() if k not in ("map", "case")}
            ours = {k: scale(k, v) for k, v in values.items()}
            if "reduction" in ours:
                ours["reduction"] = 100 * (ours["E_max"] - ours["E_min"]) / ours["E_max"]
            rows.append(Row(table, p["map"], ours, values))
    return rows


@pytest.mark.parametrize("key", ["par4", "scara"])
def test_the_paper_own_numbers_agree_with_the_paper(key):
    """Ours equal to the published energies and locations: every check agrees,
    the reduction included (the printed column is 100 (E_max - E_min)/E_max of
    the printed 3-digit energies to rounding, e.g. Table 4 (a) 64.4 %)."""
    rep = Reproduction(load_paper(key), "paper", _rows_like_the_paper(key))
    checks = rep.checks()
    assert checks and all(c.agrees for c in checks), [c for c in checks if not c.agrees]
    reductions = [c for c in checks if c.key == "reduction"]
    assert len(reductions) == (13 if key == "par4" else 0)
    assert all(abs(c.ours - c.paper) < 0.5 for c in reductions)  # printed to 0.1 %, energies to 3 digits
    lines = rep.verdict()
    assert lines[0].startswith("verdict (paper), per map, ours/paper: energies and reduction agree when "
                               "|rel. error| <= 10 %")  # fmt: skip
    assert all(line.startswith("AGREE: ") for line in lines[1:])


@pytest.mark.parametrize("side", [-1, 1])
@pytest.mark.parametrize("threshold", [0.05, 0.10])
def test_verdict_flags_a_quantity_exactly_beyond_its_tolerance(side, threshold):
    """Par4 Table 4 (a), 8.11 / 22.8 J at d = 0.65 m, theta = 1.73 / 0 rad:
    each quantity is moved to 0.98 or 1.02 times its tolerance, on either side."""
    paper = load_paper("par4")
    published = {k: v for k, v in paper.tables["4"][0].items() if k != "map"}
    loc = LOCATION_TOLERANCE["par4"]
    factor = {"E_min": 0.98, "E_max": 1.02, "theta_min": 1.02, "d_min": 0.98, "theta_max": 0.98, "d_max": 1.02}
    ours = dict(published)
    for k, f in factor.items():
        if k.startswith("E_"):
            ours[k] = published[k] * (1 + side * f * threshold)
        else:
            ours[k] = published[k] + side * f * loc[k]
    ours["reduction"] = 100 * (ours["E_max"] - ours["E_min"]) / ours["E_max"]
    rep = Reproduction(paper, "paper", [Row("4", "a", ours, published)])
    checks = {c.key: c for c in rep.checks(threshold)}
    assert set(checks) == {*factor, "reduction"}  # phi is the panel: given, not compared
    for k, f in factor.items():
        assert checks[k].agrees == (f < 1), k
        assert checks[k].tolerance == (threshold if k.startswith("E_") else loc[k])
    rel_reduction = (ours["reduction"] - published["reduction"]) / published["reduction"]
    assert checks["reduction"].agrees == (abs(rel_reduction) <= threshold)
    lines = {line.split(":")[1].strip(): line for line in rep.verdict(threshold)[1:]}
    for k, f in factor.items():
        key = f"Table 4 {k} [{'J' if k.startswith('E_') else 'rad' if 'theta' in k else 'm'}]"
        assert lines[key].startswith("AGREE" if f < 1 else "DISAGREE"), lines[key]
    e_max = lines["Table 4 E_max [J]"]
    assert f"a {ours['E_max']:.3g}/22.8 ({100 * side * 1.02 * threshold:+.1f} %)" in e_max
    # the reason the model notes give for Table 4's maxima; E_min has none
    assert "model notes, Par4 §8" in e_max
    assert lines["Table 4 d_max [m]"].endswith("reason: not explained")


def test_a_map_specific_reason_and_a_location_cost_in_the_verdict():
    """Table 5 (e): two cells tie for our minimum (model notes), so a location
    disagreement there carries that reason; our map's value at the paper's
    point is reported against our minimum."""
    paper = load_paper("par4")
    published = {k: v for k, v in paper.tables["5"][4].items() if k != "map"}
    ours = {**published, "d_min": published["d_min"] + 0.1}
    rep = Reproduction(paper, "paper", [Row("5", "e", ours, published, at_paper={"min": 1.05 * ours["E_min"]})])
    (line,) = [x for x in rep.verdict() if "Table 5 d_min" in x]
    assert line.startswith("DISAGREE: Table 5 d_min [m]: 1 of 1 maps off by more than 0.04 m")
    assert "+0.1 m; ours at the paper's point: E_min +5.0 %" in line
    assert "two cells tie for our minimum" in line
    base = Reproduction(paper, "default", rep.rows)
    (line,) = [x for x in base.verdict() if "Table 5 d_min" in x]
    assert line.endswith("reason: not explained")


def test_verdict_is_in_the_json_document():
    paper = load_paper("scara")
    rows = _rows_like_the_paper("scara", lambda k, v: v * 1.2 if k == "TEI_min" else v)
    rep = Reproduction(paper, "paper", rows)
    doc = json.loads(json.dumps(to_json([rep], {}, threshold=0.15)))
    verdict = doc["verdict"]["scara"]["paper"]
    assert verdict["tolerance"] == {"relative": 0.15, **LOCATION_TOLERANCE["scara"]}
    assert verdict["statements"] == rep.verdict(0.15)
    flagged = {(c["map"], c["key"]) for c in verdict["checks"] if not c["agrees"]}
    assert flagged == {(r.map, "TEI_min") for r in rows}
    assert len(doc["scara"]) == 4


@pytest.mark.parametrize("key", ["par4", "scara"])
def test_progress_is_called_before_each_map(key, monkeypatch):
    """Small grids (the test is about the calls): one call per sweep, index 1..total,
    before the sweep; without a callback the rows are the same."""
    events = []
    sweep = rp.energy_map

    def recording_sweep(*args, **kwargs):
        events.append("sweep")
        return sweep(*args, **kwargs)

    monkeypatch.setattr(rp, "energy_map", recording_sweep)
    paper = load_paper(key)
    rep = reproduce(key, points=3, n_samples=20, progress=lambda *call: events.append(call))
    n = len(paper.cases)
    calls = [e for e in events if e != "sweep"]
    assert events == [x for call in calls for x in (call, "sweep")]
    assert [c[1:] for c in calls] == [(i, n) for i in range(1, n + 1)]
    for (label, *_), case in zip(calls, paper.cases.values()):
        names = [p["map"] for p in paper.tables[case.table] if p.get("case", case.name) == case.name]
        assert label.startswith(f"Table {case.table} {names[0]}") and label.endswith(names[-1])
    quiet = reproduce(key, points=3, n_samples=20)
    assert [(r.map, r.ours) for r in quiet.rows] == [(r.map, r.ours) for r in rep.rows]


def test_our_map_at_the_paper_location(published_reproduction):
    """The value at the paper's location is that of the nearest grid cell, and
    can be no lower than our minimum nor higher than our maximum."""
    rep = published_reproduction
    case_of = {(c.table, p["map"]): name for name, c in rep.paper.cases.items()
               for p in rep.paper.tables[c.table] if p.get("case", name) == name}  # fmt: skip
    for r in rep.rows:
        ds = rep.maps[case_of[r.table, r.map]]
        for kind, value in r.at_paper.items():
            da = ds["TEI" if kind == "tei" else "energy"]
            where = {dim: r.paper.get(f"{dim}_{kind}", r.ours.get(dim)) for dim in da.dims}
            idx = {dim: int(np.argmin(np.abs(da[dim].values - v))) for dim, v in where.items()}
            assert value == float(da.isel(idx))
            extremum = r.ours[rp.EXTREMUM_VALUE[kind]]
            assert (value >= extremum) if kind != "max" else (value <= extremum)
        assert set(r.at_paper) == {k for k, v in rp.EXTREMUM_VALUE.items() if v in r.paper}


def test_a_tie_for_the_extremum_reports_the_first_cell_whatever_the_last_bits():
    """Two cells equal but for the last bits (another CPU's code sums in another order) tie: the
    first in the map's order is reported, whichever of them comes out lower; a cell lower by
    more than the tie tolerance is reported where it is (Par4 Table 5 map e, model notes §8)."""
    import xarray as xr

    from taskenergy.summary import extrema

    base = np.full((3, 4), 9.0)
    base[2, 3] = 12.0
    for later in (np.nextafter(7.5, 0.0), 7.5, np.nextafter(7.5, 9.0)):
        E = base.copy()
        E[0, 1], E[1, 2] = 7.5, later
        ds = xr.Dataset({"energy": (("d", "theta"), E)}, coords={"d": [0.1, 0.2, 0.3], "theta": [0.0, 1.0, 2.0, 3.0]})
        row = extrema(ds)[0]
        assert (row["d_min"], row["theta_min"]) == (0.1, 1.0)
        assert (row["d_max"], row["theta_max"]) == (0.3, 3.0)
    E = base.copy()
    E[0, 1], E[1, 2] = 7.5, 7.5 * (1 - 1e-9)
    row = extrema(xr.Dataset({"energy": (("d", "theta"), E)}, coords={"d": [0.1, 0.2, 0.3], "theta": [0.0, 1.0, 2.0, 3.0]}))[0]
    assert (row["d_min"], row["theta_min"]) == (0.2, 2.0)
