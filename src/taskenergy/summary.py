"""Minimum and maximum of energy maps, in the layout of the Par4 paper's Tables 4-6."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr


#: Cells whose values agree with a map's extremum to this relative tolerance tie for it, and the
#: first of them in the map's order is reported: which of two cells that are equal but for the
#: last bits of the arithmetic comes out lower depends on the machine code (another CPU's vector
#: width moved Par4 Table 5 map e's minimum, model notes Par4 §8).  Energies computed by another
#: order of the same sums differ by ~1e-15; physically distinct cells by far more than 1e-12.
TIE_RTOL = 1e-12


def first_extremum(values: np.ndarray, kind: str) -> tuple[int, ...]:
    """Index of the minimum (``kind`` "min") or maximum ("max") of ``values`` (any shape, NaN
    ignored, not all NaN): the first cell in C order within :data:`TIE_RTOL` of it."""
    best = np.nanmin(values) if kind == "min" else np.nanmax(values)
    with np.errstate(invalid="ignore"):  # inf - inf: an infinite extremum ties by ==
        tied = (values == best) | (np.abs(values - best) <= TIE_RTOL * np.abs(best))
    return np.unravel_index(int(np.argmax(tied)), values.shape)


def extrema(ds: xr.Dataset, var: str = "energy", panel: str | None = None) -> list[dict[str, Any]]:
    """Location and value of the minimum and maximum of ``ds[var]``, per panel.

    Parameters
    ----------
    ds : map from :func:`taskenergy.sweep.energy_map`.
    var : the energy variable [J].
    panel : a dimension to split along (one row per value), or None.

    Returns
    -------
    One dict per panel with the panel coordinate (e.g. ``phi``), ``E_min``,
    ``<dim>_min`` for every other map dimension, the same for the maximum, and
    ``reduction`` = 100 (E_max - E_min) / E_max [%] (Tables 4-6, last column).
    NaN (infeasible) cells are ignored; an all-NaN panel gives NaN values.  Of cells that tie
    for an extremum (:data:`TIE_RTOL`) the first in the map's order is reported.
    """
    da = ds[var]
    panels = [da.isel({panel: i}) for i in range(da.sizes[panel])] if panel else [da]
    rows = []
    for sub in panels:
        row: dict[str, Any] = {panel: float(sub[panel])} if panel else {}
        for kind in ("min", "max"):
            values = sub.values
            if np.all(np.isnan(values)):
                row[f"E_{kind}"] = np.nan
                row.update({f"{dim}_{kind}": np.nan for dim in sub.dims})
                continue
            idx = first_extremum(values, kind)
            row[f"E_{kind}"] = float(values[idx])
            for dim, i in zip(sub.dims, idx):
                row[f"{dim}_{kind}"] = float(sub[dim][i])
        row["reduction"] = 100.0 * (row["E_max"] - row["E_min"]) / row["E_max"]
        rows.append(row)
    return rows


def tei_summary(ds: xr.Dataset) -> dict[str, Any]:
    """Energy and TEI minima of one map, in the layout of the SCARA paper's Table 2.

    Returns E_min [J] and its placement, ``<dim>_min`` for each map dimension (theta_min, d_min
    for the SCARA paper's maps: the dimensions last first); TEI_min and its ``<dim>_tei``;
    E_at_tei, the energy of the task at the TEI minimum, with its excess over E_min in %; the
    Pearson correlation of the energy and TEI maps over the feasible cells; and E_c_at_min, the
    consumed energy (no regeneration) of the minimum-energy task.  ``ds`` needs variables
    energy, E_c and TEI.  A map without a feasible cell gives NaN throughout; the correlation is
    NaN unless at least two cells are feasible and both maps vary over them.
    """
    e_row = extrema(ds, "energy")[0]
    t_row = extrema(ds, "TEI")[0]
    dims = ds.energy.dims[::-1]
    at = {dim: t_row[f"{dim}_min"] for dim in dims}
    at_min = {dim: e_row[f"{dim}_min"] for dim in dims}
    e_at = _value_at(ds.energy, at)
    both = np.isfinite(ds.energy.values) & np.isfinite(ds.TEI.values)
    e, tei = ds.energy.values[both], ds.TEI.values[both]
    varies = e.size > 1 and np.ptp(e) > 0 and np.ptp(tei) > 0
    corr = float(np.corrcoef(e, tei)[0, 1]) if varies else np.nan
    return {
        "E_min": e_row["E_min"], **{f"{dim}_min": v for dim, v in at_min.items()},
        "TEI_min": t_row["E_min"], **{f"{dim}_tei": v for dim, v in at.items()},
        "E_at_tei": e_at, "excess": 100.0 * (e_at - e_row["E_min"]) / e_row["E_min"],
        "correlation": corr, "E_c_at_min": _value_at(ds.E_c, at_min),
    }  # fmt: skip


def _value_at(da: xr.DataArray, at: dict[str, float]) -> float:
    """``da`` at the placement ``at`` (a cell's coordinates), NaN where ``at`` is none (an all-NaN map)."""
    return float(da.sel(at)) if all(np.isfinite(v) for v in at.values()) else np.nan
