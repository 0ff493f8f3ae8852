"""Local and Trajectory Energy Indexes (SCARA paper, Eqs. 1-11)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from taskenergy import get_robot
from taskenergy.indexes import ellipse_axes, lei_ellipse, lei_square, trajectory_energy_index
from taskenergy.motion import MotionLaw
from taskenergy.sweep import energy_map
from taskenergy.tasks import SegmentTask


def _random_G(rng):
    A = rng.normal(size=(2, 2))
    return A @ A.T + 0.1 * np.eye(2)


def _ellipse_point(G, u):
    """E on the ellipse v^T G v = 1 along the unit direction u, by bisection on the ray."""
    lo, hi = 0.0, 1e3
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mid * mid * (u @ G @ u) < 1.0 else (lo, mid)
    return lo * u


@pytest.mark.parametrize("seed", range(5))
def test_eq11_equals_the_direct_distance_and_the_quadratic_form(seed):
    rng = np.random.default_rng(seed)
    G = _random_G(rng)
    a, b, phi = ellipse_axes(G[0, 0], G[0, 1], G[1, 1])
    lam = np.linalg.eigvalsh(G)
    assert a == pytest.approx(1 / np.sqrt(lam[0])) and b == pytest.approx(1 / np.sqrt(lam[1]))
    for theta in rng.uniform(-np.pi, np.pi, 20):
        u = np.array([np.cos(theta), np.sin(theta)])
        direct = 1.0 / np.linalg.norm(_ellipse_point(G, u))  # Eq. 6: 1 / |P - E|
        assert lei_ellipse(a, b, phi, theta) == pytest.approx(direct, rel=1e-9)  # Eq. 11
        assert np.sqrt(lei_square(G[0, 0], G[0, 1], G[1, 1], u[0], u[1])) == pytest.approx(direct, rel=1e-9)


def test_minimum_lei_is_one_over_a_along_the_major_axis():
    """Fig. 3 of the paper: a = 20, b = 2, phi = pi/6."""
    a, b, phi = 20.0, 2.0, np.pi / 6
    theta = np.linspace(-np.pi / 2, np.pi / 2, 20001)
    lei = np.array([lei_ellipse(a, b, phi, t) for t in theta])
    assert lei.min() == pytest.approx(1 / a, rel=1e-6)  # grid step 1.6e-4 rad
    assert theta[np.argmin(lei)] == pytest.approx(phi, abs=1e-3)
    assert lei.max() == pytest.approx(1 / b, rel=1e-6)
    # the major-axis angle recovered from G
    R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    G = R @ np.diag([1 / a**2, 1 / b**2]) @ R.T
    aa, bb, pp = ellipse_axes(G[0, 0], G[0, 1], G[1, 1])
    assert (aa, bb) == pytest.approx((a, b)) and np.tan(pp) == pytest.approx(np.tan(phi))


@pytest.mark.parametrize("robot_name", ["scara", "par4"])
def test_lei_is_twice_the_kinetic_energy_per_unit_speed(robot_name):
    """LEI^2 = u^T G u = 2 K / |v|^2 for planar motion (Eqs. 2-4), per robot."""
    robot = get_robot(robot_name)
    rng = np.random.default_rng(1)
    z = -0.1 if robot_name == "scara" else -0.9
    r = rng.uniform(0.3, 0.5, 6)
    a = rng.uniform(-np.pi, np.pi, 6)
    p = np.stack([r * np.cos(a), r * np.sin(a), np.full(6, z)], axis=-1)
    v = rng.normal(size=(6, 3))
    v[:, 2] = 0.0
    G, ok = robot.task_inertia(p[:, None, :])
    jt = robot.dynamics_operational(p[:, None, :], v[:, None, :], np.zeros_like(v)[:, None, :])
    assert ok.all() and jt.feasible.all()
    K = robot.kinetic_energy(jt.q[:, 0], jt.qd[:, 0], p, v)
    vv = v[:, :2]
    np.testing.assert_allclose(np.einsum("ni,nij,nj->n", vv, G[:, 0], vv), 2 * K, rtol=1e-9)


@pytest.mark.parametrize("robot_name", ["scara", "par4", "ur5"])
def test_tei_is_the_time_mean_of_the_lei(robot_name):
    """Eq. 7: TEI of a straight move equals the trapezoidal mean of sqrt(u^T G u), u^T G u from the
    robot's G (the SCARA's direction_inertia hook has a closed form of its own, the others
    contract G)."""
    from taskenergy.cases import cases_for

    robot = get_robot(robot_name)
    task = next(iter(cases_for(robot_name).values())).task(n_samples=101)
    task = task.model_copy(update={"law": MotionLaw(kind="poly5", T=0.8), "space": "operational"})
    where = {"scara": (0.5, 0.0, 1.2, -0.1), "par4": (0.2, 0.3, 0.7, -0.85), "ur5": (0.5, 0.0, 1.0, 0.2)}[robot_name]
    A, B = task.endpoints(*(np.array([v]) for v in where))
    tei, ok = trajectory_energy_index(robot, task, A, B)
    t, s, _, _, w = task.law.sample(task.n_samples)
    p = A[:, None, :] + s[None, :, None] * (B - A)[:, None, :]
    G, good = robot.task_inertia(p)
    u = (B - A)[0, :2] / np.linalg.norm((B - A)[0, :2])
    lei = np.sqrt(np.einsum("i,kij,j->k", u, G[0], u))
    assert ok[0] and good[0] and tei[0] == pytest.approx((w @ lei) / t[-1], rel=1e-12)
    square, _ = trajectory_energy_index(robot, task, A, B, lei="square")
    assert square[0] == pytest.approx((w @ lei**2) / t[-1], rel=1e-12)


def test_tei_map_tracks_the_energy_map():
    """The paper's claim on a coarse map: TEI and energy correlate, minima close."""
    robot = get_robot("scara")
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=60)
    ds = energy_map(robot, task, d=np.linspace(0.1, 0.7, 25), phi=0.0, theta=np.linspace(0, np.pi, 25), z=-0.1, tei=True)
    both = np.isfinite(ds.energy.values) & np.isfinite(ds.TEI.values)
    assert both.sum() > 100
    assert np.corrcoef(ds.energy.values[both], ds.TEI.values[both])[0, 1] > 0.8
    assert np.array_equal(np.isfinite(ds.TEI.values), np.isfinite(ds.energy.values))


@pytest.mark.parametrize("grid", [dict(d=np.linspace(0.0, 0.3, 5), z=-0.9), dict(d=0.0, z=np.linspace(-0.8, -1.1, 5))],
                         ids=["d-theta", "z-theta"])
def test_tei_summary_locates_both_minima_on_any_map(grid):
    """Table 2's summary of a map over (d, theta) or, like Par4 Case 3, over (z, theta): the energy
    and TEI minima at their cells, and the energy of the task at the TEI minimum (a map without
    d had no d_min and stopped `map --tei` with a KeyError)."""
    from taskenergy.summary import first_extremum, tei_summary

    task = SegmentTask(L=0.35, law=MotionLaw(kind="trapezoidal", T=0.15), n_samples=20)
    ds = energy_map(get_robot("par4"), task, phi=0.0, theta=np.linspace(0.0, np.pi, 4), tei=True, **grid)
    row = tei_summary(ds)
    swept = list(ds.energy.dims)
    cells = {var: first_extremum(ds[var].values, "min") for var in ("energy", "TEI")}  # ties: the first
    for var, key in (("energy", "min"), ("TEI", "tei")):
        assert {dim: row[f"{dim}_{key}"] for dim in swept} == {d: float(ds[d][i]) for d, i in zip(swept, cells[var])}
    assert row["E_min"] == pytest.approx(np.nanmin(ds.energy.values), rel=1e-12)
    assert row["TEI_min"] == pytest.approx(np.nanmin(ds.TEI.values), rel=1e-12)
    at_tei = ds.energy.values[cells["TEI"]]
    assert row["E_at_tei"] == at_tei and row["excess"] == pytest.approx(100 * (at_tei / row["E_min"] - 1))


def test_tei_summary_of_a_map_out_of_reach_is_nan_and_says_so():
    """Every placement of the map out of reach: the summary is NaN, with no warning (a KeyError
    from selecting the NaN placement stopped `map --tei` and `reproduce scara --grid 2` until
    2026-12-25); one feasible cell has a minimum but no correlation."""
    from taskenergy.summary import tei_summary

    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=20)
    far = energy_map(get_robot("scara"), task, d=np.linspace(2.0, 3.0, 3), phi=0.0, theta=np.linspace(0, 3, 3),
                     z=-0.1, tei=True)  # fmt: skip
    assert far.attrs["n_infeasible"] == 9
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        row = tei_summary(far)
        assert all(np.isnan(v) for v in row.values()), row
        one = far.copy(deep=True)
        for var, value in (("energy", 2.0), ("E_c", 3.0), ("TEI", 1.5)):
            one[var][0, 0] = value
        row = tei_summary(one)
    assert (row["E_min"], row["TEI_min"], row["E_at_tei"], row["E_c_at_min"]) == (2.0, 1.5, 2.0, 3.0)
    assert row["d_min"] == row["d_tei"] == 2.0 and row["excess"] == 0.0 and np.isnan(row["correlation"])


@pytest.mark.parametrize("robot_name", ["scara", "par4", "ur5"])
def test_joint_space_tei_is_the_mean_lei_along_the_forward_kinematics_path(robot_name):
    """Eq. 7 in joint space: the tool path is the forward kinematics of the joint line (the
    robot's tool-path hook), its direction the path's exact tangent (here the forward kinematics
    of q +- 1e-5 (qB - qA), in Python), G from the joint positions."""
    from taskenergy.cases import cases_for

    robot = get_robot(robot_name)
    task = next(iter(cases_for(robot_name).values())).task(n_samples=41)
    task = task.model_copy(update={"space": "joint"})
    where = {"scara": (0.45, 0.0, 1.0, -0.1), "par4": (0.2, 0.3, 0.7, -0.85), "ur5": (0.5, 0.0, 1.0, 0.2)}[robot_name]
    A, B = task.endpoints(*(np.array([v]) for v in where))
    tei, ok = trajectory_energy_index(robot, task, A, B)
    t, s, _, _, w = task.law.sample(task.n_samples)
    qA, qB = robot.inverse_kinematics(A)[0], robot.inverse_kinematics(B)[0]
    q = qA[None, :] + s[:, None] * (qB - qA)[None, :]  # (n_t, n_joints)
    # the tool path as the joint-space dynamics hook gives it (Par4: Newton tracked from sample to
    # sample; its point-by-point forward_kinematics can land in the other assembly mode off the
    # vartheta = 0 poses), equal to the forward kinematics at the end points
    def tool_path(q):
        return robot.dynamics_joint(q[None], np.zeros_like(q)[None], np.zeros_like(q)[None])[1][0]

    p = tool_path(q)
    np.testing.assert_allclose(p[[0, -1]], robot.forward_kinematics(q[[0, -1]]), atol=1e-9)
    h = 1e-5 / np.abs(qB - qA).max()
    d = (tool_path(q + h * (qB - qA)) - tool_path(q - h * (qB - qA)))[:, :2]  # tangent, O(h^2)
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    G, good = robot.task_inertia(p[None], q[None])
    lei = np.sqrt(np.einsum("ki,kij,kj->k", u, G[0], u))
    assert ok[0] and good[0]
    assert tei[0] == pytest.approx((w @ lei) / t[-1], rel=1e-9)
    # central differences along the samples, the earlier tangent, differ by more: the test tells them apart
    c = np.gradient(p[:, :2], axis=0, edge_order=1)
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    lei_c = np.sqrt(np.einsum("ki,kij,kj->k", c, G[0], c))
    assert abs((w @ lei_c) / t[-1] / tei[0] - 1) > 1e-8
