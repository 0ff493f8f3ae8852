"""Electro-mechanical model and energies (Par4 paper, Sections 3-4, Eqs. 16-21)."""

from __future__ import annotations

import numpy as np
import pytest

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
    trap = lambda f: np.trapezoid(f, res.t, axis=0)
    np.testing.assert_allclose(res.E_c_motor, trap(np.maximum(res.power, 0)), rtol=1e-10)
    assert res.E_e == pytest.approx(trap(res.power).sum(), rel=1e-10)
    assert res.E_r == pytest.approx(trap(np.maximum(-res.power, 0)).sum(), rel=1e-10)


def test_motor_is_power_consistent(par4, variant, task):
    """Terminal power = copper loss + mechanical power: v i = R i^2 + tau qd (K_e = K_t in SI).
    The printed back-emf constant K_e = 0.61 V s/rad != K_t violates it."""
    P = par4.params

    def mismatch(robot):
        res = simulate(robot, task, **PLACEMENTS[1])
        i = res.current
        terminal = P.R * i * i + robot.drive().K_e[0] * P.K_r * res.qd * i  # what the drive model uses
        _, copper, mech = _electrical_parts(robot, res)
        return np.abs(terminal - copper - mech).max() / np.abs(mech).max()

    assert mismatch(par4) < 1e-12
    assert mismatch(variant(back_emf="printed")) > 0.1


def test_driver_never_creates_energy(par4, variant, task):
    """A driver with efficiency eta_d < 1 loses energy both ways: P_e >= v i at every
    sample.  Eq. 18 read literally for braking (1/eta_d) returns more than it gets."""

    def worst(robot):
        res = simulate(robot, task, **PLACEMENTS[1])
        vi, _, _ = _electrical_parts(robot, res)
        return np.min(res.power - vi)

    assert worst(par4) >= -1e-12
    assert worst(variant(regen_efficiency="printed")) < -1.0  # watts created


@pytest.mark.parametrize("pl", PLACEMENTS[1:], ids=["p1", "p2", "p3"])
def test_electrical_energy_balance(variant, law, pl):
    """Ideal driver (eta_d = 1), per-axis regeneration: E_e = copper loss + Delta U +
    friction work (rest to rest).  Delta U and friction from the Gauss quadrature of the
    dynamics; E_e and copper from the pipeline's 1200-sample histories (n - 1 not a
    multiple of 3, see test_energy_independent_of_grid_alignment)."""
    task = SegmentTask(L=0.15, law=law, n_samples=1200)

    def residual(robot):
        res = simulate(robot, task, **pl)
        A, B = segment_endpoints(pl["d"], pl["phi"], pl["theta"], pl["z"], task.L)
        b = work_balance(robot, law, A, B, n_nodes=48)
        copper = np.trapezoid(robot.params.R * res.current**2, res.t, axis=0).sum()
        return (res.E_e - copper - b["dU"][0] - b["W_f"][0]) / res.E_c

    assert abs(residual(variant(eta_d=1.0, regeneration="per_axis"))) < 1e-3
    bad = residual(variant(eta_d=1.0, regeneration="per_axis", back_emf="printed"))
    assert abs(bad) > 5e-2


@pytest.mark.parametrize("pl", PLACEMENTS, ids=lambda pl: f"d={pl['d']},z={pl['z']}")
def test_breakdown_terms_are_physical(par4, variant, task, pl):
    """gravity term = Delta U, kinetic term ~ 0 (rest to rest), no gearbox loss
    (eta_r = 1), no back-emf mismatch, non-negative losses."""
    res = simulate(par4, task, **pl)
    b = res.breakdown
    U = par4.potential_energy(res.q[[0, -1]], res.p[[0, -1]])
    assert b["gravity"] == pytest.approx(U[1] - U[0], abs=1e-3 * res.E_c)
    assert abs(b["kinetic"]) < 2e-3 * res.E_c
    assert abs(b["gearbox"]) < 1e-9 and abs(b["emf_mismatch"]) < 1e-9
    assert b["copper"] > 0 and b["friction"] > 0 and b["driver"] > 0 and b["dumped"] >= 0
    printed = simulate(variant(back_emf="printed"), task, **pl).breakdown
    assert abs(printed["emf_mismatch"]) > 0.05 * res.E_c


def _consumed_energy_reference(robot, law, pl, n_nodes=200):
    """E_c of Eqs. 16-20 by Gauss-Legendre quadrature on each motion phase, from the
    joint torques and speeds of dynamics_operational (no time grid involved)."""
    P = robot.params
    A, B = segment_endpoints(pl["d"], pl["phi"], pl["theta"], pl["z"], 0.15)
    t, w = phase_gauss(law, n_nodes)
    jt = robot.dynamics_operational(*straight_move(law, A, B, t))
    i = jt.tau[0] / (P.K_r * P.K_t)
    vi = (P.R * i + P.K_t * P.K_r * jt.qd[0]) * i
    Pe = np.where(vi >= 0, vi / P.eta_d, vi * P.eta_d)
    return float(w @ np.maximum(Pe, 0).sum(-1))


def test_energy_converges_with_samples(par4, law, capsys):
    """E_c converges as the time grid is refined (trapezoidal rule per motion phase,
    Eq. 20), to the value of an independent Gauss-Legendre quadrature of the same
    power: second order until the kinks of Coulomb friction and of the power clipping
    (Eq. 19) take over, ~1e-5."""
    pl = PLACEMENTS[1]
    ns = [150, 300, 600, 1200, 2400, 4800]
    E = np.array([simulate(par4, SegmentTask(L=0.15, law=law, n_samples=n), **pl).E_c for n in ns])
    E_ref = _consumed_energy_reference(par4, law, pl)
    err = np.abs(E - E_ref) / E_ref
    assert err[0] < 1e-3 and np.all(err[3:] < 1e-4) and err[-1] < err[0] / 10, err
    assert abs(E[3] - E[5]) / E[5] < 1e-4
    with capsys.disabled():
        print(f"\nE_c(n) [J] {dict(zip(ns, E.round(6).tolist()))}, Gauss reference {E_ref:.6f}; "
              f"rel. errors {dict(zip(ns, err.round(6).tolist()))}")


def test_energy_independent_of_grid_alignment(par4, law):
    """Rest to rest the inertial work vanishes and E_c must not depend on whether the
    phase boundaries t1 = T/3, T - t3 = 2T/3 fall on time samples (n = 151: they do)."""
    pl = PLACEMENTS[1]
    off = simulate(par4, SegmentTask(L=0.15, law=law, n_samples=150), **pl)
    on = simulate(par4, SegmentTask(L=0.15, law=law, n_samples=151), **pl)
    assert abs(on.breakdown["kinetic"]) < 2e-3 * on.E_c
    assert on.E_c == pytest.approx(off.E_c, rel=2e-3)


@pytest.mark.parametrize("n_samples", [150, 151, 153])
def test_peaks_are_the_largest_torque_and_current(par4, n_samples):
    """The map's peak torque and current per motor equal max |tau|, max |i| of the
    per-sample histories, for any number of samples (the peak is taken four at a time)."""
    task = SegmentTask(n_samples=n_samples)
    pl = {k: np.array([v[k] for v in PLACEMENTS]) for k in PLACEMENTS[0]}
    res = run_pipeline(par4, task, **pl, history=True)
    np.testing.assert_array_equal(res.energy.peak_torque, np.abs(res.history["tau"]).max(axis=1))
    # the history recomputes the current in scalar code: equal up to FMA contraction
    np.testing.assert_allclose(res.energy.peak_current, np.abs(res.history["current"]).max(axis=1), rtol=1e-12)
    assert np.all(res.energy.peak_torque > 0)


# --------------------------------------------------------------------------
# Masking of unreachable placements
# --------------------------------------------------------------------------


def test_unreachable_placement_is_masked(par4, task):
    ds = energy_map(par4, task, d=[2.0], phi=0.0, theta=0.0, z=-0.9)
    for k in ("energy", "E_c", "E_e", "E_r", "E_c_motor", "peak_torque"):
        assert np.all(np.isnan(ds[k].values)), k
    assert not ds.feasible.values.any()
    assert ds.attrs["n_infeasible"] == 1


def test_mixed_grid_counts_exactly_the_infeasible(par4, task):
    """n_infeasible = the number of placements where some point of the path is out of
    reach, the reach decided here by the IK along the path."""
    d = np.array([0.0, 0.2, 0.5, 0.9, 1.2, 2.0])
    theta = np.array([0.0, np.pi / 2])
    ds = energy_map(par4, task, d=d, phi=0.3, theta=theta, z=-0.8)
    D, TH = np.meshgrid(d, theta, indexing="ij")
    A, B = segment_endpoints(D.ravel(), 0.3, TH.ravel(), -0.8, task.L)
    s = np.linspace(0, 1, 301)[None, :, None]
    q = par4.inverse_kinematics(A[:, None] + s * (B - A)[:, None])
    reachable = np.all(np.isfinite(q), axis=(1, 2)).reshape(D.shape)
    assert 0 < reachable.sum() < reachable.size
    feas = ds.feasible.transpose("d", "theta").values
    np.testing.assert_array_equal(feas, reachable)
    assert ds.attrs["n_infeasible"] == int((~reachable).sum())
    E = ds.energy.transpose("d", "theta").values
    assert np.all(np.isnan(E[~reachable])) and np.all(np.isfinite(E[reachable]))


def test_simulate_unreachable_is_infeasible(par4, task):
    res = simulate(par4, task, d=2.0, phi=0.0, theta=0.0, z=-0.9)
    assert not res.feasible
    assert np.isnan(res.energy) and np.isnan(res.E_c)


def test_energy_map_single_scalar_placement(par4, task):
    ds = energy_map(par4, task, d=2.0, phi=0.0, theta=0.0, z=-0.9)
    assert ds.attrs["n_infeasible"] == 1 and np.isnan(float(ds.energy))


# --------------------------------------------------------------------------
# Consistency of maps, symmetry, parameters
# --------------------------------------------------------------------------


def test_energy_map_cells_match_simulate(par4, task):
    """Each map cell is the energy of its own placement, whatever the dims and chunking."""
    d, phi, z = np.array([0.1, 0.35]), np.array([0.0, 0.8, 1.5]), np.array([-0.8, -0.95])
    ds = energy_map(par4, task, d=d, phi=phi, theta=0.7, z=z, chunk=5)
    for di in d:
        for pi in phi:
            for zi in z:
                ref = simulate(par4, task, d=di, phi=pi, theta=0.7, z=zi)
                cell = ds.sel(d=di, phi=pi, z=zi)
                assert float(cell.energy) == pytest.approx(ref.energy, rel=1e-12)
                np.testing.assert_allclose(cell.E_c_motor.values, ref.E_c_motor, rtol=1e-12)


@pytest.mark.parametrize("name", [None, "printed"])
def test_mirror_symmetry_about_xz_plane(variant, task, name):
    """The legs' geometry (Eq. 5, vartheta = 0) is symmetric under y -> -y with legs
    1 <-> 4, 2 <-> 3 (same eps, Delta l; sign(y_P) flips).  The mirrored task
    (phi, theta) -> (-phi, -theta) costs the same, motor by motor permuted."""
    robot = variant(name)
    checked = 0
    for pl in PLACEMENTS[1:] + [dict(d=0.2, phi=0.9, theta=-0.6, z=-1.0)]:
        a = simulate(robot, task, **pl)
        if not a.feasible:  # the printed variant (z_P = +0.105 m) reaches less far
            continue
        checked += 1
        b = simulate(robot, task, **{**pl, "phi": -pl["phi"], "theta": -pl["theta"]})
        np.testing.assert_allclose(b.p, a.p * [1, -1, 1], atol=1e-15)
        np.testing.assert_allclose(b.q, a.q[:, MIRROR_Y], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(b.tau, a.tau[:, MIRROR_Y], rtol=1e-9, atol=1e-9)
        assert b.energy == pytest.approx(a.energy, rel=1e-10)
        np.testing.assert_allclose(b.E_c_motor, a.E_c_motor[MIRROR_Y], rtol=1e-9)
    assert checked >= 2


def test_mirror_yz_plane_only_with_symmetric_platform(par4, variant, task):
    """x -> -x (legs 1 <-> 2, 3 <-> 4) maps B_1 - P_1 onto B_2 - P_2 mirrored only
    if l + l_1 = l_2; with Table 1 (l = 0.081, l1 = 0.044, l2 = 0.025) it is not a
    symmetry, and the energy differs noticeably."""
    P = par4.params
    sym = variant(l2=P.l + P.l1)
    for pl in PLACEMENTS[1:]:
        mirrored = {**pl, "phi": np.pi - pl["phi"], "theta": -pl["theta"]}
        a, b = simulate(sym, task, **pl), simulate(sym, task, **mirrored)
        np.testing.assert_allclose(b.tau, a.tau[:, MIRROR_X], rtol=1e-9, atol=1e-9)
        assert b.energy == pytest.approx(a.energy, rel=1e-10)
    asym = [abs(simulate(par4, task, **pl).energy / simulate(par4, task, **{**pl, "phi": np.pi - pl["phi"], "theta": -pl["theta"]}).energy - 1)
            for pl in PLACEMENTS[1:]]
    assert max(asym) > 5e-3


def test_energy_increases_with_payload(par4, task):
    for pl in PLACEMENTS:
        E = [simulate(par4.with_overrides(m_p=m), task, **pl).energy for m in (0.0, 0.1, 0.5, 1.0, 2.0)]
        assert np.all(np.diff(E) > 0), E


def test_consumed_energy_scales_with_driver_efficiency(par4, task):
    """Without regeneration only P_e = v i / eta_d > 0 counts: E_c is exactly proportional to 1/eta_d."""
    base = par4.with_overrides(eta_d=1.0)
    for pl in PLACEMENTS:
        E1 = simulate(base, task, **pl).energy
        for eta in (0.95, 0.9, 0.7):
            assert simulate(base.with_overrides(eta_d=eta), task, **pl).energy == pytest.approx(E1 / eta, rel=1e-12)


@pytest.mark.parametrize("mode", MODES)
def test_lower_driver_efficiency_costs_more(variant, task, mode):
    for pl in PLACEMENTS[1:]:
        E = [simulate(variant(regeneration=mode, eta_d=eta), task, **pl).energy for eta in (1.0, 0.9, 0.8, 0.6)]
        assert np.all(np.diff(E) > 0), E
