"""Figures on tiny maps computed with the real Par4 and SCARA models: what they
mark, say and label, and the provenance footer of saved files."""

from __future__ import annotations

from xml.sax.saxutils import escape

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from PIL import Image

from taskenergy import __version__, get_robot
from taskenergy.errors import InputError
from taskenergy.indexes import ellipse_axes
from taskenergy.motion import MotionLaw
from taskenergy.optimize import OptimumResult
from taskenergy.plots import (
    NO_FEASIBLE,
    _footer,
    _label,
    _wrap_items,
    plot_inertia_ellipses,
    plot_map,
    plot_optimal_orientations,
    plot_optimum,
    plot_pareto,
    plot_trajectory,
    provenance_text,
    save_figure,
)
from taskenergy.summary import extrema
from taskenergy.sweep import energy_map, simulate
from taskenergy.tasks import SegmentTask, segment_endpoints

TASK = SegmentTask(n_samples=20)
SCARA_TASK = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=30)
#: What the CLI passes to save_figure.
PROVENANCE = {"robot": "scara", "variant": "default", "overrides": "{}", "law": "poly3", "space": "operational",
              "T": 0.5, "L": 0.2, "accel_fraction": 0.333, "samples": 200, "direction": "A->B", "version": "0.x"}


@pytest.fixture(scope="module")
def robot():
    return get_robot("par4")


@pytest.fixture(scope="module")
def case1(robot):
    """Case 1 in miniature; d up to 2 m puts unreachable cells in the map."""
    return energy_map(robot, TASK, d=np.linspace(0, 2.0, 8), phi=np.array([0.0, 0.6]),
                      theta=np.linspace(0, np.pi, 9), z=-0.8)  # fmt: skip


@pytest.fixture(scope="module")
def case3(robot):
    return energy_map(robot, SegmentTask(L=0.35, n_samples=20), d=0.0, phi=0.0,
                      theta=np.linspace(0, np.pi, 7), z=np.linspace(-0.73, -1.23, 6))  # fmt: skip


@pytest.fixture(scope="module")
def scara():
    return get_robot("scara")


@pytest.fixture(scope="module")
def scara_map(scara):
    """A (d, theta) map whose minimum lies between the rows of a 4-arrow orientation figure."""
    return energy_map(scara, SCARA_TASK, d=np.linspace(0.3, 0.7, 9), phi=0.0, theta=np.linspace(0, np.pi, 13),
                      z=-0.1)  # fmt: skip


def map_axes(fig: Figure):
    """The map panels: every axes except the colourbar."""
    return [a for a in fig.axes if a.get_label() != "<colorbar>"]


def marker(ax, label: str):
    """The marker ``label`` of ``ax`` (also when it is labelled as on the grid's edge)."""
    (line,) = [ln for ln in ax.get_lines() if ln.get_label().split(",")[0] == label]
    return line


def test_case1_panels_and_minimum_markers(case1):
    assert case1.n_infeasible > 0
    fig = plot_map(case1, mark_max=True)
    axes = map_axes(fig)
    assert len(axes) == case1.sizes["phi"]
    for ax, phi in zip(axes, case1.phi.values):
        assert f"{phi:.3g} rad" in ax.get_title()
        panel = case1.energy.sel(phi=phi)
        lo = panel.where(case1.feasible.sel(phi=phi)).argmin(...)
        cross = marker(ax, "min")
        assert cross.get_marker() == "x" and cross.get_color() == "red"
        np.testing.assert_allclose(
            [cross.get_xdata()[0], cross.get_ydata()[0]],
            [case1.d[lo["d"]].item(), case1.theta[lo["theta"]].item()],
        )
        hi = panel.argmax(...)
        np.testing.assert_allclose(marker(ax, "max").get_xdata(), case1.d[hi["d"]].item())
        assert ax.patch.get_hatch() == "///"  # shows through the unfilled infeasible cells
    assert axes[-1].get_xlabel() == "d [m]" and axes[0].get_ylabel() == "θ [rad]"
    assert "infeasible" in [t.get_text() for t in fig.legends[0].get_texts()]
    (cbar,) = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert cbar.get_ylabel() == "energy [J]"


def test_six_panels_make_a_2x3_grid(case1):
    six = case1.isel(phi=[0, 1, 0, 1, 0, 1]).assign_coords(phi=np.linspace(0, np.pi / 2, 6))
    axes = map_axes(plot_map(six))
    assert len(axes) == 6
    assert len({a.get_position().y0 for a in axes}) == 2  # two rows of three


def test_case3_defaults_to_theta_against_z(case3):
    fig = plot_map(case3)
    (ax,) = map_axes(fig)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("θ [rad]", "z [m]")
    lo = case3.energy.argmin(...)
    cross = marker(ax, "min")
    assert cross.get_xdata()[0] == pytest.approx(case3.theta[lo["theta"]].item())
    assert cross.get_ydata()[0] == pytest.approx(case3.z[lo["z"]].item())


def test_selected_axes_and_given_ax(case1):
    one = case1.sel(phi=0.0)
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_map(one, x="theta", y="d", ax=ax, title="mine") is fig
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("θ [rad]", "d [m]")
    assert ax.get_title() == "mine"
    with pytest.raises(InputError, match="one panel"):
        plot_map(case1, ax=ax)
    with pytest.raises(InputError, match="not a dimension"):
        plot_map(case1, panel="z")


def test_save_figure_writes_png(case1, tmp_path):
    path = save_figure(plot_map(case1), tmp_path / "sub" / "map.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


def test_markers_drawn_whole_above_the_contours(case1):
    """Extrema on the border (here the max at theta = 0 or pi) are not clipped and lie above the mesh."""
    fig = plot_map(case1, mark_max=True)
    for ax in map_axes(fig):
        below = [a.get_zorder() for a in (*ax.collections, *ax.texts)]
        for which in ("min", "max"):
            m = marker(ax, which)
            assert m.get_clip_on() is False and m.get_zorder() > max(below)
    on_border = [marker(ax, "max").get_ydata()[0] for ax in map_axes(fig)]
    assert any(np.isclose(t, 0.0) or np.isclose(t, np.pi) for t in on_border)


def test_all_infeasible_map_says_so_without_colourbar(case1):
    nan = case1.assign(energy=case1.energy * np.nan)
    fig = plot_map(nan)
    assert not [a for a in fig.axes if a.get_label() == "<colorbar>"]
    for ax in map_axes(fig):
        assert [t.get_text() for t in ax.texts] == [NO_FEASIBLE]
        assert not ax.get_lines() and not ax.collections  # no min marker, no contours
        assert ax.get_xlim() == (0.0, 2.0)  # the map's own coordinates, not 0..1


def test_titles_name_variant_law_and_overrides(robot, case1):
    title = plot_map(case1).get_suptitle()
    assert "par4 (variant default)" in title and "trapezoidal law, operational space" in title
    assert "L = 0.15 m, T = 0.15 s" in title
    heavy = energy_map(robot.with_overrides(m_p=2.0), TASK, d=0.3, phi=0.0, theta=np.linspace(0, 3, 3),
                       z=np.linspace(-0.8, -1.0, 3))  # fmt: skip
    assert "par4 (variant default, m_p = 2.0)" in plot_map(heavy).get_suptitle()


@pytest.fixture(scope="module")
def scara_line(scara):
    """A map over d alone (theta, phi, z held): d = 0.3 .. 0.6 m reachable, 0 .. 0.2 and 0.7, 0.8 m not."""
    return energy_map(scara, SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=10),
                      d=np.linspace(0.0, 0.8, 9), phi=0.0, theta=1.0, z=-0.1)  # fmt: skip


def hatched_spans(ax) -> list[tuple[float, float]]:
    """(left, right) of the hatched patches of ``ax``."""
    return sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches if p.get_hatch())


def test_one_swept_dimension_is_a_line(scara_line):
    """A d sweep: the energy over d with gaps where infeasible, hatched, and the 2-D map's markers and title."""
    feasible = scara_line.feasible.values.copy()
    feasible[4] = False  # finite energy, flagged infeasible: a gap inside the line too
    ds = scara_line.assign(feasible=("d", feasible))
    np.testing.assert_array_equal(ds.feasible, [False] * 3 + [True, False, True, True] + [False] * 2)
    fig = plot_map(ds, mark_max=True)
    (ax,) = map_axes(fig)
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() not in ("min", "max")]
    energy = ds.energy.where(ds.feasible)
    np.testing.assert_array_equal(line.get_xdata(), ds.d.values)
    np.testing.assert_array_equal(line.get_ydata(), energy.values)  # NaN where infeasible
    for which in ("min", "max"):
        at = int(getattr(energy, f"arg{which}")("d"))
        m = marker(ax, which)
        assert (m.get_xdata()[0], m.get_ydata()[0]) == pytest.approx((ds.d[at].item(), energy[at].item()))
    cross = marker(ax, "min")
    assert (cross.get_marker(), cross.get_color(), cross.get_clip_on()) == ("x", "red", False)
    np.testing.assert_allclose(hatched_spans(ax), [(0.0, 0.3), (0.3, 0.5), (0.6, 0.8)])  # between feasible points
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("d [m]", "energy [J]")
    assert not [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert legend_texts(fig) == ["min", "max", "infeasible"]
    title = fig.get_suptitle()
    assert "scara (variant default): energy, φ = 0 rad, θ = 1 rad, z = -0.1 m" in title and "poly3 law" in title


def test_line_into_given_ax_and_unfit_axes(scara_line):
    """``ax`` takes the line; y and a panel need a second swept dimension, named when missing."""
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_map(scara_line, x="d", ax=ax, title="mine") is fig
    assert ax.get_title() == "mine" and ax.get_xlabel() == "d [m]"
    assert marker(ax, "min").get_xdata()[0] == pytest.approx(scara_line.d[int(scara_line.energy.argmin("d"))].item())
    with pytest.raises(InputError, match="y='d' needs a second swept dimension"):
        plot_map(scara_line, y="d")
    with pytest.raises(InputError, match="panel='d' leaves no dimension"):
        plot_map(scara_line, panel="d")
    with pytest.raises(InputError, match="'theta' is not a dimension"):
        plot_map(scara_line, x="theta")


def test_all_infeasible_line_says_so(scara_line):
    """Without a feasible placement the line is one hatched gap over the whole sweep, without markers."""
    fig = plot_map(scara_line.assign(energy=scara_line.energy * np.nan), mark_max=True)
    (ax,) = map_axes(fig)
    assert [t.get_text() for t in ax.texts] == [NO_FEASIBLE]
    assert [ln.get_label() for ln in ax.get_lines() if ln.get_label() in ("min", "max")] == []
    np.testing.assert_allclose(hatched_spans(ax), [(0.0, 0.8)])
    assert ax.get_xlim()[0] <= 0.0 and ax.get_xlim()[1] >= 0.8  # the map's own coordinates, not 0..1


def test_line_panels(scara_line):
    two = scara_line.drop_vars("phi").expand_dims(phi=[0.0, 0.6])
    axes = map_axes(plot_map(two, panel="phi"))
    assert [a.get_title() for a in axes] == ["(a) φ = 0", "(b) φ = 0.6"]
    lowest = scara_line.d[int(scara_line.energy.argmin("d"))].item()
    assert [marker(a, "min").get_xdata()[0] for a in axes] == pytest.approx([lowest, lowest])


def test_map_of_one_placement_has_nothing_to_plot(scara_line):
    with pytest.raises(InputError, match="a map of one placement has nothing to plot"):
        plot_map(scara_line.isel(d=2))


def test_plot_trajectory(robot, tmp_path):
    res = simulate(robot, TASK, d=0.325, phi=0.0, theta=np.pi / 3, z=-1.0)
    fig = plot_trajectory(res, robot, task=TASK)
    assert len(fig.axes) == 9
    assert f"{res.energy:#.3g} J" in fig.get_suptitle() and "par4 (variant default)" in fig.get_suptitle()
    assert "trapezoidal law, operational space" in fig.get_suptitle()
    tau_ax = fig.axes[2]
    np.testing.assert_allclose(tau_ax.get_lines()[0].get_ydata(), res.tau[:, 0])
    assert [ln.get_label() for ln in tau_ax.get_lines()[:4]] == list(robot.joint_names)
    assert (fig.axes[1].get_ylabel(), tau_ax.get_ylabel()) == ("q [rad]", "τ [N m]")
    assert save_figure(fig, tmp_path / "traj.png").stat().st_size > 0
    # the joints' legend beside the panels, not over a curve (it hid UR5 and Panda curves)
    assert legend_texts(fig) == list(robot.joint_names)
    assert [ax.get_legend() is not None for ax in fig.axes] == [True] + [False] * 8
    legend_box = fig.legends[0].get_window_extent()
    assert all(legend_box.x0 >= ax.get_window_extent().x1 for ax in fig.axes)


def test_prismatic_joint_in_m_and_n(scara):
    """The SCARA's quill q3 is prismatic: its position in m, speed in m/s, force in N."""
    res = simulate(scara, SCARA_TASK, d=0.6, phi=0.0, theta=1.8, z=-0.1)
    fig = plot_trajectory(res, scara)
    q, qd, qdd, tau = (fig.axes[i].get_ylabel() for i in (1, 4, 7, 2))
    assert q == "q [rad; m for q3]" and qd == "q̇ [rad/s; m/s for q3]" and qdd == "q̈ [rad/s²; m/s² for q3]"
    assert tau == "τ [N m; N for q3]"
    assert plot_trajectory(res).axes[1].get_ylabel() == "q"  # no robot: units unknown, none shown


def arrows(ax):
    return [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None]


def same_colour(rgba, colour: str) -> bool:
    return to_rgba(colour) == pytest.approx(tuple(rgba))


def legend_texts(fig: Figure) -> list[str]:
    (legend,) = fig.legends
    return [t.get_text() for t in legend.get_texts()]


def test_orientation_arrows_mark_the_printed_minimum(scara, scara_map):
    """SCARA paper Fig. 7: one arrow per distance plus the map's minimum, exactly what `map` prints."""
    ds = scara_map
    fig = plot_optimal_orientations(ds, scara, n_arrows=4)
    ax = fig.axes[0]
    rows = [ds.energy.sel(d=d, method="nearest") for d in np.linspace(0.3, 0.7, 4)]
    feasible_rows = sum(bool(np.isfinite(r.values).any()) for r in rows)
    assert feasible_rows >= 3 and len(arrows(ax)) == feasible_rows + 1  # one per distance + the minimum
    best = extrema(ds)[0]
    assert not any(np.isclose(float(r.d), best["d_min"]) for r in rows)  # not on a sampled row
    (blue,) = [a for a in arrows(ax) if same_colour(a.arrow_patch.get_edgecolor(), "C0")]
    A, B = segment_endpoints(best["d_min"], 0.0, best["theta_min"], -0.1, SCARA_TASK.L)
    np.testing.assert_allclose([blue.xyann, blue.xy], [A[0, :2], B[0, :2]])  # from start to end
    title = ax.get_title()
    assert f"θ = {best['theta_min']:.3f} rad, d = {best['d_min']:.3f} m, E = {best['E_min']:.4g} J" in title
    assert "scara (variant default)" in title and "poly3 law, operational space" in title
    assert legend_texts(fig) == ["minimum-energy θ at each d", "minimum of the map", "workspace limits",
                                 "base axis"]  # fmt: skip


def test_orientation_figure_without_feasible_placement(scara, scara_map):
    fig = plot_optimal_orientations(scara_map.assign(energy=scara_map.energy * np.nan), scara)
    assert not arrows(fig.axes[0]) and NO_FEASIBLE in fig.axes[0].get_title()
    assert [t.get_text() for t in fig.axes[0].texts] == [NO_FEASIBLE]


def test_inertia_ellipses_legend_and_stated_scale(scara, tmp_path):
    """SCARA paper Fig. 9: one ellipse per path sample, drawn at the scale the title states."""
    where = {"d": 0.6, "phi": 0.0, "theta": 1.8, "z": -0.1}
    fig = plot_inertia_ellipses(scara, SCARA_TASK, {"one": where, "two": {**where, "theta": 0.5}}, n_points=7)
    ellipses = [ln for ln in fig.axes[0].lines if len(ln.get_xdata()) == 100]
    assert len(ellipses) == 7
    title = fig.get_suptitle()
    assert "scara (variant default)" in title and "poly3 law" in title
    scale = float(title.split("drawn at ")[1].split(" m per kg")[0])  # [m kg^1/2]
    A, B = SCARA_TASK.endpoints(0.6, 0.0, 1.8, -0.1)
    G, _ = scara.task_inertia(A[:, None, :])
    a, _, _ = ellipse_axes(G[0, 0, 0, 0], G[0, 0, 0, 1], G[0, 0, 1, 1])
    first = np.hypot(ellipses[0].get_xdata() - A[0, 0], ellipses[0].get_ydata() - A[0, 1])
    assert first.max() == pytest.approx(scale * a, rel=2e-3)  # semi-major axis on paper = stated scale x a
    assert legend_texts(fig) == ["workspace limits", "base axis", "path samples P", "inertia ellipse vᵀGv = 1",
                                 "P → E along the motion, |P − E| = 1/LEI"]  # fmt: skip
    save_figure(fig, tmp_path / "e.png")
    assert (tmp_path / "e.png").stat().st_size > 1000


def test_plot_optimum_legend_markers_and_held_values(robot):
    fixed = {"phi": 0.0, "z": -0.8}
    near = [{"d": 0.30, "theta": 1.0, "energy": 10.0}, {"d": 0.31, "theta": 1.1, "energy": 10.1}]
    res = OptimumResult(optimum={**fixed, "d": 0.3, "theta": 1.0}, energy=10.0, measure="energy",
                        objective="energy", evaluations=100, tolerance=0.02, near_optimal=near,
                        region={"d": (0.3, 0.31), "theta": (1.0, 1.1)}, seed=0,
                        bounds={"d": (0.0, 0.65), "theta": (0.0, np.pi)})  # fmt: skip
    fig = plot_optimum(robot, TASK, res, points=8)
    ax = fig.axes[0]
    assert ax.get_legend() is None  # the only legend is the figure's, below the axes
    texts = legend_texts(fig)
    assert sum(t.split(",")[0] == "min" for t in texts) == 1 and "optimum" in texts and "within 2 % (2)" in texts
    fig.draw_without_rendering()
    assert fig.legends[0].get_window_extent().y1 < ax.get_window_extent().y0
    star, cross = marker(ax, "optimum"), marker(ax, "min")
    contours = max(c.get_zorder() for c in ax.collections)
    assert contours < star.get_zorder() < cross.get_zorder()  # the cross shows over the star
    assert star.get_markeredgecolor() == "k" and star.get_markerfacecolor() != cross.get_color()
    assert star.get_clip_on() is False and star.get_markersize() > cross.get_markersize()
    assert "held: φ = 0 rad (fixed), z = -0.8 m (fixed)" in fig.get_suptitle()
    assert "par4 (variant default)" in fig.get_suptitle()


def test_pareto_title_names_variant_without_a_single_T():
    T = np.array([0.1, 0.2])
    ds = xr.Dataset({"energy": ("T", [3.0, 2.0]), "accel_fraction": ("T", [0.3, 0.35])}, coords={"T": T},
                    attrs={"robot": "par4", "variant": "paper", "law": "trapezoidal", "space": "joint",
                           "L": 0.15, "T": 0.15})  # fmt: skip
    title = plot_pareto(ds).get_suptitle()
    assert title == "par4 (variant paper): Pareto front\ntrapezoidal law, joint space, L = 0.15 m"


@pytest.mark.parametrize("free_accel", [1, 0])
def test_pareto_shows_the_acceleration_fraction_only_where_optimised(free_accel):
    """A front that did not optimise t1/T (--no-free-accel, or a poly law, which has none) has one
    panel: an empty second axes stood beside a poly law's front, and a fixed 1/3 was drawn as the
    "optimal" fraction, until 2026-12-25."""
    T = np.array([0.1, 0.2])
    ds = xr.Dataset({"energy": ("T", [3.0, 2.0]), "accel_fraction": ("T", [0.3, 0.35])}, coords={"T": T},
                    attrs={"robot": "par4", "law": "trapezoidal", "free_accel": free_accel})  # fmt: skip
    poly = ds.drop_vars("accel_fraction").assign_attrs(law="poly3", free_accel=0)
    for front, panels in ((ds, 1 + free_accel), (poly, 1)):
        axes = plot_pareto(front).axes
        assert len(axes) == panels and axes[0].get_title() == "energy against execution time"
        assert all(ax.lines for ax in axes)


def test_provenance_text():
    text = provenance_text(PROVENANCE)
    assert text.startswith("taskenergy 0.x · robot=scara · variant=default · overrides={} · law=poly3")
    assert "T=0.5 · L=0.2 · accel_fraction=0.333 · samples=200 · direction=A->B" in text
    assert "version" not in text
    assert provenance_text({"robot": "par4"}) == f"taskenergy {__version__} · robot=par4"


def test_footer_below_everything_and_removed(case1):
    fig = plot_map(case1, mark_max=True)
    size = tuple(fig.get_size_inches())
    long = provenance_text(PROVENANCE) * 3  # wraps
    with _footer(fig, long) as footer:
        fig.draw_without_rendering()
        box = footer.get_window_extent()
        assert footer.get_text().count("\n") >= 2 and footer.get_color() == "0.45"
        above = [a.get_tightbbox() for a in fig.axes] + [leg.get_window_extent() for leg in fig.legends]
        assert box.y1 < min(b.y0 for b in above)  # under the axes labels and the legend
        assert box.x1 < fig.bbox.x1  # wrapped to the figure's width
    assert footer not in fig.texts and tuple(fig.get_size_inches()) == size
    assert fig.get_layout_engine().__class__.__name__ == "ConstrainedLayoutEngine"
    assert fig.legends[0].get_bbox_to_anchor() is fig.bbox


def test_footer_lines_break_after_separators():
    fig = Figure(figsize=(4, 3), layout="constrained")
    fig.subplots()
    for k in range(12):  # breaks falling at every place of an item
        text = provenance_text({"note": "x" * k, **PROVENANCE, "direction": "P_A -> P_B"})
        with _footer(fig, text) as footer:
            lines = footer.get_text().split("\n")
        assert " ".join(lines) == text and len(lines) > 1  # all of it, in order
        assert not any(line.startswith("·") for line in lines)
    items = text.split(" · ")  # no item split across lines (it split "P_A -> P_B", 2026-12-25)
    for width in range(max(map(len, items)) + 2, 80):
        lines = _wrap_items(text, width)
        assert [item for line in lines for item in line.removesuffix(" ·").split(" · ")] == items
        assert max(map(len, lines)) <= width


@pytest.mark.parametrize("suffix", ["png", "svg", "pdf"])
def test_save_figure_provenance_footer_and_metadata(case1, tmp_path, suffix):
    fig = plot_map(case1)
    plain = save_figure(fig, tmp_path / f"plain.{suffix}", dpi=100)
    path = save_figure(fig, tmp_path / f"map.{suffix}", PROVENANCE, dpi=100)
    text = provenance_text(PROVENANCE)
    if suffix == "png":
        with Image.open(path) as img, Image.open(plain) as ref:
            assert img.info["Description"] == text
            width, height = img.size
            assert height > ref.size[1] and width <= ref.size[0] * 1.02  # footer added below, not beside
    elif suffix == "svg":
        assert f"<dc:description>{escape(text)}</dc:description>" in path.read_text()
        assert "variant=default" not in plain.read_text()
    else:  # PDF strings: UTF-16 with a byte-order mark
        assert b"/Subject (\xfe\xff" + text.encode("utf-16-be") + b")" in path.read_bytes()


def test_a_power_in_a_unit_is_a_superscript():
    """The TEI's colourbar read "TEI [kg^0.5]", caret and all, until 2026-12-25."""
    assert _label("TEI", "kg^0.5") == "TEI [kg$^{0.5}$]" and _label("x", "m/s^2") == "x [m/s$^{2}$]"
    assert _label("energy", "J") == "energy [J]" and _label("phi", None) == "φ"


@pytest.mark.parametrize("centre, label", [(0.25, "min"), (0.7, "min, on the grid's edge")])
def test_an_extremum_on_the_grid_edge_says_so(centre, label):
    """A minimum on the last d of its range is labelled so (the range, not the robot, may set it)."""
    d, theta = np.linspace(0.0, 0.5, 11), np.linspace(0.0, 3.0, 7)
    energy = (d[:, None] - centre) ** 2 + (theta[None, :] - 1.5) ** 2 + 1.0
    ds = xr.Dataset({"energy": (("d", "theta"), energy, {"units": "J"})},
                    coords={"d": ("d", d, {"units": "m"}), "theta": ("theta", theta, {"units": "rad"})})  # fmt: skip
    assert legend_texts(plot_map(ds)) == [label]
