"""Figures: energy maps (Par4 paper, Figs. 8-10) and single trajectories (Figs. 6-7).

Figures are built as :class:`matplotlib.figure.Figure` objects without pyplot,
so nothing here needs a display or changes the matplotlib backend.  Values are
plotted in the units the data carry (angles in rad, lengths in m); titles name
the robot, its model variant and the motion law, and :func:`save_figure` can
add a provenance footer.
"""

from __future__ import annotations

import json
import re
import string
import textwrap
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.text import Text
from matplotlib.ticker import MaxNLocator

from . import __version__
from .cycles import CycleTask
from .errors import InputError
from .indexes import ellipse_axes
from .optimize import TIMING_VARIABLES, OptimumResult, task_with_timing
from .provenance import map_attrs, robot_record
from .robots.base import RobotModel
from .summary import extrema
from .sweep import TrajectoryResult, energy_map
from .tasks import PLACEMENT_VARIABLES, SegmentTask, segment_endpoints

#: Plot symbols of the placement and timing variables.
SYMBOLS = {"d": "d", "phi": "φ", "theta": "θ", "z": "z", "accel_fraction": "t1/T"}
#: Preferred horizontal / vertical map axes, first available wins.
X_PREFERENCE = ("d", "theta", "z", "phi", "motor")
Y_PREFERENCE = ("theta", "z", "d", "phi", "motor")
INFEASIBLE_HATCH = "///"
#: Text drawn on a map panel (or figure) without a single feasible placement.
NO_FEASIBLE = "no feasible placement"
#: z-order of optimum / extremum markers: above contours (1-2) and their labels (3).
MARKER_Z = 5


def _label(name: str, units: str | None) -> str:
    """Axis label ``symbol [units]`` of a variable; a power in the units as a superscript
    ("kg^0.5" as kg to the 0.5, not with a caret)."""
    sym = SYMBOLS.get(name, name)
    return f"{sym} [{_POWER.sub(_SUPERSCRIPT, units)}]" if units else sym


#: A power in a unit, e.g. the ^0.5 of kg^0.5, and its mathtext superscript (:func:`_label`).
_POWER, _SUPERSCRIPT = re.compile(r"\^(-?[\d.]+)"), r"$^{\1}$"


def _coord_label(da: xr.DataArray, name: str) -> str:
    return _label(name, da[name].attrs.get("units"))


def _coord_value(da: xr.DataArray, name: str) -> str:
    """``symbol = value units`` of a (scalar) coordinate."""
    value = da[name].item()
    text = f"{value:.3g}" if isinstance(value, float) else str(value)
    units = da[name].attrs.get("units")
    return f"{SYMBOLS.get(name, name)} = {text}" + (f" {units}" if units else "")


def _describe(attrs: Mapping[str, object]) -> tuple[str, str]:
    """(robot and model variant, task and motion law) of map attributes.

    ``attrs`` are those of a map (:func:`taskenergy.provenance.map_attrs`:
    ``robot``, ``variant``, ``overrides`` (JSON text or a dict), ``law``,
    ``space``, ``L``, ``T``, ``reverse``, or ``cycle`` and ``cycle_time``);
    missing ones are left out.
    """
    overrides = attrs.get("overrides") or {}
    if isinstance(overrides, str):
        overrides = json.loads(overrides) if overrides.startswith("{") else {}
    model = [f"variant {attrs['variant']}"] if "variant" in attrs else []
    model += [f"{k} = {v}" for k, v in overrides.items()]
    who = str(attrs.get("robot", "robot")) + (f" ({', '.join(model)})" if model else "")
    if "cycle" in attrs:
        return who, f"cycle {attrs['cycle']} in {float(attrs['cycle_time']):.3g} s"
    how = [f"{attrs['law']} law" if "law" in attrs else "", f"{attrs['space']} space" if "space" in attrs else "",
           f"L = {float(attrs['L']):.3g} m" if "L" in attrs else "",
           f"T = {float(attrs['T']):.3g} s" if "T" in attrs else "",
           "travel P_B → P_A" if attrs.get("reverse") else ""]  # fmt: skip
    return who, ", ".join(h for h in how if h)


def _task_title(attrs: Mapping[str, object], what: str) -> str:
    """Two-line title: ``robot (variant v): what`` over the task and motion law."""
    who, how = _describe(attrs)
    return f"{who}: {what}" + (f"\n{how}" if how else "")


def _map_dims(
    da: xr.DataArray, panel: str | None, x: str | None, y: str | None
) -> tuple[str | None, str, str | None]:
    """Resolve the (panel, x, y) dimensions of a map variable; y is None when one dimension is left for x (a line)."""
    dims = list(da.dims)
    if not dims:
        raise InputError("plot_map: a map of one placement has nothing to plot; sweep at least one variable")
    for name in (panel, x, y):
        if name is not None and name not in dims:
            raise InputError(f"plot_map: {name!r} is not a dimension of {da.name!r} {dims}")
    swept = len(dims) - (panel is not None)
    if swept == 0:
        raise InputError(f"plot_map: panel={panel!r} leaves no dimension of {da.name!r} {dims} to plot against")
    if swept == 1 and y is not None:
        raise InputError(f"plot_map: y={y!r} needs a second swept dimension; {da.name!r} {dims} is drawn as a line")
    taken = {panel, x, y}
    x = x or next(d for d in X_PREFERENCE + tuple(dims) if d in dims and d not in taken)
    taken.add(x)
    if swept > 1:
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


def _mark(ax: Axes, da: xr.DataArray, x: str, y: str | None, which: str, **style: object) -> None:
    """Mark the arg-min / arg-max of the map ``da`` with a point labelled ``which``.

    The point is at the (``x``, ``y``) coordinates of a 2-D map, at the
    ``x`` coordinate and the value of a line (``y`` None).  One on the first or last value of
    an axis is labelled so: the grid's range, not the robot, may have set it.
    """
    if da.isnull().all():
        return
    at = getattr(da, f"arg{which}")(...)
    edge = any(int(at[d]) in (0, da.sizes[d] - 1) for d in (x, y) if d is not None)
    ax.plot(da[x][at[x]].item(), (da[y][at[y]] if y else da.isel(at)).item(), ls="none",
            label=f"{which}, on the grid's edge" if edge else which, zorder=MARKER_Z, clip_on=False,
            **style)  # fmt: skip


def _line(ax: Axes, da: xr.DataArray, x: str) -> None:
    """The 1-D map ``da`` as points joined over ``x``, its infeasible placements (NaN) as hatched gaps.

    A hatched span runs from the last feasible placement before a run of
    infeasible ones to the first after it: the stretch where the line breaks off.
    """
    c, bad = da[x].values, da.isnull().values
    for i, j in np.flatnonzero(np.diff(np.r_[False, bad, False])).reshape(-1, 2):  # runs bad[i:j]
        ax.axvspan(c[max(i - 1, 0)], c[min(j, len(c) - 1)], fc="none", ec="0.6", hatch=INFEASIBLE_HATCH, lw=0)
    ax.plot(c, da.values, marker=".", lw=1.2)


def _no_feasible(ax: Axes) -> None:
    """Say on ``ax`` that it shows no feasible placement."""
    ax.text(0.5, 0.5, NO_FEASIBLE, transform=ax.transAxes, ha="center", va="center",
            fontsize=10, bbox={"fc": "white", "ec": "0.6"})  # fmt: skip


def _line_handles(axes: Sequence[Axes]) -> list[Line2D]:
    """The labelled lines of ``axes``, one per label (legend handles)."""
    return [ln for ln in {ln.get_label(): ln for a in axes for ln in a.get_lines()}.values()
            if not ln.get_label().startswith("_")]  # fmt: skip


def _map_legend(fig: Figure, axes: Sequence[Axes], own: bool, infeasible: bool) -> None:
    """One legend of the markers on ``axes`` (one entry per label) and the infeasible hatch.

    ``own``: the figure is the map's own, so the legend goes below the panels,
    off the data; otherwise in the best corner of the single axes.
    """
    handles: list[Line2D | Patch] = list(_line_handles(axes))
    if infeasible:
        handles.append(Patch(fc="none", ec="0.6", hatch=INFEASIBLE_HATCH, label="infeasible"))
    if own:
        fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 4), fontsize=8,
                   frameon=False)  # fmt: skip
    else:
        axes[0].legend(handles=handles, loc="best", fontsize=7, framealpha=0.85)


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
    units of ``ds[var].attrs["units"]``.  Markers are drawn above the contours
    and unclipped, so extrema on the border show whole; a panel without a
    feasible placement says so (and a map without any has no colourbar).

    A map with one swept dimension (besides ``panel``) is drawn as a line
    instead: ``ds[var]`` [its units] against that dimension (``x``), with the
    same markers and title and no colourbar; infeasible placements are gaps
    in the line, hatched.  A map of a single placement raises InputError.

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
        (phi for Case 1, z for Case 2) becomes ``panel``.  A line has no ``y``.
    ax : matplotlib.axes.Axes, optional
        Draw a single-panel map into this axes (and its figure).
    levels : int or array
        Approximate number of colour levels, or the level values [var units].
    title : str, optional
        Figure title (the axes title with ``ax``); by default the robot and
        its model variant, the variable, the fixed placement values, and the
        motion law, planning space, L and T.  ``""`` for none.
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

    lo, hi = float(da.min()), float(da.max())  # NaN (and levels unused) when nothing is feasible
    if np.ndim(levels) == 0:
        levels = MaxNLocator(nbins=int(levels)).tick_values(lo, hi) if hi > lo else [lo - 1, lo + 1]
    levels = np.asarray(levels, dtype=float)
    lines = levels[::2] if len(levels) > 12 else levels

    if ax is None:
        fig = Figure(layout="constrained")
        axes = _panel_grid(fig, len(slices))
    else:
        fig, axes = ax.get_figure(), [ax]

    filled = None
    units = ds[var].attrs.get("units")
    for i, (a, s) in enumerate(zip(axes, slices)):
        if y is None:
            _line(a, s, x)
            a.set_ylabel(_label(var, units))
        else:
            s = s.transpose(y, x)
            a.patch.set_hatch(INFEASIBLE_HATCH)
            a.patch.set_edgecolor("0.6")
            if s.isnull().all():
                a.set(xlim=(float(s[x].min()), float(s[x].max())), ylim=(float(s[y].min()), float(s[y].max())))
            else:
                filled = a.contourf(s[x], s[y], s, levels=levels, cmap=cmap, extend="neither")
                iso = a.contour(s[x], s[y], s, levels=lines, colors="k", linewidths=0.5, alpha=0.7)
                a.clabel(iso, inline=True, fontsize=7, fmt="%.3g")
            a.set_ylabel(_coord_label(s, y))
        if s.isnull().all():
            _no_feasible(a)
        _mark(a, s, x, y, "min", marker="x", color="red", ms=9, mew=2.2)
        if mark_max:
            _mark(a, s, x, y, "max", marker="o", mfc="white", mec="k", ms=6)
        a.set_xlabel(_coord_label(s, x))
        a.label_outer()
        if panel is not None:
            a.set_title(f"({string.ascii_lowercase[i % 26]}) {_coord_value(s, panel)}", fontsize=10)

    if filled is not None:
        fig.colorbar(filled, ax=axes, label=_label(var, units), shrink=0.9 if len(axes) > 1 else 1.0)
    _map_legend(fig, axes, own=ax is None, infeasible=bool(da.isnull().any()))
    if title is None:
        fixed = [_coord_value(ds, k) for k in ds.coords if ds[k].ndim == 0]
        title = _task_title(ds.attrs, ", ".join([var] + fixed))
    if title:
        (fig.suptitle if ax is None else ax.set_title)(title, fontsize=11 if ax is None else 9)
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


def _joint_label(symbol: str, units: Sequence[str] | None, names: Sequence[str]) -> str:
    """Axis label of a joint quantity: ``q [rad]``, or ``q [rad; m for q3]`` when the units differ.

    ``units`` per joint (as :meth:`RobotModel.joint_units` gives them), or
    None when unknown (no unit shown).
    """
    if units is None:
        return symbol
    joints: dict[str, list[str]] = {}
    for unit, name in zip(units, names):
        joints.setdefault(unit.replace("^2", "²"), []).append(name)
    first, *others = joints
    parts = [first] + [f"{unit} for {', '.join(joints[unit])}" for unit in others]
    return f"{symbol} [{'; '.join(parts)}]"


def plot_trajectory(
    result: TrajectoryResult, robot: RobotModel | None = None, *, task: SegmentTask | CycleTask | None = None
) -> Figure:
    """Time histories of one executed task, as in Figs. 6-7 of the Par4 paper.

    Three columns over time t [s]: the end effector's x and y position [m],
    velocity [m/s] and acceleration [m/s^2] (Fig. 6); the joint positions q,
    velocities and accelerations (Fig. 7); the motors' joint torque or force
    tau, current [A] and electric power [W].  Joint units are the robot's
    (:meth:`RobotModel.joint_units`: rad, rad/s, rad/s^2, N m for revolute
    joints; m, m/s, m/s^2, N for prismatic ones).  The title names the robot,
    its model variant and (with ``task``) the motion law, and gives the
    energies E (drawn under the robot's regeneration mode), E_c, E_e and E_r [J].

    Parameters
    ----------
    result : TrajectoryResult
        From :func:`taskenergy.sweep.simulate`.
    robot : RobotModel, optional
        The robot that executed it: joint names and units.  Without it the
        joints are named "1", "2", ... and their axes carry no units.
    task : SegmentTask or CycleTask, optional
        The executed task, for the motion law, space, L and T in the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n_j = result.q.shape[1]
    names = list(robot.joint_names) if robot else [str(i + 1) for i in range(n_j)]
    if len(names) != n_j:
        raise InputError(f"plot_trajectory: robot {robot.name} has {len(names)} joints, the result {n_j}")

    def joint(symbol: str, quantity: str) -> str:
        return _joint_label(symbol, robot.joint_units(quantity) if robot else None, names)

    fig = Figure(figsize=(13, 8), layout="constrained")
    axes = fig.subplots(3, 3, sharex=True)
    columns = {
        "end effector": [(result.p[:, :2], "position [m]"), (result.pd[:, :2], "velocity [m/s]"),
                         (result.pdd[:, :2], "acceleration [m/s²]")],
        "actuated joints": [(result.q, joint("q", "q")), (result.qd, joint("q̇", "qd")),
                            (result.qdd, joint("q̈", "qdd"))],
        "motors": [(result.tau, joint("τ", "tau")), (result.current, "current [A]"),
                   (result.power, "electric power [W]")],
    }  # fmt: skip
    for col, (name, panels) in zip(axes.T, columns.items()):
        ee = name == "end effector"
        for a, (values, ylabel) in zip(col, panels):
            _lines(a, result.t, values, ["x", "y"] if ee else names, ylabel,
                   XY_STYLES if ee else None)  # fmt: skip
        col[0].set_title(name)
        col[-1].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    # the joints' one legend, beside the panels: inside one it hid a UR5's or Panda's curves
    fig.legend(handles=axes[0, 1].get_lines()[:n_j], title="joints", fontsize=8, loc="outside right upper")
    attrs = map_attrs(robot, task) if robot and task else robot_record(robot) if robot else {}
    energies = (  # "#": trailing zeros kept, so that the four read alike (12.0 J beside 20.3 J)
        f"$E$ = {result.energy:#.3g} J (regeneration: {result.regeneration}):   "
        f"$E_c$ = {result.E_c:#.3g} J,  $E_e$ = {result.E_e:#.3g} J,  $E_r$ = {result.E_r:#.3g} J"
        + ("" if result.feasible else "  [infeasible]")
    )
    fig.suptitle(_task_title(attrs, energies) if attrs else energies)
    return fig


#: Metadata key that carries the provenance, per file format that has one.
PROVENANCE_KEY = {"png": "Description", "pdf": "Subject", "svg": "Description", "svgz": "Description"}
#: Font size [pt] and colour of the provenance footer.
FOOTER_STYLE = {"fontsize": 7.0, "color": "0.45"}


def provenance_text(provenance: Mapping[str, object]) -> str:
    """One line ``taskenergy <version> · key=value · ...`` of a provenance mapping.

    A ``version`` (or ``taskenergy``) entry gives the version (default: this package's); floats
    are written with 4 significant digits.
    """
    items = dict(provenance)
    version = items.pop("version", items.pop("taskenergy", __version__))
    values = {k: f"{v:.4g}" if isinstance(v, float) else str(v) for k, v in items.items()}
    return " · ".join([f"taskenergy {version}"] + [f"{k}={v}" for k, v in values.items()])


def _wrap_items(text: str, width: int) -> list[str]:
    """Lines of at most ``width`` characters of the " · "-separated items of ``text``, broken only
    between items (each line but the last ending on " ·"); an item longer than a line alone is
    broken inside, as the only place it can be (a wrap by words split "P_A -> P_B" and
    "robot_definition")."""
    room = width - 2  # for the closing " ·"
    lines: list[str] = []
    for item in text.split(" · "):
        if lines and len(lines[-1]) + 3 + len(item) <= room:
            lines[-1] += " · " + item
        else:
            if lines:
                lines[-1] += " ·"
            lines += textwrap.wrap(item, room, break_on_hyphens=False) or [item]
    return lines


@contextmanager
def _footer(fig: Figure, text: str) -> Iterator[Text]:
    """``text`` in small grey type under everything drawn on ``fig``, wrapped to its width.

    The figure is laid out once (its layout engine reserves room for legends
    outside the axes), then held in that layout while the footer sits below
    its tight bounding box, axes labels, legends and unclipped markers
    included; save with ``bbox_inches="tight"`` to keep it.  Figure legends
    placed against the figure's edge (``loc="outside ..."``) stay where the
    layout put them.  On exit the footer is removed and the figure restored.
    """
    fig.draw_without_rendering()
    width, height = fig.get_size_inches()
    margin = 0.08  # [in]
    size = float(FOOTER_STYLE["fontsize"])
    lines = _wrap_items(text, int((width - 2 * margin) * 72 / (0.62 * size)))
    top = (fig.get_tightbbox().y0 - margin) / height
    engine = fig.get_layout_engine()
    edge_legends = [leg for leg in fig.legends if leg.get_bbox_to_anchor() is fig.bbox]
    fig.set_layout_engine("none")
    for leg in edge_legends:  # the tight bounding box moves fig.bbox, not the figure's frame
        leg.set_bbox_to_anchor((0, 0, 1, 1), transform=fig.transFigure)
    artist = fig.text(margin / width, top, "\n".join(lines), ha="left", va="top", **FOOTER_STYLE)
    try:
        yield artist
    finally:
        artist.remove()
        for leg in edge_legends:
            leg.set_bbox_to_anchor(None)
        fig.set_layout_engine(engine if engine is not None else "none")


def save_figure(
    fig: Figure, path: str | Path, provenance: Mapping[str, object] | None = None, dpi: int = 150
) -> Path:
    """Save ``fig`` as PNG (or the format of ``path``'s suffix) at ``dpi``, creating parent dirs.

    With ``provenance`` (e.g. robot, variant, overrides, law, space, T [s],
    L [m], accel_fraction, samples, direction, version) a grey footer line
    ``taskenergy <version> · key=value · ...`` (see :func:`provenance_text`)
    goes below the figure's content, and the same text into the file's
    metadata where the format has a field for it (PNG and SVG
    ``Description``, PDF ``Subject``).  ``fig`` itself is left unchanged.

    Returns the path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if provenance is None:
        fig.savefig(path, dpi=dpi)
        return path
    text = provenance_text(provenance)
    fmt = path.suffix.removeprefix(".").lower() or rcParams["savefig.format"]
    metadata = {PROVENANCE_KEY[fmt]: text} if fmt in PROVENANCE_KEY else None
    with _footer(fig, text):
        fig.savefig(path, dpi=dpi, metadata=metadata, bbox_inches="tight", pad_inches=0.08)
    return path


def plot_optimum(robot: RobotModel, task: SegmentTask | CycleTask, result: OptimumResult,
                 points: int = 40) -> Figure:  # fmt: skip
    """Energy map around an optimum with the near-optimal placements (optimiser report).

    The map spans the bounds of the first two free placement variables of
    ``result`` (a :class:`taskenergy.optimize.OptimumResult`) on a
    ``points`` x ``points`` grid; every other placement variable is held, at
    its fixed value or (when it was free too) at the optimum, and so are the
    optimised T and t1/T.  The held values are stated in the title.  The
    near-optimal evaluated placements are white dots, the optimum a gold star
    and the grid's minimum a red cross drawn over it; the legend lies below
    the axes, off the data.
    """
    free = [k for k in result.bounds if k in PLACEMENT_VARIABLES][:2]
    if len(free) < 2:
        raise InputError("plot_optimum needs two free placement variables")
    opt = result.optimum
    grid = {k: (np.linspace(*result.bounds[k], points) if k in free else opt[k]) for k in PLACEMENT_VARIABLES}
    task = task_with_timing(task, opt.get("T"), opt.get("accel_fraction"))
    ds = energy_map(robot, task, **grid)
    units = {k: unit for k, (unit, _, _) in (PLACEMENT_VARIABLES | TIMING_VARIABLES).items() if unit != "-"}
    held = [f"{SYMBOLS.get(k, k)} = {v:.4g}" + (f" {units[k]}" if k in units else "")
            + (" (at the optimum)" if k in result.bounds else " (fixed)")
            for k, v in opt.items() if k not in free]  # fmt: skip
    what = (f"{result.measure} around the optimum ({result.energy:.4g} J, {result.evaluations} evaluations)"
            f"\nheld: {', '.join(held)}")  # fmt: skip
    x, y = free
    fig = plot_map(ds, x=x, y=y, title=_task_title(ds.attrs, what))
    ax = fig.axes[0]
    near = result.near_optimal
    ax.plot([p[x] for p in near], [p[y] for p in near], "o", mfc="white", mec="0.2", mew=0.4, ms=3.5, ls="none",
            zorder=MARKER_Z - 1, clip_on=False, label=f"within {100 * result.tolerance:g} % ({len(near)})")
    ax.plot([opt[x]], [opt[y]], "*", mfc="gold", mec="k", mew=0.8, ms=18, ls="none", zorder=MARKER_Z - 0.5,
            clip_on=False, label="optimum")  # fmt: skip
    for legend in fig.legends:
        legend.remove()
    _map_legend(fig, [ax], own=True, infeasible=bool(ds.energy.isnull().any()))
    return fig


def plot_pareto(ds: xr.Dataset) -> Figure:
    """Minimum energy against execution time, and beside it the optimal acceleration fraction
    when the front optimised it (attribute ``free_accel``; a law without phases has none)."""
    optimised = "accel_fraction" in ds and bool(ds.attrs.get("free_accel"))
    fig = Figure(figsize=(9, 3.6) if optimised else (5, 3.6), layout="constrained")
    axes = fig.subplots(1, 2 if optimised else 1, squeeze=False)[0]
    ax1 = axes[0]
    ax1.plot(ds["T"], ds["energy"], "o-")
    ax1.set(xlabel="T [s]", ylabel="minimum energy [J]", title="energy against execution time")
    ax1.grid(alpha=0.3)
    if optimised:
        ax2 = axes[1]
        ax2.plot(ds["T"], ds["accel_fraction"], "s-", color="C1")
        ax2.axhline(1 / 3, color="k", lw=0.8, ls="--", label="t1 = T/3 (paper)")
        ax2.set(xlabel="T [s]", ylabel="optimal t1/T", ylim=(0, 0.55), title="optimal acceleration fraction")
        ax2.legend(fontsize=8)
        ax2.grid(alpha=0.3)
    attrs = {k: v for k, v in ds.attrs.items() if k != "T"}  # T varies along the front
    fig.suptitle(_task_title(attrs, "Pareto front"), fontsize=11)
    return fig


def _workspace_circles(ax: Axes, robot: RobotModel) -> None:
    """Dashed workspace limits of robots that have an annular workspace (r_in, r_out), and the base axis."""
    t = np.linspace(0, 2 * np.pi, 200)
    radii = [r for r in (getattr(robot.params, name, None) for name in ("r_in", "r_out")) if r]
    for i, r in enumerate(radii):
        ax.plot(r * np.cos(t), r * np.sin(t), "k--", lw=0.8, label="workspace limits" if i == 0 else "_nolegend_")
    ax.plot([0], [0], "o", color="red", ms=8, mfc="none", mew=2, ls="none", label="base axis")
    ax.set_aspect("equal")
    ax.set(xlabel="x [m]", ylabel="y [m]")


def _task_arrow(ax: Axes, A: np.ndarray, B: np.ndarray, color: str, lw: float) -> None:
    """The task as an arrow from its start ``A`` to its end ``B`` (x, y [m])."""
    ax.annotate("", B[:2], A[:2], arrowprops={"arrowstyle": "->", "color": color, "lw": lw})


def _arrow_handle(color: str, lw: float, label: str) -> Line2D:
    """Legend entry of the arrows drawn by :func:`_task_arrow`."""
    return Line2D([], [], color=color, lw=lw, marker=">", ms=5, label=label)


def plot_optimal_orientations(
    ds: xr.Dataset, robot: RobotModel, n_arrows: int = 15, d_range: tuple[float, float] | None = None
) -> Figure:
    """The minimum-energy orientation theta for each distance d, as arrows in the workspace (SCARA paper, Fig. 7).

    ``ds`` is a map over (d, theta) at fixed phi and z.  For ``n_arrows``
    distances over ``d_range`` [m] (default: the map's), the grid row nearest
    to each has its minimum-energy task drawn as a red arrow from its start to
    its end point; the map's minimum, ``taskenergy.summary.extrema(ds)[0]``
    (what ``taskenergy map`` prints), is drawn in blue and stated in the title.
    """
    e = ds["energy"].transpose("d", "theta")
    lo, hi = d_range or (float(e.d.min()), float(e.d.max()))
    fig = Figure(figsize=(6.5, 6.4), layout="constrained")
    ax = fig.subplots()
    _workspace_circles(ax, robot)
    L, phi, z = float(ds.attrs["L"]), float(ds.phi), float(ds.z)
    reverse = bool(ds.attrs.get("reverse"))

    def endpoints(d: float, theta: float) -> tuple[np.ndarray, np.ndarray]:
        A, B = segment_endpoints(d, phi, theta, z, L)
        return (B[0], A[0]) if reverse else (A[0], B[0])

    for d in np.linspace(lo, hi, n_arrows):
        row = e.sel(d=d, method="nearest")
        if not np.isnan(row.values).all():
            _task_arrow(ax, *endpoints(float(row.d), float(row.theta[np.nanargmin(row.values)])), "C3", 1.5)
    best = extrema(ds)[0]
    handles = [_arrow_handle("C3", 1.5, "minimum-energy θ at each d")]
    if np.isnan(best["E_min"]):
        _no_feasible(ax)
        minimum = NO_FEASIBLE
    else:
        _task_arrow(ax, *endpoints(best["d_min"], best["theta_min"]), "C0", 2.5)
        handles.append(_arrow_handle("C0", 2.5, "minimum of the map"))
        minimum = f"minimum: θ = {best['theta_min']:.3f} rad, d = {best['d_min']:.3f} m, E = {best['E_min']:.4g} J"
    title = _task_title(ds.attrs, f"optimal orientation per distance, φ = {phi:.3g} rad, z = {z:.3g} m")
    ax.set_title(f"{title}\n{minimum}", fontsize=9)
    fig.legend(handles=handles + _line_handles([ax]), loc="outside lower center", ncols=2, fontsize=8, frameon=False)
    r = max(getattr(robot.params, "r_out", 0) or 0, float(e.d.max()) + L)
    ax.set(xlim=(-0.2 * r, 1.05 * r), ylim=(-0.6 * r, 0.6 * r))
    return fig


def plot_inertia_ellipses(
    robot: RobotModel, task: SegmentTask, placements: dict[str, dict[str, float]], n_points: int = 9
) -> Figure:
    """Inertia ellipses v^T G v = 1 along tasks, e.g. the maximum- and minimum-energy ones (SCARA paper, Fig. 9).

    ``placements`` maps a panel title to a placement {d, phi, theta, z}; on each
    path, ``n_points`` samples (red crosses) carry the inertia ellipse (blue)
    and the vector from the sample P to the point E where the direction of
    motion meets the ellipse (green; its length is 1/LEI).  Semi-axes and |P - E|
    [kg^-1/2] are drawn to one scale for all panels, stated in the title.
    """
    paths = {}
    for title, where in placements.items():
        A, B = task.endpoints(*(where[k] for k in ("d", "phi", "theta", "z")))
        p = A[:, None, :] + np.linspace(0, 1, n_points)[None, :, None] * (B - A)[:, None, :]
        G, ok = robot.task_inertia(p)
        semi = [ellipse_axes(g[0, 0], g[0, 1], g[1, 1]) for g in G[0]] if ok[0] else None
        paths[title] = (where, (B - A)[0, :2], p[0], G[0], semi)
    feasible_a = [a for *_, semi in paths.values() if semi for a, _, _ in semi]
    scale = 0.4 * task.L / max(feasible_a) if feasible_a else np.nan  # [m kg^1/2]

    fig = Figure(figsize=(5.5 * len(placements), 6.0), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(placements)))
    t = np.linspace(0, 2 * np.pi, 100)
    for ax, (title, (where, step, p, G, semi)) in zip(axes, paths.items()):
        _workspace_circles(ax, robot)
        ax.plot(p[:, 0], p[:, 1], "x", color="red", ls="none", label="path samples P")
        where_text = f"d = {where['d']:.3g} m, θ = {where['theta']:.3g} rad"
        if semi is None:
            ax.set_title(f"{title}, {where_text}: {NO_FEASIBLE}", fontsize=9)
            continue
        u = step / np.linalg.norm(step)
        for (x, y, _), (a, b, phi), g in zip(p, semi, G):
            ex = scale * (a * np.cos(t) * np.cos(phi) - b * np.sin(t) * np.sin(phi))
            ey = scale * (a * np.cos(t) * np.sin(phi) + b * np.sin(t) * np.cos(phi))
            ax.plot(x + ex, y + ey, color="C0", lw=0.8, label="inertia ellipse vᵀGv = 1")
            r = scale / np.sqrt(u @ g @ u)  # |P - E| = 1 / LEI, to the same scale
            ax.arrow(x, y, r * u[0], r * u[1], color="green", width=0.002, length_includes_head=True)
        ax.set_title(f"{title}, {where_text}", fontsize=9)
    handles: list[Line2D | Patch] = list(_line_handles(axes))
    handles.append(Patch(color="green", label="P → E along the motion, |P − E| = 1/LEI"))
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=8, frameon=False)
    scale_text = (f"semi-axes and |P − E| drawn at {scale:.3g} m per kg$^{{-1/2}}$" if feasible_a
                  else NO_FEASIBLE)  # fmt: skip
    fig.suptitle(_task_title(map_attrs(robot, task), f"inertia ellipses; {scale_text}"), fontsize=10)
    return fig
