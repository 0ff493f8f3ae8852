"""Output files: checked before any computation; maps saved and loaded as NetCDF
(portable, self-describing, with units)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import InputError

if TYPE_CHECKING:  # imported where a map is read: checking a path needs no xarray
    import xarray as xr


def check_output_dir(path: Path, option: str) -> None:
    """Raise ``InputError`` unless ``path`` is a folder, or can be made one, that is writable."""
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: is a file, expected a folder")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{option} {path}: {parent} is a file, so the folder cannot be made")
    # a folder made and removed at once: permission bits do not tell (root passes every os.access
    # test, yet cannot make a folder in /proc or on a read-only mount)
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".taskenergy-", dir=parent))
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot make a folder in {parent} ({exc.strerror})") from None


def figure_formats() -> list[str]:
    """File suffixes matplotlib writes figures to (png, pdf, svg, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return sorted(FigureCanvasBase.get_supported_filetypes())


def check_output_file(path: Path, option: str, figure: bool = False) -> None:
    """Raise ``InputError`` unless ``path`` can be written: not a folder, its folder
    writable or makeable, and (``figure``) a suffix matplotlib writes."""
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder, expected a file name")
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"{option} {path}: the file is not writable")
    check_output_dir(path.parent, option)
    if figure and path.suffix and path.suffix[1:].lower() not in figure_formats():
        raise InputError(f"{option} {path}: unknown figure format {path.suffix!r}; allowed: {', '.join(figure_formats())}")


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
    import xarray as xr

    ds = xr.load_dataset(path, engine="scipy")
    for name, da in ds.data_vars.items():
        if da.attrs.get("dtype") == "bool":
            ds[name] = (da != 0).assign_attrs({k: v for k, v in da.attrs.items() if k != "dtype"})
    return ds
