"""Independent physics helpers for the test suite.

Everything here is written from the paper (Par4 paper, Sections 2-4) and from
elementary mechanics, not from the library's internals, so the tests compare
the library against a second derivation instead of against itself.
"""

from __future__ import annotations

import numpy as np

SQRT2 = np.sqrt(2.0)
#: Quadrant signs of the motors P_i (legs numbered counter-clockwise from (-,-)).
SX = np.array([-1.0, 1.0, 1.0, -1.0])
SY = np.array([-1.0, -1.0, 1.0, 1.0])
EPS = np.array([1.0, 0.0, 0.0, 1.0])
#: Mirror y -> -y maps leg 1 <-> 4 and 2 <-> 3; mirror x -> -x maps 1 <-> 2, 3 <-> 4.
MIRROR_Y = [3, 2, 1, 0]
MIRROR_X = [1, 0, 3, 2]
EZ = np.array([0.0, 0.0, 1.0])


def radial_units() -> np.ndarray:
    """e_r of each leg, (4, 3): the horizontal unit vector from O towards P_i."""
    return np.stack([SX, SY, np.zeros(4)], axis=-1) / SQRT2


def motor_points(P) -> np.ndarray:
    """P_i, (4, 3) [m]."""
    return P.OP * radial_units() + np.array([0.0, 0.0, P.z_P])


def platform_points(P, p: np.ndarray, vartheta: float | np.ndarray = 0.0) -> np.ndarray:
    """B_i, (..., 4, 3) [m], for end-effector positions p (..., 3): Par4 paper, Eq. 5.

    B_i - P_i = (M_i, N_i, z + z_e - z_P), so B_i = P_i + (M_i, N_i, dz).
    """
    p = np.asarray(p, float)
    vt = np.asarray(vartheta, float)[..., None]
    x, y, z = p[..., 0, None], p[..., 1, None], p[..., 2, None]
    dl = np.array([P.l1, P.l2, P.l2, P.l1])
    bx = x - EPS * P.l - SY * 0.5 * P.h * np.sin(vt / 4) + SX * dl
    by = y + SY * 0.5 * P.h * np.cos(vt / 4) + SY * P.h1
    bz = np.broadcast_to(z + P.z_e, bx.shape)
    return np.stack([bx, by, bz], axis=-1)


def elbow_points(P, q: np.ndarray) -> np.ndarray:
    """A_i, (..., 4, 3) [m]: the upper arm swings in the vertical plane through O
    and P_i, q measured from the horizontal, positive downwards."""
    q = np.asarray(q, float)[..., None]
    return motor_points(P) + P.r_u * (np.cos(q) * radial_units() - np.sin(q) * EZ)


def closure_coefficients(P, p: np.ndarray, vartheta=0.0):
    """I, L, K of I sin q + L cos q + K = 0, derived here from |B - A(q)|^2 = r_l^2."""
    D = platform_points(P, p, vartheta) - motor_points(P)  # B_i - P_i
    er = radial_units()
    I = 2.0 * P.r_u * D[..., 2]
    L = -2.0 * P.r_u * np.sum(D * er, axis=-1)
    K = np.sum(D * D, axis=-1) + P.r_u**2 - P.r_l**2
    return I, L, K


def inverse_kinematics(P, p: np.ndarray, vartheta=0.0) -> np.ndarray:
    """Elbow-outside IK at any rotation vartheta, from the half-angle substitution
    t = tan(q/2) in I sin q + L cos q + K = 0: (K - L) t^2 + 2 I t + (K + L) = 0."""
    I, L, K = closure_coefficients(P, p, vartheta)
    return 2.0 * np.arctan((-I - np.sqrt(I * I - K * K + L * L)) / (K - L))


def elbow_side(P, q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Signed side of the elbow A_i w.r.t. the line P_i -> B_i in the plane of leg i.

    In-plane coordinates (rho along e_r, z up); the 2-D cross product
    (A - P) x (B - P) is negative when A lies on the outer side (away from the
    robot axis) of the line from P to the projection of B: e.g. B straight
    below P and A radially outwards gives rho_A * (-depth) < 0.
    """
    er = radial_units()
    a = elbow_points(P, q) - motor_points(P)
    b = platform_points(P, p) - motor_points(P)
    a2 = np.stack([np.sum(a * er, -1), a[..., 2]], -1)
    b2 = np.stack([np.sum(b * er, -1), b[..., 2]], -1)
    return a2[..., 0] * b2[..., 1] - a2[..., 1] * b2[..., 0]


def equivalent_inertia(P) -> float:
    """I_eq of Eq. 11 [kg m^2]: actuator (motor + gearbox) reflected through K_r,
    the upper arm as a rod about its end, the elbow point mass m_c at r_u."""
    return P.K_r**2 * (P.I_m + P.I_r) + P.m_a * P.r_u**2 / 3.0 + P.m_c * P.r_u**2


def translating_mass(P) -> float:
    """Mass moving with the end effector [kg]: platform, the four forearm ends
    (2 m_C = m_plat + 4 m_c) and the payload.  The same mass must appear in
    the kinetic and in the potential energy (equivalence principle)."""
    return P.m_plat + 4.0 * P.m_c + P.m_p


def kinetic_energy(P, qd: np.ndarray, pd: np.ndarray) -> np.ndarray:
    """K [J] of the lumped model: 1/2 I_eq sum qd^2 + 1/2 m |pd|^2."""
    return 0.5 * equivalent_inertia(P) * np.sum(qd**2, -1) + 0.5 * translating_mass(P) * np.sum(pd**2, -1)


def potential_energy(P, q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """U [J] up to a constant: arm centre of mass at r_u/2, elbow mass m_c at r_u
    (both at height -r_u sin q below the motor axis), translating mass at z."""
    q = np.asarray(q, float)
    arms = -P.g * (0.5 * P.m_a + P.m_c) * P.r_u * np.sin(q)
    return arms.sum(-1) + translating_mass(P) * P.g * np.asarray(p, float)[..., 2]


def straight_move(law, A, B, t):
    """p, pd, pdd (n, len(t), 3) of straight rest-to-rest moves A -> B (n, 3) timed by law."""
    s, sd, sdd = law.profile(np.asarray(t, float))
    A, B = np.atleast_2d(A), np.atleast_2d(B)
    D = (B - A)[:, None, :]
    return A[:, None, :] + s[None, :, None] * D, sd[None, :, None] * D, sdd[None, :, None] * D


def phase_gauss(law, n_nodes: int = 16, t_end: float | None = None):
    """Gauss-Legendre nodes and weights on each phase of the trapezoidal law.

    The acceleration jumps at t1 and T - t3, so each phase (where the
    integrand is smooth) gets its own rule.  With ``t_end`` only [0, t_end]
    is covered (t_end must be a phase boundary for spectral accuracy).
    """
    T = law.T
    edges = [0.0, law.accel_fraction * T, T - law.decel_fraction * T, T]
    if t_end is not None:
        edges = [e for e in edges if e < t_end - 1e-15] + [t_end]
    x, w = np.polynomial.legendre.leggauss(n_nodes)
    ts, ws = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        if b > a:
            ts.append(0.5 * (b - a) * x + 0.5 * (a + b))
            ws.append(0.5 * (b - a) * w)
    return np.concatenate(ts), np.concatenate(ws)


def work_terms(jt, w):
    """W = int sum tau qd, W_f = int sum tau_f qd and gross = int sum |tau_i qd_i|, each (n,),
    of joint histories ``jt`` (tau, tau_friction, qd: (n, n_t, n_joints)) with quadrature weights w."""
    W = np.einsum("k,nki,nki->n", w, jt.tau, jt.qd)
    W_f = np.einsum("k,nki,nki->n", w, jt.tau_friction, jt.qd)
    return W, W_f, np.einsum("k,nki->n", w, np.abs(jt.tau * jt.qd))


def work_balance(robot, law, A, B, t_end=None, n_nodes=16):
    """Mechanical work terms of moves A -> B over [0, t_end] (default: whole move).

    Returns a dict of (n,) arrays: W = int sum tau qd, W_f = int sum tau_f qd,
    gross = int sum |tau_i qd_i|, dU = U(end) - U(start) (robot.potential_energy),
    dU_phys (this module's U), dK_phys (this module's K), feasible.
    """
    t, w = phase_gauss(law, n_nodes, t_end)
    p, pd, pdd = straight_move(law, A, B, t)
    jt = robot.dynamics_operational(p, pd, pdd)
    W, W_f, gross = work_terms(jt, w)
    t_e = np.array([0.0, law.T if t_end is None else t_end])
    pe, pde, pdde = straight_move(law, A, B, t_e)
    je = robot.dynamics_operational(pe, pde, np.zeros_like(pdde))
    qe = robot.inverse_kinematics(pe)
    U = robot.potential_energy(qe, pe)
    P = robot.params
    U_phys = potential_energy(P, qe, pe)
    K_phys = kinetic_energy(P, je.qd, pde)
    return {
        "W": W,
        "W_f": W_f,
        "gross": gross,
        "dU": U[:, 1] - U[:, 0],
        "dU_phys": U_phys[:, 1] - U_phys[:, 0],
        "dK_phys": K_phys[:, 1] - K_phys[:, 0],
        "feasible": jt.feasible & je.feasible,
    }
