"""Minimum and maximum of energy maps, in the layout of the Par4 paper's Tables 4-6."""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr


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
    NaN (infeasible) cells are ignored; an all-NaN panel gives NaN values.
    """
    da = ds[var]
    panels = [da.isel({panel: i}) for i in range(da.sizes[panel])] if panel else [da]
    rows = []
    for sub in panels:
        row: dict[str, Any] = {panel: float(sub[panel])} if panel else {}
        for kind, pick in (("min", np.nanargmin), ("max", np.nanargmax)):
            values = sub.values
            if np.all(np.isnan(values)):
                row[f"E_{kind}"] = np.nan
                row.update({f"{dim}_{kind}": np.nan for dim in sub.dims})
                continue
            idx = np.unravel_index(pick(values), values.shape)
            row[f"E_{kind}"] = float(values[idx])
            for dim, i in zip(sub.dims, idx):
                row[f"{dim}_{kind}"] = float(sub[dim][i])
        row["reduction"] = 100.0 * (row["E_max"] - row["E_min"]) / row["E_max"]
        rows.append(row)
    return rows
