"""Figures: energy maps (Par4 paper, Figs. 8-10) and single trajectories (Figs. 6-7).

Figures are built as :class:`matplotlib.figure.Figure` objects without pyplot,
so nothing here needs a display or changes the matplotlib backend.  Values are
plotted in the units the data carry (angles in rad, lengths in m).
"""

from __future__ import annotations

import string
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from .errors import InputError
from .sweep import TrajectoryResult

#: Plot symbols of the placement variables.
SYMBOLS = {"d": "d", "phi": "φ", "theta": "θ", "z": "z"}
#: Preferred horizontal / vertical map axes, first available wins.
X_PREFERENCE = ("d", "theta", "z", "phi", "motor")
Y_PREFERENCE = ("theta", "z", "d", "phi", "motor")
INFEASIBLE_HATCH = "///"


def _label(name: str, units: str | None) -> str:
    """Axis label ``symbol [units]`` of a variable."""
    sym = SYMBOLS.get(name, name)
    return f"{sym} [{units}]" if units else sym


def _coord_label(da: xr.DataArray, name: str) -> str:
    return _label(name, da[name].attrs.get("units"))


def _coord_value(da: xr.DataArray, name: str) -> str:
    """``symbol = value units`` of a (scalar) coordinate."""
    value = da[name].item()
    text = f"{value:.3g}" if isinstance(value, float) else str(value)
    units = da[name].attrs.get("units")
    return f"{SYMBOLS.get(name, name)} = {text}" + (f" {units}" if units else "")


def _map_dims(
    da: xr.DataArray, panel: str | None, x: str | None, y: str | None
) -> tuple[str | None, str, str]:
    """Resolve the (panel, x, y) dimensions of a map variable."""
    dims = list(da.dims)
    for name in (panel, x, y):
        if name is not None and name not in dims:
            raise InputError(f"plot_map: {name!r} is not a dimension of {da.name!r} {dims}")
    taken = {panel, x, y}
    x = x or next(d for d in X_PREFERENCE + tuple(dims) if d in dims and d not in taken)
    taken.add(x)
    y = y or next(d for d in Y_PREFERENCE + tuple(dims) if d in dims and d not in taken)
    rest = [d for d in dims if d not in (x, y, panel)]
    if panel is None and len(rest) == 1:
        panel, rest = rest[0], []
    if rest:
        raise InputError(
            f"plot_map: {da.name!r} has dimensions {dims}; select {rest} first (ds.sel / ds.isel)"
        )
    return panel, x, y


def _panel_grid(fig: Figure, n: int) -> list[Axes]:
    """Up to three panels a row, sharing their axes; the figure is sized to fit."""
    ncols = min(n, 3)
    nrows = -(-n // ncols)
    w, h = (3.6, 3.1) if n > 1 else (5.0, 4.0)  # inches per panel
    fig.set_size_inches(w * ncols + 1.2, h * nrows + 0.9)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True).ravel()
    for ax in axes[n:]:
        ax.remove()
    return list(axes[:n])


def _mark(ax: Axes, da: xr.DataArray, x: str, y: str, which: str, **style: object) -> None:
    """Mark the arg-min / arg-max of the 2-D map ``da`` with a point labelled ``which``."""
    if da.isnull().all():
        return
    at = getattr(da, f"arg{which}")(...)
    ax.plot(da[x][at[x]].item(), da[y][at[y]].item(), ls="none", label=which,
            zorder=5, clip_on=False, **style)  # fmt: skip


def plot_map(
    ds: xr.Dataset,
    var: str = "energy",
    panel: str | None = None,
    x: str | None = None,
    y: str | None = None,
    ax: Axes | None = None,
    levels: int | np.ndarray = 20,
    title: str | None = None,
    *,
    mark_max: bool = False,
    cmap: str = "viridis",
) -> Figure:
    """Energy map(s) of ``ds[var]``, one panel per value of ``panel`` (Figs. 8-10).

    Each panel shows filled contours over the (``x``, ``y``) placement grid,
    labelled iso-lines, the panel's minimum as a red cross (and with
    ``mark_max`` its maximum as a white circle).  Infeasible placements
    (``ds["feasible"]`` False or NaN values) are left unfilled over a hatched
    background.  All panels share one colour scale and one colourbar in the
    units of ``ds[var].attrs["units"]``.

    Parameters
    ----------
    ds : xarray.Dataset
        Map from :func:`taskenergy.sweep.energy_map`; coordinates carry their
        units (d, z in m; phi, theta in rad, plotted as stored).
    var : str
        Variable to plot, e.g. "energy", "E_c", "E_r" [J].
    panel, x, y : str, optional
        Dimensions for the panels and the horizontal / vertical axes.  By
        default x = d and y = theta when both vary, otherwise x = theta and
        y = the other dimension (Case 3: x = theta, y = z); a third dimension
        (phi for Case 1, z for Case 2) becomes ``panel``.
    ax : matplotlib.axes.Axes, optional
        Draw a single-panel map into this axes (and its figure).
    levels : int or array
        Approximate number of colour levels, or the level values [var units].
    title : str, optional
        Figure title (the axes title with ``ax``); by default the robot, the
        variable, the fixed placement values and L.  ``""`` for none.
    mark_max : bool
        Also mark the maximum of each panel.
    cmap : str
        Matplotlib colour map of the filled contours.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; each map axes holds Line2D "min" (and "max") markers.
    """
    if var not in ds:
        raise InputError(f"plot_map: no variable {var!r} in the map; have {list(ds.data_vars)}")
    da = ds[var]
    if "feasible" in ds and set(ds["feasible"].dims) <= set(da.dims):
        da = da.where(ds["feasible"])
    panel, x, y = _map_dims(da, panel, x, y)
    slices = [da] if panel is None else [da.isel({panel: i}) for i in range(da.sizes[panel])]
    if ax is not None and len(slices) > 1:
        raise InputError(f"plot_map: ax= draws one panel, but {panel!r} has {len(slices)} values")

    lo, hi = float(da.min()), float(da.max())
    if np.isnan(lo):
        lo = hi = 0.0
    if np.ndim(levels) == 0:
        levels = MaxNLocator(nbins=int(levels)).tick_values(lo, hi) if hi > lo else [lo - 1, lo + 1]
    levels = np.asarray(levels, dtype=float)
    lines = levels[::2] if len(levels) > 12 else levels

    if ax is None:
        fig = Figure(layout="constrained")
        axes = _panel_grid(fig, len(slices))
    else:
        fig, axes = ax.get_figure(), [ax]

    for i, (a, s) in enumerate(zip(axes, slices)):
        s = s.transpose(y, x)
        a.patch.set_hatch(INFEASIBLE_HATCH)
        a.patch.set_edgecolor("0.6")
        filled = a.contourf(s[x], s[y], s, levels=levels, cmap=cmap, extend="neither")
        iso = a.contour(s[x], s[y], s, levels=lines, colors="k", linewidths=0.5, alpha=0.7)
        a.clabel(iso, inline=True, fontsize=7, fmt="%.3g")
        _mark(a, s, x, y, "min", marker="x", color="red", ms=9, mew=2.2)
        if mark_max:
            _mark(a, s, x, y, "max", marker="o", mfc="white", mec="k", ms=6)
        a.set_xlabel(_coord_label(s, x))
        a.set_ylabel(_coord_label(s, y))
        a.label_outer()
        if panel is not None:
            a.set_title(f"({string.ascii_lowercase[i % 26]}) {_coord_value(s, panel)}", fontsize=10)

    units = ds[var].attrs.get("units")
    fig.colorbar(filled, ax=axes, label=_label(var, units), shrink=0.9 if len(axes) > 1 else 1.0)
    handles = list({ln.get_label(): ln for a in axes for ln in a.get_lines()}.values())
    if da.isnull().any():
        handles.append(Patch(fc="none", ec="0.6", hatch=INFEASIBLE_HATCH, label="infeasible"))
    if ax is None:  # own figure: legend below the panels, off the data
        fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=8, frameon=False)
    else:
        ax.legend(handles=handles, loc="best", fontsize=7, framealpha=0.85)
    if title is None:
        fixed = [_coord_value(ds, k) for k in ds.coords if ds[k].ndim == 0]
        title = ", ".join([f"{ds.attrs.get('robot', '')} {var}".strip()] + fixed)
        if "L" in ds.attrs:
            title += f", L = {ds.attrs['L']:.3g} m"
    if title:
        (fig.suptitle if ax is None else ax.set_title)(title, fontsize=11)
    return fig


#: Line styles of the end-effector x and y, kept apart from the joint colours.
XY_STYLES = ({"color": "k"}, {"color": "k", "ls": "--"})


def _lines(
    ax: Axes, t: np.ndarray, values: np.ndarray, labels: list[str], ylabel: str,
    styles: tuple[dict, ...] | None = None,
) -> None:  # fmt: skip
    """Plot the columns of ``values`` over ``t``, one label (and style) each."""
    for i, (col, label) in enumerate(zip(values.T, labels)):
        ax.plot(t, col, label=label, lw=1.2, **(styles[i] if styles else {}))
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.axhline(0.0, color="k", lw=0.5)


def plot_trajectory(
    result: TrajectoryResult, robot_joint_names: list[str] | tuple[str, ...] | None = None
) -> Figure:
    """Time histories of one executed task, as in Figs. 6-7 of the Par4 paper.

    Three columns over time t [s]: the end effector's x and y position [m],
    velocity [m/s] and acceleration [m/s^2] (Fig. 6); the joint positions q
    [rad], velocities [rad/s] and accelerations [rad/s^2] (Fig. 7); the
    motors' joint torque tau [N m], current [A] and electric power [W].  The
    title gives the energies E (drawn under the robot's regeneration mode),
    E_c, E_e and E_r [J].

    Parameters
    ----------
    result : TrajectoryResult
        From :func:`taskenergy.sweep.simulate`.
    robot_joint_names : sequence of str, optional
        Legend names of the joints / motors, e.g. ``robot.joint_names``;
        default "1", "2", ...

    Returns
    -------
    matplotlib.figure.Figure
    """
    n_j = result.q.shape[1]
    names = list(robot_joint_names or [str(i + 1) for i in range(n_j)])
    if len(names) != n_j:
        raise InputError(f"plot_trajectory: {len(names)} joint names for {n_j} joints")
    fig = Figure(figsize=(13, 8), layout="constrained")
    axes = fig.subplots(3, 3, sharex=True)
    columns = {
        "end effector": [(result.p[:, :2], "position [m]"), (result.pd[:, :2], "velocity [m/s]"),
                         (result.pdd[:, :2], "acceleration [m/s²]")],
        "actuated joints": [(result.q, "q [rad]"), (result.qd, "q̇ [rad/s]"),
                            (result.qdd, "q̈ [rad/s²]")],
        "motors": [(result.tau, "τ [N m]"), (result.current, "current [A]"),
                   (result.power, "electric power [W]")],
    }  # fmt: skip
    for col, (name, panels) in zip(axes.T, columns.items()):
        ee = name == "end effector"
        for a, (values, ylabel) in zip(col, panels):
            _lines(a, result.t, values, ["x", "y"] if ee else names, ylabel,
                   XY_STYLES if ee else None)  # fmt: skip
        col[0].set_title(name)
        col[0].legend(fontsize=8, ncols=1 if ee else 2)
        col[-1].set_xlabel("t [s]")
    title = (
        f"$E$ = {result.energy:.3g} J (regeneration: {result.regeneration}):   "
        f"$E_c$ = {result.E_c:.3g} J,  $E_e$ = {result.E_e:.3g} J,  $E_r$ = {result.E_r:.3g} J"
    )
    fig.suptitle(title + ("" if result.feasible else "  [infeasible]"))
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Save ``fig`` as PNG (or the format of ``path``'s suffix) at ``dpi``, creating parent dirs.

    Returns the path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def plot_optimum(robot, task, result, points: int = 40) -> Figure:
    """Energy map around an optimum with the near-optimal placements (optimiser report).

    The map spans the bounds of the first two free placement variables of
    ``result`` (a :class:`taskenergy.optimize.OptimumResult`), the others held
    at the optimum; the near-optimal evaluated placements are drawn as dots
    and the optimum as a red star.
    """
    from .optimize import task_with_timing
    from .sweep import energy_map
    from .tasks import PLACEMENT_VARIABLES

    free = [k for k in result.bounds if k in PLACEMENT_VARIABLES][:2]
    if len(free) < 2:
        raise InputError("plot_optimum needs two free placement variables")
    opt = result.optimum
    grid = {k: (np.linspace(*result.bounds[k], points) if k in free else opt[k]) for k in PLACEMENT_VARIABLES}
    task = task_with_timing(task, opt.get("T"), opt.get("accel_fraction"))
    ds = energy_map(robot, task, **grid)
    x, y = free
    fig = plot_map(ds, x=x, y=y, title=f"{robot.name}: {result.measure} around the optimum "
                   f"({result.energy:.4g} J, {result.evaluations} evaluations)")  # fmt: skip
    ax = fig.axes[0]
    near = result.near_optimal
    ax.plot([p[x] for p in near], [p[y] for p in near], ".", color="white", ms=3, alpha=0.7,
            label=f"within {100 * result.tolerance:g} % ({len(near)})")  # fmt: skip
    ax.plot([opt[x]], [opt[y]], "*", color="red", ms=14, mec="k", label="optimum")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def plot_pareto(ds: xr.Dataset) -> Figure:
    """Minimum energy against execution time, and the optimal acceleration fraction."""
    fig = Figure(figsize=(9, 3.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(ds["T"], ds["energy"], "o-")
    ax1.set(xlabel="T [s]", ylabel="minimum energy [J]", title="energy against cycle time")
    ax1.grid(alpha=0.3)
    if "accel_fraction" in ds:
        ax2.plot(ds["T"], ds["accel_fraction"], "s-", color="C1")
        ax2.axhline(1 / 3, color="k", lw=0.8, ls="--", label="t1 = T/3 (paper)")
        ax2.set(xlabel="T [s]", ylabel="optimal t1/T", ylim=(0, 0.55), title="optimal acceleration fraction")
        ax2.legend(fontsize=8)
        ax2.grid(alpha=0.3)
    fig.suptitle(f"{ds.attrs.get('robot', '')}: Pareto front ({ds.attrs.get('law', '')} law)")
    return fig


def _workspace_circles(ax: Axes, robot) -> None:
    """Dashed workspace limits of robots that have an annular workspace (r_in, r_out)."""
    for name in ("r_in", "r_out"):
        r = getattr(robot.params, name, None)
        if r:
            t = np.linspace(0, 2 * np.pi, 200)
            ax.plot(r * np.cos(t), r * np.sin(t), "k--", lw=0.8)
    ax.plot([0], [0], "o", color="red", ms=8, mfc="none", mew=2)
    ax.set_aspect("equal")
    ax.set(xlabel="x [m]", ylabel="y [m]")


def plot_optimal_orientations(ds: xr.Dataset, robot, n_arrows: int = 15, d_range: tuple[float, float] | None = None) -> Figure:
    """The minimum-energy orientation theta for each distance d, as arrows in the workspace (SCARA paper, Fig. 7).

    ``ds`` is a map over (d, theta) at fixed phi and z; each arrow is the task
    from its start to its end point; the overall optimum is drawn in blue.
    """
    from .tasks import segment_endpoints

    e = ds["energy"].transpose("d", "theta")
    lo, hi = d_range or (float(e.d.min()), float(e.d.max()))
    fig = Figure(figsize=(6.5, 6), layout="constrained")
    ax = fig.subplots()
    _workspace_circles(ax, robot)
    L, phi, z = ds.attrs["L"], float(ds.phi), float(ds.z)
    best = (np.inf, None)
    for d in np.linspace(lo, hi, n_arrows):
        row = e.sel(d=d, method="nearest")
        if np.all(np.isnan(row.values)):
            continue
        k = int(np.nanargmin(row.values))
        theta, energy = float(row.theta[k]), float(row.values[k])
        A, B = segment_endpoints(float(row.d), phi, theta, z, L)
        if ds.attrs.get("reverse"):
            A, B = B, A
        ax.annotate("", B[0, :2], A[0, :2], arrowprops={"arrowstyle": "->", "color": "C3", "lw": 1.5})
        if energy < best[0]:
            best = (energy, (A, B, float(row.d), theta))
    if best[1] is not None:
        A, B, d, theta = best[1]
        ax.annotate("", B[0, :2], A[0, :2], arrowprops={"arrowstyle": "->", "color": "C0", "lw": 2.5})
        ax.set_title(f"{robot.name}: optimal orientation per distance; best θ = {theta:.3f} rad, "
                     f"d = {d:.3f} m ({best[0]:.4g} J)", fontsize=9)  # fmt: skip
    r = max(getattr(robot.params, "r_out", 0) or 0, hi + L)
    ax.set(xlim=(-0.2 * r, 1.05 * r), ylim=(-0.6 * r, 0.6 * r))
    return fig


def plot_inertia_ellipses(robot, task, placements: dict[str, dict[str, float]], n_points: int = 9) -> Figure:
    """Inertia ellipses v^T G v = 1 along tasks, e.g. the maximum- and minimum-energy ones (SCARA paper, Fig. 9).

    ``placements`` maps a panel title to a placement {d, phi, theta, z}; on each
    path, ``n_points`` samples (red crosses) carry the ellipse (blue, scaled to
    a common size) and the vector r from P to E along the motion (green).
    """
    from .indexes import ellipse_axes

    fig = Figure(figsize=(5.5 * len(placements), 5.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(placements)))
    for ax, (title, where) in zip(axes, placements.items()):
        A, B = task.endpoints(*(where[k] for k in ("d", "phi", "theta", "z")))
        s = np.linspace(0, 1, n_points)
        p = A[:, None, :] + s[None, :, None] * (B - A)[:, None, :]
        G, ok = robot.task_inertia(p)
        _workspace_circles(ax, robot)
        ax.plot(p[0, :, 0], p[0, :, 1], "x", color="red")
        if not ok[0]:
            ax.set_title(f"{title}: infeasible")
            continue
        u = (B - A)[0, :2] / np.linalg.norm((B - A)[0, :2])
        axes_ab = [ellipse_axes(g[0, 0], g[0, 1], g[1, 1]) for g in G[0]]
        scale = 0.4 * task.L / max(a for a, _, _ in axes_ab)
        t = np.linspace(0, 2 * np.pi, 100)
        for (x, y, _), (a, b, phi), g in zip(p[0], axes_ab, G[0]):
            ex = scale * (a * np.cos(t) * np.cos(phi) - b * np.sin(t) * np.sin(phi))
            ey = scale * (a * np.cos(t) * np.sin(phi) + b * np.sin(t) * np.cos(phi))
            ax.plot(x + ex, y + ey, color="C0", lw=0.8)
            r = scale / np.sqrt(u @ g @ u)  # |P - E| = 1 / LEI, to the same scale
            ax.arrow(x, y, r * u[0], r * u[1], color="green", width=0.002, length_includes_head=True)
        ax.set_title(title + ", " + ", ".join(f"{k} = {v:.3g}" for k, v in where.items() if k in ("d", "theta")), fontsize=9)
    return fig
