"""Par4-family 4-DOF delta-like parallel robot (Scalera et al. 2020, "Par4 paper").

Kinematics (Eqs. 1-10), lumped-mass dynamics (Eqs. 11-15) and the parameter
set of Tables 1-2.  Each equation is one compiled function; the robot hooks
below call them for every time sample of every placed task.

Frame and conventions (docs/model-notes.md, Par4 section): base frame O with z
up; motor i sits at P_i = OP (sx_i, sy_i)/sqrt(2) at height z_P, numbered
counter-clockwise from the (-,-) quadrant, so sx = (-1, 1, 1, -1) and
sy = (-1, -1, 1, 1); the upper arm swings in the vertical plane through O and
P_i and ``q_i`` is measured from the horizontal, positive downwards (the
convention that makes Eq. 4 the closure equation).  The fourth DOF (the
end-effector rotation) is held at zero in operational-space planning; in
joint-space planning it follows from the joints by forward kinematics.

The robot hooks of :mod:`taskenergy.robots.base` are :func:`par4_trajectory`
(operational space), :func:`par4_joint_trajectory` (joint space) and
:func:`par4_task_inertia`; they share the leg stage (Eqs. 5, 8, 9, 11) and
the platform stage (Eqs. 13-15).
"""

from __future__ import annotations

from typing import ClassVar, Literal, NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload
from pydantic import Field

from .._jit import HOOK_OPTIONS, entry, kernel
from ..drives import DriveArrays
from ..sincos import sincos
from .base import (
    WORK_ROWS, Parameters, RobotModel, direction_inertia, direction_inertia_from_task_inertia, joint_trajectory,
    motion_inertia, motion_inertia_from_tool_path, operational_trajectory, task_inertia, tool_path,
)

SQRT2 = np.sqrt(2.0)
#: Quadrant signs of the motor positions and the leg constants of Eq. 5.
SX = np.array([-1.0, 1.0, 1.0, -1.0])
SY = np.array([-1.0, -1.0, 1.0, 1.0])
EPS = np.array([1.0, 0.0, 0.0, 1.0])


def rate_term(a, rate):
    """``a * rate``: the term of the platform rotation's rate in Eqs. 7, 10, 13-14, or -0.0 where
    the rate is None (the rotation held, as operational-space planning holds it).

    x + (-0.0) is x for every x, so the compiler drops a held term, which it may not do for
    x * 0.0 (NaN or inf times 0 is NaN): 3-4 % of a Par4 map (docs/model-notes.md, Par4 section 2).
    """
    return -0.0 if rate is None else a * rate


@overload(rate_term)
def _rate_term(a, rate):
    if isinstance(rate, types.NoneType):
        return lambda a, rate: -0.0
    return lambda a, rate: a * rate


def _p(value_range: str, symbol: str, unit: str, description: str, **kw: float) -> Field:
    return Field(
        description=f"{description} ({value_range})",
        json_schema_extra={"symbol": symbol, "unit": unit},
        **kw,
    )


class Par4Parameters(Parameters):
    """Tables 1-2 of the Par4 paper and the modelling options (SI units)."""

    OP: float = _p("> 0", "OP_i", "m", "distance from O to each motor axis", gt=0)
    r_u: float = _p("> 0", "r_{u,i}", "m", "upper-arm length", gt=0)
    r_l: float = _p("> 0", "r_{l,i}", "m", "forearm length", gt=0)
    z_P: float = _p("|z_P| <= 1", "z_{P_i}", "m", "height of the motor axes", ge=-1, le=1)
    z_e: float = _p(">= 0", "z_e", "m", "end-effector plane to B_i plane", ge=0)
    l: float = _p(">= 0", "l", "m", "offset of the end effector along x", ge=0)
    l1: float = _p(">= 0", "l_1", "m", "half length, bar of legs 1 and 4", ge=0)
    l2: float = _p(">= 0", "l_2", "m", "half length, bar of legs 2 and 3", ge=0)
    h: float = _p(">= 0", "h", "m", "platform linkage length", ge=0)
    h1: float = _p(">= 0", "h_1", "m", "offset of B_i from the bar axis", ge=0)
    K_t: float = _p("> 0", "K_t", "N m/A", "motor torque constant", gt=0)
    K_e: float = _p("> 0", "K_e", "V s/rad", "motor back-emf constant", gt=0)
    R: float = _p(">= 0", "R", "Ohm", "winding resistance", ge=0)
    I_m: float = _p(">= 0", "I_m", "kg m^2", "motor rotor inertia", ge=0)
    f_s: float = _p(">= 0", "f_s", "N m", "Coulomb friction torque", ge=0)
    f_v: float = _p(">= 0", "f_v", "N m s/rad", "viscous friction coefficient", ge=0)
    eta_d: float = _p("(0, 1]", "eta_d", "-", "driver efficiency", gt=0, le=1)
    g: float = _p(">= 0", "g", "m/s^2", "gravitational acceleration", ge=0)
    K_r: float = _p(">= 1", "K_r", "-", "reduction ratio", ge=1)
    I_r: float = _p(">= 0", "I_r", "kg m^2", "gearbox inertia (motor side)", ge=0)
    m_a: float = _p(">= 0", "m_a", "kg", "upper-arm mass", ge=0)
    m_c: float = _p(">= 0", "m_c", "kg", "lumped forearm mass at each end", ge=0)
    m_plat: float = _p(">= 0", "m_plat", "kg", "platform mass", ge=0)
    m_p: float = _p(">= 0", "m_p", "kg", "payload mass", ge=0)
    I_p: float = _p(">= 0", "I_p", "kg m^2", "payload inertia about z", ge=0)
    ik_formula: Literal["atan", "printed-arcsin"] = Field(
        "atan", description="Eq. 6: 2 atan (solves Eq. 3) or the printed 2 arcsin"
    )
    arm_gravity: Literal["potential", "printed"] = Field(
        "potential", description="Eq. 11 gravity torque: dU/dq (consistent) or +g M_arm cos q as printed"
    )
    platform_inertia: Literal["lumped", "printed"] = Field(
        "lumped", description="Eq. 13: 2 m_C in inertia and weight, or m_plat inertia / 2 m_C weight"
    )
    back_emf: Literal["kt", "printed"] = Field(
        "kt", description="Eq. 17 back-emf constant: K_t (power-consistent) or the printed K_e"
    )
    friction_side: Literal["motor", "joint"] = Field(
        "motor", description="f_s, f_v act on the motor shaft (x K_r, K_r^2 at the joint) or the joint"
    )
    actuator_inertia: Literal["motor+gearbox", "motor"] = Field(
        "motor+gearbox", description="I_act in I_eq of Eq. 11: I_m + I_r, or I_m"
    )
    regen_efficiency: Literal["lossy", "printed"] = Field(
        "lossy", description="Eq. 18 for braking power: times eta_d (lossy) or divided by eta_d (printed)"
    )
    singularity_tol: float = _p(
        "(0, 0.5)", "-", "-", "smallest |sin| of arm/forearm angle and of J_X kept", gt=0, lt=0.5
    )

    @property
    def m_C(self) -> float:
        """Lumped mass of each platform half [kg]: m_C = m_D = m_plat/2 + 2 m_c (Section 2.2)."""
        return 0.5 * self.m_plat + 2.0 * self.m_c

    def table(self) -> list[dict]:
        rows = super().table()
        rows.append(
            {
                "name": "m_C",
                "symbol": "m_C",
                "value": self.m_C,
                "unit": "kg",
                "description": "point mass (platform) = m_plat/2 + 2 m_c (derived; Table 2: 2.23)",
            }
        )
        return rows


# --------------------------------------------------------------------------
# Kinematics, one function per equation
# --------------------------------------------------------------------------


@kernel
def ik_offsets(x, y, c4, s4, x_P, y_P, sx, sy, eps, dl, dh, l, h):
    """M_i, N_i [m]: Par4 paper, Eq. 5 (horizontal offset B_i - P_i).

    ``c4, s4`` are cos(vartheta/4), sin(vartheta/4); ``sx, sy`` are
    sign(x_P_i), sign(y_P_i); ``eps, dl, dh`` are the i-th entries of
    epsilon = (1, 0, 0, 1), Delta l = (l1, l2, l2, l1), Delta h = (h1, ...).
    """
    M = x - eps * l - sy * 0.5 * h * s4 + sx * dl - x_P
    N = y + sy * 0.5 * h * c4 + sy * dh - y_P
    return M, N


@kernel
def ik_coefficients(M, N, dz, sx, sy, r_u, r_l):
    """I_i, L_i, K_i of the closure equation: Par4 paper, Eq. 4.

    ``dz = z + z_e - z_P`` [m] is the height of B_i above the motor axis.
    """
    I = 2.0 * dz * r_u
    L = -SQRT2 * (M * sx + N * sy) * r_u
    K = M * M + N * N + dz * dz + r_u * r_u - r_l * r_l
    return I, L, K


@kernel
def joint_angle(I, L, K, printed_arcsin, with_angle):
    """Actuated joint angle q_i [rad] solving Eq. 3: Par4 paper, Eq. 6.

    q = 2 atan(t), t = (-I - sqrt(Delta)) / (K - L), Delta = I^2 - K^2 + L^2:
    the half-angle-tangent solution of I sin q + L cos q + K = 0, on the
    branch with the elbow outside the line P_i B_i.  ``printed_arcsin`` uses
    the 2 arcsin printed in the paper, which does not solve Eq. 3.

    Where I <= 0 (the platform below the motor) t is evaluated as the equal
    (K + L) / (sqrt(Delta) - I), which does not lose precision where K ~ L.
    With t = u / v (u, v the numerator and denominator of that form), cos q
    = (1 - t^2) / (1 + t^2) = (v^2 - u^2) / (v^2 + u^2) and sin q = 2 t /
    (1 + t^2) = 2 u v / (v^2 + u^2): one division and no transcendental call
    (docs/model-notes.md, Par4 section 2), finite also where v = 0 (q = pi).

    Returns (q, cos q, sin q); q itself only if ``with_angle`` (else 0).
    Where Delta < 0 (out of reach) the square root makes all three NaN.
    """
    root = np.sqrt(I * I - K * K + L * L)
    # the same root of (K - L) t^2 + 2 I t + (K + L) = 0 written without cancellation
    below = I <= 0.0
    u = K + L if below else -I - root
    v = root - I if below else K - L
    if printed_arcsin:
        t = u / v
        r = np.sqrt(1.0 - t * t)  # NaN where |t| > 1: arcsin undefined
        q = 2.0 * np.arcsin(t) if with_angle else 0.0 * r
        return q, 1.0 - 2.0 * t * t + 0.0 * r, 2.0 * t * r
    w = 1.0 / (v * v + u * u)
    q = 2.0 * np.arctan(u / v) if with_angle else 0.0 * w
    return q, (v * v - u * u) * w, 2.0 * u * v * w


@kernel
def closure_residual(q, M, N, dz, sx, sy, r_u, r_l):
    """Residual [m^2] of the closure equation r_l^T r_l - r_l^2: Par4 paper, Eqs. 1-3."""
    I, L, K = ik_coefficients(M, N, dz, sx, sy, r_u, r_l)
    return I * np.sin(q) + L * np.cos(q) + K


@kernel
def actuation_jacobian(cq, sq, M, N, dz, sx, sy, r_u):
    """Diagonal entry u_i^T (r_u,i x r_l,i) [m^2] of J_q: Par4 paper, Eq. 8.

    With e_r = (sx, sy, 0)/sqrt(2), the motor axis u = e_z x e_r and the upper
    arm r_u,i = r_u (cos q e_r - sin q e_z), the triple product equals
    r_l . (u x r_u,i) = r_l . dA_i/dq.  Returns it and r_l,i = B_i - A_i [m].

    With r_l,i = (M, N, dz) - r_u (cos q e_r - sin q e_z) and |e_r| = 1 the
    r_u^2 terms cancel: J_q,ii = -r_u (sin q (M, N) . e_r + cos q dz), which
    is evaluated so (fewer operations, and not after r_l,i).
    """
    erx, ery = sx / SQRT2, sy / SQRT2
    rlx = M - r_u * cq * erx
    rly = N - r_u * cq * ery
    rlz = dz + r_u * sq
    jq = -r_u * (sq * (M * erx + N * ery) + cq * dz)
    return jq, rlx, rly, rlz


@kernel
def platform_jacobian_row(rlx, rly, rlz, sy, h, c4, s4):
    """Row i of J_X: Par4 paper, Eq. 9.

    (x_bi, y_bi, z_bi) = r_l,i and the fourth entry r_l,i . dB_i/dvartheta,
    which equals sy_i (1/8) e_z^T (h x r_l,i) with h = F_3 - F_2 rotated by
    vartheta/4: -1/8 for legs 1-2 and +1/8 for legs 3-4 as printed.
    """
    return rlx, rly, rlz, -sy * h / 8.0 * (c4 * rlx + s4 * rly)


@kernel
def joint_velocity(jq, jx0, jx1, jx2, jx3, xd, yd, zd, vd):
    """qd_i [rad/s] = (J_q^-1 J_X Xd)_i: Par4 paper, Eq. 7 (J_q is diagonal); ``vd`` None: the
    rotation held (:func:`rate_term`)."""
    return (jx0 * xd + jx1 * yd + jx2 * zd + rate_term(jx3, vd)) / jq


@kernel
def joint_acceleration(
    jq, rlx, rly, rlz, jx3, cq, sq, qd, sx, sy, r_u, h, c4, s4,
    xd, yd, zd, vd, xdd, ydd, zdd, vdd,
):  # fmt: skip
    """qdd_i [rad/s^2]: Par4 paper, Eq. 10, qdd = J^-1 Xdd + J_q^-1 (Jd_X - Jd_q J^-1) Xd.

    Row i reads J_q,ii qdd_i = J_X,i Xdd + Jd_X,i Xd - Jd_q,ii qd_i, with
    Jd_X,i = (rd_l,i, rd_l,i . dB/dvartheta + r_l,i . d2B/dvartheta2 vd) and
    Jd_q,ii = rd_l . dA/dq + r_l . d2A/dq2 qd, rd_l = Bd - dA/dq qd.
    ``jq, r_l, jx3`` come from Eqs. 8-9 at the same sample; ``vd, vdd`` None: the rotation held
    (:func:`rate_term`).
    """
    erx, ery = sx / SQRT2, sy / SQRT2
    dbx, dby = -sy * h / 8.0 * c4, -sy * h / 8.0 * s4
    ddbx, ddby = sy * h / 32.0 * s4, -sy * h / 32.0 * c4
    dax, day, daz = -r_u * sq * erx, -r_u * sq * ery, -r_u * cq
    ddax, dday, ddaz = -r_u * cq * erx, -r_u * cq * ery, r_u * sq
    rdx = xd + rate_term(dbx, vd) - dax * qd
    rdy = yd + rate_term(dby, vd) - day * qd
    rdz = zd - daz * qd
    jxd3 = rdx * dbx + rdy * dby + rate_term(rlx * ddbx + rly * ddby, vd)
    jqd = (rdx * dax + rdy * day + rdz * daz) + (rlx * ddax + rly * dday + rlz * ddaz) * qd
    rhs = (
        rlx * xdd + rly * ydd + rlz * zdd + rate_term(jx3, vdd)
        + rdx * xd + rdy * yd + rdz * zd + rate_term(jxd3, vd)
        - jqd * qd
    )  # fmt: skip
    return rhs / jq


# --------------------------------------------------------------------------
# Dynamics, one function per equation
# --------------------------------------------------------------------------


@kernel
def actuator_torque(cq, qd, qdd, I_eq, m_eq, g, f_s, f_v, gravity_sign):
    """tau_act [N m] of one actuator and upper arm: Par4 paper, Eq. 11.

    tau_act = I_eq qdd + gravity + f_s sign(qd) + f_v qd, with ``cq = cos q``
    and the gravity torque gravity_sign * g m_eq cos q (-1: dU/dq for q positive downwards,
    the consistent default; +1: as printed).  Returns (total, gravity, friction).
    """
    grav = gravity_sign * g * m_eq * cq
    fric = f_s * np.sign(qd) + f_v * qd
    return I_eq * qdd + grav + fric, grav, fric


@kernel
def platform_force(xdd, ydd, zdd, vdd, m_inertia, m_weight, I_plat, g):
    """Operational force of the platform masses C, D: Par4 paper, Eq. 13.

    F = M_plat Xdd + 2 M_C G with G = (0, 0, g, 0): inertia of ``m_inertia``,
    weight of ``m_weight`` (both 2 m_C in the consistent model); ``vdd`` None: the rotation held
    (:func:`rate_term`).  Returns the (inertial, gravity) parts, each a 4-tuple [N, N, N, N m].
    """
    return (
        (m_inertia * xdd, m_inertia * ydd, m_inertia * zdd, rate_term(I_plat, vdd)),
        (0.0, 0.0, m_weight * g, 0.0),
    )


@kernel
def payload_force(xdd, ydd, zdd, vdd, m_p, I_p, g):
    """Operational force of the payload M_p (Xdd + G): Par4 paper, Eq. 14.

    Returns the (inertial, gravity) parts, each a 4-tuple [N, N, N, N m]; ``vdd`` None: the
    rotation held (:func:`rate_term`).
    """
    return (m_p * xdd, m_p * ydd, m_p * zdd, rate_term(I_p, vdd)), (0.0, 0.0, m_p * g, 0.0)


@kernel
def _inverse_transposed(
    a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23, a30, a31, a32, a33
):  # fmt: skip
    """A^-T of a 4x4 matrix A (cofactor formula, no branches), row-major 16-tuple, and det A."""
    s0, s1, s2 = a00 * a11 - a10 * a01, a00 * a12 - a10 * a02, a00 * a13 - a10 * a03
    s3, s4, s5 = a01 * a12 - a11 * a02, a01 * a13 - a11 * a03, a02 * a13 - a12 * a03
    c5, c4, c3 = a22 * a33 - a32 * a23, a21 * a33 - a31 * a23, a21 * a32 - a31 * a22
    c2, c1, c0 = a20 * a33 - a30 * a23, a20 * a32 - a30 * a22, a20 * a31 - a30 * a21
    det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0
    r = 1.0 / det
    return (
        (a11 * c5 - a12 * c4 + a13 * c3) * r, (-a10 * c5 + a12 * c2 - a13 * c1) * r,
        (a10 * c4 - a11 * c2 + a13 * c0) * r, (-a10 * c3 + a11 * c1 - a12 * c0) * r,
        (-a01 * c5 + a02 * c4 - a03 * c3) * r, (a00 * c5 - a02 * c2 + a03 * c1) * r,
        (-a00 * c4 + a01 * c2 - a03 * c0) * r, (a00 * c3 - a01 * c1 + a02 * c0) * r,
        (a31 * s5 - a32 * s4 + a33 * s3) * r, (-a30 * s5 + a32 * s2 - a33 * s1) * r,
        (a30 * s4 - a31 * s2 + a33 * s0) * r, (-a30 * s3 + a31 * s1 - a32 * s0) * r,
        (-a21 * s5 + a22 * s4 - a23 * s3) * r, (a20 * s5 - a22 * s2 + a23 * s1) * r,
        (-a20 * s4 + a21 * s2 - a23 * s0) * r, (a20 * s3 - a21 * s1 + a22 * s0) * r,
    ), det


@kernel
def total_torque(tau_act, jq, inv_t, f0, f1, f2, f3):
    """Joint torque [N m] of one actuator: Par4 paper, Eq. 15, tau = tau_act + J^T (F_plat + F_p).

    J^T F = J_q J_X^-T F since J = J_X^-1 J_q (Eq. 7) and J_q is diagonal;
    ``inv_t`` is this actuator's row of J_X^-T (4-tuple), ``f0..f3`` the
    operational force [N, N, N, N m] and ``tau_act`` the torque of Eq. 11.
    """
    return tau_act + jq * (inv_t[0] * f0 + inv_t[1] * f1 + inv_t[2] * f2 + inv_t[3] * f3)


class Par4Kernel(NamedTuple):
    """The Par4 model as plain floats and arrays for the compiled kernels."""

    x_P: np.ndarray
    y_P: np.ndarray
    z_P: float
    dl: np.ndarray
    dh: np.ndarray
    r_u: float
    r_l: float
    z_e: float
    l: float
    h: float
    I_eq: float
    m_eq: float
    g: float
    f_s: float
    f_v: float
    gravity_sign: float
    m_inertia: float
    m_weight: float
    m_p: float
    I_p: float
    printed_arcsin: bool
    tol: float


# Rows of the scratch buffer used by the Par4 hooks: J_X (row-major, 16 rows),
# J_q (4), the J_X regularity margin, cos q and sin q (4 each), and for the
# joint-space hook and the inertia a 4-vector (the closure residuals, then
# right-hand sides of Eqs. 7 and 10); 33 of WORK_ROWS = 48.
_JX, _JQ, _COND, _CQ, _SQ, _RES = 0, 16, 20, 21, 25, 29

#: Newton forward kinematics: largest step [m] taken as converged, and at
#: the round-off floor, the iteration cap per sample, and the longest step
#: taken at once [m], [rad].
FK_TOL, FK_FLOOR = 1e-13, 1e-11
FK_ITERATIONS = 40
FK_MAX_SHIFT, FK_MAX_TURN = 0.3, 1.0

#: The policy of :data:`kernel` without ``inline="always"``, for the forward
#: kinematics and J_X^-1 b of the joint-space hook: called, not inlined, they
#: cut its compile time at no measurable run-time cost (numba types inlined
#: code once per call site, and these hold most of the hook's tuple code).
_called = njit(cache=True, error_model="numpy", nogil=True)


# --------------------------------------------------------------------------
# Stages shared by the hooks
# --------------------------------------------------------------------------


@kernel
def leg_pose(k, i, x, y, z, c4, s4):
    """M_i, N_i of Eq. 5 and dz_i = z + z_e - z_P of Eq. 4 for leg i at the pose
    (x, y, z, vartheta), ``c4, s4 = cos(vartheta/4), sin(vartheta/4)``."""
    M, N = ik_offsets(x, y, c4, s4, k.x_P[i], k.y_P[i], SX[i], SY[i], EPS[i], k.dl[i], k.dh[i], k.l, k.h)
    return M, N, z + k.z_e - k.z_P


@kernel
def leg_jacobians(k, i, cq, sq, M, N, dz, c4, s4):
    """J_q,ii (Eq. 8) and row i of J_X (Eq. 9) = (r_l,i, j3) of leg i.

    Returns (jq, rlx, rly, rlz, j3); r_l,i = B_i - A_i [m] is also the x, y, z
    part of the row.
    """
    jq, rlx, rly, rlz = actuation_jacobian(cq, sq, M, N, dz, SX[i], SY[i], k.r_u)
    j3 = platform_jacobian_row(rlx, rly, rlz, SY[i], k.h, c4, s4)[3]
    return jq, rlx, rly, rlz, j3


@kernel
def _leg_stage(k, i, t, cq, qdi, qddi, jq, rlx, rly, rlz, j3, work, out):
    """Eq. 11 for leg i at sample t, and the leg's share of the scratch buffer.

    Writes tau_act (row 3, which :func:`_platform_stage` completes to tau), its gravity part
    (row 4, likewise) and tau_friction (row 5) to ``out``, and J_X row i and J_q,ii to
    ``work``; qd and qdd are the operational hook's to write (in the joint hook they are the
    path, rows 1-2 of ``out``, which it only reads: :data:`~taskenergy._jit.HOOK_OPTIONS`).
    Nothing more: every row a hook's loop over samples writes costs time (the Par4 map,
    2026-12-16: two rows of cos q, sin q fewer, 8 % less; docs/model-notes.md).
    """
    ta, tg, tf = actuator_torque(cq, qdi, qddi, k.I_eq, k.m_eq, k.g, k.f_s, k.f_v, k.gravity_sign)
    work[_JX + 4 * i, t], work[_JX + 4 * i + 1, t] = rlx, rly
    work[_JX + 4 * i + 2, t], work[_JX + 4 * i + 3, t] = rlz, j3
    work[_JQ + i, t] = jq
    out[3, i, t], out[4, i, t], out[5, i, t] = ta, tg, tf


@kernel
def _jx_inverse_transposed(work, t, tol):
    """J_X^-T (row-major 16-tuple) from the J_X rows in ``work``, and the regularity margin
    det(J_X)^2 - tol^2 prod_c |column c|^2.

    The margin is >= 0 exactly where the condition measure |det J_X| / prod(column norms) (1
    for orthogonal columns, 0 when singular, invariant to the units of each operational
    coordinate) is >= tol.  Squared, the test needs no square root and no division
    (docs/model-notes.md, Par4 section 2); the margin is NaN where J_X is.
    """
    inv, det = _inverse_transposed(
        work[0, t], work[1, t], work[2, t], work[3, t], work[4, t], work[5, t],
        work[6, t], work[7, t], work[8, t], work[9, t], work[10, t], work[11, t],
        work[12, t], work[13, t], work[14, t], work[15, t],
    )  # fmt: skip
    norms = 1.0
    for c in range(4):
        col = work[c, t] * work[c, t] + work[4 + c, t] * work[4 + c, t]
        norms *= col + work[8 + c, t] * work[8 + c, t] + work[12 + c, t] * work[12 + c, t]
    return inv, det * det - tol * tol * norms


@kernel
def _platform_stage(k, t, inv, xdd, ydd, zdd, vdd, work, out):
    """Eqs. 13-15 at sample t: tau and tau_gravity of every leg (``out`` rows 3, 4).

    ``inv`` is J_X^-T (row-major 16-tuple) at this sample, ``xdd .. vdd`` the
    operational acceleration [m/s^2, rad/s^2]; J_q comes from ``work``, tau_act and its
    gravity part from ``out`` rows 3, 4 (written by :func:`_leg_stage`), which it completes.
    """
    (fi0, fi1, fi2, fi3), (fg0, fg1, fg2, fg3) = platform_force(
        xdd, ydd, zdd, vdd, k.m_inertia, k.m_weight, 0.0, k.g
    )
    (pi0, pi1, pi2, pi3), (pg0, pg1, pg2, pg3) = payload_force(xdd, ydd, zdd, vdd, k.m_p, k.I_p, k.g)
    g0, g1, g2, g3 = fg0 + pg0, fg1 + pg1, fg2 + pg2, fg3 + pg3
    f0, f1, f2, f3 = fi0 + pi0 + g0, fi1 + pi1 + g1, fi2 + pi2 + g2, fi3 + pi3 + g3
    for i in range(4):
        row = (inv[4 * i], inv[4 * i + 1], inv[4 * i + 2], inv[4 * i + 3])
        jqi = work[_JQ + i, t]
        out[3, i, t] = total_torque(out[3, i, t], jqi, row, f0, f1, f2, f3)
        out[4, i, t] = total_torque(out[4, i, t], jqi, row, g0, g1, g2, g3)


@kernel
def _actuation_regular(k, work, n):
    """No serial singularity and every leg in reach: |J_q,ii| >= tol r_u r_l at all samples."""
    limit = k.tol * k.r_u * k.r_l
    bad = 0  # counted, not returned at the first: a count vectorises, an early exit does not
    for i in range(4):
        for t in range(n):
            bad += not abs(work[_JQ + i, t]) >= limit  # also counts NaN (out of reach)
    return bad == 0


@kernel
def _platform_regular(k, work, n):
    """No parallel singularity: |det J_X| / prod(column norms) >= tol at all samples (the margin
    of :func:`_jx_inverse_transposed` >= 0)."""
    bad = 0
    for t in range(n):
        bad += not work[_COND, t] >= 0.0  # also counts NaN
    return bad == 0


# --------------------------------------------------------------------------
# The hooks
# --------------------------------------------------------------------------


@_called
def _joint_angles(k, p, out):
    """q_i [rad] along the positions p (3, n) at vartheta = 0 into ``out`` row 0: Eq. 6 with its
    arctan, for the histories only.  Called, not inlined (like the forward kinematics): inlined
    into the hook, the first ``taskenergy trajectory`` from an empty cache took 1.12x as long as
    before (6 runs paired), called 1.02x (12 runs paired, 2026-12-16)."""
    for i in range(4):
        for t in range(p.shape[1]):
            M, N, dz = leg_pose(k, i, p[0, t], p[1, t], p[2, t], 1.0, 0.0)
            I, L, K = ik_coefficients(M, N, dz, SX[i], SY[i], k.r_u, k.r_l)
            out[0, i, t] = joint_angle(I, L, K, k.printed_arcsin, True)[0]


@kernel
def par4_trajectory(k, p, pd, pdd, work, out, full):
    """Inverse kinematics and dynamics (Eqs. 4-15) along one trajectory, vartheta = 0.

    p, pd, pdd : (3, n) [m, m/s, m/s^2]; writes ``out`` (6, 4, n) (rows q, qd,
    qdd, tau, tau_gravity, tau_friction; q only when ``full``) and returns False where any sample is
    out of reach or singular.  The loops over samples hold no branches or
    library calls, so the compiler vectorises them; the feasibility checks
    run afterwards, and the joint angles (row 0 of ``out``, Eq. 6 with its
    arctan) only when ``full``.  Each leg's Eq. 6 runs in a loop of its own, its cos q, sin q
    kept in ``work``: in one loop with Eqs. 7-11 its square root and division began a chain of
    dependent operations longer than the processor could overlap across samples
    (docs/model-notes.md, "Loops the latency bounds").
    """
    n = p.shape[1]
    c4, s4, vtd, vtdd = 1.0, 0.0, None, None  # the fourth DOF is held at zero
    for i in range(4):
        sx, sy = SX[i], SY[i]
        for t in range(n):
            M, N, dz = leg_pose(k, i, p[0, t], p[1, t], p[2, t], c4, s4)
            I, L, K = ik_coefficients(M, N, dz, sx, sy, k.r_u, k.r_l)
            _, work[_CQ + i, t], work[_SQ + i, t] = joint_angle(I, L, K, k.printed_arcsin, False)
        for t in range(n):
            xd, yd, zd = pd[0, t], pd[1, t], pd[2, t]
            cq, sq = work[_CQ + i, t], work[_SQ + i, t]
            M, N, dz = leg_pose(k, i, p[0, t], p[1, t], p[2, t], c4, s4)
            jqi, rlx, rly, rlz, j3 = leg_jacobians(k, i, cq, sq, M, N, dz, c4, s4)
            qdi = joint_velocity(jqi, rlx, rly, rlz, j3, xd, yd, zd, vtd)
            qddi = joint_acceleration(
                jqi, rlx, rly, rlz, j3, cq, sq, qdi, sx, sy, k.r_u, k.h, c4, s4,
                xd, yd, zd, vtd, pdd[0, t], pdd[1, t], pdd[2, t], vtdd,
            )  # fmt: skip
            _leg_stage(k, i, t, cq, qdi, qddi, jqi, rlx, rly, rlz, j3, work, out)
            out[1, i, t], out[2, i, t] = qdi, qddi
    if not _actuation_regular(k, work, n):
        return False
    if full:  # a loop of its own: arctan is a library call that would keep the loop above scalar
        _joint_angles(k, p, out)
    for t in range(n):
        inv, margin = _jx_inverse_transposed(work, t, k.tol)
        work[_COND, t] = margin
        _platform_stage(k, t, inv, pdd[0, t], pdd[1, t], pdd[2, t], vtdd, work, out)
    return _platform_regular(k, work, n)


@overload(operational_trajectory, jit_options=HOOK_OPTIONS)
def _par4_operational_trajectory(k, p, pd, pdd, work, out, full):
    if isinstance(k, types.BaseNamedTuple) and k.instance_class is Par4Kernel:
        return lambda k, p, pd, pdd, work, out, full: par4_trajectory(k, p, pd, pdd, work, out, full)
    return None


@_called
def _jx_solve(inv, work, row, t):
    """J_X^-1 b for b = work[row:row + 4, t], with ``inv`` = J_X^-T (row-major
    16-tuple), so (J_X^-1)_{c,i} = inv[4 i + c]."""
    b0, b1, b2, b3 = work[row, t], work[row + 1, t], work[row + 2, t], work[row + 3, t]
    return (
        inv[0] * b0 + inv[4] * b1 + inv[8] * b2 + inv[12] * b3,
        inv[1] * b0 + inv[5] * b1 + inv[9] * b2 + inv[13] * b3,
        inv[2] * b0 + inv[6] * b1 + inv[10] * b2 + inv[14] * b3,
        inv[3] * b0 + inv[7] * b1 + inv[11] * b2 + inv[15] * b3,
    )


@_called
def _forward_kinematics_sample(k, t, x, y, z, vt, work):
    """Newton's method on the closure equations (Eq. 3) in X = (x, y, z, vartheta) at sample t.

    The joint angles enter through ``work[_CQ + i, t], work[_SQ + i, t]``
    (cos q_i, sin q_i).  The residual r_i = |B_i - A_i|^2 - r_l^2 has the
    gradient 2 (row i of J_X) in X (Eqs. 1, 9), so the step is
    dX = -J_X^-1 r / 2, shortened to at most FK_MAX_SHIFT, FK_MAX_TURN.
    Starts from (x, y, z, vt).  The step is measured by how far it moves the
    platform joints B_i: max(|dp|, h/8 |dvartheta|) [m] (dB_i/dvartheta has
    length h/8); converged once that is at most FK_TOL, or at most FK_FLOOR
    and no longer halving (the round-off floor of an ill-conditioned J_X).

    Returns (converged, x, y, z, vt, J_X^-T, regularity margin of J_X).  On return ``work`` holds
    J_X and J_q (Eqs. 8-9) of the last iterate, a converged step from the
    solution.
    """
    last = np.inf
    for it in range(FK_ITERATIONS):
        s4, c4 = sincos(0.25 * vt)
        for i in range(4):
            M, N, dz = leg_pose(k, i, x, y, z, c4, s4)
            jq, rlx, rly, rlz, j3 = leg_jacobians(k, i, work[_CQ + i, t], work[_SQ + i, t], M, N, dz, c4, s4)
            work[_JX + 4 * i, t], work[_JX + 4 * i + 1, t] = rlx, rly
            work[_JX + 4 * i + 2, t], work[_JX + 4 * i + 3, t] = rlz, j3
            work[_JQ + i, t] = jq
            work[_RES + i, t] = rlx * rlx + rly * rly + rlz * rlz - k.r_l * k.r_l
        inv, margin = _jx_inverse_transposed(work, t, k.tol)
        ex, ey, ez, ev = _jx_solve(inv, work, _RES, t)
        dx, dy, dzz, dv = -0.5 * ex, -0.5 * ey, -0.5 * ez, -0.5 * ev
        shift = max(max(abs(dx), abs(dy)), abs(dzz))
        step = max(shift, 0.125 * k.h * abs(dv))
        # damped far from the solution, so that a cold start does not jump
        # to another assembly mode or to vartheta + 8 pi
        scale = min(1.0, min(FK_MAX_SHIFT / shift, FK_MAX_TURN / abs(dv)))
        x, y, z, vt = x + scale * dx, y + scale * dy, z + scale * dzz, vt + scale * dv
        converged = step <= FK_TOL or (step <= FK_FLOOR and step > 0.5 * last)
        last = step
        # stop when converged, on the last iteration, or on a step no pose of
        # this robot needs (diverging, NaN out of reach, or singular); the one
        # exit keeps ``inv`` defined
        if converged or it == FK_ITERATIONS - 1 or not step < 10.0:
            return converged, x, y, z, vt, inv, margin
    raise AssertionError("unreachable")


@kernel
def _sphere_centre(k, i, cq, sq):
    """A_i - b_i [m]: the centre of the sphere of radius r_l on which the end
    effector lies when vartheta = 0 (b_i = B_i - p from Eq. 5, A_i from q_i)."""
    M0, N0, dz0 = leg_pose(k, i, 0.0, 0.0, 0.0, 1.0, 0.0)  # B_i - P_i at p = 0
    erx, ery = SX[i] / SQRT2, SY[i] / SQRT2
    return k.r_u * cq * erx - M0, k.r_u * cq * ery - N0, -k.r_u * sq - dz0


@kernel
def _trilaterate(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, r):
    """A point at distance r from a, b and c, and twice the area of the
    triangle abc [m^2], which measures how well a, b, c determine it.

    Of the two points, mirror images in the plane abc, the one below the
    plane (on the side of -e_z) unless it misses distance r from d by more
    than 1 um and the other one ten times less.
    """
    ux, uy, uz = bx - ax, by - ay, bz - az
    s = np.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / s, uy / s, uz / s
    wx, wy, wz = cx - ax, cy - ay, cz - az
    ci = ux * wx + uy * wy + uz * wz
    vx, vy, vz = wx - ci * ux, wy - ci * uy, wz - ci * uz
    cj = np.sqrt(vx * vx + vy * vy + vz * vz)
    vx, vy, vz = vx / cj, vy / cj, vz / cj
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    # in the frame (u, v, n) at a: b = (s, 0, 0), c = (ci, cj, 0), equal radii
    s1 = 0.5 * s
    s2 = (ci * ci + cj * cj - 2.0 * ci * s1) / (2.0 * cj)
    s3 = np.sqrt(max(r * r - s1 * s1 - s2 * s2, 0.0))
    if nz > 0.0:
        s3 = -s3  # now m + s3 n is below the plane
    mx, my, mz = ax + s1 * ux + s2 * vx, ay + s1 * uy + s2 * vy, az + s1 * uz + s2 * vz
    below = abs(np.sqrt((mx + s3 * nx - dx) ** 2 + (my + s3 * ny - dy) ** 2 + (mz + s3 * nz - dz) ** 2) - r)
    above = abs(np.sqrt((mx - s3 * nx - dx) ** 2 + (my - s3 * ny - dy) ** 2 + (mz - s3 * nz - dz) ** 2) - r)
    if below > 1e-6 and above < 0.1 * below:  # not both round-off: coplanar centres
        s3 = -s3
    return s * cj, mx + s3 * nx, my + s3 * ny, mz + s3 * nz


@_called
def _forward_kinematics_cold(k, work):
    """A start for the pose at sample 0, where no previous solution exists;
    ``work[_CQ + i, 0], work[_SQ + i, 0]`` hold cos q_i, sin q_i.

    Newton's method from a fixed guess can converge to another assembly mode
    (or not at all) for targets far from the guess, so the start comes from
    the closed-form forward kinematics of the translation: at vartheta = 0
    each B_i = p + b_i with b_i constant (Eq. 5), so p lies on the four
    spheres |p - (A_i - b_i)| = r_l.  Three of them (the triple of largest
    triangle) meet in two points, mirror images in the plane of the three
    centres.  The working mode is the one below it (the platform hangs below
    the elbows); only when the other point fits the fourth sphere far better
    is it taken instead (arms raised high).  Where the four centres are
    coplanar (q_1 = q_2 and q_3 = q_4, say) both points are exact solutions:
    the fourth sphere cannot tell the assembly modes apart.
    Returns that start (x, y, z, vartheta = 0) for Newton's method, which
    then solves for all four legs and vartheta.
    """
    ax, ay, az = _sphere_centre(k, 0, work[_CQ, 0], work[_SQ, 0])
    bx, by, bz = _sphere_centre(k, 1, work[_CQ + 1, 0], work[_SQ + 1, 0])
    cx, cy, cz = _sphere_centre(k, 2, work[_CQ + 2, 0], work[_SQ + 2, 0])
    dx, dy, dz = _sphere_centre(k, 3, work[_CQ + 3, 0], work[_SQ + 3, 0])
    r = k.r_l
    s0, x0, y0, z0 = _trilaterate(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, r)
    s1, x1, y1, z1 = _trilaterate(bx, by, bz, cx, cy, cz, dx, dy, dz, ax, ay, az, r)
    s2, x2, y2, z2 = _trilaterate(cx, cy, cz, dx, dy, dz, ax, ay, az, bx, by, bz, r)
    s3, x3, y3, z3 = _trilaterate(dx, dy, dz, ax, ay, az, bx, by, bz, cx, cy, cz, r)
    if s1 > s0:
        s0, x0, y0, z0 = s1, x1, y1, z1
    if s2 > s0:
        s0, x0, y0, z0 = s2, x2, y2, z2
    if s3 > s0:
        s0, x0, y0, z0 = s3, x3, y3, z3
    return x0, y0, z0, 0.0


@entry
@kernel
def _forward_kinematics_points(k, q, work, X):
    """Pose X (n, 4) = (x, y, z, vartheta) of independent joint vectors q (n, 4):
    each from the closed-form start and Newton's method; NaN where it fails."""
    for a in range(q.shape[0]):
        for i in range(4):
            work[_SQ + i, 0], work[_CQ + i, 0] = sincos(q[a, i])
        x, y, z, vt = _forward_kinematics_cold(k, work)
        ok, x, y, z, vt, _, _ = _forward_kinematics_sample(k, 0, x, y, z, vt, work)
        X[a, 0], X[a, 1], X[a, 2], X[a, 3] = (x, y, z, vt) if ok else (np.nan, np.nan, np.nan, np.nan)


@kernel
def _joint_trig(q, work):
    """cos q_i, sin q_i of the joint path q (4, n) into the rows _CQ, _SQ of ``work``, by the
    polynomial :func:`~taskenergy.sincos.sincos` (a loop with no library call vectorises)."""
    for i in range(4):
        for t in range(q.shape[1]):
            work[_SQ + i, t], work[_CQ + i, t] = sincos(q[i, t])


@kernel
def _pose_change(t, x, y, z, vt, xn, yn, zn, vn, ex, ey, ez, ev):
    """The linear predictor's step after sample t: the change from the previous pose (x, y, z,
    vt) to the new one (xn, yn, zn, vn); at t = 0, where there is no previous pose, (ex, ey, ez, ev)."""
    if t > 0:
        return xn - x, yn - y, zn - z, vn - vt
    return ex, ey, ez, ev


@kernel
def par4_tool_path(k, q, work, pos):
    """The tool path pos (3, n) [m] of the joint path q (4, n): the pose tracking of
    :func:`par4_joint_trajectory` without its dynamics (the hook
    :func:`~taskenergy.robots.base.tool_path`).  False where Newton does not converge."""
    _joint_trig(q, work)
    x, y, z, vt = _forward_kinematics_cold(k, work)
    ex, ey, ez, ev = 0.0, 0.0, 0.0, 0.0
    for t in range(q.shape[1]):
        ok, xn, yn, zn, vn, _, _ = _forward_kinematics_sample(k, t, x + ex, y + ey, z + ez, vt + ev, work)
        if not ok:
            return False
        ex, ey, ez, ev = _pose_change(t, x, y, z, vt, xn, yn, zn, vn, ex, ey, ez, ev)
        x, y, z, vt = xn, yn, zn, vn
        pos[0, t], pos[1, t], pos[2, t] = x, y, z
    return True


@kernel
def par4_joint_trajectory(k, q, qd, qdd, work, out, pos, full):
    """Forward kinematics and inverse dynamics (Eqs. 3, 7-15) along one joint-space trajectory.

    q, qd, qdd : (4, n) [rad, rad/s, rad/s^2].  Per sample: the pose X =
    (x, y, z, vartheta) by Newton on Eq. 3, warm-started from the previous
    samples' solutions (linear extrapolation 2 X[t-1] - X[t-2], which saves
    a third of the iterations; the first sample from the closed-form
    solution at vartheta = 0, :func:`_forward_kinematics_cold`); the
    operational velocity Xd = J_X^-1 J_q qd (Eq. 7) and acceleration from
    Eq. 10 rearranged,
    J_X Xdd = J_q qdd + Jd_q qd - Jd_X Xd, whose velocity terms are
    J_q times :func:`joint_acceleration` at Xdd = 0; then Eqs. 11-15 with
    the actual vartheta, its rate and acceleration (the fourth joint moves
    the end-effector rotation in joint-space planning).

    q, qd, qdd are rows 0-2 of ``out`` (6, 4, n) (:func:`~taskenergy.robots.base.joint_trajectory`).
    Writes ``pos`` (3, n) = (x, y, z) [m] and rows 3-5 of ``out`` (tau, tau_gravity,
    tau_friction) whatever ``full``.
    Returns False where Newton does not converge (out of reach) or J_q, J_X
    is singular (the tolerances of :func:`par4_trajectory`).

    The platform's own inertia about vartheta is 0 as in the operational hook
    (Eq. 13 gives none); the payload's I_p (Eq. 14) acts on vartheta_ddot.
    """
    n = q.shape[1]
    _joint_trig(q, work)
    x, y, z, vt = _forward_kinematics_cold(k, work)
    ex, ey, ez, ev = 0.0, 0.0, 0.0, 0.0  # last change of the pose: linear predictor
    for t in range(n):
        ok, xn, yn, zn, vn, inv, margin = _forward_kinematics_sample(
            k, t, x + ex, y + ey, z + ez, vt + ev, work
        )
        if not ok:
            return False
        ex, ey, ez, ev = _pose_change(t, x, y, z, vt, xn, yn, zn, vn, ex, ey, ez, ev)
        x, y, z, vt = xn, yn, zn, vn
        work[_COND, t] = margin
        pos[0, t], pos[1, t], pos[2, t] = x, y, z
        # Eq. 7: J_X Xd = J_q qd
        for i in range(4):
            work[_RES + i, t] = work[_JQ + i, t] * qd[i, t]
        xd, yd, zd, vd = _jx_solve(inv, work, _RES, t)
        # Eq. 10: J_X Xdd = J_q (qdd - a0), a0 = joint_acceleration at Xdd = 0
        s4, c4 = sincos(0.25 * vt)
        for i in range(4):
            a0 = joint_acceleration(
                work[_JQ + i, t], work[_JX + 4 * i, t], work[_JX + 4 * i + 1, t],
                work[_JX + 4 * i + 2, t], work[_JX + 4 * i + 3, t], work[_CQ + i, t],
                work[_SQ + i, t], qd[i, t], SX[i], SY[i], k.r_u, k.h, c4, s4,
                xd, yd, zd, vd, 0.0, 0.0, 0.0, 0.0,
            )  # fmt: skip
            work[_RES + i, t] = work[_JQ + i, t] * (qdd[i, t] - a0)
        xdd, ydd, zdd, vdd = _jx_solve(inv, work, _RES, t)
        for i in range(4):
            _leg_stage(
                k, i, t, work[_CQ + i, t], qd[i, t], qdd[i, t], work[_JQ + i, t],
                work[_JX + 4 * i, t], work[_JX + 4 * i + 1, t], work[_JX + 4 * i + 2, t],
                work[_JX + 4 * i + 3, t], work, out,
            )  # fmt: skip
        _platform_stage(k, t, inv, xdd, ydd, zdd, vdd, work, out)
    return _actuation_regular(k, work, n) and _platform_regular(k, work, n)


@overload(joint_trajectory, jit_options=HOOK_OPTIONS)
def _par4_joint_trajectory(k, q, qd, qdd, work, out, pos, full):
    if isinstance(k, types.BaseNamedTuple) and k.instance_class is Par4Kernel:
        return lambda k, q, qd, qdd, work, out, pos, full: par4_joint_trajectory(
            k, q, qd, qdd, work, out, pos, full
        )
    return None


@overload(tool_path, jit_options=HOOK_OPTIONS)
def _par4_tool_path(k, q, qd, work, pos):
    if isinstance(k, types.BaseNamedTuple) and k.instance_class is Par4Kernel:
        return lambda k, q, qd, work, pos: par4_tool_path(k, q, work, pos)
    return None


@kernel
def par4_task_inertia(k, p, q, have_q, work, G):
    """Operational inertia in the x-y plane: SCARA paper, Eq. 3 (G = J^-T M J^-1),
    applied to the Par4 lumped-mass model.

    With vartheta = 0 and its rate zero, qd = A pd with A = J_q^-1 J_X[:, 0:3]
    (Eq. 7, 4 x 3), and the kinetic energy of the model (Eqs. 11, 13, 14) is
    1/2 qd^T I_eq qd + 1/2 (m_inertia + m_p) |pd|^2, so
    G_xyz = I_eq A^T A + (m_inertia + m_p) I_3.

    p : (3, n) [m]; q : (4, n) joint positions if ``have_q``, else filled by
    inverse kinematics (Eq. 6).  Writes G (3, n) = (G_xx, G_xy, G_yy) [kg];
    returns False where any sample is out of reach or singular (the
    tolerances of :func:`par4_trajectory`).
    """
    n = p.shape[1]
    c4, s4 = 1.0, 0.0
    m = k.m_inertia + k.m_p
    if have_q:
        _joint_trig(q, work)
    else:
        for i in range(4):
            for t in range(n):
                M, N, dz = leg_pose(k, i, p[0, t], p[1, t], p[2, t], c4, s4)
                I, L, K = ik_coefficients(M, N, dz, SX[i], SY[i], k.r_u, k.r_l)
                q[i, t], work[_CQ + i, t], work[_SQ + i, t] = joint_angle(I, L, K, k.printed_arcsin, True)
    for t in range(n):
        gxx, gxy, gyy = 0.0, 0.0, 0.0
        for i in range(4):
            M, N, dz = leg_pose(k, i, p[0, t], p[1, t], p[2, t], c4, s4)
            cq, sq = work[_CQ + i, t], work[_SQ + i, t]
            jq, rlx, rly, rlz, j3 = leg_jacobians(k, i, cq, sq, M, N, dz, c4, s4)
            work[_JX + 4 * i, t], work[_JX + 4 * i + 1, t] = rlx, rly
            work[_JX + 4 * i + 2, t], work[_JX + 4 * i + 3, t] = rlz, j3
            work[_JQ + i, t] = jq
            ax, ay = rlx / jq, rly / jq  # row i of A, x and y columns
            gxx += ax * ax
            gxy += ax * ay
            gyy += ay * ay
        G[0, t], G[1, t], G[2, t] = k.I_eq * gxx + m, k.I_eq * gxy, k.I_eq * gyy + m
        work[_COND, t] = _jx_inverse_transposed(work, t, k.tol)[1]
    return _actuation_regular(k, work, n) and _platform_regular(k, work, n)


@overload(task_inertia, jit_options=HOOK_OPTIONS)
def _par4_task_inertia(k, p, q, have_q, work, G):
    if isinstance(k, types.BaseNamedTuple) and k.instance_class is Par4Kernel:
        return lambda k, p, q, have_q, work, G: par4_task_inertia(k, p, q, have_q, work, G)
    return None


@overload(direction_inertia, jit_options=HOOK_OPTIONS)
def _par4_direction_inertia(k, p, ux, uy, work, aux, m):
    if isinstance(k, types.BaseNamedTuple) and k.instance_class is Par4Kernel:
        return lambda k, p, ux, uy, work, aux, m: direction_inertia_from_task_inertia(k, p, ux, uy, work, aux, m)
    return None


@overload(motion_inertia, jit_options=HOOK_OPTIONS)
def _par4_motion_inertia(k, q, qd, dq, work, aux, m):
    if isinstance(k, types.BaseNamedTuple) and k.instance_class is Par4Kernel:
        return lambda k, q, qd, dq, work, aux, m: motion_inertia_from_tool_path(k, q, qd, dq, work, aux, m)
    return None


@entry
@kernel
def _closure_kernel(q, X, x_P, y_P, z_P, dl, dh, r_u, r_l, z_e, l, h, printed_arcsin, residual, out):
    """Per point and leg: the IK joint angle (Eq. 6) or the closure residual (Eq. 3)."""
    for a in range(X.shape[0]):
        x, y, z, vt = X[a, 0], X[a, 1], X[a, 2], X[a, 3]
        s4, c4 = sincos(0.25 * vt)
        dz = z + z_e - z_P
        for i in range(4):
            M, N = ik_offsets(x, y, c4, s4, x_P[i], y_P[i], SX[i], SY[i], EPS[i], dl[i], dh[i], l, h)
            if residual:
                out[a, i] = closure_residual(q[a, i], M, N, dz, SX[i], SY[i], r_u, r_l)
            else:
                I, L, K = ik_coefficients(M, N, dz, SX[i], SY[i], r_u, r_l)
                out[a, i] = joint_angle(I, L, K, printed_arcsin, True)[0]


class Par4(RobotModel):
    """The Par4-family parallel robot of the Par4 paper (Tables 1-2)."""

    name: ClassVar[str] = "par4"
    parameters_class: ClassVar[type[Parameters]] = Par4Parameters
    joint_names: ClassVar[tuple[str, ...]] = ("q1", "q2", "q3", "q4")
    params: Par4Parameters

    # --- derived constants --------------------------------------------------

    def _legs(self) -> dict[str, np.ndarray]:
        P = self.params
        return {
            "x_P": SX * P.OP / SQRT2,
            "y_P": SY * P.OP / SQRT2,
            "dl": np.array([P.l1, P.l2, P.l2, P.l1]),
            "dh": np.full(4, P.h1),
        }

    def _masses(self) -> dict[str, float]:
        """Equivalent inertias and masses of Eqs. 11 and 13 (joint side)."""
        P = self.params
        I_act = P.I_m + (P.I_r if P.actuator_inertia == "motor+gearbox" else 0.0)
        I_a = P.m_a * P.r_u**2 / 3.0
        I_c = P.m_c * P.r_u**2
        motor = P.friction_side == "motor"
        return {
            "I_eq": P.K_r**2 * I_act + I_a + I_c,
            "m_eq": P.m_a * P.r_u / 2.0 + P.m_c * P.r_u,
            "f_s": P.f_s * (P.K_r if motor else 1.0),
            "f_v": P.f_v * (P.K_r**2 if motor else 1.0),
            "gravity_sign": -1.0 if P.arm_gravity == "potential" else 1.0,
            "m_inertia": 2.0 * P.m_C if P.platform_inertia == "lumped" else P.m_plat,
            "m_weight": 2.0 * P.m_C,
        }

    # --- interface ----------------------------------------------------------

    def drive(self) -> DriveArrays:
        P = self.params
        return DriveArrays.uniform(
            4,
            K_r=P.K_r,
            eta_r=1.0,
            gear_printed=0.0,
            K_t=P.K_t,
            K_e=P.K_t if P.back_emf == "kt" else P.K_e,
            R=P.R,
            eta_d=P.eta_d,
            regen_factor=P.eta_d if P.regen_efficiency == "lossy" else 1.0 / P.eta_d,
            I_m=0.0,  # rotor and friction are in the lumped leg dynamics (Eq. 11); eta_r = 1, so
            f_v=0.0,  # the motor-side chain gives the same energy (model-notes, "One drive chain")
            f_s=0.0,
        )

    def kernel_params(self) -> Par4Kernel:
        P, legs, m = self.params, self._legs(), self._masses()
        return Par4Kernel(
            legs["x_P"], legs["y_P"], P.z_P, legs["dl"], legs["dh"], P.r_u, P.r_l, P.z_e, P.l, P.h,
            m["I_eq"], m["m_eq"], P.g, m["f_s"], m["f_v"], m["gravity_sign"],
            m["m_inertia"], m["m_weight"], P.m_p, P.I_p, P.ik_formula == "printed-arcsin",
            P.singularity_tol,
        )  # fmt: skip

    def inverse_kinematics(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        X = np.zeros(p.shape[:-1] + (4,))
        X[..., :3] = p
        return self._closure(np.zeros_like(X), X, residual=False)

    def closure_residuals(self, q: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Residuals [m^2] of Eq. 3 for joints q (..., 4) and poses X (..., 4) = (x, y, z, vartheta)."""
        return self._closure(q, X, residual=True)

    def _closure(self, q: np.ndarray, X: np.ndarray, residual: bool) -> np.ndarray:
        q, X = np.broadcast_arrays(np.asarray(q, float), np.asarray(X, float))
        shape = q.shape
        out = np.empty((int(np.prod(shape[:-1])), 4))
        legs, P = self._legs(), self.params
        _closure_kernel(
            np.ascontiguousarray(q.reshape(-1, 4)), np.ascontiguousarray(X.reshape(-1, 4)),
            legs["x_P"], legs["y_P"], P.z_P, legs["dl"], legs["dh"], P.r_u, P.r_l, P.z_e,
            P.l, P.h, P.ik_formula == "printed-arcsin", residual, out,
        )  # fmt: skip
        return out.reshape(shape)

    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """Numerical forward kinematics (closed-form start at vartheta = 0, then Newton on Eq. 3).

        q : (..., 4) [rad] -> p : (..., 3) [m]; NaN where Newton does not
        converge.  The rotation vartheta is solved for too (``last_vartheta``)
        and must come out ~0 for joint values produced by :meth:`inverse_kinematics`.
        Each point starts from vartheta = 0: for joint values whose pose has a
        rotation, Newton can reach the other assembly mode (platform above the
        base); along a path, the joint-space hooks track the pose from sample
        to sample instead.
        """
        q = np.asarray(q, dtype=float)
        flat = np.ascontiguousarray(q.reshape(-1, 4))
        X = np.empty_like(flat)
        _forward_kinematics_points(self.kernel_params(), flat, np.zeros((WORK_ROWS, 16)), X)
        self.last_vartheta = X[:, 3].reshape(q.shape[:-1])
        return X[:, :3].reshape(q.shape[:-1] + (3,))

    def potential_energy(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        P = self.params
        q = np.asarray(q, float)
        arms = P.g * (P.m_a * (P.z_P - 0.5 * P.r_u * np.sin(q)) + P.m_c * (P.z_P - P.r_u * np.sin(q)))
        return arms.sum(axis=-1) + (2.0 * P.m_C + P.m_p) * P.g * np.asarray(p, float)[..., 2]

    def kinetic_energy(self, q, qd, p, pd) -> np.ndarray:
        m = self._masses()
        qd, pd = np.asarray(qd, float), np.asarray(pd, float)
        return 0.5 * m["I_eq"] * (qd**2).sum(axis=-1) + 0.5 * (m["m_inertia"] + self.params.m_p) * (
            pd**2
        ).sum(axis=-1)
