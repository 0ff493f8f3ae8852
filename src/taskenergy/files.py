"""Saving and loading maps as NetCDF files (portable, self-describing, with units)."""

from __future__ import annotations

from pathlib import Path

import xarray as xr


def save_map(ds: xr.Dataset, path: str | Path) -> Path:
    """Write a map to NetCDF (NetCDF-3 through scipy: no C library needed).

    Boolean variables are stored as int8 (NetCDF-3 has no bool) and restored
    by :func:`load_map`.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = ds.copy()
    for name, da in ds.data_vars.items():
        if da.dtype == bool:
            out[name] = da.astype("int8").assign_attrs(da.attrs, dtype="bool")
    out.to_netcdf(path, engine="scipy")
    return path


def load_map(path: str | Path) -> xr.Dataset:
    """Read a map written by :func:`save_map`."""
    ds = xr.load_dataset(path, engine="scipy")
    for name, da in ds.data_vars.items():
        if da.attrs.get("dtype") == "bool":
            ds[name] = (da != 0).assign_attrs({k: v for k, v in da.attrs.items() if k != "dtype"})
    return ds
