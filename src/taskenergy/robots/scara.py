"""3-DOF RRP SCARA robot (Vidussi, Boscariol, Gasparetto, Scalera 2021, "SCARA paper").

Kinematics (Fig. 4, Eq. 12), Lagrangian dynamics (Eqs. 13-17), gearbox and
PMSM drive (Eqs. 18-23) and the parameter set of Table 1.  Each equation is
one compiled function; the three robot hooks (:func:`scara_operational`,
:func:`scara_joint`, :func:`scara_task_inertia`) and the Python-level helpers
(:meth:`Scara.mass_matrix`, :meth:`Scara.inverse_dynamics`, ...) call the
same functions.

Frame and conventions (docs/model-notes.md): base frame O with z up,
joint 1 on the z axis.  theta_1 is measured from the x axis to link 1,
theta_2 from link 1 to link 2, both counter-clockwise seen from above; the
quill (joint 3) slides along -z, so q_3 is positive downwards (the -1 in the
third column of Eq. 12) and the tool tip is

    p = (a1 c1 + a2 c12,  a1 s1 + a2 s12,  z_0 - q3).

Lumped masses (the bodies of Eq. 14): link i at l_i from joint i along the
link; motor 1 on the base (only its rotor moves); motor 2 at the end of
link 1 (on the joint-2 axis); motor 3 on link 2 at h_2 from joint 2
(``motor3_mount = "link2"``) or riding on the quill (``"quill"``); the quill
(link 3) and the payload m_p on the joint-3 axis.  Everything on the quill
is the vertically carried mass ``m_quill``, the only mass that gravity acts
on in a way that depends on q (Eq. 15).  Rotor inertias are reflected
through the reduction, K_r^2 I_m on the diagonal of M.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal, NamedTuple

import numpy as np
from numba import types
from numba.extending import overload
from pydantic import Field

from .._jit import HOOK_OPTIONS, entry, kernel
from ..drives import DriveArrays
from ..sincos import atan2, sincos
from .base import (
    Parameters, RobotModel, direction_inertia, joint_trajectory, motion_inertia, operational_trajectory, task_inertia,
    tool_path,
)

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Efficiency = Annotated[float, Field(gt=0, le=1)]


def _p(value_range: str, symbol: str, unit: str, description: str, **kw: Any) -> Any:
    return Field(
        description=f"{description} ({value_range})",
        json_schema_extra={"symbol": symbol, "unit": unit},
        **kw,
    )


class ScaraParameters(Parameters):
    """Table 1 of the SCARA paper, the values it does not give, and the modelling options (SI units).

    Per-joint values are tuples (joint 1, joint 2, joint 3); override one
    joint with ``NAME[i]=VALUE`` (1-based).
    """

    a: tuple[Positive, Positive] = _p("> 0", "a_i", "m", "link lengths a_1, a_2")
    m_l: tuple[NonNegative, NonNegative, NonNegative] = _p(">= 0", "m_{l_i}", "kg", "link masses")
    k_r: tuple[Positive, Positive, Positive] = _p(
        "> 0", "k_{r_i}", "-", "gear ratios as printed in Table 1 (1/80, 1/50, 1/50); see ratio_reading"
    )
    eta_r: tuple[Efficiency, Efficiency, Efficiency] = _p("(0, 1]", "eta_{r_i}", "-", "gear efficiencies")
    m_m: tuple[NonNegative, NonNegative, NonNegative] = _p(
        ">= 0", "m_{m_i}", "kg", "motor masses (motor 1 sits on the base and does not move)"
    )
    I_m: tuple[NonNegative, NonNegative, NonNegative] = _p(">= 0", "I_{m_i}", "kg m^2", "rotor inertias")
    f_v: tuple[NonNegative, NonNegative, NonNegative] = _p(
        ">= 0", "f_v", "N m s/rad", "viscous friction coefficients (see friction_side)"
    )
    f_s: tuple[NonNegative, NonNegative, NonNegative] = _p(
        ">= 0", "f_s", "N m", "Coulomb friction torques (see friction_side)"
    )
    R: tuple[NonNegative, NonNegative, NonNegative] = _p(">= 0", "R_i", "Ohm", "winding resistance per phase")
    k_e: tuple[Positive, Positive, Positive] = _p(
        "> 0", "k_{e_i}", "V s/rad", "back-emf constant p_p Lambda_mg (Eq. 22)"
    )
    k_t: tuple[Positive, Positive, Positive] = _p("> 0", "k_{t_i}", "N m/A", "torque constant (Eq. 21)")
    eta_d: tuple[Efficiency, Efficiency, Efficiency] = _p("(0, 1]", "eta_d", "-", "driver efficiencies")
    g: float = _p(">= 0", "g", "m/s^2", "gravitational acceleration", ge=0)
    # --- not given by the paper --------------------------------------------
    l: tuple[NonNegative, NonNegative] = _p(
        ">= 0", "l_i", "m", "centre of mass of links 1, 2 from their joint (default a_i/2)"
    )
    h_2: float = _p(">= 0", "h_2", "m", "motor 3 from joint 2 along link 2 (Eq. 17; default a_2)", ge=0)
    screw_lead: float = _p("> 0", "lead", "m/rev", "ball-screw lead of joint 3", gt=0)
    m_p: float = _p(">= 0", "m_p", "kg", "payload mass, carried by the quill", ge=0)
    z_0: float = _p("any", "z_0", "m", "tool-tip height at q_3 = 0")
    q3_max: float = _p("> 0", "q_3,max", "m", "stroke of the quill: 0 <= q_3 <= q3_max", gt=0)
    q2_max: float = _p(
        "(0, pi)", "theta_2,max", "rad", "joint-2 limit |theta_2| <= q2_max (sets r_in)", gt=0, lt=np.pi
    )
    elbow: Literal["right", "left"] = Field(
        "right",
        description="IK branch: right = theta_2 > 0 (elbow to the right of the base-to-tool line "
        "seen from above, z up), left = theta_2 < 0",
    )
    # --- modelling options (readings of the paper) --------------------------
    ratio_reading: Literal["reduction", "printed"] = Field(
        "reduction",
        description="Eq. 18 q_m = K_r q with K_r = 1/k_r (motor faster than joint; 80, 50, "
        "2 pi/lead * 50) or K_r = k_r as printed (1/80, 1/50, 2 pi/lead / 50)",
    )
    screw_reading: Literal["lead", "table"] = Field(
        "table",
        description="joint 3: a ball screw of screw_lead behind the 1/k_r3 gear (K_r3 = 2 pi/lead / k_r3), "
        "or k_r3 read as the whole transmission in m/rad (K_r3 = 1/k_r3 = 50 rad/m)",
    )
    gear_efficiency: Literal["lossy", "printed"] = Field(
        "lossy",
        description="Eq. 18: tau_m = tau/(K_r eta_r) while motoring, tau eta_r/K_r while braking; "
        "or eta_r tau/K_r always (printed)",
    )
    back_emf: Literal["kt", "printed"] = Field(
        "kt",
        description="Eq. 23 electromechanical term 3/2 k_e qd_m i with 3/2 k_e = k_t "
        "(power-consistent) or the printed k_e",
    )
    friction_side: Literal["motor", "joint"] = Field(
        "motor",
        description="f_s, f_v act on the motor shaft, before the gearbox (in the drive chain), "
        "or on the joint (Eq. 16)",
    )
    rotor_inertia: Literal["motor", "reflected"] = Field(
        "motor",
        description="I_m acts on the motor shaft, before the gearbox (in the drive chain), or is "
        "reflected into M as K_r^2 I_m (Eq. 14, so the gearbox efficiency scales it)",
    )
    link_inertia: Literal["disc", "rod"] = Field(
        "disc", description="I_li about the link's centre of mass: 1/2 m l_i^2 as printed, or a rod m a_i^2/12"
    )
    motor3_mount: Literal["link2", "quill"] = Field(
        "link2", description="motor 3 on link 2 at h_2 (Eq. 17's epsilon) or riding on the quill"
    )
    regen_efficiency: Literal["lossy", "printed"] = Field(
        "lossy", description="Eq. 23 braking power: times eta_d (lossy) or divided by eta_d (printed)"
    )
    singularity_tol: float = _p("(0, 0.5)", "-", "-", "smallest |sin theta_2| kept", gt=0, lt=0.5)

    # --- derived quantities -------------------------------------------------

    @property
    def K_r(self) -> tuple[float, float, float]:
        """Reduction ratios of Eq. 18, motor speed / joint speed [-, -, rad/m]."""
        return tuple(
            reduction_ratio(
                k, self.screw_lead, i == 2 and self.screw_reading == "lead", self.ratio_reading == "printed"
            )
            for i, k in enumerate(self.k_r)
        )

    @property
    def m_quill(self) -> float:
        """Vertically carried mass [kg]: link 3 + payload (+ motor 3 when it rides on the quill)."""
        return self.m_l[2] + self.m_p + (self.m_m[2] if self.motor3_mount == "quill" else 0.0)

    @property
    def r_out(self) -> float:
        """Outer workspace radius [m], a_1 + a_2 (theta_2 = 0)."""
        return self.a[0] + self.a[1]

    @property
    def r_in(self) -> float:
        """Inner workspace radius [m], |a_1 + a_2 e^{i q2_max}| (theta_2 at its limit)."""
        a1, a2 = self.a
        return float(np.sqrt(a1 * a1 + a2 * a2 + 2 * a1 * a2 * np.cos(self.q2_max)))

    def table(self) -> list[dict]:
        rows = super().table()
        derived = [
            ("K_r", "K_r", self.K_r, "-, -, rad/m", "reduction ratios used, motor / joint speed (derived)"),
            ("m_quill", "m_quill", self.m_quill, "kg", "vertically carried mass, g = (0, 0, -g m_quill) (derived)"),
            ("r_in", "r_in", self.r_in, "m", "inner workspace radius from q2_max (derived)"),
            ("r_out", "r_out", self.r_out, "m", "outer workspace radius a_1 + a_2 (derived)"),
        ]  # fmt: skip
        rows += [dict(zip(("name", "symbol", "value", "unit", "description"), d)) for d in derived]
        return rows


# --------------------------------------------------------------------------
# Kinematics, one function per equation
# --------------------------------------------------------------------------


@kernel
def elbow_cosine(x, y, a1, a2):
    """cos theta_2 = (x^2 + y^2 - a1^2 - a2^2) / (2 a1 a2) of a tool position (law of cosines, Fig. 4)."""
    return (x * x + y * y - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)


@kernel
def inverse_kinematics_point(x, y, z, a1, a2, z0, elbow):
    """Closed-form inverse kinematics of the RRP arm (SCARA paper, Fig. 4; the paper does not print it).

    c2 = (x^2 + y^2 - a1^2 - a2^2) / (2 a1 a2), s2 = elbow sqrt(1 - c2^2)
    (``elbow`` = +1: theta_2 > 0, -1: theta_2 < 0), and theta_1 from
    (x, y) = R(theta_1) (a1 + a2 c2, a2 s2):  c1 = (k1 x + k2 y) / r^2,
    s1 = (k1 y - k2 x) / r^2 with k1 = a1 + a2 c2, k2 = a2 s2;  q3 = z0 - z.

    Returns (c1, s1, c2, s2, q3, inv_det) with inv_det = 1 / det J
    (:func:`jacobian_det`) [1/m^2] for :func:`joint_velocity`: no library
    call, one sqrt and two divisions; NaN where |c2| > 1 (out of reach).
    """
    r2 = x * x + y * y
    c2 = elbow_cosine(x, y, a1, a2)
    s2 = elbow * np.sqrt(1.0 - c2 * c2)
    k1, k2 = a1 + a2 * c2, a2 * s2
    inv_r2 = 1.0 / r2
    return (k1 * x + k2 * y) * inv_r2, (k1 * y - k2 * x) * inv_r2, c2, s2, z0 - z, 1.0 / jacobian_det(s2, a1, a2)


@kernel
def forward_kinematics_point(c1, s1, c2, s2, q3, a1, a2, z0):
    """Tool-tip position [m] (SCARA paper, Fig. 4): (a1 c1 + a2 c12, a1 s1 + a2 s12, z0 - q3)."""
    c12, s12 = c1 * c2 - s1 * s2, s1 * c2 + c1 * s2
    return a1 * c1 + a2 * c12, a1 * s1 + a2 * s12, z0 - q3


@kernel
def jacobian(c1, s1, c2, s2, a1, a2):
    """Planar block of the geometric Jacobian: SCARA paper, Eq. 12.

    Returns (J11, J12, J21, J22) = (-a1 s1 - a2 s12, -a2 s12, a1 c1 + a2 c12,
    a2 c12) [m]; the other entries are constants: J33 = -1 (q3 positive
    downwards), J61 = J62 = 1, zero elsewhere.  det = a1 a2 s2 (:func:`jacobian_det`).
    """
    c12, s12 = c1 * c2 - s1 * s2, s1 * c2 + c1 * s2
    return -a1 * s1 - a2 * s12, -a2 * s12, a1 * c1 + a2 * c12, a2 * c12


@kernel
def jacobian_det(s2: float, a1: float, a2: float) -> float:
    """det of the planar block of Eq. 12 (SCARA paper) [m^2]: J11 J22 - J12 J21 = a1 a2 s2."""
    return a1 * a2 * s2


@kernel
def joint_velocity(j11, j12, j21, j22, inv_det, xd, yd, zd):
    """qd = J^-1 pd [rad/s, rad/s, m/s]: SCARA paper, Eqs. 2 and 12 (the x, y, z rows of J).

    ``inv_det`` is 1 / :func:`jacobian_det` [1/m^2].
    """
    return (j22 * xd - j12 * yd) * inv_det, (j11 * yd - j21 * xd) * inv_det, -zd


@kernel
def jacobian_dot_qd(c1, s1, c2, s2, a1, a2, qd1, qd2):
    """x, y entries of Jd qd [m/s^2], the time derivative of Eq. 12 (SCARA paper) times qd.

    Jd qd = -(a1 c1 qd1^2 + a2 c12 (qd1 + qd2)^2, a1 s1 qd1^2 + a2 s12 (qd1 + qd2)^2),
    the centripetal acceleration of the tool at constant joint speed; zero on z.
    """
    c12, s12 = c1 * c2 - s1 * s2, s1 * c2 + c1 * s2
    w1, w12 = qd1 * qd1, (qd1 + qd2) * (qd1 + qd2)
    return -(a1 * c1 * w1 + a2 * c12 * w12), -(a1 * s1 * w1 + a2 * s12 * w12)


@kernel
def joint_acceleration(j11, j12, j21, j22, inv_det, xdd, ydd, zdd, jdx, jdy):
    """qdd = J^-1 (pdd - Jd qd) [rad/s^2, rad/s^2, m/s^2]: derivative of Eq. 12 (SCARA paper).

    ``jdx, jdy`` are the x, y entries of Jd qd from :func:`jacobian_dot_qd`;
    ``inv_det`` as for :func:`joint_velocity`.
    """
    return joint_velocity(j11, j12, j21, j22, inv_det, xdd - jdx, ydd - jdy, zdd)


# --------------------------------------------------------------------------
# Dynamics, one function per equation
# --------------------------------------------------------------------------


def link_inertia(m, l, a, rod):
    """Moment of inertia I_li [kg m^2] of link i about its centre of mass: SCARA paper, Eq. 14.

    The paper prints I_li = 1/2 m_li l_i^2 (a disc of radius l_i); ``rod``
    uses a slender rod of length a_i instead, m_li a_i^2 / 12.
    """
    return m * a * a / 12.0 if rod else 0.5 * m * l * l


def inertia_coefficients(a1, a2, l1, l2, h2, m_l1, m_l2, m_m2, m_m3, m_q, I_l1, I_l2, J_r1, J_r2, J_r3):
    """Constant coefficients of M(q): SCARA paper, Eq. 14 summed over the lumped bodies.

    Bodies: link 1 (m_l1 at l1, inertia I_l1); motor 2 (m_m2 at a1); link 2
    (m_l2 at l2 from joint 2, inertia I_l2); motor 3 (``m_m3`` at h2, 0 when
    it rides on the quill); the quill mass ``m_q`` at a2 (link 3, payload
    and possibly motor 3); rotors reflected through the reduction,
    ``J_ri = K_ri^2 I_mi``, on the diagonal.  With S0 = sum m, S1 = sum m r,
    S2 = sum m r^2 + I_l2 over the bodies on link 2:

        M11 = J_r1 + I_l1 + m_l1 l1^2 + (m_m2 + S0) a1^2 + S2 + 2 a1 S1 c2
        M12 = S2 + a1 S1 c2,   M22 = J_r2 + S2,   M33 = J_r3 + m_q,  M13 = M23 = 0.

    Returns (A11, A12, A22, A33, B) with M11 = A11 + 2 B c2, M12 = A12 + B c2,
    M22 = A22, M33 = A33; B = a1 S1 is the -epsilon / s2 of Eq. 17.
    """
    S0 = m_l2 + m_m3 + m_q
    S1 = m_l2 * l2 + m_m3 * h2 + m_q * a2
    S2 = m_l2 * l2 * l2 + m_m3 * h2 * h2 + m_q * a2 * a2 + I_l2
    A11 = J_r1 + I_l1 + m_l1 * l1 * l1 + (m_m2 + S0) * a1 * a1 + S2
    return A11, S2, J_r2 + S2, J_r3 + m_q, a1 * S1


@kernel
def mass_matrix(c2, A11, A12, A22, A33, B):
    """Inertia matrix M(q) [kg m^2 / kg]: SCARA paper, Eq. 14 (coefficients of :func:`inertia_coefficients`).

    Returns (M11, M12, M22, M33); M13 = M23 = 0.
    """
    return A11 + 2.0 * B * c2, A12 + B * c2, A22, A33


@kernel
def coriolis_torque(s2, qd1, qd2, B):
    """C(q, qd) qd [N m]: SCARA paper, Eq. 17, epsilon = -a1 s2 (l2 m_l2 + a2 m_l3 + h2 m_m3) = -B s2.

    C = [[eps qd2, eps (qd1 + qd2), 0], [-eps qd1, 0, 0], [0, 0, 0]].
    """
    eps = -B * s2
    return eps * qd2 * qd1 + eps * (qd1 + qd2) * qd2, -eps * qd1 * qd1, 0.0


@kernel
def gravity_torque(g, m_q):
    """g(q) [N m, N m, N]: SCARA paper, Eqs. 15 and 17, dU/dq with U = g m_quill (z_0 - q3).

    (0, 0, -g m_quill); the paper prints m_l3 (quill without payload and motor).
    """
    return 0.0, 0.0, -g * m_q


@kernel
def friction_torque(qd, f_s, f_v):
    """Friction on one joint [N m or N]: SCARA paper, Eq. 16, F_v qd + f_c sgn(qd)."""
    return f_v * qd + f_s * np.sign(qd)


@kernel
def joint_torques(k, c2, s2, qd1, qd2, qd3, qdd1, qdd2, qdd3):
    """tau = M qdd + C qd + F_v qd + f_c sgn(qd) + g: SCARA paper, Eq. 16.

    ``k`` is the :class:`ScaraKernel`.  Returns three 3-tuples: the total,
    gravity and friction torques of joints 1-3 [N m, N m, N].
    """
    M11, M12, M22, M33 = mass_matrix(c2, k.A11, k.A12, k.A22, k.A33, k.B)
    h1, h2, h3 = coriolis_torque(s2, qd1, qd2, k.B)
    g1, g2, g3 = gravity_torque(k.g, k.m_q)
    f1 = friction_torque(qd1, k.f_s[0], k.f_v[0])
    f2 = friction_torque(qd2, k.f_s[1], k.f_v[1])
    f3 = friction_torque(qd3, k.f_s[2], k.f_v[2])
    t1 = M11 * qdd1 + M12 * qdd2 + h1 + f1 + g1
    t2 = M12 * qdd1 + M22 * qdd2 + h2 + f2 + g2
    t3 = M33 * qdd3 + h3 + f3 + g3
    return (t1, t2, t3), (g1, g2, g3), (f1, f2, f3)


@kernel
def operational_inertia(j11, j12, j21, j22, inv_det, M11, M12, M22):
    """G = J^-T M J^-1 in the x-y plane [kg]: SCARA paper, Eq. 3 (joints 1-2 block).

    ``inv_det`` is 1 / :func:`jacobian_det` [1/m^2].  Returns (G_xx, G_xy,
    G_yy); 1/2 v^T G v is the kinetic energy of a tool velocity v in the plane.
    """
    a, b, c, d = j22 * inv_det, -j12 * inv_det, -j21 * inv_det, j11 * inv_det  # J^-1 = [[a, b], [c, d]]
    Gxx = a * a * M11 + 2.0 * a * c * M12 + c * c * M22
    Gxy = a * b * M11 + (a * d + b * c) * M12 + c * d * M22
    Gyy = b * b * M11 + 2.0 * b * d * M12 + d * d * M22
    return Gxx, Gxy, Gyy


@kernel
def direction_inertia_point(k, x, y, ux, uy):
    """u^T G u [kg] of a unit planar direction u at the tool position (x, y) [m]: SCARA paper, Eqs. 3,
    6, 12 and 14 (joints 1-2), with J^-1 u from the position instead of the angles.

    u^T G u = v^T M v with v = J^-1 u = adj(J) u / det J.  The columns of Eq. 12's planar block
    are (-y, x) and (-y + a1 s1, x - a1 c1), so adj(J) u = (u.p - a1 u.e1, -u.p) with
    e1 = (c1, s1), and by :func:`inverse_kinematics_point` r^2 u.e1 = k1 u.p + k2 (ux y - uy x).
    With n = r^2 adj(J) u and D = r^2 det J: u^T G u = (M11 n1^2 + 2 M12 n1 n2 + M22 n2^2) / D^2,
    one square root and one division, against :func:`task_inertia_point`'s angles, two
    divisions and the three entries of G.  NaN out of reach.
    """
    r2 = x * x + y * y
    c2 = elbow_cosine(x, y, k.a1, k.a2)
    s2 = k.elbow * np.sqrt(1.0 - c2 * c2)
    k1, k2 = k.a1 + k.a2 * c2, k.a2 * s2
    up = ux * x + uy * y
    n1 = r2 * up - k.a1 * (k1 * up + k2 * (ux * y - uy * x))
    n2 = -r2 * up
    M11, M12, M22, _ = mass_matrix(c2, k.A11, k.A12, k.A22, k.A33, k.B)
    D = r2 * jacobian_det(s2, k.a1, k.a2)
    return (M11 * n1 * n1 + 2.0 * M12 * n1 * n2 + M22 * n2 * n2) / (D * D)


# --------------------------------------------------------------------------
# Workspace
# --------------------------------------------------------------------------


@kernel
def in_workspace(c2, q3, c2_min, q3_max):
    """Reachable: r_in <= r <= r_out (i.e. cos q2_max <= c2 <= 1) and 0 <= q3 <= q3_max.

    False for NaN (out of reach in the inverse kinematics).
    """
    return (c2 >= c2_min) & (c2 <= 1.0) & (q3 >= 0.0) & (q3 <= q3_max)


@kernel
def path_in_workspace(k, p):
    """Every sample of the path p (3, n) [m] inside the annulus and the stroke, and |sin theta_2| >= tol.

    The feasibility test of :func:`scara_operational`, done first and from
    the positions alone, so that an infeasible task costs no dynamics.
    """
    s2_min_sq = k.tol * k.tol
    good = 0
    for t in range(p.shape[1]):
        c2 = elbow_cosine(p[0, t], p[1, t], k.a1, k.a2)
        good += in_workspace(c2, k.z0 - p[2, t], k.c2_min, k.q3_max) & (1.0 - c2 * c2 >= s2_min_sq)
    return good == p.shape[1]


@kernel
def path_within_joint_limits(k, q):
    """Every sample of the joint path q (3, n) within |theta_2| <= q2_max and the stroke."""
    good = 0
    for t in range(q.shape[1]):
        good += within_joint_limits(q[1, t], q[2, t], k.q2_max, k.q3_max)
    return good == q.shape[1]


@kernel
def within_joint_limits(q2, q3, q2_max, q3_max):
    """|theta_2| <= q2_max and 0 <= q3 <= q3_max (joint-space feasibility); False for NaN."""
    return (np.abs(q2) <= q2_max) & (q3 >= 0.0) & (q3 <= q3_max)


# --------------------------------------------------------------------------
# Drives: Eqs. 18-23 mapped onto the generic DC-equivalent chain
# --------------------------------------------------------------------------


def reduction_ratio(k_r, lead, screw, printed):
    """K_r of Eq. 18 (SCARA paper), motor speed / joint speed [-] or [rad/m].

    Table 1 prints k_r = 1/80, 1/50, 1/50 with qd_m = K_r qd.  Default
    reading: K_r = 1/k_r (the motor turns 80 or 50 times faster than the
    joint); ``printed``: K_r = k_r.  With ``screw`` (joint 3 as a ball screw
    of ``lead`` [m/rev] behind the gear) K_r3 = 2 pi / lead times the gear's
    factor; without, k_r3 itself is read as the transmission [m/rad].
    """
    gear = k_r if printed else 1.0 / k_r
    return gear * 2.0 * np.pi / lead if screw else gear


def pmsm_equivalent(R, k_e, k_t, printed_emf):
    """DC-equivalent constants (R_eff, K_e_eff, K_t) of a q-axis PMSM: SCARA paper, Eqs. 19-23.

    With i_d = 0 and no current transients (Eq. 22) the three-phase power of
    Eq. 23 is P = 3/2 (R i^2 + k_e qd_m i) / eta_d with tau_m = k_t i
    (Eq. 21), so the generic chain P = (R_eff i^2 + K_e_eff qd_m i) / eta_d
    needs R_eff = 3/2 R, K_t = k_t and K_e_eff = 3/2 k_e.  Power balance
    requires 3/2 k_e = k_t (Eq. 21: k_t = 3/2 p_p Lambda_mg, k_e = p_p
    Lambda_mg); Table 1 does not satisfy it, so by default K_e_eff = k_t
    and ``printed_emf`` uses 3/2 k_e.
    """
    return 1.5 * R, (1.5 * k_e if printed_emf else k_t), k_t


# --------------------------------------------------------------------------
# The robot hooks
# --------------------------------------------------------------------------


class ScaraKernel(NamedTuple):
    """The SCARA model as plain floats and arrays for the compiled kernels."""

    a1: float
    a2: float
    z0: float
    elbow: float  # +1: theta_2 > 0, -1: theta_2 < 0
    A11: float
    A12: float
    A22: float
    A33: float
    B: float
    g: float
    m_q: float
    f_s: np.ndarray  # (3,) joint side
    f_v: np.ndarray  # (3,) joint side
    c2_min: float  # cos(q2_max)
    q2_max: float
    q3_max: float
    tol: float


#: Rows of the scratch buffer that :func:`path_inverse_kinematics` fills: cos and sin of theta_1,
#: theta_2 and 1 / det J.
_C1, _S1, _C2, _S2, _INV_DET = 0, 1, 2, 3, 4


@kernel
def path_inverse_kinematics(k, p, work):
    """:func:`inverse_kinematics_point` along the path p (3, n) [m] into the rows ``_C1`` ..
    ``_INV_DET`` of ``work``, in a loop of its own: its square root and divisions begin a chain of
    dependent operations that the loops after it would otherwise carry (docs/model-notes.md,
    "Loops the latency bounds")."""
    for t in range(p.shape[1]):
        c1, s1, c2, s2, _, inv_det = inverse_kinematics_point(p[0, t], p[1, t], p[2, t], k.a1, k.a2, k.z0, k.elbow)
        work[_C1, t], work[_S1, t], work[_C2, t], work[_S2, t], work[_INV_DET, t] = c1, s1, c2, s2, inv_det


@kernel
def _ik_at(work, t):
    """(c1, s1, c2, s2, inv_det) of sample t as :func:`path_inverse_kinematics` left them."""
    return work[_C1, t], work[_S1, t], work[_C2, t], work[_S2, t], work[_INV_DET, t]


@kernel
def scara_operational(k, p, pd, pdd, work, out, full):
    """Inverse kinematics and dynamics (Eqs. 12, 14-17) along one operational trajectory.

    p, pd, pdd : (3, n) [m, m/s, m/s^2]; writes ``out`` (6, 3, n) (rows q, qd,
    qdd, tau, tau_gravity, tau_friction); row 0 (theta_1, theta_2, q3) only
    when ``full``.  Returns False, before any dynamics, when any sample is
    outside the annulus r_in <= r <= r_out or the stroke, or |sin theta_2| <
    tol (:func:`path_in_workspace`).  Three loops over the samples, none with a library call, so
    they vectorise: the inverse kinematics (one square root and two divisions a sample) into
    ``work``, the joint rates into ``out`` rows 1-2, then the torques from those rows.  Each
    sample's operations form one chain of dependent steps; three shorter chains overlap across
    samples better than one (docs/model-notes.md, "Loops the latency bounds").
    """
    if not path_in_workspace(k, p):
        return False
    path_inverse_kinematics(k, p, work)
    for t in range(p.shape[1]):
        c1, s1, c2, s2, inv_det = _ik_at(work, t)
        j11, j12, j21, j22 = jacobian(c1, s1, c2, s2, k.a1, k.a2)
        qd1, qd2, qd3 = joint_velocity(j11, j12, j21, j22, inv_det, pd[0, t], pd[1, t], pd[2, t])
        jdx, jdy = jacobian_dot_qd(c1, s1, c2, s2, k.a1, k.a2, qd1, qd2)
        qdd1, qdd2, qdd3 = joint_acceleration(
            j11, j12, j21, j22, inv_det, pdd[0, t], pdd[1, t], pdd[2, t], jdx, jdy
        )
        out[1, 0, t], out[1, 1, t], out[1, 2, t] = qd1, qd2, qd3
        out[2, 0, t], out[2, 1, t], out[2, 2, t] = qdd1, qdd2, qdd3
    for t in range(p.shape[1]):
        tau, tg, tf = joint_torques(
            k, work[_C2, t], work[_S2, t], out[1, 0, t], out[1, 1, t], out[1, 2, t], out[2, 0, t], out[2, 1, t],
            out[2, 2, t],
        )
        for j in range(3):
            out[3, j, t], out[4, j, t], out[5, j, t] = tau[j], tg[j], tf[j]
    if full:  # a loop of its own, for histories only: libm's arctan2 keeps it scalar, and compiles
        # faster than the inlined polynomial :func:`~taskenergy.sincos.atan2` of the map's end points
        for t in range(p.shape[1]):
            c1, s1, c2, s2, q3, _ = inverse_kinematics_point(p[0, t], p[1, t], p[2, t], k.a1, k.a2, k.z0, k.elbow)
            out[0, 0, t], out[0, 1, t], out[0, 2, t] = np.arctan2(s1, c1), np.arctan2(s2, c2), q3
    return True


@kernel
def scara_joint(k, q, qd, qdd, work, out, pos, full):
    """Inverse dynamics (Eqs. 14-17) along one joint trajectory and the tool path (Fig. 4).

    q, qd, qdd : (3, n), rows 0-2 of ``out`` (6, 3, n) (:func:`~taskenergy.robots.base.joint_trajectory`);
    writes rows 3-5, and ``pos`` (3, n) [m] only when ``full``.  Returns False, before any dynamics, when any sample
    breaks |theta_2| <= q2_max or the stroke (:func:`path_within_joint_limits`).
    sin and cos of the joint angles come from the polynomial :func:`~taskenergy.sincos.sincos`,
    so that the loops have no library call (and vectorise).
    """
    if not path_within_joint_limits(k, q):
        return False
    for t in range(q.shape[1]):
        s2, c2 = sincos(q[1, t])
        tau, tg, tf = joint_torques(k, c2, s2, qd[0, t], qd[1, t], qd[2, t], qdd[0, t], qdd[1, t], qdd[2, t])
        for j in range(3):
            out[3, j, t], out[4, j, t], out[5, j, t] = tau[j], tg[j], tf[j]
    if full:  # the tool path only for histories
        forward_kinematics_path(k, q, pos)
    return True


@kernel
def forward_kinematics_path(k, q, pos):
    """Tool path pos (3, n) [m] of the joint path q (3, n): :func:`forward_kinematics` per sample."""
    for t in range(q.shape[1]):
        pos[0, t], pos[1, t], pos[2, t] = forward_kinematics(q[0, t], q[1, t], q[2, t], k.a1, k.a2, k.z0)


@kernel
def scara_tool_path(k, q, pos):
    """The tool path pos (3, n) [m] of the joint path q (3, n), the hook :func:`~taskenergy.robots.base.tool_path`;
    False, before any, when a sample breaks the limits :func:`scara_joint` checks."""
    if not path_within_joint_limits(k, q):
        return False
    forward_kinematics_path(k, q, pos)
    return True


@kernel
def forward_kinematics(
    q1: float, q2: float, q3: float, a1: float, a2: float, z0: float
) -> tuple[float, float, float]:
    """Tool-tip position [m] of joint positions (theta_1, theta_2 [rad], q3 [m]) (SCARA paper, Fig. 4).

    :func:`forward_kinematics_point` with sin and cos from the polynomial
    :func:`~taskenergy.sincos.sincos`.  Plain floats, not the kernel tuple:
    with the tuple (which holds arrays) the loop around it did not vectorise.
    """
    s1, c1 = sincos(q1)
    s2, c2 = sincos(q2)
    return forward_kinematics_point(c1, s1, c2, s2, q3, a1, a2, z0)


@kernel
def task_inertia_point(
    k: ScaraKernel, c1: float, s1: float, c2: float, s2: float, inv_det: float
) -> tuple[float, float, float]:
    """G = J^-T M J^-1 (Eq. 3) of one configuration from Eqs. 12 and 14 (joints 1-2): (G_xx, G_xy, G_yy) [kg].

    ``inv_det`` is 1 / :func:`jacobian_det` [1/m^2].
    """
    j11, j12, j21, j22 = jacobian(c1, s1, c2, s2, k.a1, k.a2)
    M11, M12, M22, _ = mass_matrix(c2, k.A11, k.A12, k.A22, k.A33, k.B)
    return operational_inertia(j11, j12, j21, j22, inv_det, M11, M12, M22)


@kernel
def scara_task_inertia(k, p, q, have_q, work, G):
    """G = J^-T M J^-1 (Eq. 3) along one path from the joint-1-2 blocks of Eqs. 12 and 14.

    p : (3, n) [m]; q : (3, n) joint positions if ``have_q``, else unused;
    G : (3, n) written (G_xx, G_xy, G_yy) [kg].  Returns False, before any
    G, when any sample is unreachable (or beyond the joint limits if
    ``have_q``), or when any |sin theta_2| < tol.  The loops are free of
    library calls: sin and cos from the inverse kinematics of p (in a loop of
    its own, as in :func:`scara_operational`), or from the polynomial
    :func:`~taskenergy.sincos.sincos` of q.
    """
    n = p.shape[1]
    good = 0
    if have_q:
        if not path_within_joint_limits(k, q):
            return False
        for t in range(n):
            s1, c1 = sincos(q[0, t])
            s2, c2 = sincos(q[1, t])
            inv_det = 1.0 / jacobian_det(s2, k.a1, k.a2)
            G[0, t], G[1, t], G[2, t] = task_inertia_point(k, c1, s1, c2, s2, inv_det)
            good += np.abs(s2) >= k.tol
    else:
        if not path_in_workspace(k, p):
            return False
        path_inverse_kinematics(k, p, work)
        for t in range(n):
            c1, s1, c2, s2, inv_det = _ik_at(work, t)
            G[0, t], G[1, t], G[2, t] = task_inertia_point(k, c1, s1, c2, s2, inv_det)
            good += np.abs(s2) >= k.tol
    return good == n


@kernel
def scara_direction_inertia(k, p, ux, uy, m):
    """u^T G u [kg] along the path p (3, n) [m] in the direction (ux, uy), the hook
    :func:`~taskenergy.robots.base.direction_inertia`: :func:`direction_inertia_point` per
    sample, after the feasibility test of :func:`scara_operational` (False, before any m)."""
    if not path_in_workspace(k, p):
        return False
    for t in range(p.shape[1]):
        m[t] = direction_inertia_point(k, p[0, t], p[1, t], ux, uy)
    return True


@kernel
def scara_motion_inertia(k, q, dq, m):
    """u^T G u [kg] along a straight joint-space path q (3, n) moving by dq (3,), the hook
    :func:`~taskenergy.robots.base.motion_inertia`: SCARA paper, Eqs. 3, 12 and 14.

    With v = J dq the tool's planar velocity direction (joints 1-2 block of
    Eq. 12) and G = J^-T M J^-1, u^T G u = dq^T M dq / |J dq|^2 (twice the
    kinetic energy over the squared tool speed); both depend on theta_2 alone:
    |J dq|^2 = a1^2 dq1^2 + a2^2 (dq1 + dq2)^2 + 2 a1 a2 cos(theta_2) dq1 (dq1 + dq2).
    One sin/cos per sample (the polynomial :func:`~taskenergy.sincos.sincos`),
    no forward kinematics.  False when a sample breaks the joint limits
    (checked first, before any m), when any |sin theta_2| < tol, or when dq
    moves the tool only vertically.
    """
    if not path_within_joint_limits(k, q):
        return False
    d1, d2 = dq[0], dq[1]
    d12 = d1 + d2
    a1, a2 = k.a1, k.a2
    good = 0
    for t in range(q.shape[1]):
        s2, c2 = sincos(q[1, t])
        M11, M12, M22, _ = mass_matrix(c2, k.A11, k.A12, k.A22, k.A33, k.B)
        speed2 = a1 * a1 * d1 * d1 + a2 * a2 * d12 * d12 + 2.0 * a1 * a2 * c2 * d1 * d12
        m[t] = (M11 * d1 * d1 + 2.0 * M12 * d1 * d2 + M22 * d2 * d2) / speed2
        good += (np.abs(s2) >= k.tol) & (speed2 > 0.0)
    return good == q.shape[1]


def _is_scara(k) -> bool:
    return isinstance(k, types.BaseNamedTuple) and k.instance_class is ScaraKernel


@overload(operational_trajectory, jit_options=HOOK_OPTIONS)
def _scara_operational_trajectory(k, p, pd, pdd, work, out, full):
    if _is_scara(k):
        return lambda k, p, pd, pdd, work, out, full: scara_operational(k, p, pd, pdd, work, out, full)
    return None


@overload(joint_trajectory, jit_options=HOOK_OPTIONS)
def _scara_joint_trajectory(k, q, qd, qdd, work, out, pos, full):
    if _is_scara(k):
        return lambda k, q, qd, qdd, work, out, pos, full: scara_joint(k, q, qd, qdd, work, out, pos, full)
    return None


@overload(tool_path, jit_options=HOOK_OPTIONS)
def _scara_tool_path(k, q, qd, work, pos):
    if _is_scara(k):
        return lambda k, q, qd, work, pos: scara_tool_path(k, q, pos)
    return None


@overload(task_inertia, jit_options=HOOK_OPTIONS)
def _scara_task_inertia(k, p, q, have_q, work, G):
    if _is_scara(k):
        return lambda k, p, q, have_q, work, G: scara_task_inertia(k, p, q, have_q, work, G)
    return None


@overload(direction_inertia, jit_options=HOOK_OPTIONS)
def _scara_direction_inertia(k, p, ux, uy, work, aux, m):
    if _is_scara(k):
        return lambda k, p, ux, uy, work, aux, m: scara_direction_inertia(k, p, ux, uy, m)
    return None


@overload(motion_inertia, jit_options=HOOK_OPTIONS)
def _scara_motion_inertia(k, q, qd, dq, work, aux, m):
    if _is_scara(k):
        return lambda k, q, qd, dq, work, aux, m: scara_motion_inertia(k, q, dq, m)
    return None


# --------------------------------------------------------------------------
# Batch kernels behind the Python-level helpers
# --------------------------------------------------------------------------


@entry
@kernel
def _ik_kernel(k, p, out):
    """Joint positions out (n, 3) (theta_1, theta_2, q3) of the tool positions p (n, 3), NaN
    outside the workspace.  The angles from the polynomial :func:`~taskenergy.sincos.atan2` in a
    loop of their own, over rows of sin and cos (theta_1's, then theta_2's: one call to compile)
    and into a row, which a third loop copies to ``out``: with p read or ``out`` written by point
    in the loop of the angles, it did not vectorise (20,000 points 1.0-1.1 ms against 0.33,
    2026-12-17)."""
    n = p.shape[0]
    rows = np.empty((3, 2 * n))  # sin, cos and the angle: theta_1 in the first n, theta_2 after
    q3 = np.empty(n)
    for a in range(n):
        c1, s1, c2, s2, q3_a, _ = inverse_kinematics_point(p[a, 0], p[a, 1], p[a, 2], k.a1, k.a2, k.z0, k.elbow)
        bad = np.nan if not in_workspace(c2, q3_a, k.c2_min, k.q3_max) else 0.0
        rows[0, a], rows[1, a], rows[0, n + a], rows[1, n + a] = s1 + bad, c1 + bad, s2 + bad, c2 + bad
        q3[a] = q3_a + bad
    for i in range(2 * n):
        rows[2, i] = atan2(rows[0, i], rows[1, i])
    for a in range(n):
        out[a, 0], out[a, 1], out[a, 2] = rows[2, a], rows[2, n + a], q3[a]


@entry
@kernel
def _fk_kernel(k, q, out):
    for a in range(q.shape[0]):
        out[a, 0], out[a, 1], out[a, 2] = forward_kinematics(q[a, 0], q[a, 1], q[a, 2], k.a1, k.a2, k.z0)


@entry
@kernel
def _jacobian_kernel(k, q, out):
    for a in range(q.shape[0]):
        (s1, c1), (s2, c2) = sincos(q[a, 0]), sincos(q[a, 1])
        out[a, 0, 0], out[a, 0, 1], out[a, 1, 0], out[a, 1, 1] = jacobian(c1, s1, c2, s2, k.a1, k.a2)
        out[a, 2, 2], out[a, 5, 0], out[a, 5, 1] = -1.0, 1.0, 1.0


@entry
@kernel
def _mass_kernel(k, q, out):
    for a in range(q.shape[0]):
        M11, M12, M22, M33 = mass_matrix(sincos(q[a, 1])[1], k.A11, k.A12, k.A22, k.A33, k.B)
        out[a, 0, 0], out[a, 0, 1], out[a, 1, 0], out[a, 1, 1], out[a, 2, 2] = M11, M12, M12, M22, M33


@entry
@kernel
def _dynamics_kernel(k, q, qd, qdd, friction, out):
    for a in range(q.shape[0]):
        s2, c2 = sincos(q[a, 1])
        tau, _, tf = joint_torques(
            k, c2, s2, qd[a, 0], qd[a, 1], qd[a, 2], qdd[a, 0], qdd[a, 1], qdd[a, 2]
        )
        for j in range(3):
            out[a, j] = tau[j] if friction else tau[j] - tf[j]


def _flat(x: np.ndarray, n: int = 3) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1, n))


class Scara(RobotModel):
    """The 3-DOF RRP SCARA robot of the SCARA paper (Table 1)."""

    name: ClassVar[str] = "scara"
    parameters_class: ClassVar[type[Parameters]] = ScaraParameters
    joint_names: ClassVar[tuple[str, ...]] = ("theta1", "theta2", "q3")
    prismatic: ClassVar[tuple[bool, ...]] = (False, False, True)  # type: ignore[misc]
    params: ScaraParameters

    # --- derived constants --------------------------------------------------

    def _joint_friction(self) -> tuple[np.ndarray, np.ndarray]:
        """f_s, f_v in the joint dynamics [N m, N m s/rad; N, N s/m on joint 3]:
        Eq. 16's, or zero when they act on the motor shaft (``drive()``)."""
        P = self.params
        on_joint = float(P.friction_side == "joint")
        return on_joint * np.array(P.f_s), on_joint * np.array(P.f_v)

    def inertia_coefficients(self) -> tuple[float, float, float, float, float]:
        """(A11, A12, A22, A33, B) of Eq. 14 for these parameters (see :func:`inertia_coefficients`)."""
        P = self.params
        (a1, a2), (l1, l2) = P.a, P.l
        rod = P.link_inertia == "rod"
        J = np.array(P.K_r) ** 2 * np.array(P.I_m) * float(P.rotor_inertia == "reflected")
        m_m3 = P.m_m[2] if P.motor3_mount == "link2" else 0.0
        return inertia_coefficients(
            a1, a2, l1, l2, P.h_2, P.m_l[0], P.m_l[1], P.m_m[1], m_m3, P.m_quill,
            link_inertia(P.m_l[0], l1, a1, rod), link_inertia(P.m_l[1], l2, a2, rod), J[0], J[1], J[2],
        )  # fmt: skip

    # --- interface ----------------------------------------------------------

    def drive(self) -> DriveArrays:
        P = self.params
        emf = P.back_emf == "printed"
        consts = [pmsm_equivalent(R, k_e, k_t, emf) for R, k_e, k_t in zip(P.R, P.k_e, P.k_t)]
        R_eff, K_e, K_t = (np.array(v) for v in zip(*consts))
        eta_d = np.array(P.eta_d)
        return DriveArrays(
            K_r=np.array(P.K_r),
            eta_r=np.array(P.eta_r),
            gear_printed=np.full(3, 1.0 if P.gear_efficiency == "printed" else 0.0),
            K_t=K_t,
            K_e=K_e,
            R=R_eff,
            eta_d=eta_d,
            regen_factor=eta_d if P.regen_efficiency == "lossy" else 1.0 / eta_d,
            I_m=np.array(P.I_m) * float(P.rotor_inertia == "motor"),
            f_v=np.array(P.f_v) * float(P.friction_side == "motor"),
            f_s=np.array(P.f_s) * float(P.friction_side == "motor"),
        )

    def kernel_params(self) -> ScaraKernel:
        P = self.params
        A11, A12, A22, A33, B = self.inertia_coefficients()
        f_s, f_v = self._joint_friction()
        return ScaraKernel(
            P.a[0], P.a[1], P.z_0, 1.0 if P.elbow == "right" else -1.0, A11, A12, A22, A33, B,
            P.g, P.m_quill, f_s, f_v, float(np.cos(P.q2_max)), P.q2_max, P.q3_max, P.singularity_tol,
        )  # fmt: skip

    def inverse_kinematics(self, p: np.ndarray) -> np.ndarray:
        """Joint positions (theta_1, theta_2, q_3) [rad, rad, m] for tool positions p (..., 3) [m].

        The branch is the ``elbow`` parameter; NaN outside the annulus
        r_in <= r <= r_out or the stroke 0 <= q_3 <= q3_max.
        """
        p = np.asarray(p, dtype=float)
        out = np.empty((int(np.prod(p.shape[:-1])), 3))
        _ik_kernel(self.kernel_params(), _flat(p), out)
        return out.reshape(p.shape)

    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """Tool positions (..., 3) [m] for joint positions q (..., 3) (Fig. 4)."""
        q = np.asarray(q, dtype=float)
        out = np.empty((int(np.prod(q.shape[:-1])), 3))
        _fk_kernel(self.kernel_params(), _flat(q), out)
        return out.reshape(q.shape)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian of Eq. 12, shape (..., 6, 3), for q (..., 3)."""
        q = np.asarray(q, dtype=float)
        out = np.zeros((int(np.prod(q.shape[:-1])), 6, 3))
        _jacobian_kernel(self.kernel_params(), _flat(q), out)
        return out.reshape(q.shape[:-1] + (6, 3))

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix M(q) of Eq. 14, shape (..., 3, 3) [kg m^2, kg], for q (..., 3)."""
        q = np.asarray(q, dtype=float)
        out = np.zeros((int(np.prod(q.shape[:-1])), 3, 3))
        _mass_kernel(self.kernel_params(), _flat(q), out)
        return out.reshape(q.shape[:-1] + (3, 3))

    def inverse_dynamics(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, friction: bool = False
    ) -> np.ndarray:
        """Joint torques of Eq. 16, (..., 3) [N m, N m, N]: M qdd + C qd + g, plus friction if asked.

        q, qd, qdd : arrays broadcastable to (..., 3).  No workspace check.
        """
        q, qd, qdd = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (q, qd, qdd)))
        out = np.empty((int(np.prod(q.shape[:-1])), 3))
        _dynamics_kernel(self.kernel_params(), _flat(q), _flat(qd), _flat(qdd), friction, out)
        return out.reshape(q.shape)

    def potential_energy(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        """U [J] of Eq. 15: g m_quill z with z = z_0 - q_3 (the only q-dependent term)."""
        P = self.params
        return P.g * P.m_quill * (P.z_0 - np.asarray(q, dtype=float)[..., 2])

    def kinetic_energy(self, q, qd, p, pd) -> np.ndarray:
        """K = 1/2 qd^T M(q) qd [J] (Eq. 1), rotors included."""
        qd = np.asarray(qd, dtype=float)
        return 0.5 * np.einsum("...i,...ij,...j->...", qd, self.mass_matrix(q), qd)
