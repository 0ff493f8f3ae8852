"""SCARA robot (SCARA paper, Eqs. 3, 12-23, Table 1): kinematics, dynamics,
drives and workspace checked against independent references.

The references are written here from the paper and elementary mechanics:
Pinocchio's CRBA and RNEA on the same lumped-mass arm, finite differences of
the kinematics, energy conservation, the ellipse geometry of Eqs. 8-11 and
the q-axis power of Eq. 23.
"""

from __future__ import annotations

import numpy as np
import pytest

import taskenergy
from taskenergy.errors import InputError
from taskenergy.indexes import trajectory_energy_index
from taskenergy.motion import MotionLaw, quintic_profile
from taskenergy.pipeline import run_pipeline
from taskenergy.sweep import simulate
from taskenergy.tasks import SegmentTask, segment_endpoints

from _physics import work_terms

Z_TASK = -0.1  # task height: q3 = 0.1 m with z_0 = 0


@pytest.fixture(scope="module")
def scara():
    return taskenergy.get_robot("scara")


@pytest.fixture(scope="module")
def make(robot_factory):
    """Factory of (cached) SCARA robots: make(variant=None, **overrides)."""
    return robot_factory("scara")


def _annulus_points(P, n, seed, margin=0.02, z=(-0.25, -0.05)):
    """Random tool positions with r_in + margin <= r <= r_out - margin, polar angle in (-60, 60) deg
    (keeps theta_1 away from the +-pi wrap of atan2)."""
    rng = np.random.default_rng(seed)
    a1, a2 = P.a
    r_in = np.sqrt(a1**2 + a2**2 + 2 * a1 * a2 * np.cos(P.q2_max))
    r = rng.uniform(r_in + margin, a1 + a2 - margin, n)
    ang = rng.uniform(-np.pi / 3, np.pi / 3, n)
    return np.stack([r * np.cos(ang), r * np.sin(ang), rng.uniform(*z, n)], -1)


def _line(A, B, s, sd, sdd):
    """p, pd, pdd (n, n_t, 3) of straight moves A -> B (n, 3) along the normalised law s(t)."""
    D = (B - A)[:, None]
    return A[:, None] + s[None, :, None] * D, sd[None, :, None] * D, sdd[None, :, None] * D


def _reduction(P):
    """K_r [-, -, rad/m]: motor turns 1/k_r times per joint turn; joint 3: 1/k_r3 rad per m, or a
    ball screw of lead [m/rev] behind the 1/k_r3 gear."""
    K = 1.0 / np.array(P.k_r)
    if P.screw_reading == "lead":
        K[2] *= 2 * np.pi / P.screw_lead
    return K


# --------------------------------------------------------------------------
# Dynamics against Pinocchio (Eqs. 14-17)
# --------------------------------------------------------------------------


def _pinocchio_model(pin, P):
    """The same RRP arm in Pinocchio, built from the raw parameters: revolute z, revolute z,
    prismatic -z; lumped point masses at the centres of mass, link inertias about z,
    rotors as armature K_r^2 I_m when the model reflects them into M (else they are
    on the motor shaft, in the drive chain)."""
    (a1, a2), (l1, l2) = P.a, P.l
    rod = P.link_inertia == "rod"
    I_l = [P.m_l[i] * (P.a[i] ** 2 / 12 if rod else P.l[i] ** 2 / 2) for i in range(2)]
    on_quill = P.motor3_mount == "quill"

    def body(m, x, Izz=0.0):
        return pin.Inertia(m, np.array([x, 0.0, 0.0]), np.diag([0.0, 0.0, Izz]))

    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -P.g])
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "theta1")
    model.appendBodyToJoint(j1, body(P.m_l[0], l1, I_l[0]) + body(P.m_m[1], a1), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([a1, 0.0, 0.0])), "theta2")
    link2 = body(P.m_l[1], l2, I_l[1]) + body(0.0 if on_quill else P.m_m[2], P.h_2)
    model.appendBodyToJoint(j2, link2, pin.SE3.Identity())
    j3 = model.addJoint(
        j2, pin.JointModelPrismaticUnaligned(np.array([0.0, 0.0, -1.0])),
        pin.SE3(np.eye(3), np.array([a2, 0.0, 0.0])), "q3",
    )  # fmt: skip
    quill = P.m_l[2] + P.m_p + (P.m_m[2] if on_quill else 0.0)
    model.appendBodyToJoint(j3, body(quill, 0.0), pin.SE3.Identity())
    model.armature = _reduction(P) ** 2 * np.array(P.I_m) * (P.rotor_inertia == "reflected")
    return model


PIN_CASES = [
    ({}, "default"),
    ({"link_inertia": "rod"}, "rod"),
    ({"motor3_mount": "quill", "m_p": 2.0}, "quill+payload"),
    ({"h_2": 0.21, "l": (0.12, 0.2), "a": (0.4, 0.3)}, "other-geometry"),
]


@pytest.mark.parametrize("overrides", [c[0] for c in PIN_CASES], ids=[c[1] for c in PIN_CASES])
def test_mass_matrix_and_torques_match_pinocchio(make, overrides):
    """M(q) (CRBA) and M qdd + C qd + g (RNEA) equal ours to 1e-9 relative, friction off."""
    pin = pytest.importorskip("pinocchio")
    robot = make(**overrides)
    model = _pinocchio_model(pin, robot.params)
    data = model.createData()
    rng = np.random.default_rng(5)
    n = 50
    q = np.stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(-2.5, 2.5, n), rng.uniform(0, 0.3, n)], -1)
    qd, qdd = rng.normal(scale=2.0, size=(n, 3)), rng.normal(scale=10.0, size=(n, 3))
    M = robot.mass_matrix(q)
    tau = robot.inverse_dynamics(q, qd, qdd)
    for k in range(n):
        Mp = pin.crba(model, data, q[k]).copy()
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.abs(M[k] - Mp).max() <= 1e-9 * np.abs(Mp).max()
        tp = pin.rnea(model, data, q[k], qd[k], qdd[k])
        assert np.abs(tau[k] - tp).max() <= 1e-9 * np.abs(tp).max()


def test_hooks_use_the_same_dynamics(scara):
    """The compiled operational hook's torques are inverse_dynamics (with friction) at its own q, qd, qdd."""
    p = _annulus_points(scara.params, 40, 1)
    rng = np.random.default_rng(2)
    v, a = rng.normal(size=p.shape), rng.normal(scale=5, size=p.shape)
    jt = scara.dynamics_operational(p[:, None], v[:, None], a[:, None])
    assert jt.feasible.all()
    tau = scara.inverse_dynamics(jt.q[:, 0], jt.qd[:, 0], jt.qdd[:, 0], friction=True)
    np.testing.assert_allclose(jt.tau[:, 0], tau, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(jt.tau_gravity[:, 0], np.tile([0, 0, -9.81 * 1.0], (40, 1)), atol=1e-12)


# --------------------------------------------------------------------------
# Kinematics (Fig. 4, Eq. 12)
# --------------------------------------------------------------------------


@pytest.mark.parametrize("elbow", ["right", "left"])
def test_ik_round_trip_both_branches(make, elbow):
    """FK(IK(p)) = p; theta_2 has the branch's sign; |elbow| = a1 and |tool - elbow| = a2."""
    robot = make(elbow=elbow)
    P = robot.params
    p = _annulus_points(P, 500, 3, margin=1e-3)
    q = robot.inverse_kinematics(p)
    assert np.all(np.isfinite(q))
    assert np.all(np.sign(q[:, 1]) == (1 if elbow == "right" else -1))
    assert np.abs(robot.forward_kinematics(q) - p).max() < 1e-12
    a1, a2 = P.a
    E = a1 * np.stack([np.cos(q[:, 0]), np.sin(q[:, 0])], -1)
    np.testing.assert_allclose(np.linalg.norm(p[:, :2] - E, axis=-1), a2, atol=1e-12)
    np.testing.assert_allclose(q[:, 2], P.z_0 - p[:, 2], atol=1e-15)


def test_branches_reach_the_same_point_mirrored(make):
    """Both branches reach p; theta_2 flips sign and the elbow mirrors about the base-tool line."""
    p = _annulus_points(make().params, 200, 4)
    qr, ql = make(elbow="right").inverse_kinematics(p), make(elbow="left").inverse_kinematics(p)
    np.testing.assert_allclose(qr[:, 1], -ql[:, 1], atol=1e-12)
    phi = np.arctan2(p[:, 1], p[:, 0])
    np.testing.assert_allclose(qr[:, 0] - phi, -(ql[:, 0] - phi), atol=1e-12)


def test_unreachable_points_are_nan(scara):
    P = scara.params
    p = np.array(
        [[0.71, 0.0, Z_TASK], [0.1, 0.1, Z_TASK], [0.0, 0.0, Z_TASK], [0.4, 0.1, 0.05], [0.4, 0.1, -0.35]]
    )  # beyond r_out, inside r_in, at the axis, above and below the stroke
    assert np.all(np.isnan(scara.inverse_kinematics(p)))
    edge = np.array([[P.r_out, 0, Z_TASK], [0, P.r_in * (1 + 1e-9), Z_TASK]])
    assert np.all(np.isfinite(scara.inverse_kinematics(edge)))


def test_jacobian_is_fk_derivative(scara):
    """Eq. 12: position rows are d FK / dq (4th-order central differences); J_6 = (1, 1, 0)."""
    rng = np.random.default_rng(6)
    q = np.stack([rng.uniform(-3, 3, 100), rng.uniform(-2.5, 2.5, 100), rng.uniform(0, 0.3, 100)], -1)
    J = scara.jacobian(q)
    h = 1e-4
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fk = lambda s: scara.forward_kinematics(q + s * e)
        fd = (-fk(2) + 8 * fk(1) - 8 * fk(-1) + fk(-2)) / (12 * h)
        assert np.abs(J[:, :3, j] - fd).max() < 1e-11
    np.testing.assert_array_equal(J[:, 3:, :], np.broadcast_to([[0, 0, 0], [0, 0, 0], [1, 1, 0]], (100, 3, 3)))


def _points_and_motion(scara, n=200, seed=7):
    rng = np.random.default_rng(seed)
    p = _annulus_points(scara.params, n, seed, margin=0.05)
    return p, rng.normal(scale=0.5, size=(n, 3)), rng.normal(scale=3.0, size=(n, 3))


def test_joint_velocity_is_ik_derivative(scara):
    """qd = J^-1 pd equals the directional derivative of IK along pd."""
    p, v, a = _points_and_motion(scara)
    jt = scara.dynamics_operational(p[:, None], v[:, None], a[:, None])
    assert jt.feasible.all()
    h = 1e-5
    ik = lambda e: scara.inverse_kinematics(p + e * v)
    fd = (-ik(2 * h) + 8 * ik(h) - 8 * ik(-h) + ik(-2 * h)) / (12 * h)
    assert np.abs(jt.qd[:, 0] - fd).max() < 1e-8 * np.abs(fd).max()


@pytest.mark.parametrize("with_accel", [True, False], ids=["pdd", "pdd=0"])
def test_joint_acceleration_is_second_ik_derivative(scara, with_accel):
    """qdd = J^-1 (pdd - Jd qd) equals d2/de2 IK(p + e pd + e^2/2 pdd); with pdd = 0 only Jd qd is left."""
    p, v, a = _points_and_motion(scara)
    a = a if with_accel else 0 * a
    qdd = scara.dynamics_operational(p[:, None], v[:, None], a[:, None]).qdd[:, 0]
    h = 1e-3
    ik = lambda e: scara.inverse_kinematics(p + e * v + 0.5 * e * e * a)
    fd = (-ik(2 * h) + 16 * ik(h) - 30 * ik(0) + 16 * ik(-h) - ik(-2 * h)) / (12 * h * h)
    assert np.abs(qdd - fd).max() < 1e-6 * np.abs(fd).max()
    if not with_accel:
        assert np.abs(qdd).max() > 0.1  # the velocity-product term is really tested


def test_qdd_is_time_derivative_of_qd(scara):
    """Along poly5 straight moves qdd(t) = d qd / dt."""
    law = MotionLaw(kind="poly5", T=0.8)
    A = np.array([[0.45, -0.2, -0.05], [0.3, 0.3, -0.1], [0.55, 0.1, -0.2]])
    B = np.array([[0.35, 0.2, -0.2], [0.55, 0.0, -0.1], [0.3, -0.15, -0.1]])
    t0, h = np.array([0.1, 0.3, 0.45, 0.7]), 1e-5
    ts = (t0[:, None] + h * np.arange(-2, 3)[None, :]).ravel()
    jt = scara.dynamics_operational(*_line(A, B, *law.profile(ts)))
    assert jt.feasible.all()
    qd, qdd = jt.qd.reshape(3, 4, 5, 3), jt.qdd.reshape(3, 4, 5, 3)[:, :, 2]
    fd = (qd[:, :, 0] - 8 * qd[:, :, 1] + 8 * qd[:, :, 3] - qd[:, :, 4]) / (12 * h)
    assert np.abs(fd - qdd).max() < 1e-7 * np.abs(qdd).max()


# --------------------------------------------------------------------------
# Energy conservation (Eqs. 13-17)
# --------------------------------------------------------------------------

#: Rest-to-rest moves: three planar (Delta U = 0), two with the quill moving down and up.
MOVES_A = np.array(
    [[0.45, -0.20, -0.10], [0.30, 0.30, -0.10], [0.60, 0.00, -0.10], [0.40, 0.25, -0.05], [0.50, -0.1, -0.25]]
)
MOVES_B = np.array(
    [[0.35, 0.20, -0.10], [0.55, 0.00, -0.10], [0.25, -0.20, -0.10], [0.30, -0.15, -0.25], [0.45, 0.2, -0.05]]
)
PLANAR = [0, 1, 2]


def _work_balance(robot, A, B, T=0.8, t_end=None, n_nodes=40):
    """Work terms of poly5 rest-to-rest straight moves A -> B over [0, t_end] (Gauss-Legendre):
    W = int tau . qd, W_f = int tau_f . qd, gross = int sum |tau_i qd_i|, dU and dK (independent U)."""
    t_end = T if t_end is None else t_end
    x, w = np.polynomial.legendre.leggauss(n_nodes)
    t, w = 0.5 * t_end * (x + 1), 0.5 * t_end * w
    jt = robot.dynamics_operational(*_line(A, B, *quintic_profile(t, T)))
    s_e, sd_e, _ = quintic_profile(np.array([0.0, t_end]), T)
    p_e, pd_e, _ = _line(A, B, s_e, sd_e, sd_e)
    q_e = robot.inverse_kinematics(p_e)
    qd_e = robot.dynamics_operational(p_e, pd_e, 0 * pd_e).qd
    P = robot.params
    m_quill = P.m_l[2] + P.m_p + (P.m_m[2] if P.motor3_mount == "quill" else 0.0)
    K = robot.kinetic_energy(q_e, qd_e, p_e, pd_e)
    W, W_f, gross = work_terms(jt, w)
    return {
        "W": W,
        "W_f": W_f,
        "gross": gross,
        "dU": P.g * m_quill * (p_e[:, 1, 2] - p_e[:, 0, 2]),
        "dK": K[:, 1] - K[:, 0],
        "feasible": jt.feasible,
    }


@pytest.mark.parametrize(
    "overrides",
    [{}, {"f_s": 0.0, "f_v": 0.0}, {"motor3_mount": "quill", "m_p": 3.0, "screw_reading": "lead", "screw_lead": 2.0}],
    ids=["default", "frictionless", "quill+payload"],
)
def test_energy_balance_rest_to_rest(make, overrides):
    """int tau . qd dt = Delta U + friction work (1e-6 of the gross work) on planar and vertical poly5 moves."""
    b = _work_balance(make(**overrides), MOVES_A, MOVES_B)
    assert b["feasible"].all()
    residual = b["W"] - b["dU"] - b["W_f"]
    assert np.all(np.abs(residual) <= 1e-6 * b["gross"]), residual / b["gross"]
    assert np.all(b["dU"][PLANAR] == 0)
    assert np.all(np.abs(b["dU"][3:]) > 1e-4 * b["gross"][3:])  # gravity: > 100x the tolerance
    if "f_s" in overrides:
        assert np.all(b["W_f"] == 0)


def test_energy_balance_over_first_half(scara):
    """Over [0, T/2] the kinetic energy 1/2 qd^T M qd is not zero at the end:
    int tau . qd = Delta K + Delta U + friction work (checks C against M)."""
    b = _work_balance(scara, MOVES_A[PLANAR], MOVES_B[PLANAR], t_end=0.4)
    residual = b["W"] - b["dK"] - b["dU"] - b["W_f"]
    assert np.all(b["dK"] > 0.1 * b["gross"])
    assert np.all(np.abs(residual) <= 1e-6 * b["gross"]), residual / b["gross"]


@pytest.mark.parametrize("side", ["motor", "joint"])
def test_friction_side(make, side):
    """On the joint side (Eq. 16 as printed) f_s sgn(qd) + f_v qd are in the joint dynamics; on the
    motor shaft they are not (the drive chain carries them, before the gearbox)."""
    robot = make(friction_side=side)
    P = robot.params
    q = np.array([[0.3, 1.0, 0.1], [-1.0, -2.0, 0.2]])
    qd = np.array([[0.5, -0.7, 0.01], [-0.2, 0.0, -0.03]])
    tau_f = robot.inverse_dynamics(q, qd, 0 * qd, friction=True) - robot.inverse_dynamics(q, qd, 0 * qd)
    on_joint = side == "joint"
    expect = on_joint * (np.array(P.f_s) * np.sign(qd) + np.array(P.f_v) * qd)
    np.testing.assert_allclose(tau_f, expect, rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(robot.drive().f_v, (not on_joint) * np.array(P.f_v))


def test_friction_is_dissipative(scara):
    jt = scara.dynamics_operational(*_line(MOVES_A, MOVES_B, *quintic_profile(np.linspace(0, 0.8, 50), 0.8)))
    assert np.all(jt.tau_friction * jt.qd >= 0)


# --------------------------------------------------------------------------
# Operational-space inertia (Eqs. 3, 8-11)
# --------------------------------------------------------------------------


def test_task_inertia_is_kinetic_energy(scara):
    """1/2 v^T G v = 1/2 qd^T M qd of joints 1-2 with qd = d IK / dt (finite differences) for v in the plane."""
    rng = np.random.default_rng(8)
    p = _annulus_points(scara.params, 100, 8, margin=0.05)
    G, ok = scara.task_inertia(p[None])
    assert ok.all()
    v = rng.normal(size=(100, 3))
    v[:, 2] = 0.0
    h = 1e-5
    ik = lambda e: scara.inverse_kinematics(p + e * v)
    qd = (-ik(2 * h) + 8 * ik(h) - 8 * ik(-h) + ik(-2 * h)) / (12 * h)
    K = scara.kinetic_energy(ik(0), qd, p, v)
    KG = 0.5 * np.einsum("ni,nij,nj->n", v[:, :2], G[0], v[:, :2])
    np.testing.assert_allclose(KG, K, rtol=1e-8)
    G_q, ok_q = scara.task_inertia(p[None], scara.inverse_kinematics(p)[None])
    assert ok_q.all()
    np.testing.assert_allclose(G_q, G, rtol=1e-12)


def test_lei_minimum_is_one_over_major_axis(scara):
    """LEI(theta) = sqrt(u^T G u), u = (cos theta, sin theta), is Eq. 11 with a, b from the eigenvalues
    of G; its minimum over directions is 1/a, reached along the major axis (theta = phi)."""
    p = _annulus_points(scara.params, 30, 9, margin=0.05)
    G = scara.task_inertia(p[None])[0][0]
    th = np.linspace(0, np.pi, 3601)
    u = np.stack([np.cos(th), np.sin(th)], -1)
    for Gk in G:
        lam, vec = np.linalg.eigh(Gk)
        a, b = 1 / np.sqrt(lam[0]), 1 / np.sqrt(lam[1])
        phi = np.arctan2(vec[1, 0], vec[0, 0])
        lei = np.sqrt(np.einsum("ti,ij,tj->t", u, Gk, u))
        beta = np.arctan(a / b * np.tan(th - phi))
        eq11 = (a**2 * np.cos(beta) ** 2 + b**2 * np.sin(beta) ** 2) ** -0.5
        np.testing.assert_allclose(lei, eq11, rtol=1e-9)
        assert abs(lei.min() - 1 / a) < 1e-6 / a
        best = u[np.argmin(lei)]
        assert abs(abs(best @ vec[:, 0]) - 1) < 1e-6


# --------------------------------------------------------------------------
# Workspace feasibility of placed tasks
# --------------------------------------------------------------------------


def _joint_space_move(robot, A, B, n=100, T=0.8):
    """Joint-space poly5 move between IK(A) and IK(B): (JointTrajectory, tool path)."""
    law = quintic_profile(np.linspace(0, T, n), T)
    return robot.dynamics_joint(*_line(robot.inverse_kinematics(A), robot.inverse_kinematics(B), *law))


def test_feasibility_of_hand_checked_cells(scara):
    """r_in = 0.181 m, r_out = 0.70 m, L = 0.28 m, phi = 0 (each cell by hand):
    (d, theta) = (0.5, pi/2) ends at r = 0.519: feasible; (0.15, pi/2) ends at r = 0.205 but its
    midpoint is at 0.15 < r_in: infeasible; (0.2, 0) starts at 0.06: infeasible; (0.65, 0) ends at
    0.79: infeasible; (0.555, 0) ends at 0.695: feasible; (0.565, 0) ends at 0.705: infeasible."""
    d = np.array([0.5, 0.15, 0.2, 0.65, 0.555, 0.565])
    th = np.array([np.pi / 2, np.pi / 2, 0, 0, 0, 0])
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=101)
    res = run_pipeline(scara, task, d, np.zeros(6), th, np.full(6, Z_TASK))
    np.testing.assert_array_equal(res.energy.feasible, [True, False, False, False, True, False])
    assert np.all(np.isfinite(res.energy.E_e[[0, 4]])) and np.all(np.isnan(res.energy.E_e[[1, 2, 3, 5]]))
    # planned in joint space, the chord crossing the inner circle becomes a feasible arc
    joint_task = task.model_copy(update={"space": "joint"})
    joint = run_pipeline(scara, joint_task, d, np.zeros(6), th, np.full(6, Z_TASK))
    np.testing.assert_array_equal(joint.energy.feasible, [True, True, False, False, True, False])


def test_joint_space_move_around_the_inner_circle_is_feasible(scara):
    """The chord (0.15, pi/2) crosses the inner circle, but the joint-space move between the same end
    points is an arc that stays outside it: feasible, while the straight line is not."""
    A, B = segment_endpoints(0.15, 0.0, np.pi / 2, Z_TASK, 0.28)
    jt, pos = _joint_space_move(scara, A, B)
    assert jt.feasible.all()
    r = np.linalg.norm(pos[0, :, :2], axis=-1)
    assert r.min() >= scara.params.r_in - 1e-12
    np.testing.assert_allclose(pos[0, [0, -1]], np.concatenate([A, B]), atol=1e-12)
    assert not scara.dynamics_operational(*_line(A, B, *quintic_profile(np.linspace(0, 0.8, 100), 0.8))).feasible[0]


def test_joint_limit_makes_joint_move_infeasible(scara):
    """A joint move that swings theta_2 past q2_max = 150 deg is infeasible, and one inside is not."""
    n = 50
    q0, q1 = np.array([[0.0, 1.0, 0.1]] * 3), np.array([[0.5, 2.5, 0.1], [0.5, 2.7, 0.1], [0.5, 2.5, 0.35]])
    jt, _ = scara.dynamics_joint(*_line(q0, q1, *quintic_profile(np.linspace(0, 0.8, n), 0.8)))
    np.testing.assert_array_equal(jt.feasible, [True, False, False])


def test_near_singular_straight_move_is_infeasible(make):
    """A radial move (d, theta) = (0.55, 0) reaches r = 0.69 m, where cos theta_2 = 0.943 and
    |sin theta_2| = 0.332: feasible with the default tolerance 1e-3, infeasible (masked) with
    singularity_tol = 0.4, the energy and the TEI alike; the joint-space move does not invert J."""
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=101)
    one = dict(d=np.array([0.55]), phi=np.zeros(1), theta=np.zeros(1), z=np.full(1, Z_TASK))
    for tol, feasible in ((1e-3, True), (0.4, False)):
        robot = make(singularity_tol=tol)
        assert run_pipeline(robot, task, **one).energy.feasible[0] == feasible
        A, B = segment_endpoints(0.55, 0.0, 0.0, Z_TASK, 0.28)
        assert trajectory_energy_index(robot, task, A.reshape(-1, 3), B.reshape(-1, 3))[1][0] == feasible
    joint_task = task.model_copy(update={"space": "joint"})
    assert run_pipeline(make(singularity_tol=0.4), joint_task, **one).energy.feasible[0]


# --------------------------------------------------------------------------
# Drives (Eqs. 18-23)
# --------------------------------------------------------------------------


@pytest.mark.parametrize("variant", [None, "printed-emf", "printed"])
def test_electric_power_is_eq23(make, variant):
    """Per-sample power = 3/(2 eta_d) (R i^2 + k qd_m i), i = tau_m / k_t, tau_m from Eq. 18 plus the
    rotor and motor-shaft friction where they act on the motor shaft (k = k_t by default, 3/2 k_e ... written here as the printed k_e with the 3/2 outside)."""
    robot = make(variant)
    P = robot.params
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=60)
    tr = simulate(robot, task, d=0.5, phi=0.0, theta=1.0, z=Z_TASK)
    assert tr.feasible
    printed_ratio = P.ratio_reading == "printed"
    K = np.array(P.k_r) if printed_ratio else 1 / np.array(P.k_r)
    if P.screw_reading == "lead":
        K[2] *= 2 * np.pi / P.screw_lead
    eta = np.array(P.eta_r)
    tau, qd = tr.tau, tr.qd
    if P.gear_efficiency == "printed":
        tau_m = eta * tau / K
    else:
        tau_m = np.where(tau * qd >= 0, tau / (K * eta), tau * eta / K)
    if P.rotor_inertia == "motor":  # on the motor shaft, before the gearbox
        tau_m = tau_m + np.array(P.I_m) * K * tr.qdd
    if P.friction_side == "motor":
        tau_m = tau_m + np.array(P.f_v) * K * qd + np.array(P.f_s) * np.sign(qd)
    i = tau_m / np.array(P.k_t)
    k = np.array(P.k_e) if P.back_emf == "printed" else np.array(P.k_t) / 1.5
    p_q = 1.5 * (np.array(P.R) * i**2 + k * K * qd * i)
    eta_d = np.array(P.eta_d)
    braking = eta_d if P.regen_efficiency == "lossy" else 1 / eta_d
    expect = np.where(p_q >= 0, p_q / eta_d, p_q * braking)
    np.testing.assert_allclose(tr.power, expect, rtol=1e-12, atol=1e-12 * np.abs(expect).max())
    assert tr.regeneration == "per_axis" and abs(tr.energy - tr.E_e) < 1e-12 * abs(tr.E_e)


@pytest.mark.parametrize("variant", [None, "paper"])
def test_holding_energy_is_the_quill_against_gravity(make, variant):
    """At rest only the quill's weight loads a drive: i_3 = m_quill g / (K_r3 eta_r3 k_t3), so
    E_hold = 3/2 R_3 i_3^2 / eta_d3 * T (m_quill = 1 kg by default, 3.5 kg with motor 3 on the
    quill).  In a planar move joint 3 does not move, so motor 3's energy is exactly E_hold."""
    robot = make(variant)
    P = robot.params
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=60)
    tr = simulate(robot, task, d=0.5, phi=0.0, theta=1.0, z=Z_TASK)
    i3 = P.m_quill * P.g / (P.K_r[2] * P.eta_r[2] * P.k_t[2])
    assert tr.E_hold == pytest.approx(1.5 * P.R[2] * i3**2 / P.eta_d[2] * 0.8, rel=1e-12)
    assert tr.E_c_motor[2] == pytest.approx(tr.E_hold, rel=1e-12)
    assert P.m_quill == (3.5 if variant == "paper" else 1.0)


def test_power_consistent_drive_has_no_emf_mismatch(scara, make):
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8), n_samples=100)
    for robot, zero in ((scara, True), (make("printed-emf"), False)):
        b = simulate(robot, task, d=0.5, phi=0.0, theta=1.0, z=Z_TASK).breakdown
        assert (abs(b["emf_mismatch"]) < 1e-12) == zero
        assert abs(sum(b.values()) - simulate(robot, task, d=0.5, phi=0.0, theta=1.0, z=Z_TASK).energy) < 1e-9


# --------------------------------------------------------------------------
# Parameter file and validation
# --------------------------------------------------------------------------


def test_table1_is_shipped_as_printed(scara):
    P = scara.params
    assert P.a == (0.35, 0.35) and P.m_l == (9.0, 8.0, 1.0) and P.m_m == (7.1, 6.3, 2.5)
    np.testing.assert_allclose(P.k_r, (1 / 80, 1 / 50, 1 / 50))
    np.testing.assert_allclose(P.K_r, (80, 50, 50))
    np.testing.assert_allclose(scara.with_overrides(screw_reading="lead").params.K_r, (80, 50, 2 * np.pi / 0.02 * 50))
    assert P.k_e == (0.16, 0.16, 0.12) and P.k_t == (0.28, 0.28, 0.21) and P.R == (0.39, 0.39, 1.67)
    assert scara.regeneration == "per_axis"
    assert abs(P.r_in - 0.35 * 2 * np.cos(np.radians(75))) < 1e-12 and P.r_out == 0.7


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"m_l": (9.0, -1.0, 1.0)}, "m_l"),
        ({"eta_r[2]": 1.5}, "eta_r"),
        ({"a[1]": 0.0}, "a"),
        ({"q2_max": 4.0}, "q2_max"),
        ({"screw_lead": 0.0}, "screw_lead"),
        ({"elbow": "up"}, "elbow"),
        ({"friction_side": "both"}, "friction_side"),
        ({"k_t[4]": 0.3}, "k_t[4]"),
        ({"no_such_parameter": 1.0}, "no_such_parameter"),
    ],
)
def test_bad_parameter_is_named(overrides, field):
    with pytest.raises(InputError) as exc:
        taskenergy.get_robot("scara", None, overrides)
    assert field in str(exc.value)


def test_per_joint_override_changes_only_that_joint(scara):
    r = taskenergy.get_robot("scara", None, {"m_l[2]": 5.0})
    assert r.params.m_l == (9.0, 5.0, 1.0)
    changed = {k for k, v in r.params.model_dump().items() if v != getattr(scara.params, k)}
    assert changed == {"m_l"}
    # a joint-3 friction override changes the friction of joint 3 only
    f = taskenergy.get_robot("scara", None, {"f_v[3]": 1e-3})
    diff = f.drive().f_v - scara.drive().f_v
    assert diff[0] == 0 and diff[1] == 0 and diff[2] != 0


@pytest.mark.parametrize("space", ["operational", "joint"])
def test_motor_side_terms_are_not_scaled_by_gear_efficiency(make, space):
    """Rotor inertia and motor-shaft friction act before the gearbox: the motor current is
    (tau_links / (K_r eta_r) [motoring; tau eta_r / K_r braking] + I_m qdd_m + f_v qd_m + f_s sgn qd_m) / K_t,
    with tau_links the rigid-body torques of the links alone (a model without rotors and friction).
    Dividing the rotor and friction torques by eta_r as well (the reading before the shared
    chain) is off by about 4 % of the current of a fast move and fails this test."""
    robot = make()
    P, dv = robot.params, robot.drive()
    bare = make(I_m=0.0, f_v=0.0, f_s=0.0)
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.5), n_samples=101, space=space)
    res = simulate(robot, task, d=0.5, phi=0.0, theta=1.2, z=-0.1)
    assert res.feasible
    tau = bare.inverse_dynamics(res.q, res.qd, res.qdd, friction=True)
    np.testing.assert_allclose(res.tau, tau, rtol=1e-9, atol=1e-9 * np.abs(tau).max())
    K = np.array(P.K_r)
    qd_m, qdd_m = K * res.qd, K * res.qdd
    eta = np.array(P.eta_r)
    through_gear = np.where(tau * res.qd >= 0, tau / (K * eta), tau * eta / K)
    tau_m = through_gear + np.array(P.I_m) * qdd_m + np.array(P.f_v) * qd_m + np.array(P.f_s) * np.sign(qd_m)
    np.testing.assert_allclose(res.current, tau_m / dv.K_t, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("law", ["trapezoidal", "poly3"])
def test_joint_space_tool_rates_are_the_jacobian_of_the_joint_rates(scara, law):
    """A joint-space move's tool velocity is J(q) qd and its acceleration J(q) qdd + Jd qd (Eq. 12
    and its time derivative, Jd qd from J along qd), at every sample: 0 at rest, and the
    trapezoidal law's jumps in acceleration kept at its duplicated phase nodes.  Until
    2026-12-25 they were differences of the path along time, 0.02 m/s at rest and the jumps
    smeared into ramps."""
    task = SegmentTask(L=0.28, law=MotionLaw(kind=law, T=0.8), n_samples=61, space="joint")
    tr = simulate(scara, task, d=0.5, phi=0.0, theta=0.5, z=Z_TASK)
    J = scara.jacobian(tr.q)[:, :3]
    eps = 1e-6
    Jd = (scara.jacobian(tr.q + eps * tr.qd)[:, :3] - scara.jacobian(tr.q - eps * tr.qd)[:, :3]) / (2 * eps)
    v = np.einsum("nij,nj->ni", J, tr.qd)
    a = np.einsum("nij,nj->ni", J, tr.qdd) + np.einsum("nij,nj->ni", Jd, tr.qd)
    assert np.abs(tr.pd - v).max() < 1e-7 * np.abs(v).max()
    assert np.abs(tr.pdd - a).max() < 1e-6 * np.abs(a).max()
    assert np.all(tr.pd[[0, -1]] == 0.0)
    if law == "trapezoidal":  # a jump at t1 and t2: equal times, different accelerations
        (twins,) = np.nonzero(np.diff(tr.t) == 0.0)
        assert twins.size == 2 and np.all(np.abs(tr.pdd[twins] - tr.pdd[twins + 1]).max(axis=1) > 0.1)
