"""Par4 velocity/acceleration kinematics (Eqs. 7-10) and dynamics (Eqs. 11-15)
checked by finite differences and by energy conservation."""

from __future__ import annotations

import numpy as np
import pytest

from _physics import inverse_kinematics, kinetic_energy, phase_gauss, potential_energy, straight_move, work_balance


def _points(workspace_points, n=150, seed=7):
    rng = np.random.default_rng(seed)
    p = workspace_points[:n]
    v = rng.normal(scale=1.5, size=(n, 3))  # ~ m/s, typical of the paper's task
    a = rng.normal(scale=20.0, size=(n, 3))  # ~ m/s^2
    return p, v, a


def _dyn(robot, p, pd, pdd):
    """Each point as its own one-sample trajectory."""
    jt = robot.dynamics_operational(p[:, None, :], pd[:, None, :], pdd[:, None, :])
    assert jt.feasible.all()
    return jt


def _rel(a, b):
    return np.linalg.norm(a - b, axis=-1) / np.linalg.norm(b, axis=-1)


# --------------------------------------------------------------------------
# Eqs. 7-10 against finite differences of the inverse kinematics
# --------------------------------------------------------------------------


def test_joint_velocity_is_ik_derivative(par4, workspace_points):
    """qd = J^-1 pd (Eqs. 7-9) equals the directional derivative of IK along pd."""
    p, v, a = _points(workspace_points)
    qd = _dyn(par4, p, v, a).qd[:, 0]
    h = 1e-4
    ik = lambda e: par4.inverse_kinematics(p + e * v)
    fd = (-ik(2 * h) + 8 * ik(h) - 8 * ik(-h) + ik(-2 * h)) / (12 * h)
    assert _rel(qd, fd).max() < 1e-7


@pytest.mark.parametrize("with_accel", [True, False], ids=["pdd", "pdd=0"])
def test_joint_acceleration_is_second_ik_derivative(par4, workspace_points, with_accel):
    """qdd of Eq. 10 equals d2/de2 IK(p + e pd + e^2/2 pdd) at e = 0.

    With pdd = 0 the whole qdd is the velocity-product term
    J_q^-1 (Jd_X - Jd_q J^-1) Xd, so the Jdot terms are tested on their own.
    """
    p, v, a = _points(workspace_points)
    if not with_accel:
        a = np.zeros_like(a)
    qdd = _dyn(par4, p, v, a).qdd[:, 0]
    h = 1e-3
    ik = lambda e: par4.inverse_kinematics(p + e * v + 0.5 * e * e * a)
    fd = (-ik(2 * h) + 16 * ik(h) - 30 * ik(0) + 16 * ik(-h) - ik(-2 * h)) / (12 * h * h)
    assert _rel(qdd, fd).max() < 1e-6


def test_velocity_terms_of_eq10_matter(par4, workspace_points):
    """The Jdot terms are far above the 1e-6 tolerance: dropping them (qdd = J^-1 pdd,
    i.e. the same call with pd = 0) breaks the finite-difference check."""
    p, v, a = _points(workspace_points)
    qdd = _dyn(par4, p, v, a).qdd[:, 0]
    qdd_no_vel = _dyn(par4, p, 0 * v, a).qdd[:, 0]
    assert np.median(_rel(qdd_no_vel, qdd)) > 1e-2


def test_qdd_is_time_derivative_of_qd_along_trajectory(par4, law, moves):
    """Along the trapezoidal move, qdd(t) = d qd/dt (central differences inside each phase)."""
    A, B = moves
    T, t1 = law.T, law.accel_fraction * law.T
    t0 = np.array([0.3 * t1, 0.7 * t1, 1.5 * t1, T - 0.5 * t1, T - 0.2 * t1])
    h = 1e-5
    ts = (t0[:, None] + h * np.array([-2, -1, 0, 1, 2])[None, :]).ravel()
    jt = par4.dynamics_operational(*straight_move(law, A, B, ts))
    assert jt.feasible.all()
    qd = jt.qd.reshape(len(A), len(t0), 5, 4)
    qdd = jt.qdd.reshape(len(A), len(t0), 5, 4)[:, :, 2]
    fd = (qd[:, :, 0] - 8 * qd[:, :, 1] + 8 * qd[:, :, 3] - qd[:, :, 4]) / (12 * h)
    scale = np.abs(qdd).max()
    assert np.abs(fd - qdd).max() < 1e-6 * scale


# --------------------------------------------------------------------------
# Energy conservation
# --------------------------------------------------------------------------


def test_friction_is_dissipative(par4, law, moves):
    t, _ = phase_gauss(law, 8)
    jt = par4.dynamics_operational(*straight_move(law, *moves, t))
    assert np.all(jt.tau_friction * jt.qd >= 0)


@pytest.mark.parametrize("frictionless", [False, True], ids=["friction", "no-friction"])
def test_energy_balance_rest_to_rest(par4, variant, law, moves, frictionless):
    """int sum tau qd dt = Delta U + friction work on rest-to-rest moves (1e-6 of the gross work).

    Gauss-Legendre on each phase of the trapezoidal law; some moves change z.
    """
    robot = variant(f_s=0.0, f_v=0.0) if frictionless else par4
    b = work_balance(robot, law, *moves)
    assert b["feasible"].all()
    residual = b["W"] - b["dU"] - b["W_f"]
    assert np.all(np.abs(residual) <= 1e-6 * b["gross"]), residual / b["gross"]
    if frictionless:
        assert np.all(b["W_f"] == 0)
    # the moves do exercise gravity: several change the potential energy a lot
    assert np.sum(np.abs(b["dU"]) > 0.1 * b["gross"]) >= 3


def test_energy_balance_over_acceleration_phase(par4, law, moves):
    """Over [0, t1] the kinetic energy is not zero at the end:
    int sum tau qd dt = Delta K + Delta U + friction work, with K built here from
    the lumped masses (the same translating mass as in the weight)."""
    t1 = law.accel_fraction * law.T
    b = work_balance(par4, law, *moves, t_end=t1)
    residual = b["W"] - b["dK_phys"] - b["dU_phys"] - b["W_f"]
    assert np.all(b["dK_phys"] > 0.1 * b["gross"])  # the kinetic term is really tested
    assert np.all(np.abs(residual) <= 1e-6 * b["gross"]), residual / b["gross"]


def test_printed_gravity_sign_violates_energy_balance(variant, law, moves):
    """Gravity torque +g m_eq cos q (Eq. 11 as printed) is not dU/dq: the balance
    breaks by far more than its tolerance on every move (> 1 % of the gross work)."""
    b = work_balance(variant(arm_gravity="printed"), law, *moves)
    residual = b["W"] - b["dU"] - b["W_f"]
    assert np.all(np.abs(residual) > 1e-2 * b["gross"]), residual / b["gross"]


def test_printed_platform_inertia_violates_energy_balance(variant, law, moves):
    """Inertia m_plat but weight 2 m_C (Eq. 13 as printed).  A constant inertial mass
    does no net work rest to rest, so this shows over the acceleration phase, where
    Delta K != 0: the balance breaks by > 1 % of the gross work."""
    t1 = law.accel_fraction * law.T
    b = work_balance(variant(platform_inertia="printed"), law, *moves, t_end=t1)
    residual = b["W"] - b["dK_phys"] - b["dU_phys"] - b["W_f"]
    assert np.all(np.abs(residual) > 1e-2 * b["gross"]), residual / b["gross"]


def test_printed_variant_violates_energy_balance(variant, law, moves):
    """The whole printed variant (arcsin IK, printed gravity, ...) is not conservative."""
    b = work_balance(variant("printed"), law, *moves)
    residual = b["W"] - b["dU"] - b["W_f"]
    assert b["feasible"].sum() >= 3
    assert np.all(~b["feasible"] | (np.abs(residual) > 1e-2 * b["gross"]))


def test_pointwise_power_balance(par4, law, moves):
    """sum tau qd = d/dt (K + U) + sum tau_f qd at instants inside each phase
    (d/dt by a 4th-order central difference in time)."""
    A, B = moves
    P = par4.params
    T, t1 = law.T, law.accel_fraction * law.T
    t0 = np.array([0.25 * t1, 0.8 * t1, 1.2 * t1, 1.9 * t1, T - 0.6 * t1, T - 0.1 * t1])
    h = 1e-5
    offs = np.array([-2, -1, 0, 1, 2])
    ts = (t0[:, None] + h * offs[None, :]).ravel()
    p, pd, pdd = straight_move(law, A, B, ts)
    jt = par4.dynamics_operational(p, pd, pdd)
    assert jt.feasible.all()
    E = kinetic_energy(P, jt.qd, pd) + potential_energy(P, jt.q, p)
    E = E.reshape(len(A), len(t0), 5)
    dEdt = (E[..., 0] - 8 * E[..., 1] + 8 * E[..., 3] - E[..., 4]) / (12 * h)
    power = np.sum(jt.tau * jt.qd, -1).reshape(len(A), len(t0), 5)[..., 2]
    fric = np.sum(jt.tau_friction * jt.qd, -1).reshape(len(A), len(t0), 5)[..., 2]
    scale = np.sum(np.abs(jt.tau * jt.qd), -1).max()
    assert np.abs(power - dEdt - fric).max() < 1e-6 * scale


def test_model_energy_functions_match_lumped_masses(par4, law, moves):
    """robot.kinetic_energy and robot.potential_energy are the lumped-mass K and U
    (U up to a constant)."""
    t = np.linspace(0.0, law.T, 7)
    p, pd, pdd = straight_move(law, *moves, t)
    jt = par4.dynamics_operational(p, pd, pdd)
    P = par4.params
    np.testing.assert_allclose(
        par4.kinetic_energy(jt.q, jt.qd, p, pd), kinetic_energy(P, jt.qd, pd), rtol=1e-12, atol=1e-12
    )
    dU = par4.potential_energy(jt.q, p) - potential_energy(P, jt.q, p)
    np.testing.assert_allclose(dU, dU.flat[0], rtol=0, atol=1e-10)


def test_static_torques_do_virtual_work_of_potential(par4, variant, workspace_points):
    """At rest, tau . (J^-1 v) = grad_p U . v for any virtual velocity v
    (principle of virtual work; U(p) = U(IK(p), p); with and without payload)."""
    rng = np.random.default_rng(11)
    p = workspace_points[:60]
    v = rng.normal(size=p.shape)
    for robot in (par4, variant(m_p=2.0)):
        zero = np.zeros_like(p)
        jt = _dyn(robot, p, zero, zero)
        qd = _dyn(robot, p, v, zero).qd[:, 0]  # J^-1 v
        assert np.all(jt.tau_friction == 0)
        np.testing.assert_allclose(jt.tau, jt.tau_gravity, rtol=0, atol=1e-12)
        virtual = np.sum(jt.tau[:, 0] * qd, -1)
        U = lambda e: robot.potential_energy(robot.inverse_kinematics(p + e * v), p + e * v)
        h = 1e-4
        dU = (-U(2 * h) + 8 * U(h) - 8 * U(-h) + U(-2 * h)) / (12 * h)
        assert np.abs(virtual - dU).max() < 1e-7 * np.abs(dU).max()


def test_static_torques_do_no_work_on_the_held_rotation(par4, workspace_points):
    """The fourth DOF is held at vartheta = 0 with no torque about z on the platform
    (F_4 = I_p vartheta_dd = 0), so along the joint motion that rotates the platform
    at fixed (x, y, z) the static torques do exactly the work dU/dvartheta
    (the arms move, the platform does not).  q(vartheta) from this suite's own IK."""
    P = par4.params
    p = workspace_points[:60]
    zero = np.zeros_like(p)
    tau = _dyn(par4, p, zero, zero).tau[:, 0]
    np.testing.assert_allclose(inverse_kinematics(P, p), par4.inverse_kinematics(p), atol=1e-12)
    h = 1e-4
    q = lambda e: inverse_kinematics(P, p, e)
    U = lambda e: par4.potential_energy(q(e), p)
    dq = (-q(2 * h) + 8 * q(h) - 8 * q(-h) + q(-2 * h)) / (12 * h)
    dU = (-U(2 * h) + 8 * U(h) - 8 * U(-h) + U(-2 * h)) / (12 * h)
    assert np.linalg.norm(dq, axis=-1).min() > 1e-2  # the rotation really moves the joints
    virtual = np.sum(tau * dq, -1)
    assert np.abs(virtual - dU).max() < 1e-7 * np.abs(tau).max() * np.abs(dq).max()


def test_torques_scale_with_payload_weight(par4, variant, workspace_points):
    """Extra payload dm at rest adds exactly the static torque that holds dm g:
    its virtual work along any v is dm g v_z."""
    rng = np.random.default_rng(12)
    p = workspace_points[:40]
    v = rng.normal(size=p.shape)
    zero = np.zeros_like(p)
    dm = 1.5
    heavy = variant(m_p=par4.params.m_p + dm)
    dtau = _dyn(heavy, p, zero, zero).tau[:, 0] - _dyn(par4, p, zero, zero).tau[:, 0]
    qd = _dyn(par4, p, v, zero).qd[:, 0]
    np.testing.assert_allclose(np.sum(dtau * qd, -1), dm * par4.params.g * v[:, 2], rtol=1e-9, atol=1e-9)
