"""Electro-mechanical model and energies (Par4 paper, Sections 3-4, Eqs. 16-21)."""

from __future__ import annotations

import numpy as np
import pytest

from taskenergy.motion import MotionLaw
from taskenergy.pipeline import run_pipeline
from taskenergy.sweep import energy_map, simulate
from taskenergy.tasks import SegmentTask, segment_endpoints

from _physics import MIRROR_X, MIRROR_Y, phase_gauss, straight_move, work_balance

#: A few placements (d, phi, theta, z) inside the workspace of Table 3.
PLACEMENTS = [
    dict(d=0.0, phi=0.0, theta=0.0, z=-0.8),
    dict(d=0.3, phi=0.4, theta=1.0, z=-0.9),
    dict(d=0.5, phi=1.2, theta=2.5, z=-0.8),
    dict(d=0.25, phi=0.0, theta=np.pi / 3, z=-1.0),
]
MODES = ("none", "per_axis", "shared_bus")


def _electrical_parts(robot, res):
    """Per-sample terminal power v i, copper loss R i^2 and mechanical power tau qd
    of a simulated trajectory, for a power-consistent motor (v = R i + K_t qd_m)."""
    P = robot.params
    i = res.current
    v = P.R * i + P.K_t * P.K_r * res.qd
    return v * i, P.R * i * i, res.tau * res.qd


# --------------------------------------------------------------------------
# Eqs. 16-20
# --------------------------------------------------------------------------


@pytest.mark.parametrize("pl", PLACEMENTS, ids=lambda pl: f"d={pl['d']},z={pl['z']}")
def test_net_energy_is_consumed_minus_recovered(par4, task, pl):
    """E_e = E_c - E_r (Eq. 19-20), per motor and in total; recovery really happens."""
    res = simulate(par4, task, **pl)
    assert res.feasible
    assert res.E_e == pytest.approx(res.E_c - res.E_r, rel=1e-12, abs=1e-12)
    assert res.E_c_motor.sum() == pytest.approx(res.E_c, rel=1e-12)
    assert res.E_r > 0 and res.E_c > 0
    e = run_pipeline(par4, task, *(np.array([pl[k]]) for k in ("d", "phi", "theta", "z"))).energy
    np.testing.assert_allclose(e.E_e, e.E_c - e.E_r, rtol=1e-12, atol=1e-12)
    assert np.all(e.E_c >= 0) and np.all(e.E_r >= 0)
    assert e.E_c.sum() == pytest.approx(res.E_c, rel=1e-12)


def test_energy_map_net_energy(par4, task):
    ds = energy_map(par4, task, d=np.array([0.0, 0.3]), phi=np.array([0.0, 0.7]), theta=np.array([0.4, 2.0]), z=-0.9)
    np.testing.assert_allclose(ds.E_e, ds.E_c - ds.E_r, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ds.E_c_motor.sum("motor"), ds.E_c, rtol=1e-12)


@pytest.mark.parametrize("pl", PLACEMENTS[1:3], ids=["p1", "p2"])
def test_regeneration_modes(variant, task, pl):
    """energy(none) = E_c, energy(per_axis) = E_e, E_e <= energy(shared_bus) <= E_c,
    and the breakdown terms add up to the drawn energy in every mode."""
    out = {}
    for mode in MODES:
        res = simulate(variant(regeneration=mode), task, **pl)
        assert sum(res.breakdown.values()) == pytest.approx(res.energy, rel=1e-10)
        assert res.breakdown["dumped"] >= -1e-12
        out[mode] = res
    E_c, E_e = out["none"].E_c, out["none"].E_e
    for res in out.values():  # the mode changes what is drawn, not the powers
        assert res.E_c == pytest.approx(E_c, rel=1e-12)
        assert res.E_e == pytest.approx(E_e, rel=1e-12)
    assert out["none"].energy == pytest.approx(E_c, rel=1e-12)
    assert out["per_axis"].energy == pytest.approx(E_e, rel=1e-12)
    assert E_e < out["shared_bus"].energy < E_c  # strict: motors brake while others drive
    assert out["per_axis"].breakdown["dumped"] == pytest.approx(0.0, abs=1e-10)


@pytest.mark.parametrize("mode", MODES)
def test_energy_map_breakdown_sums_to_energy(variant, task, mode):
    ds = energy_map(
        variant(regeneration=mode), task, d=np.array([0.1, 0.4]), phi=0.3, theta=np.array([0.0, 1.5]), z=-0.85,
        breakdown=True,
    )
    total = sum(ds[k] for k in ds.data_vars if k.startswith("breakdown_"))
    np.testing.assert_allclose(total, ds.energy, rtol=1e-10)
    assert len([k for k in ds.data_vars if k.startswith("breakdown_")]) >= 7
    # the terms are integrated in a loop of their own: the map without them has the same bits
    plain = energy_map(variant(regeneration=mode), task, d=np.array([0.1, 0.4]), phi=0.3,
                       theta=np.array([0.0, 1.5]), z=-0.85)  # fmt: skip
    assert not any(k.startswith("breakdown_") for k in plain.data_vars)
    for k in ("energy", "E_c", "E_r", "E_e"):
        np.testing.assert_array_equal(plain[k], ds[k])


def test_power_history_follows_drive_equations(par4, task):
    """Pipeline histories against Eqs. 16-18 and 20: i = tau / (K_r K_t),
    P_e = v i / eta_d when drawing, v i eta_d when braking (lossy driver),
    E = trapezoidal integral of P_e."""
    P = par4.params
    res = simulate(par4, task, **PLACEMENTS[1])
    np.testing.assert_allclose(res.current, res.tau / (P.K_r * P.K_t), rtol=1e-12, atol=1e-12)
    vi, _, _ = _electrical_parts(par4, res)
    expect = np.where(vi >= 0, vi / P.eta_d, vi * P.eta_d)
    np.testing.assert_allclose(res.power, expect, rtol=1e-10, atol=1e-9)
    # Eq. 20 integrates over the motion: at the rest end points the integrand takes its limit from
    # inside, where the joints' Coulomb friction already acts (here: torque extrapolated linearly)
    tau = res.tau.copy()
    tau[0], tau[-1] = 2 * tau[1] - tau[2], 2 * tau[-2] - tau[-3]
    i = tau / (P.K_r * P.K_t)
    vi = (P.R * i + P.K_t * P.K_r * res.qd) * i
    power = np.where(vi >= 0, vi / P.eta_d, vi * P.eta_d)
    trap = lambda f: np.trapezoid(f, res.t, axis=0)
    np.testing.assert_allclose(res.E_c_motor, trap(np.maximum(power, 0)), rtol=1e-6)
    assert res.E_e == pytest.approx(trap(power).sum(), rel=1e-6)
    assert res.E_r == pytest.approx(trap(np.maximum(-power, 0)).sum(), rel=1e-6)
    assert abs(res.E_e - trap(res.power).sum()) > 1e-5 * abs(res.E_e)  # the holding values would differ


@pytest.mark.parametrize("robot_name", ["par4", "scara"])
def test_energy_integral_converges_as_h_squared(robot_name):
    """Eq. 20 by the trapezoidal rule: over a map, halving the step quarters the error (median over
    the placements; kinks where a power changes sign scatter single placements).  Coulomb friction and
    the gearbox direction switch on as the joints start; taken at the rest values of the end samples
    they made the rule first order (median ratio 2.0)."""
    from taskenergy import get_robot
    from taskenergy.motion import MotionLaw

    robot = get_robot(robot_name)
    task = SegmentTask(L=0.15, law=MotionLaw(kind="poly3", T=0.8), n_samples=100, space="joint")
    z = -0.85 if robot_name == "par4" else -0.1
    grid = dict(d=np.linspace(0.2, 0.5, 5), phi=0.0, theta=np.linspace(0.0, 3.0, 5), z=z)
    E = {n: energy_map(robot, task.model_copy(update={"n_samples": n}), **grid).E_c.values for n in (101, 201, 401, 12801)}
    err = {n: np.abs(E[n] - E[12801]) for n in (101, 201, 401)}
    ratios = np.concatenate([(err[101] / err[201]).ravel(), (err[201] / err[401]).ravel()])
    assert 3.3 < np.nanmedian(ratios) < 4.7, np.nanmedian(ratios)


@pytest.mark.parametrize("robot_name", ["par4", "scara"])
def test_peaks_are_the_largest_magnitudes(robot_factory, robot_name):
    """peak_torque and peak_current are max |tau| and max |i| over the samples of the move, the
    rest end points taken an instant inside the motion (here extrapolated linearly from the
    next two samples), negative values by their magnitude: a SCARA quill holds against gravity."""
    robot = robot_factory(robot_name)()
    law = MotionLaw(kind="poly3", T=0.8) if robot_name == "scara" else MotionLaw(T=0.15)
    task = SegmentTask(L=0.2, law=law, n_samples=151)
    where = dict(d=0.4, phi=0.0, theta=1.0, z=-0.1) if robot_name == "scara" else PLACEMENTS[2]
    res = run_pipeline(robot, task, *(np.atleast_1d(where[k]) for k in ("d", "phi", "theta", "z")), history=True)
    for name, peak in (("tau", res.energy.peak_torque[0]), ("current", res.energy.peak_current[0])):
        x = res.history[name][0].copy()
        x[0], x[-1] = 2 * x[1] - x[2], 2 * x[-2] - x[-3]
        at_peak = np.take_along_axis(x, np.abs(x).argmax(axis=0)[None], axis=0)
        assert (at_peak < 0).any()  # the largest magnitude of some joint is a negative value
        np.testing.assert_allclose(peak, np.abs(x).max(axis=0), rtol=1e-3)
        assert np.all(peak >= np.abs(x[1:-1]).max(axis=0))


def test_peak_by_bits_orders_magnitudes():
    """The integer maximum of :func:`magnitude_bits` is max |x|, signed zeros, inf and NaN
    included (a NaN wins, as in np.max), and :func:`bits_value` gives the value back."""
    from numba import njit

    from taskenergy.pipeline import bits_value, magnitude_bits

    @njit
    def peak(x):
        top = 0
        for v in x:
            top = max(top, magnitude_bits(v))
        return bits_value(top)

    rng = np.random.default_rng(1)
    x = rng.standard_normal(1000) * 10.0 ** rng.integers(-300, 300, 1000)
    for row in (x, -np.abs(x), np.array([-0.0, 0.0]), np.array([3.0, -np.inf, 1.0]), np.append(x, np.nan)):
        assert np.array_equal(peak(row), np.max(np.abs(row)), equal_nan=True)


@pytest.mark.parametrize("robot_name, space", [("par4", "operational"), ("scara", "operational"), ("scara", "joint")])
def test_the_vector_padding_changes_no_result(robot_factory, monkeypatch, robot_name, space):
    """The kernels see the samples padded to whole vectors, the last sample repeated with weight 0
    (:func:`taskenergy.pipeline.vector_padded`): every energy, breakdown term, coarse sum, peak,
    history and TEI is what the samples unpadded give, to the last bits that the order of the
    sums leaves (1e-12); the one-sided limits at the end (Coulomb friction, gearbox direction)
    stay at the true last sample."""
    from taskenergy import pipeline
    from taskenergy.indexes import trajectory_energy_index
    from taskenergy.pipeline import run_segment

    robot = robot_factory(robot_name)()
    law = MotionLaw(kind="poly3", T=0.8) if robot_name == "scara" else MotionLaw(T=0.15)
    z = -0.1 if robot_name == "scara" else -0.85
    A, B = segment_endpoints(np.linspace(0.3, 0.55, 5), 0.3, np.linspace(0.2, 2.8, 5), z, 0.2)
    for n in (law.embedded_samples(79), law.embedded_samples(150)):
        task = SegmentTask(L=0.2, law=law, n_samples=n, space=space)
        runs = {}
        for multiple in (1, pipeline.VECTOR_SAMPLES):
            monkeypatch.setattr(pipeline, "VECTOR_SAMPLES", multiple)
            res = run_segment(robot, task, A, B, history=True, coarse=True)
            runs[multiple] = (res, trajectory_energy_index(robot, task, A, B)[0])
        (plain, tei_plain), (padded, tei_padded) = runs.values()
        assert n % pipeline.VECTOR_SAMPLES != 0  # the counts here need padding
        assert plain.energy.feasible.all()
        for name in ("E_c", "E_e", "E_r", "E_bus_c", "E_bus_r", "tau_sq", "coarse", "peak_torque", "peak_current"):
            np.testing.assert_allclose(getattr(padded.energy, name), getattr(plain.energy, name), rtol=1e-12, atol=1e-12,
                                       err_msg=name)  # fmt: skip
        for term, value in plain.energy.breakdown.items():
            np.testing.assert_allclose(padded.energy.breakdown[term], value, rtol=1e-12, atol=1e-12, err_msg=term)
        for name, value in plain.history.items():
            assert padded.history[name].shape == value.shape == (5, n) + value.shape[2:]
            np.testing.assert_allclose(padded.history[name], value, rtol=1e-12, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(tei_padded, tei_plain, rtol=1e-12)
