"""Motion law (Par4 paper, Section 4) and task placement (Eq. 21)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from taskenergy.motion import MIN_FRACTION, MotionLaw, sample_laws, trapezoidal_profile
from taskenergy.tasks import SegmentTask, segment_endpoints


@pytest.mark.parametrize("fractions", [(1 / 3, 1 / 3), (0.2, 0.5), (0.5, 0.5), (0.1, 0.1)])
def test_trapezoidal_profile_is_a_rest_to_rest_law(fractions):
    """s: 0 -> 1, sd continuous, sd = ds/dt, sdd = dsd/dt inside the phases, cruise
    speed 1 / (T - (t1 + t3)/2), accelerations v/t1 and -v/t3."""
    T = 0.15
    law = MotionLaw(T=T, accel_fraction=fractions[0], decel_fraction=fractions[1])
    t1, t3 = fractions[0] * T, fractions[1] * T
    s, sd, sdd = law.profile(np.array([0.0, T]))
    np.testing.assert_allclose(s, [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(sd, [0.0, 0.0], atol=1e-12)
    # derivatives inside each phase (central differences, exact for quadratics)
    v = 1.0 / (T - 0.5 * (t1 + t3))
    h = 1e-6
    for tm, acc in [(0.5 * t1, v / t1), (T - 0.5 * t3, -v / t3)] + ([(0.5 * (t1 + T - t3), 0.0)] if t1 + t3 < T else []):
        s3, sd3, sdd3 = law.profile(np.array([tm - h, tm, tm + h]))
        assert (s3[2] - s3[0]) / (2 * h) == pytest.approx(sd3[1], rel=1e-8, abs=1e-8)
        assert (sd3[2] - sd3[0]) / (2 * h) == pytest.approx(sdd3[1], rel=1e-7, abs=1e-6)
        assert sdd3[1] == pytest.approx(acc, rel=1e-12, abs=1e-12)
    # sd continuous across the boundaries, peak = cruise speed
    tb = np.array([t1, T - t3])
    lo, hi = law.profile(tb - 1e-9)[1], law.profile(tb + 1e-9)[1]
    np.testing.assert_allclose(lo, hi, rtol=1e-6)
    s_all, sd_all, _ = law.profile(np.linspace(0, T, 2001))
    assert sd_all.max() == pytest.approx(v, rel=1e-12)
    assert np.all(np.diff(s_all) >= 0)
    # the speed integrates to the displacement
    assert np.trapezoid(sd_all, dx=T / 2000) == pytest.approx(1.0, rel=1e-6)


def test_paper_law_values():
    """T = 0.15 s, t1 = t3 = T/3: cruise at 1.5 L/T, acceleration 1.5 / t1 / T."""
    law = MotionLaw()
    assert law.T == 0.15 and law.accel_fraction == pytest.approx(1 / 3)
    _, sd, sdd = trapezoidal_profile(np.array([0.02, 0.075]), 0.15, 0.05, 0.05)
    assert sd[1] == pytest.approx(10.0)  # 1/(0.15 - 0.05) [1/s]
    assert sdd[0] == pytest.approx(200.0)  # 10 / 0.05 [1/s^2]


def test_segment_endpoints_geometry():
    """Eq. 21: |B - A| = L, midpoint C at distance d and angle phi, direction at
    angle theta from OC, same height z."""
    rng = np.random.default_rng(5)
    n, L = 50, 0.2
    d, phi, theta, z = rng.uniform(0.01, 0.6, n), rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-1.2, -0.7, n)
    A, B = segment_endpoints(d, phi, theta, z, L)
    assert A.shape == B.shape == (n, 3)
    np.testing.assert_allclose(np.linalg.norm(B - A, axis=-1), L, rtol=1e-12)
    C = 0.5 * (A + B)
    np.testing.assert_allclose(np.hypot(C[:, 0], C[:, 1]), d, rtol=1e-12)
    np.testing.assert_allclose(np.arctan2(C[:, 1], C[:, 0]), np.angle(np.exp(1j * phi)), atol=1e-12)
    np.testing.assert_allclose(A[:, 2], z)
    np.testing.assert_allclose(B[:, 2], z)
    u = (B - A)[:, :2] / L
    oc = C[:, :2] / d[:, None]
    cos_t = np.sum(u * oc, -1)
    sin_t = oc[:, 0] * u[:, 1] - oc[:, 1] * u[:, 0]
    np.testing.assert_allclose(cos_t, np.cos(theta), atol=1e-12)
    np.testing.assert_allclose(sin_t, np.sin(theta), atol=1e-12)


def test_operational_trajectory_is_the_straight_line(law):
    task = SegmentTask(L=0.15, law=law, n_samples=31)
    A = np.array([[0.1, 0.0, -0.9]])
    B = np.array([[0.1, 0.15, -0.9]])
    p, pd, pdd = task.operational_trajectory(A, B)
    assert p.shape == pd.shape == pdd.shape == (1, 31, 3)
    np.testing.assert_allclose(p[0, 0], A[0])
    np.testing.assert_allclose(p[0, -1], B[0], atol=1e-15)
    # on the line, velocity and acceleration along it
    rel = p[0] - A[0]
    np.testing.assert_allclose(np.cross(rel, B[0] - A[0]), 0, atol=1e-15)
    np.testing.assert_allclose(np.cross(pd[0], B[0] - A[0]), 0, atol=1e-15)
    np.testing.assert_allclose(np.cross(pdd[0], B[0] - A[0]), 0, atol=1e-12)
    t = task.time_grid()
    assert t[0] == 0 and t[-1] == pytest.approx(law.T) and len(t) == 31


#: A reachable placement (d, phi, theta, z) per robot.
REST_PLACEMENTS = {"par4": dict(d=0.3, phi=0.4, theta=1.0, z=-0.9), "scara": dict(d=0.5, phi=0.0, theta=1.0, z=-0.1)}


@pytest.mark.parametrize("robot_name", ["par4", "scara"])
@pytest.mark.parametrize("space", ["operational", "joint"])
@pytest.mark.parametrize("kind", ["trapezoidal", "poly3", "poly5"])
def test_every_law_is_rest_to_rest_on_the_end_points(robot_name, space, kind):
    """Every law, planned in either space, starts at A and ends at B of Eq. 21 with zero
    joint speed and tool speed at both ends (the executed path, from the pipeline's histories)."""
    import taskenergy
    from taskenergy.sweep import simulate

    robot = taskenergy.get_robot(robot_name)
    law = MotionLaw(kind=kind, T=0.15 if robot_name == "par4" else 0.8)
    task = SegmentTask(L=0.15, law=law, n_samples=60, space=space)
    pl = REST_PLACEMENTS[robot_name]
    res = simulate(robot, task, **pl)
    assert res.feasible
    A, B = segment_endpoints(pl["d"], pl["phi"], pl["theta"], pl["z"], 0.15)
    np.testing.assert_allclose(res.p[0], A.ravel(), atol=1e-9)
    np.testing.assert_allclose(res.p[-1], B.ravel(), atol=1e-9)
    np.testing.assert_allclose(res.qd[[0, -1]], 0.0, atol=1e-12)
    if space == "operational":
        np.testing.assert_allclose(res.pd[[0, -1]], 0.0, atol=1e-12)
    else:  # pd, pdd from finite differences of p: finite everywhere, small at the ends
        assert np.all(np.isfinite(res.pd)) and np.all(np.isfinite(res.pdd))
        assert np.abs(res.pd[[0, -1]]).max() < 0.05 * np.abs(res.pd).max()



@pytest.mark.parametrize(
    "axes",
    [
        dict(d=np.linspace(0.1, 0.6, 7), phi=np.linspace(-3, 3, 5), theta=np.linspace(0, np.pi, 9), z=np.linspace(-1.1, -0.7, 3)),
        dict(d=np.linspace(0.1, 0.6, 7), phi=0.314, theta=np.linspace(0, np.pi, 9), z=-0.8),
        dict(d=0.0, phi=0.0, theta=np.linspace(0, np.pi, 9), z=np.linspace(-1.2, -0.7, 4)),
        dict(d=np.linspace(0.1, 0.6, 7), phi=np.linspace(-3, 3, 5), theta=1.0, z=-0.8),
    ],
)
def test_a_grid_gives_the_end_points_of_its_placements(axes):
    """Eq. 21's angles gathered from the grid's axes (what a map uses) are the bits of those
    computed placement by placement, for any subset of the points."""
    from taskenergy.sweep import Grid

    grid = Grid.build(**axes)
    flat = np.random.default_rng(2).permutation(grid.size)[: grid.size // 2 + 1]
    where = grid.at(flat)
    task = SegmentTask(L=0.2)
    for ours, direct in zip(task.endpoints(*where, grid.trig_at(flat)), task.endpoints(*where)):
        assert np.array_equal(ours, direct)
    assert all(np.array_equal(a, b) for a, b in zip(grid.trig(0, grid.size), grid.trig_at(np.arange(grid.size))))

def test_a_law_hands_out_fresh_samples():
    """The samples of a law and count are computed once and kept: what one caller changes in its
    arrays must not reach the next caller."""
    law = MotionLaw(kind="trapezoidal", T=0.2)
    n = law.embedded_samples(40)
    first, w2 = law.sample(n), law.coarse_weights(n)
    for arr in (*first, w2):
        arr[:] = np.nan
    again = law.sample(n)
    assert np.all(np.isfinite(np.concatenate(again))) and np.isfinite(law.coarse_weights(n)).all()
    assert again.t[0] == 0.0 and again.t[-1] == pytest.approx(0.2) and again.s[-1] == pytest.approx(1.0)


FRACTIONS = st.floats(math.log10(MIN_FRACTION), math.log10(0.5)).map(lambda x: 10.0**x)


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["trapezoidal", "poly3", "poly5"]),
    timings=st.lists(st.tuples(st.floats(-3.0, 3.0), FRACTIONS, FRACTIONS), min_size=1, max_size=6),
    extra=st.integers(0, 300),
)
@example(kind="trapezoidal", timings=[(-0.8, 0.4, 0.4)], extra=0)
def test_many_laws_sample_as_each_law_alone(kind, timings, extra):
    """From the fewest samples a law asks for (3 a phase) up, every phase gets at least 3 nodes,
    the counts add up to the samples asked for, and each phase's grid is numpy's own
    linspace, the profile's values on it and, for the acceleration, just inside the phase; a
    batch of laws (for a population of candidates) gives each law its own row, bit for bit.
    (A 0.4 / 0.4 law at 9 samples was refused, "need at least 9".)"""
    laws = [MotionLaw(kind=kind, T=10.0**lg, accel_fraction=a, decel_fraction=d) for lg, a, d in timings]
    n = max(law.min_samples() for law in laws) + extra
    batch = sample_laws(laws, n)
    for i, law in enumerate(laws):
        counts = law._counts(n)
        assert min(counts) >= 3 and sum(counts) == n
        t = np.concatenate([np.linspace(a, b, m) for (a, b), m in zip(law.phases(), counts)])
        inside = np.concatenate([np.clip(np.linspace(a, b, m), a + 1e-9 * (b - a), b - 1e-9 * (b - a))
                                 for (a, b), m in zip(law.phases(), counts)])  # fmt: skip
        s, sd, _ = law.profile(t)
        alone = law.sample(n)
        for ours, reference in zip(alone[:4], (t, s, sd, law.profile(inside)[2])):
            assert ours.tobytes() == reference.tobytes()
        assert alone.w.sum() == pytest.approx(law.T, rel=1e-12)
        assert all(row[i].tobytes() == x.tobytes() for row, x in zip(batch, alone))


def test_a_short_phase_keeps_its_samples_few_and_its_move_at_rest():
    """A trapezoidal law with a phase of 1e-4 T gets an even number of steps in every phase at
    about the count asked for (three nodes in the short phase), and the move still starts and
    ends at rest; a phase below MIN_FRACTION is refused, naming the field, rather than dropped
    (which would start the move at cruise speed)."""
    from taskenergy.errors import InputError

    law = MotionLaw(kind="trapezoidal", T=0.15, accel_fraction=1e-4, decel_fraction=0.3)
    n = law.embedded_samples(95)
    assert n <= 100
    t, s, sd, _, _ = law.sample(n)
    assert s[0] == 0.0 and sd[0] == 0.0 and s[-1] == pytest.approx(1.0) and abs(sd[-1]) < 1e-9
    assert t[2] == pytest.approx(1e-4 * 0.15) and t[3] == t[2] > t[1] > 0.0  # 3 nodes; the boundary twice
    for name in ("accel_fraction", "decel_fraction"):
        with pytest.raises(InputError, match=f"motion.{name}"):
            MotionLaw(kind="trapezoidal", **{name: MIN_FRACTION / 2})


@settings(max_examples=40, deadline=None)
@given(
    robot_name=st.sampled_from(["par4", "scara"]),
    space=st.sampled_from(["operational", "joint"]),
    kind=st.sampled_from(["trapezoidal", "poly3", "poly5"]),
    log_T=st.floats(-3.0, 3.0),
    accel=st.floats(math.log10(MIN_FRACTION), math.log10(0.45)).map(lambda x: 10.0**x),
    decel=st.floats(math.log10(MIN_FRACTION), math.log10(0.45)).map(lambda x: 10.0**x),
)
@example(robot_name="par4", space="operational", kind="trapezoidal", log_T=-0.8, accel=MIN_FRACTION, decel=MIN_FRACTION)
def test_any_valid_law_moves_rest_to_rest(robot_name, space, kind, log_T, accel, decel):
    """For any law the models accept (T from 1 ms to 1000 s, phases down to MIN_FRACTION of T)
    the drives' work on the kinetic energy sums to zero over the move, as from rest to rest it
    must: |kinetic| <= 1e-4 of the largest energy term at 201 samples (at most 1.6e-5 measured).
    A phase dropped from the law would start the move at cruise speed: the term is then of the
    order of the others."""
    from taskenergy.robots import get_robot
    from taskenergy.sweep import simulate

    law = MotionLaw(kind=kind, T=10.0**log_T, accel_fraction=accel, decel_fraction=decel)
    task = SegmentTask(L=0.1, law=law, n_samples=201, space=space)
    res = simulate(get_robot(robot_name), task, **REST_PLACEMENTS[robot_name])
    assert res.feasible
    scale = max(abs(v) for v in res.breakdown.values())
    assert abs(res.breakdown["kinetic"]) <= 1e-4 * scale, res.breakdown


def test_a_maps_coordinates_are_xarrays_own():
    """The map's coordinates with their indexes made by hand (sweep.indexed_coordinates) give the
    Dataset that xarray makes from the same tuples: values, attributes, indexes, selection."""
    import xarray as xr

    from taskenergy.sweep import Grid, indexed_coordinates

    grid = Grid.build(d=np.linspace(0.1, 0.7, 5), phi=np.linspace(0, 1, 3), theta=np.linspace(0, np.pi, 4), z=-0.1)
    coords = grid.coords() | {"motor": ("motor", ["theta1", "theta2", "q3"])}
    data = {"energy": (grid.dims, np.arange(grid.size, dtype=float).reshape(grid.shape), {"units": "J"})}
    ours = xr.Dataset(data, coords=indexed_coordinates(coords))
    theirs = xr.Dataset(data, coords=coords)
    assert ours.identical(theirs) and list(ours.indexes) == list(theirs.indexes)
    assert ours.energy.sel(d=0.4, theta=np.pi, phi=0.5).item() == theirs.energy.sel(d=0.4, theta=np.pi, phi=0.5).item()
