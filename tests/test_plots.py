"""Smoke tests of the figures on a tiny map computed with the real Par4 model."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from taskenergy import get_robot
from taskenergy.errors import InputError
from taskenergy.plots import plot_map, plot_trajectory, save_figure
from taskenergy.sweep import energy_map, simulate
from taskenergy.tasks import SegmentTask

TASK = SegmentTask(n_samples=20)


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


def map_axes(fig: Figure):
    """The map panels: every axes except the colourbar."""
    return [a for a in fig.axes if a.get_label() != "<colorbar>"]


def marker(ax, label: str):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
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


def test_plot_trajectory(robot, tmp_path):
    res = simulate(robot, TASK, d=0.325, phi=0.0, theta=np.pi / 3, z=-1.0)
    fig = plot_trajectory(res, robot.joint_names)
    assert len(fig.axes) == 9
    assert f"{res.energy:.3g} J" in fig.get_suptitle()
    tau_ax = fig.axes[2]
    np.testing.assert_allclose(tau_ax.get_lines()[0].get_ydata(), res.tau[:, 0])
    assert save_figure(fig, tmp_path / "traj.png").stat().st_size > 0


def test_orientation_arrows_and_inertia_ellipses(tmp_path):
    """SCARA paper Figs. 7 and 9: one arrow per distance plus the best; one ellipse per path sample."""
    from taskenergy.motion import MotionLaw
    from taskenergy.plots import plot_inertia_ellipses, plot_optimal_orientations

    robot = get_robot("scara")
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=30)
    ds = energy_map(robot, task, d=np.linspace(0.3, 0.7, 9), phi=0.0, theta=np.linspace(0, np.pi, 13), z=-0.1)
    fig = plot_optimal_orientations(ds, robot, n_arrows=5)
    arrows = [t for t in fig.axes[0].texts if getattr(t, "arrow_patch", None) is not None]
    rows = [ds.energy.sel(d=d, method="nearest") for d in np.linspace(0.3, 0.7, 5)]
    feasible_rows = sum(bool(np.isfinite(r.values).any()) for r in rows)
    assert feasible_rows >= 3 and len(arrows) == feasible_rows + 1  # one per distance + the best
    best = ds.energy.where(ds.energy == ds.energy.min(), drop=True)
    assert f"{float(best.theta.values.ravel()[0]):.3f}" in fig.axes[0].get_title()
    where = {"d": 0.6, "phi": 0.0, "theta": 1.8, "z": -0.1}
    fig2 = plot_inertia_ellipses(robot, task, {"one": where}, n_points=7)
    ellipses = [ln for ln in fig2.axes[0].lines if len(ln.get_xdata()) == 100]
    assert len(ellipses) == 7
    save_figure(fig2, tmp_path / "e.png")
    assert (tmp_path / "e.png").stat().st_size > 1000
