"""The design space of a study as people in the field read it: E_min against each design axis."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory


def usable(ds: xr.Dataset) -> xr.DataArray:
    """Per design: some placement feasible and the minimum within the torque and current limits."""
    return np.isfinite(ds.E_min) & ds.within_limits.astype(bool) & ds.done.astype(bool)


def _positions(coord: xr.DataArray) -> tuple[np.ndarray, list[str] | None]:
    """x positions of an axis's values: the numbers, or 0..n-1 with the labels for words."""
    if np.issubdtype(coord.dtype, np.number) and coord.dtype != bool:
        return coord.values.astype(float), None
    return np.arange(coord.size, dtype=float), [str(v) for v in coord.values]


def _label(ds: xr.Dataset, dim: str) -> str:
    unit = ds[dim].attrs.get("units", "")
    key = ds[dim].attrs.get("study_key", dim)
    return f"{key} [{unit}]" if unit and unit != "-" else key


def _heatmap(fig: Figure, ds: xr.Dataset, E: xr.DataArray, bad: xr.DataArray) -> None:
    ax = fig.add_subplot()
    rows, cols = E.dims
    mesh = ax.imshow(E.values, origin="lower", aspect="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="E_min [J]")
    r, c = np.nonzero(bad.values)
    ax.plot(c, r, "x", color="red", ms=9, mew=2, ls="none", label="infeasible or over the limits")
    for setter, dim in ((ax.set_xticks, cols), (ax.set_yticks, rows)):
        setter(range(ds.sizes[dim]), [f"{v:.4g}" if isinstance(v, float) else str(v) for v in ds[dim].values])
    ax.set_xlabel(_label(ds, cols))
    ax.set_ylabel(_label(ds, rows))
    if r.size:
        ax.legend(loc="upper right", fontsize="small")


def _lines(ax, ds: xr.Dataset, E: xr.DataArray, dim: str, by: str | None) -> None:
    """E_min against ``dim``, one line per value of ``by``, every other axis at its best design."""
    others = [d for d in E.dims if d not in (dim, by)]
    best = E.min(dim=others, skipna=True) if others else E
    x, ticks = _positions(ds[dim])
    strip = blended_transform_factory(ax.transData, ax.transAxes)
    for i in range(ds.sizes[by]) if by else [None]:
        y = (best.isel({by: i}) if by else best).transpose(dim).values
        name = f"{ds[by].attrs.get('study_key', by)} = {ds[by].values[i]}" if by else "E_min"
        (line,) = ax.plot(x, y, "o-", label=name)
        gone = ~np.isfinite(y)
        ax.plot(x[gone], np.full(gone.sum(), 0.03), "x", color=line.get_color(), ms=9, mew=2, transform=strip)
    if ticks is not None:
        ax.set_xticks(x, ticks)
    ax.set_xlabel(_label(ds, dim))
    ax.set_ylabel("E_min [J]" + (" (best over the other axes)" if others else ""))
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)


def plot_study(ds: xr.Dataset) -> Figure:
    """E_min [J] of a study (:func:`taskenergy.study.open_study`) against its design axes.

    Two axes: a heatmap.  Otherwise one panel per axis, one line per value of
    the next axis, each point the best design over the remaining axes.
    Designs with no feasible placement, over a torque or current limit, or
    not computed count as infeasible: red crosses on the heatmap, crosses at
    the foot of a panel where no design of that point is usable.
    """
    ok = usable(ds).compute()
    E = ds.E_min.where(ok).compute()
    dims = list(E.dims)
    title = f"{ds.attrs.get('robot', '')} ({ds.attrs.get('variant', 'default')}): minimum energy over the placements"
    if len(dims) == 2:
        fig = Figure(figsize=(7, 5), layout="constrained")
        _heatmap(fig, ds, E, ~ok)
    else:
        fig = Figure(figsize=(5 * len(dims), 4), layout="constrained")
        axes = fig.subplots(1, len(dims), squeeze=False)[0]
        for i, (ax, dim) in enumerate(zip(axes, dims)):
            _lines(ax, ds, E, dim, dims[(i + 1) % len(dims)] if len(dims) > 1 else None)
    fig.suptitle(title)
    return fig
