"""Par4 joint-space dynamics hook (``robot.dynamics_joint``) and operational
inertia hook (``robot.task_inertia``), checked against the operational-space
dynamics, energy conservation and the kinetic energy of the lumped masses."""

from __future__ import annotations

import numpy as np
import pytest

from _physics import (
    elbow_points,
    equivalent_inertia,
    inverse_kinematics,
    platform_points,
    potential_energy,
    translating_mass,
    work_terms,
)
from taskenergy.motion import quintic_profile
from taskenergy.tasks import SegmentTask, segment_endpoints

T_MOVE = 0.15

# Joint-space moves: start IK(A) at vartheta = 0, end IK(B) at vartheta = VT_B,
# so the fourth joint also interpolates and the end effector turns.
JOINT_A = np.array([[0.10, 0.05, -0.80], [0.30, -0.20, -1.00], [-0.20, 0.25, -0.85], [0.05, -0.30, -1.05]])
JOINT_B = np.array([[0.20, -0.05, -1.00], [0.20, 0.00, -1.00], [-0.05, 0.20, -1.05], [0.00, -0.25, -0.80]])
VT_B = np.array([0.4, -0.6, 0.0, 0.25])


def _rel(a, b):
    return np.linalg.norm(a - b, axis=-1) / np.linalg.norm(b, axis=-1)


def _joint_move(P, t, vt_b):
    """q, qd, qdd (n, len(t), 4) of linear joint interpolation with the quintic law."""
    qA = inverse_kinematics(P, JOINT_A)
    qB = inverse_kinematics(P, JOINT_B, vt_b)
    s, sd, sdd = quintic_profile(np.asarray(t, float), T_MOVE)
    d = (qB - qA)[:, None, :]
    return qA[:, None, :] + s[None, :, None] * d, sd[None, :, None] * d, sdd[None, :, None] * d


def _gauss(t_end, n_nodes=24):
    x, w = np.polynomial.legendre.leggauss(n_nodes)
    return 0.5 * t_end * (x + 1.0), 0.5 * t_end * w


# --------------------------------------------------------------------------
# joint_trajectory
# --------------------------------------------------------------------------


def test_joint_hook_reproduces_operational_dynamics(par4, law):
    """The joints of a straight operational move, fed back through the joint
    hook (forward kinematics, Eqs. 7 and 10 solved for Xd, Xdd), give the same
    path (1e-10 m) and the same torques (1e-8 relative) as the operational hook."""
    task = SegmentTask(L=0.15, law=law, n_samples=150)
    A, B = segment_endpoints(
        np.array([0.0, 0.3, 0.5, 0.45, 0.2, 0.6, 0.65]),
        np.array([0.0, 0.7, -2.0, 2.6, 1.5, -0.5, 0.0]),
        np.array([0.3, -1.2, 2.5, 0.0, 1.57, 3.0, 0.0]),
        np.array([-0.8, -1.0, -1.05, -0.9, -1.2, -0.75, -1.0]),
        task.L,
    )
    p, pd, pdd = task.operational_trajectory(A, B)
    jt = par4.dynamics_operational(p, pd, pdd)
    assert jt.feasible.all()
    jj, pos = par4.dynamics_joint(jt.q, jt.qd, jt.qdd)
    assert jj.feasible.all()
    assert np.abs(pos - p).max() < 1e-10
    for name in ("tau", "tau_gravity"):
        assert _rel(getattr(jj, name), getattr(jt, name)).max() < 1e-8, name
    for name in ("q", "qd", "qdd", "tau_friction"):  # copies of the input, and friction(qd)
        np.testing.assert_array_equal(getattr(jj, name), getattr(jt, name))


@pytest.mark.parametrize("turn", [False, True], ids=["vartheta=0 ends", "vartheta turns"])
def test_joint_move_energy_balance_rest_to_rest(par4, turn):
    """Linear joint interpolation (quintic, rest to rest) between IK(A) and
    IK(B, vartheta_B): int sum tau qd dt = Delta U + friction work (1e-6 of the
    gross work), and the hook's path starts at A and ends at B."""
    P = par4.params
    vt_b = VT_B if turn else 0.0 * VT_B
    t, w = _gauss(T_MOVE)
    q, qd, qdd = _joint_move(P, t, vt_b)
    jj, pos = par4.dynamics_joint(q, qd, qdd)
    assert jj.feasible.all()
    W, W_f, gross = work_terms(jj, w)
    qe, qde, _ = _joint_move(P, [0.0, T_MOVE], vt_b)
    je, pe = par4.dynamics_joint(qe, qde, 0 * qde)
    assert je.feasible.all()
    np.testing.assert_allclose(pe[:, 0], JOINT_A, rtol=0, atol=1e-10)
    np.testing.assert_allclose(pe[:, 1], JOINT_B, rtol=0, atol=1e-10)
    U = par4.potential_energy(qe, pe)
    # the model's U does not depend on vartheta (the platform turns in its plane)
    U_phys = potential_energy(P, qe, pe)
    np.testing.assert_allclose(U - U_phys, (U - U_phys).flat[0], rtol=0, atol=1e-10)
    residual = W - (U[:, 1] - U[:, 0]) - W_f
    assert np.all(np.abs(residual) <= 1e-6 * gross), residual / gross
    assert np.all(W_f > 0.05 * gross) and np.sum(np.abs(U[:, 1] - U[:, 0]) > 0.1 * gross) >= 2


def test_joint_move_energy_balance_mid_move(par4):
    """Over [0, T/2] the kinetic energy does not vanish: int sum tau qd dt =
    Delta K + Delta U + friction work, with K = 1/2 I_eq |qd|^2 + 1/2 m |pd|^2
    + 1/2 I_p vartheta_dot^2 (Eqs. 11, 13, 14; robot.kinetic_energy has no
    vartheta_dot argument, so the payload's turning energy is added here).
    The end velocities come from central differences of the forward
    kinematics in time; the turning term is far above the tolerance."""
    P = par4.params
    t_end = 0.5 * T_MOVE
    t, w = _gauss(t_end)
    q, qd, qdd = _joint_move(P, t, VT_B)
    jj, _ = par4.dynamics_joint(q, qd, qdd)
    assert jj.feasible.all()
    W, W_f, gross = work_terms(jj, w)
    qe, qde, _ = _joint_move(P, np.array([0.0, t_end]), VT_B)
    _, pe = par4.dynamics_joint(qe, qde, 0 * qde)
    U = par4.potential_energy(qe, pe)
    h = 1e-6  # X = (p, vartheta) at t_end +- h
    qh = _joint_move(P, np.array([t_end - h, t_end + h]), VT_B)[0]
    X = np.concatenate([par4.forward_kinematics(qh), par4.last_vartheta[..., None]], -1)
    Xd = (X[:, 1] - X[:, 0]) / (2 * h)
    turn = 0.5 * P.I_p * Xd[:, 3] ** 2
    K = par4.kinetic_energy(qe[:, 1], qde[:, 1], pe[:, 1], Xd[:, :3]) + turn  # K = 0 at t = 0
    residual = W - K - (U[:, 1] - U[:, 0]) - W_f
    assert np.all(np.abs(residual) <= 1e-6 * gross), residual / gross
    assert np.sum(turn > 1e-4 * gross) >= 2  # the vartheta dynamics is really tested


def test_forward_kinematics_of_each_sample_from_cold(par4, workspace_points):
    """Every point as its own one-sample trajectory, so the hook's forward
    kinematics starts without a previous solution: FK(IK(p)) = p, also at the
    edge of the workspace (d = 0.65 m at z = -0.73 m, d = 0.3 m at z = -1.23 m)
    and on x = 0.05 m, where q_1 = q_2 and q_3 = q_4 and the mirror-image pose
    above the elbows closes the four legs as well (the other assembly mode)."""
    ang = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    ring = [
        np.stack([d * np.cos(ang), d * np.sin(ang), np.full(48, z)], -1) for d, z in ((0.65, -0.73), (0.3, -1.23))
    ]
    line = np.stack([np.full(9, 0.05), np.linspace(-0.4, 0.4, 9), np.linspace(-1.15, -0.75, 9)], -1)
    p = np.concatenate([workspace_points, *ring, line])
    zero = np.zeros_like(p)[:, None]
    jt = par4.dynamics_operational(p[:, None], zero, zero)
    assert jt.feasible.all()
    q = jt.q[:, 0]
    np.testing.assert_allclose(q[-9:, 0], q[-9:, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(q[-9:, 2], q[-9:, 3], rtol=0, atol=1e-12)
    jj, pos = par4.dynamics_joint(jt.q, jt.qd, jt.qdd)
    assert jj.feasible.all()
    assert np.abs(pos[:, 0] - p).max() < 1e-9


def _closure_error(P, q, starts=20):
    """Smallest max_i | |B_i - A_i| - r_l | [m] over poses X = (x, y, z, vartheta)
    found by least squares from random starts (this suite's geometry)."""
    from scipy.optimize import least_squares

    rng = np.random.default_rng(0)
    A = elbow_points(P, q)
    f = lambda X: np.linalg.norm(platform_points(P, X[:3], X[3]) - A, axis=-1) - P.r_l  # noqa: E731
    best = np.inf
    for _ in range(starts):
        X0 = np.r_[rng.uniform(-0.8, 0.8, 2), rng.uniform(-1.6, 0.8), rng.uniform(-6.0, 6.0)]
        best = min(best, np.abs(least_squares(f, X0).fun).max())
    return best


def test_unreachable_joint_values_are_flagged(par4):
    """Joint values no pose closes, or NaN, give feasible False and NaN rows;
    the good trajectories of the same batch are unaffected."""
    P = par4.params
    t = np.linspace(0.0, T_MOVE, 30)
    q, qd, qdd = _joint_move(P, t, VT_B)
    good, pos_good = par4.dynamics_joint(q[:2], qd[:2], qdd[:2])
    assert good.feasible.all()
    # arms alternately 1.5 rad down and up: no pose closes the four legs
    twist = np.array([1.5, -1.5, 1.5, -1.5])
    assert _closure_error(P, twist) > 0.1
    bad_far = q[0].copy()
    bad_far[12:] = twist  # the path jumps out of the workspace part-way
    bad_nan = q[1].copy()
    bad_nan[10, 2] = np.nan
    batch = np.stack([q[0], bad_far, bad_nan, q[1]])
    batch_d = np.stack([qd[0], qd[0], qd[1], qd[1]])
    batch_dd = np.stack([qdd[0], qdd[0], qdd[1], qdd[1]])
    jj, pos = par4.dynamics_joint(batch, batch_d, batch_dd)
    np.testing.assert_array_equal(jj.feasible, [True, False, False, True])
    assert np.isnan(jj.tau[1:3]).all() and np.isnan(pos[1:3]).all()
    np.testing.assert_array_equal(jj.tau[[0, 3]], good.tau)
    np.testing.assert_array_equal(pos[[0, 3]], pos_good)


# --------------------------------------------------------------------------
# task_inertia
# --------------------------------------------------------------------------


def test_task_inertia_gives_kinetic_energy(par4, workspace_points):
    """1/2 v^T G v = robot.kinetic_energy for planar velocities v (pd = (v, 0),
    qd = J^-1 pd from the operational hook), rel 1e-10; G is symmetric positive
    definite and at least the translating mass in every direction."""
    rng = np.random.default_rng(17)
    p = workspace_points[:300]
    v = rng.normal(scale=1.5, size=(len(p), 2))
    pd = np.concatenate([v, np.zeros((len(p), 1))], -1)
    jt = par4.dynamics_operational(p[:, None], pd[:, None], np.zeros_like(pd)[:, None])
    assert jt.feasible.all()
    G, ok = par4.task_inertia(p[:, None])
    assert ok.all() and G.shape == (len(p), 1, 2, 2)
    G = G[:, 0]
    K = par4.kinetic_energy(jt.q[:, 0], jt.qd[:, 0], p, pd)
    np.testing.assert_allclose(0.5 * np.einsum("ni,nij,nj->n", v, G, v), K, rtol=1e-10)
    np.testing.assert_array_equal(G[:, 0, 1], G[:, 1, 0])
    eig = np.linalg.eigvalsh(G)
    assert np.all(eig >= translating_mass(par4.params) * (1 - 1e-12))


def test_task_inertia_is_lumped_mass_operational_inertia(par4, workspace_points):
    """G = J^-T M J^-1 built here: I_eq sum_i grad q_i grad q_i^T + m I_2, with
    grad q_i = d IK_i / d(x, y) by finite differences of this suite's IK; the
    same with joints given (no IK inside)."""
    P = par4.params
    p = workspace_points[300:400]
    h = 1e-4
    grads = []
    for c in range(2):
        e = np.zeros(3)
        e[c] = h
        ik = lambda s: inverse_kinematics(P, p + s * e)  # noqa: E731
        grads.append((-ik(2) + 8 * ik(1) - 8 * ik(-1) + ik(-2)) / (12 * h))
    g = np.stack(grads, -1)  # (n, 4, 2)
    G_ref = equivalent_inertia(P) * np.einsum("nia,nib->nab", g, g) + translating_mass(P) * np.eye(2)
    G, ok = par4.task_inertia(p[:, None])
    assert ok.all()
    np.testing.assert_allclose(G[:, 0], G_ref, rtol=1e-8, atol=1e-8 * np.abs(G_ref).max())
    Gq, okq = par4.task_inertia(p[:, None], par4.inverse_kinematics(p)[:, None])
    assert okq.all()
    np.testing.assert_allclose(Gq, G, rtol=0, atol=1e-12 * np.abs(G).max())


def test_task_inertia_unreachable_points_are_flagged(par4):
    """Out-of-reach points give feasible False and NaN, without an exception,
    and do not disturb the reachable paths of the same batch."""
    good = np.array([[[0.1, 0.0, -0.9], [0.2, 0.1, -1.0]]])
    far = np.array([[[0.1, 0.0, -0.9], [1.5, 0.0, -1.0]]])  # second sample beyond r_u + r_l
    high = np.array([[[0.0, 0.0, 1.2], [0.0, 0.0, 1.3]]])  # more than r_u + r_l above the motors
    G, ok = par4.task_inertia(np.concatenate([good, far, high, good]))
    np.testing.assert_array_equal(ok, [True, False, False, True])
    assert np.isnan(G[1:3]).all() and np.isfinite(G[[0, 3]]).all()
