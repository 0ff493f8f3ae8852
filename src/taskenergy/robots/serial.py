"""Serial arms from a robot card: URDF kinematics and inertias, the card's drives.

The robot family ``serial``: any serial chain that Pinocchio reads from a
URDF (revolute, continuous and prismatic joints; unused joints locked), with
the drives of a card (:mod:`taskenergy.robots.card`).  The compiled hooks
run the chain kernels of :mod:`taskenergy.robots.chain`:

* operational space: the tool follows the straight path with its orientation
  held (:func:`solve_task`, damped least squares warm-started from the
  previous sample, converged to :data:`TOL_POSITION` and
  :data:`TOL_ORIENTATION` or the placement is masked); joint speeds and
  accelerations from the square task Jacobian; torques by RNEA;
* joint space: RNEA along the joint path;
* task inertia: G = the x-y block of the operational-space inertia (LEI/TEI).

Task coordinates: ``position`` (3 rows of J), ``position_yaw`` (x, y, z and
the rotation about the world z axis), ``pose`` (all 6).  A redundant arm
keeps ``held_joints`` at their home value (its drives still hold them
against gravity), so that the task fixes every joint and the joint path is
continuous: the one redundancy rule (docs/model-notes.md, "Serial arms").
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, NamedTuple

import numpy as np
from numba import types
from numba.extending import overload
from pydantic import Field

from .._jit import FORWARD_OPTIONS, entry, kernel, routine, uncounted
from ..drives import SPEED_AT_REST, DriveArrays, rest_sign
from ..errors import InputError
from .base import (
    ModelFile, Parameters, RobotModel, build_parameters, direction_inertia, direction_inertia_from_task_inertia,
    joint_trajectory, motion_inertia, motion_inertia_from_tool_path, operational_trajectory, task_inertia, tool_path,
)
from .card import TCP_FRAME, Card, build_model
from .chain import (
    PRISMATIC,
    CHAIN_WORK_COLS,
    Chain,
    chain_from_pinocchio,
    chain_work_rows,
    crba,
    pin_configuration,
    rnea,
    tool_bias_from_work,
    tool_jacobian,
    tool_pose,
)
from .chain import inverse_dynamics as chain_inverse_dynamics
from .chain import jacobian as chain_jacobian
from .chain import mass_matrix as chain_mass_matrix

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Efficiency = Annotated[float, Field(gt=0, le=1)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]

#: Inverse kinematics converges when the position error is below this [m] ...
TOL_POSITION = 1e-10
#: ... and the orientation error below this [rad].
TOL_ORIENTATION = 1e-9
#: Newton iterations from the home posture (end points) and from the previous sample.
MAX_ITER_HOME, MAX_ITER_PATH = 200, 30
#: Largest joint step of one iteration [rad or m] (keeps far starts on their branch).
MAX_STEP = 0.2

TASK_ROWS = {"position": (0, 1, 2), "position_yaw": (0, 1, 2, 5), "pose": (0, 1, 2, 3, 4, 5)}
#: Size of every task system in the compiled hooks: the m controlled coordinates (m <= 6),
#: padded by an identity block (see "Small dense linear algebra").
TASK_SIZE = 6


def _p(symbol: str, unit: str, description: str, **kw: Any) -> Any:
    return Field(description=description, json_schema_extra={"symbol": symbol, "unit": unit}, **kw)


class SerialParameters(Parameters):
    """A robot card's ``[parameters]`` (SI units); per-joint values in chain order."""

    tool_frame: str = _p("-", "-", "URDF frame on the last actuated body that carries the tool")
    tool_xyz: Vec3 = _p("-", "m", "fixed tool offset in the tool frame", default=(0.0, 0.0, 0.0))
    tool_rpy: Vec3 = _p("-", "rad", "tool offset rotation (roll, pitch, yaw)", default=(0.0, 0.0, 0.0))
    base_xyz: Vec3 = _p("-", "m", "robot base in the cell frame", default=(0.0, 0.0, 0.0))
    base_rpy: Vec3 = _p("-", "rad", "robot base rotation in the cell frame", default=(0.0, 0.0, 0.0))
    locked_joints: tuple[str, ...] = _p("-", "-", "URDF joints removed (locked at lock_values)", default=())
    lock_values: tuple[Finite, ...] = _p("-", "rad or m", "values of the locked joints", default=())
    home: tuple[Finite, ...] = _p("q_home", "rad or m", "reference posture: picks the inverse-kinematics branch")
    task_coordinates: Literal["position", "position_yaw", "pose"] = _p(
        "-", "-", "what the arm controls: position (3-DOF), position + yaw (4-DOF), full pose (6-DOF)"
    )
    hold_rpy: Vec3 = _p(
        "-", "rad", "tool orientation held during moves, cell-frame roll-pitch-yaw (default: tool z down)",
        default=(np.pi, 0.0, 0.0),
    )  # fmt: skip
    held_joints: tuple[str, ...] = _p("-", "-", "redundant joints kept at their home value", default=())
    m_p: NonNegative = _p("m_p", "kg", "payload, a point mass at the tool centre point", default=0.0)
    g: NonNegative = _p("g", "m/s^2", "gravitational acceleration", default=9.81)
    K_r: tuple[Positive, ...] = _p("K_r", "-", "gear ratio, motor speed / joint speed (rad/m for a screw)")
    eta_r: tuple[Efficiency, ...] = _p("eta_r", "-", "gear efficiency (0, 1]")
    I_m: tuple[NonNegative, ...] = _p("I_m", "kg m^2", "rotor inertia on the motor shaft")
    f_v: tuple[NonNegative, ...] = _p("f_v", "N m s/rad", "viscous friction (side: friction_side)")
    f_s: tuple[NonNegative, ...] = _p("f_s", "N m", "Coulomb friction (side: friction_side)")
    friction_side: Literal["joint", "motor"] = Field(
        "joint", description="f_v, f_s act at the joint (after the gear) or on the motor shaft"
    )
    K_t: tuple[Positive, ...] = _p("K_t", "N m/A", "motor torque constant (= back-emf constant, V s/rad)")
    R: tuple[NonNegative, ...] = _p("R", "Ohm", "winding resistance (DC-equivalent)")
    eta_d: tuple[Efficiency, ...] = _p("eta_d", "-", "driver efficiency (0, 1]")
    i_max: tuple[Positive, ...] | None = _p("i_max", "A", "peak motor current (optional)", default=None)
    tau_max: tuple[Positive, ...] | None = _p("tau_max", "N m", "joint torque limit (default: URDF effort)", default=None)
    qd_max: tuple[Positive, ...] | None = _p("qd_max", "rad/s", "joint speed limit (default: URDF velocity)", default=None)
    singularity_tol: float = _p(
        "-", "-", "smallest singular value of the task Jacobian kept (0, 1)", default=1e-3, gt=0, lt=1
    )

    PER_JOINT: ClassVar[tuple[str, ...]] = (
        "home", "K_r", "eta_r", "I_m", "f_v", "f_s", "K_t", "R", "eta_d", "i_max", "tau_max", "qd_max",
    )  # fmt: skip


class SerialKernel(NamedTuple):
    """A serial arm as plain arrays for the compiled kernels."""

    chain: Chain
    free: np.ndarray  # (m,) int64, joints the task moves
    held: np.ndarray  # (n - m,) int64, joints kept at home
    rows: np.ndarray  # (m,) int64, rows of the 6-row Jacobian that the task controls
    q_home: np.ndarray  # (n,)
    R_hold: np.ndarray  # (3, 3) held tool orientation in the world
    q_min: np.ndarray  # (n,)
    q_max: np.ndarray  # (n,)
    qd_max: np.ndarray  # (n,) inf where unlimited
    f_v: np.ndarray  # (n,) joint-side viscous friction (0 when on the motor shaft)
    f_s: np.ndarray  # (n,) joint-side Coulomb friction
    tol: float  # smallest singular value of the task Jacobian kept


# --------------------------------------------------------------------------
# Small dense linear algebra (m <= 6), in place, no allocation
#
# The hooks call these with m = TASK_SIZE: the m x m task matrix sits in the
# top-left block of a 6 x 6 array whose other rows and columns are those of
# the identity, and vectors are zero beyond m.  Partial pivoting never picks
# a padding row for a task column (its entries there are 0), so the factors
# of the task block, the solutions and the singular-vector iterates are those
# of the unpadded m x m system, and the padding stays identity / zero.  The
# constant size lets LLVM unroll the loops (one 6 x 6 lu_solve in a compiled
# loop: 87 ns against 243 ns with the size known only at run time).
# --------------------------------------------------------------------------


@kernel
def lu_factor(A, piv, m):
    """LU factorisation with partial pivoting of A[:m, :m] in place (Golub & Van Loan, Alg. 3.4.1).

    piv : (m,) int64 written.  Returns False if a pivot is exactly zero.
    """
    for k in range(m):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, m):
            if abs(A[i, k]) > big:
                big, p = abs(A[i, k]), i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(m):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, m):
            A[i, k] *= inv
            f = A[i, k]
            for j in range(k + 1, m):
                A[i, j] -= f * A[k, j]
    return True


@kernel
def lu_solve(LU, piv, b, m):
    """Solve A x = b in place (b becomes x) from :func:`lu_factor`'s output."""
    for k in range(m):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(m):
        s = b[i]
        for j in range(i):
            s -= LU[i, j] * b[j]
        b[i] = s
    for i in range(m - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, m):
            s -= LU[i, j] * b[j]
        b[i] = s / LU[i, i]


@kernel
def lu_solve_transposed(LU, piv, b, m):
    """Solve A^T x = b in place from :func:`lu_factor`'s output (P A = L U)."""
    for i in range(m):
        s = b[i]
        for j in range(i):
            s -= LU[j, i] * b[j]
        b[i] = s / LU[i, i]
    for i in range(m - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, m):
            s -= LU[j, i] * b[j]
        b[i] = s
    for k in range(m - 1, -1, -1):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]


@kernel
def smallest_singular_value(LU, piv, u, m, iterations):
    """Estimate of sigma_min of A [A's units] by inverse iteration on A^T A (Golub & Van Loan, Sec. 8.2.2).

    ``u`` (m,) is the start vector, overwritten by the estimate's singular
    vector (warm-start it from the previous sample); the estimate is an upper
    bound that converges to sigma_min.
    """
    sigma = np.inf
    for _ in range(iterations):
        norm = 0.0
        for i in range(m):
            norm += u[i] * u[i]
        norm = np.sqrt(norm)
        if not norm > 0.0:
            for i in range(m):
                u[i] = 1.0
            norm = np.sqrt(float(m))
        for i in range(m):
            u[i] /= norm
        lu_solve_transposed(LU, piv, u, m)
        lu_solve(LU, piv, u, m)  # u = (A^T A)^-1 u_unit
        growth = 0.0
        for i in range(m):
            growth += u[i] * u[i]
        sigma = 1.0 / np.sqrt(np.sqrt(growth))
    return sigma


# --------------------------------------------------------------------------
# Reference counts
#
# Every array that numba hands from a NamedTuple field (``s.q``, ``k.free``)
# or into an inlined call is reference-counted, with an atomic, non-inlined
# NRT_incref/NRT_decref per array; LLVM's refcount pruner removes these pairs
# only where it can match them, and it gives up on a whole function as soon
# as a tuple field is read, or a kernel taking a tuple called, inside a
# conditional branch.  In the per-sample kernels below that left about 600
# atomic calls in the UR5 operational loop (~1 us of its ~2.9 us a sample).
# So these kernels read the fields they need into locals at their top,
# unconditionally, and call tuple-taking kernels outside branches.  The loops
# over a path's samples go further: they allocate nothing, so they are compiled
# ``uncounted`` (``_jit.py``: no reference counting at all), which removed the
# ~50 pairs a sample that inlining ``solve_path_point`` still left
# (operational 2165 -> 1263 ns a UR5 sample, results bit for bit the same).
# --------------------------------------------------------------------------


# --------------------------------------------------------------------------
# Inverse kinematics: the task error and its Newton / DLS steps
# --------------------------------------------------------------------------


@kernel
def task_error(k, x, y, z, R, p, e):
    """Task-space error of the tool pose (R, p) from the target (x, y, z) with ``k.R_hold`` held.

    e (m,) written over ``k.rows``: position rows x - p [m]; orientation rows
    the world-frame vector of R_hold R^T (half the skew part, sin(angle) x
    axis) [rad], which the Jacobian's angular rows drive to zero.  Returns
    (position error norm [m], orientation error norm [rad]).
    """
    Rh = k.R_hold
    # vee of the skew part of E = R_hold R^T: E_ij = sum_k Rh_ik R_jk
    e21 = Rh[2, 0] * R[1, 0] + Rh[2, 1] * R[1, 1] + Rh[2, 2] * R[1, 2]
    e12 = Rh[1, 0] * R[2, 0] + Rh[1, 1] * R[2, 1] + Rh[1, 2] * R[2, 2]
    e02 = Rh[0, 0] * R[2, 0] + Rh[0, 1] * R[2, 1] + Rh[0, 2] * R[2, 2]
    e20 = Rh[2, 0] * R[0, 0] + Rh[2, 1] * R[0, 1] + Rh[2, 2] * R[0, 2]
    e10 = Rh[1, 0] * R[0, 0] + Rh[1, 1] * R[0, 1] + Rh[1, 2] * R[0, 2]
    e01 = Rh[0, 0] * R[1, 0] + Rh[0, 1] * R[1, 1] + Rh[0, 2] * R[1, 2]
    o0, o1, o2 = 0.5 * (e21 - e12), 0.5 * (e02 - e20), 0.5 * (e10 - e01)
    ep = er = 0.0
    for r in range(k.rows.shape[0]):
        row = k.rows[r]
        if row == 0:
            e[r] = x - p[0]
        elif row == 1:
            e[r] = y - p[1]
        elif row == 2:
            e[r] = z - p[2]
        else:
            e[r] = o0 if row == 3 else (o1 if row == 4 else o2)
        if row < 3:
            ep += e[r] * e[r]
        else:
            er += e[r] * e[r]
    return np.sqrt(ep), np.sqrt(er)


@kernel
def task_matrix(k, J, A):
    """A (m, m) = the controlled rows of the Jacobian J (6, n), free joints' columns."""
    for r in range(k.rows.shape[0]):
        for c in range(k.free.shape[0]):
            A[r, c] = J[k.rows[r], k.free[c]]


@kernel
def dls_step(A, e, N, piv, dq, m, damping):
    """Damped least squares step dq = (A^T A + damping I)^-1 A^T e (Wampler 1986; Nakamura & Hanafusa 1986).

    A (m, m), e (m,); N (m, m) and piv (m,) scratch; dq (m,) written.
    """
    for i in range(m):
        s = 0.0
        for r in range(m):
            s += A[r, i] * e[r]
        dq[i] = s
        for j in range(m):
            s = 0.0
            for r in range(m):
                s += A[r, i] * A[r, j]
            N[i, j] = s
        N[i, i] += damping
    lu_factor(N, piv, m)
    lu_solve(N, piv, dq, m)


@uncounted
def solve_task(k, x, y, z, q, s, max_iter, min_steps):
    """Inverse kinematics of one tool position with the orientation held, from the guess q (n,).

    Damped least squares iterations on the free joints (held joints stay at
    home), each step at most :data:`MAX_STEP`, until the position error is
    below :data:`TOL_POSITION` and the orientation error below
    :data:`TOL_ORIENTATION`, after at least ``min_steps`` steps (1 from a
    close prediction: one Newton step squares its error, so that the result is
    at machine precision rather than anywhere within the tolerances).  ``s`` is the :class:`IkScratch`; on return it
    holds, at the converged q, the tool pose, the Jacobian, the task matrix A
    and the chain's frames (for :func:`tool_bias_from_work`).  Returns True
    when converged.  Called, not inlined: every hook that solves a point shares
    one compiled copy (docs/model-notes.md, "One IK solve is compiled once").
    """
    m = k.free.shape[0]
    for it in range(max_iter + 1):
        tool_jacobian(k.chain, q, s.w, s.R, s.p, s.J)
        ep, er = task_error(k, x, y, z, s.R, s.p, s.e)
        task_matrix(k, s.J, s.A)  # before the branches: see "Reference counts"
        if ep <= TOL_POSITION and er <= TOL_ORIENTATION and it >= min_steps:
            return True
        if it == max_iter or not (ep < 1e3 and er < 1e3):
            return False
        err2 = ep * ep + er * er
        dls_step(s.A, s.e, s.N, s.piv, s.dq, TASK_SIZE, min(1e-4, 1e-2 * err2))
        big = 0.0
        for c in range(m):
            big = max(big, abs(s.dq[c]))
        scale = min(1.0, MAX_STEP / big) if big > 0.0 else 1.0
        for c in range(m):
            q[k.free[c]] += scale * s.dq[c]
    return False


class IkScratch(NamedTuple):
    """Per-trajectory scratch of the serial hooks (allocated once per trajectory)."""

    w: np.ndarray  # chain work
    R: np.ndarray  # (3, 3)
    p: np.ndarray  # (3,)
    J: np.ndarray  # (6, n)
    A: np.ndarray  # (TASK_SIZE, TASK_SIZE) task matrix, identity-padded beyond m
    N: np.ndarray  # (TASK_SIZE, TASK_SIZE)
    e: np.ndarray  # (TASK_SIZE,) zero beyond m, as are dq, u and b
    dq: np.ndarray  # (TASK_SIZE,)
    piv: np.ndarray  # (TASK_SIZE,) int64
    u: np.ndarray  # (TASK_SIZE,) singular-vector estimate
    b: np.ndarray  # (TASK_SIZE,)
    a6: np.ndarray  # (6,)
    tau: np.ndarray  # (n,)
    tau_g: np.ndarray  # (n,)
    q: np.ndarray  # (n,)
    qd: np.ndarray  # (n,)
    qdd: np.ndarray  # (n,)
    M: np.ndarray  # (n, n)
    X: np.ndarray  # (2, TASK_SIZE)
    arc: np.ndarray  # (2, 3, n) q, dq/ds, d2q/ds2 along the path's arc length s, sample t in slot t % 2
    speed: np.ndarray  # (2,) ds/dt [m/s] of those samples; 0 where not recorded


@kernel
def ik_scratch(k):
    n, m, size = k.q_home.shape[0], k.free.shape[0], TASK_SIZE
    u = np.zeros(size)
    u[:m] = 1.0
    return IkScratch(
        np.zeros((chain_work_rows(n), CHAIN_WORK_COLS)), np.zeros((3, 3)), np.zeros(3), np.zeros((6, n)),
        np.eye(size), np.zeros((size, size)), np.zeros(size), np.zeros(size), np.zeros(size, dtype=np.int64),
        u, np.zeros(size), np.zeros(6), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
        np.zeros(n), np.zeros((n, n)), np.zeros((2, size)), np.zeros((2, 3, n)), np.zeros(2),
    )  # fmt: skip


@kernel
def within_joint_limits(k, q, qd):
    """Joint positions within [q_min, q_max] and speeds within qd_max (the URDF's or the card's)."""
    q_min, q_max, qd_max = k.q_min, k.q_max, k.qd_max  # see "Reference counts"
    ok = True
    for j in range(q.shape[0]):
        ok = ok and q_min[j] <= q[j] <= q_max[j] and abs(qd[j]) <= qd_max[j]
    return ok


@kernel
def record_arc_rates(s, pd, pdd, t):
    """Store q and its derivatives with respect to the arc length s of the path at sample t
    (slot t % 2 of ``s.arc``) for :func:`predict_from_arc`.

    pd, pdd : (3, n_t) [m/s, m/s^2].  Chain rule with ds/dt = |pd| and
    d2s/dt2 = pd . pdd / |pd|: dq/ds = qd / (ds/dt), d2q/ds2 = (qdd - dq/ds
    d2s/dt2) / (ds/dt)^2.  At rest (|pd| = 0) the slot is marked unknown.
    """
    q, qd, qdd, arc, speed = s.q, s.qd, s.qdd, s.arc, s.speed  # see "Reference counts"
    slot = t % 2
    vx, vy, vz = pd[0, t], pd[1, t], pd[2, t]
    sd2 = vx * vx + vy * vy + vz * vz
    sd = np.sqrt(sd2)
    sdd = (vx * pdd[0, t] + vy * pdd[1, t] + vz * pdd[2, t]) / sd
    speed[slot] = sd if sd2 > 0.0 else 0.0
    for j in range(q.shape[0]):
        d1 = qd[j] / sd
        arc[slot, 0, j] = q[j]
        arc[slot, 1, j] = d1
        arc[slot, 2, j] = (qdd[j] - d1 * sdd) / sd2


@kernel
def predict_from_arc(k, p, t, s):
    """Predict the free joints at sample t (t >= 2) of path p (3, n_t) into ``s.q`` from the two
    previous samples recorded by :func:`record_arc_rates`: the two-point quintic Hermite
    interpolant in the arc length (values, first and second derivatives at both ends; de Boor,
    A Practical Guide to Splines (2001), Ch. I, osculatory interpolation), extrapolated by at most
    three previous steps.  Its error is O(h^6) in the step h (UR5, 150-sample move: median
    ~1e-12, so that the one Newton step that follows converges to machine precision).

    Returns False (``s.q`` untouched) where a sample was at rest or not recorded, the step grows
    more than threefold, or the prediction is not finite.
    """
    q, b, arc, speed, free = s.q, s.b, s.arc, s.speed, k.free  # see "Reference counts"
    i, j = t % 2, (t - 1) % 2  # slots of samples t - 2 and t - 1
    H = h = 0.0
    if t >= 2:
        H = np.sqrt((p[0, t - 1] - p[0, t - 2]) ** 2 + (p[1, t - 1] - p[1, t - 2]) ** 2 + (p[2, t - 1] - p[2, t - 2]) ** 2)
        h = np.sqrt((p[0, t] - p[0, t - 1]) ** 2 + (p[1, t] - p[1, t - 1]) ** 2 + (p[2, t] - p[2, t - 1]) ** 2)
    ok = t >= 2 and speed[i] > 0.0 and speed[j] > 0.0 and H > 0.0 and h <= 3.0 * H
    x = 1.0 + h / H if ok else 0.0
    x2 = x * x
    x3 = x2 * x
    w0 = 1.0 + x3 * (-10.0 + x * (15.0 - 6.0 * x))
    w1 = 1.0 - w0
    d0 = H * (x + x3 * (-6.0 + x * (8.0 - 3.0 * x)))
    d1 = H * x3 * (-4.0 + x * (7.0 - 3.0 * x))
    c0 = H * H * 0.5 * x2 * (1.0 + x * (-3.0 + x * (3.0 - x)))
    c1 = H * H * 0.5 * x3 * (1.0 + x * (-2.0 + x))
    for c in range(free.shape[0]):
        f = free[c]
        b[c] = w0 * arc[i, 0, f] + w1 * arc[j, 0, f] + d0 * arc[i, 1, f] + d1 * arc[j, 1, f] + c0 * arc[i, 2, f] + c1 * arc[j, 2, f]
        ok = ok and np.isfinite(b[c])
    if ok:
        for c in range(free.shape[0]):
            q[free[c]] = b[c]
    return ok


@kernel
def solve_path_point(k, p, t, s, first):
    """IK of sample t of path p (3, n_t) into ``s.q``: from home if ``first``, else from
    :func:`predict_from_arc` (then at least one Newton step) or, where it has no prediction,
    from the previous sample by one linear step (A^-1 of the position change).  Then the LU
    of the task matrix and the singularity estimate.  Returns False if unconverged or singular."""
    q, b, A, piv, u, speed = s.q, s.b, s.A, s.piv, s.u, s.speed  # see "Reference counts"
    free, rows, q_home, tol = k.free, k.rows, k.q_home, k.tol
    if first:
        for j in range(q.shape[0]):
            q[j] = q_home[j]
        speed[0] = speed[1] = 0.0
    predicted = predict_from_arc(k, p, t, s)  # False at a first sample: its speeds are reset
    if not (first or predicted):
        for r in range(free.shape[0]):
            row = rows[r]
            b[r] = p[row, t] - p[row, t - 1] if row < 3 else 0.0
        lu_solve(A, piv, b, TASK_SIZE)
        for c in range(free.shape[0]):
            q[free[c]] += b[c]
    ok = solve_task(k, p[0, t], p[1, t], p[2, t], q, s, MAX_ITER_HOME if first else MAX_ITER_PATH, int(predicted))
    ok = ok and lu_factor(A, piv, TASK_SIZE)
    return ok and smallest_singular_value(A, piv, u, TASK_SIZE, 3 if first else 1) >= tol


@kernel
def solve_rates(k, v, a, s):
    """Joint speeds and accelerations of the free joints from the task velocity v and
    acceleration a (3,) [m/s, m/s^2], orientation held: qd = A^-1 S v, qdd = A^-1 (S a - S Jdot qd)."""
    m = k.free.shape[0]
    for j in range(s.qd.shape[0]):
        s.qd[j] = 0.0
        s.qdd[j] = 0.0
    for r in range(m):
        row = k.rows[r]
        s.b[r] = v[row] if row < 3 else 0.0
    lu_solve(s.A, s.piv, s.b, TASK_SIZE)
    for c in range(m):
        s.qd[k.free[c]] = s.b[c]
    tool_bias_from_work(k.chain, s.qd, s.w, s.a6)
    for r in range(m):
        row = k.rows[r]
        s.b[r] = (a[row] if row < 3 else 0.0) - s.a6[row]
    lu_solve(s.A, s.piv, s.b, TASK_SIZE)
    for c in range(m):
        s.qdd[k.free[c]] = s.b[c]


@kernel
def joint_torques_into(k, s, out, t):
    """RNEA at (s.q, s.qd, s.qdd) plus joint-side friction into out[3:, :, t] (rows tau, tau_g, tau_f)."""
    rnea(k.chain, s.q, s.qd, s.qdd, s.w, s.tau, s.tau_g)
    for j in range(s.q.shape[0]):
        tf = k.f_v[j] * s.qd[j] + k.f_s[j] * rest_sign(s.qd[j])
        out[3, j, t], out[4, j, t], out[5, j, t] = s.tau[j] + tf, s.tau_g[j], tf


@routine
def serial_operational(k, p, pd, pdd, work, out, full):
    """Inverse kinematics and dynamics along one straight tool path, orientation held.

    p, pd, pdd : (3, n_t) [m, m/s, m/s^2]; writes ``out`` (6, n, n_t).
    Returns False where a sample does not converge, is singular or leaves
    the joint position or speed limits.
    """
    return _operational_path(k, p, pd, pdd, out, ik_scratch(k), np.zeros(3), np.zeros(3))


@uncounted
def _operational_path(k, p, pd, pdd, out, s, v, a):
    """The loop of :func:`serial_operational` over the samples, without reference counting."""
    for t in range(p.shape[1]):
        if not solve_path_point(k, p, t, s, t == 0):
            return False
        for c in range(3):
            v[c], a[c] = pd[c, t], pdd[c, t]
        solve_rates(k, v, a, s)
        if not within_joint_limits(k, s.q, s.qd):
            return False
        record_arc_rates(s, pd, pdd, t)
        for j in range(s.q.shape[0]):
            out[0, j, t], out[1, j, t], out[2, j, t] = s.q[j], s.qd[j], s.qdd[j]
        joint_torques_into(k, s, out, t)
    return True


@routine
def serial_joint(k, q, qd, qdd, work, out, pos, full):
    """RNEA along one joint path q, qd, qdd (n, n_t), rows 0-2 of ``out``; the tool path into
    ``pos`` (3, n_t) when ``full``.

    Returns False where a sample leaves the joint position or speed limits.
    """
    return _joint_path(k, q, qd, qdd, out, pos, full, ik_scratch(k))


@uncounted
def _joint_path(k, q, qd, qdd, out, pos, full, s):
    """The loops of :func:`serial_joint` over the samples, without reference counting."""
    for t in range(q.shape[1]):
        for j in range(q.shape[0]):  # element copies: a strided slice per sample costs ~0.8 us
            s.q[j], s.qd[j], s.qdd[j] = q[j, t], qd[j, t], qdd[j, t]
        if not within_joint_limits(k, s.q, s.qd):
            return False
        joint_torques_into(k, s, out, t)
    return _tool_path(k, q, qd, pos, s) if full else True


@routine
def serial_tool_path(k, q, qd, work, pos):
    """The tool path pos (3, n_t) [m] of the joint path q (n, n_t), the hook
    :func:`~taskenergy.robots.base.tool_path`; False where a sample leaves the joint limits."""
    return _tool_path(k, q, qd, pos, ik_scratch(k))


@uncounted
def _tool_path(k, q, qd, pos, s):
    """The loop of :func:`serial_tool_path` over the samples, without reference counting."""
    for t in range(q.shape[1]):
        for j in range(q.shape[0]):
            s.q[j], s.qd[j] = q[j, t], qd[j, t]
        if not within_joint_limits(k, s.q, s.qd):
            return False
        tool_pose(k.chain, s.q, s.w, s.R, s.p)
        pos[0, t], pos[1, t], pos[2, t] = s.p[0], s.p[1], s.p[2]
    return True


@kernel
def planar_inertia(k, s, G, t):
    """G_xx, G_xy, G_yy [kg] of the operational-space inertia at s.q (the task matrix factored in s.A).

    With qd = A^-1 S v the kinetic energy of the free joints is 1/2 v^T
    (A^-T M_ff A^-1) v; for a non-redundant arm A^-T M A^-1 = (J M^-1 J^T)^-1
    (SCARA paper, Eq. 3), the orientation rows held at zero: its translational
    x-y block is G.
    """
    m = k.free.shape[0]
    crba(k.chain, s.q, s.w, s.M)
    X = s.X
    for d in range(2):
        s.b[:] = 0.0
        s.b[d] = 1.0
        lu_solve(s.A, s.piv, s.b, TASK_SIZE)
        X[d] = s.b
    gxx = gxy = gyy = 0.0
    for i in range(m):
        for j in range(m):
            Mij = s.M[k.free[i], k.free[j]]
            gxx += X[0, i] * Mij * X[0, j]
            gxy += X[0, i] * Mij * X[1, j]
            gyy += X[1, i] * Mij * X[1, j]
    G[0, t], G[1, t], G[2, t] = gxx, gxy, gyy


@routine
def serial_task_inertia(k, p, q, have_q, work, G):
    """G along one path (3, n_t): from the joint path q (n, n_t) if ``have_q``, else by inverse kinematics."""
    s = ik_scratch(k)
    for t in range(p.shape[1]):
        if have_q:
            for j in range(q.shape[0]):
                s.q[j] = q[j, t]
            tool_jacobian(k.chain, s.q, s.w, s.R, s.p, s.J)
            task_matrix(k, s.J, s.A)
            if not lu_factor(s.A, s.piv, TASK_SIZE) or smallest_singular_value(s.A, s.piv, s.u, TASK_SIZE, 3) < k.tol:
                return False
        elif not solve_path_point(k, p, t, s, t == 0):
            return False
        planar_inertia(k, s, G, t)
    return True


def _is_serial(k) -> bool:
    return isinstance(k, types.BaseNamedTuple) and k.instance_class is SerialKernel


@overload(operational_trajectory, jit_options=FORWARD_OPTIONS)
def _serial_operational_trajectory(k, p, pd, pdd, work, out, full):
    if _is_serial(k):
        return lambda k, p, pd, pdd, work, out, full: serial_operational(k, p, pd, pdd, work, out, full)
    return None


@overload(joint_trajectory, jit_options=FORWARD_OPTIONS)
def _serial_joint_trajectory(k, q, qd, qdd, work, out, pos, full):
    if _is_serial(k):
        return lambda k, q, qd, qdd, work, out, pos, full: serial_joint(k, q, qd, qdd, work, out, pos, full)
    return None


@overload(tool_path, jit_options=FORWARD_OPTIONS)
def _serial_tool_path(k, q, qd, work, pos):
    if _is_serial(k):
        return lambda k, q, qd, work, pos: serial_tool_path(k, q, qd, work, pos)
    return None


@overload(task_inertia, jit_options=FORWARD_OPTIONS)
def _serial_task_inertia(k, p, q, have_q, work, G):
    if _is_serial(k):
        return lambda k, p, q, have_q, work, G: serial_task_inertia(k, p, q, have_q, work, G)
    return None


@overload(direction_inertia, jit_options=FORWARD_OPTIONS)
def _serial_direction_inertia(k, p, ux, uy, work, aux, m):
    if _is_serial(k):
        return lambda k, p, ux, uy, work, aux, m: direction_inertia_from_task_inertia(k, p, ux, uy, work, aux, m)
    return None


@overload(motion_inertia, jit_options=FORWARD_OPTIONS)
def _serial_motion_inertia(k, q, qd, dq, work, aux, m):
    if _is_serial(k):
        return lambda k, q, qd, dq, work, aux, m: motion_inertia_from_tool_path(k, q, qd, dq, work, aux, m)
    return None


@routine
def polish(k, x, y, z, s, steps):
    """Newton steps (undamped) after convergence: end points to machine precision, so that a
    joint that does not move between two end points (Delta q ~ 1e-16, not the 1e-10 of the
    tolerance) is at rest along the joint-space path."""
    m = k.free.shape[0]
    for _ in range(steps):
        tool_jacobian(k.chain, s.q, s.w, s.R, s.p, s.J)
        task_error(k, x, y, z, s.R, s.p, s.e)
        task_matrix(k, s.J, s.A)
        if not lu_factor(s.A, s.piv, TASK_SIZE):
            return
        lu_solve(s.A, s.piv, s.e, TASK_SIZE)
        for c in range(m):
            s.q[k.free[c]] += s.e[c]


@entry
@routine
def _ik_points(k, P, out):
    s = ik_scratch(k)
    path = np.zeros((3, 1))
    for a in range(P.shape[0]):
        path[0, 0], path[1, 0], path[2, 0] = P[a, 0], P[a, 1], P[a, 2]
        ok = solve_path_point(k, path, 0, s, True)
        if ok:
            polish(k, P[a, 0], P[a, 1], P[a, 2], s, 2)
            ok = within_joint_limits(k, s.q, s.qd * 0.0)
        for j in range(out.shape[1]):
            out[a, j] = s.q[j] if ok else np.nan


# --------------------------------------------------------------------------
# The robot
# --------------------------------------------------------------------------


class SerialArm(RobotModel):
    """A serial arm described by a robot card (URDF + drives)."""

    name: ClassVar[str] = "serial"
    parameters_class: ClassVar[type[Parameters]] = SerialParameters
    joint_names: tuple[str, ...]  # type: ignore[misc]
    params: SerialParameters

    def __init__(self, card: str | Path, variant: str | None = None, overrides: dict[str, Any] | None = None) -> None:
        self.card = Card.load(str(card))
        self.name = self.card.name  # type: ignore[misc]
        self.file = ModelFile(self.card.name, self.card.title, self.card.source, self.card.parameters, self.card.variants)
        self.variant = variant
        self.params = build_parameters(SerialParameters, self.file, variant, overrides)
        self.pin_model = build_model(self.card, self.params)
        self.joint_names = tuple(self.pin_model.names)[1:]
        self._check_per_joint()
        self.chain = chain_from_pinocchio(self.pin_model, TCP_FRAME)
        self._kernel = self._build_kernel()

    @property
    def prismatic(self) -> tuple[bool, ...]:
        return tuple(bool(k == PRISMATIC) for k in self.chain.kind)

    def with_overrides(self, **overrides: Any) -> SerialArm:
        merged = {**self.overrides, **overrides}
        return type(self)(self.card.path, self.variant, merged)

    def _check_per_joint(self) -> None:
        P, n = self.params, self.n_joints
        for name in SerialParameters.PER_JOINT:
            value = getattr(P, name)
            if value is not None and len(value) != n:
                raise InputError(
                    f"{self.card.name}.{name}: {len(value)} values, expected {n} (one per joint: "
                    f"{', '.join(self.joint_names)})"
                )
        for joint in P.held_joints:
            if joint not in self.joint_names:
                raise InputError(f"{self.card.name}.held_joints: unknown joint {joint!r}; joints: {self.joint_names}")
        m = len(TASK_ROWS[P.task_coordinates])
        if m + len(P.held_joints) != n:
            raise InputError(
                f"{self.card.name}.task_coordinates = {P.task_coordinates!r} fixes {m} coordinates, "
                f"held_joints {len(P.held_joints)}: together they must equal the {n} joints"
            )

    def _build_kernel(self) -> SerialKernel:
        import pinocchio as pin

        P, model, n = self.params, self.pin_model, self.n_joints
        held = [self.joint_names.index(j) for j in P.held_joints]
        free = [j for j in range(n) if j not in held]
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        for j in range(n):
            jm = model.joints[j + 1]
            if jm.nq == 1:
                lo[j], hi[j] = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        qd_max = np.array(P.qd_max) if P.qd_max is not None else np.where(model.velocityLimit > 0, model.velocityLimit, np.inf)
        friction_on_joint = float(P.friction_side == "joint")
        return SerialKernel(
            self.chain, np.array(free, dtype=np.int64), np.array(held, dtype=np.int64),
            np.array(TASK_ROWS[P.task_coordinates], dtype=np.int64), np.array(P.home, float),
            pin.rpy.rpyToMatrix(*P.hold_rpy), lo, hi, np.asarray(qd_max, float),
            friction_on_joint * np.array(P.f_v), friction_on_joint * np.array(P.f_s), float(P.singularity_tol),
        )  # fmt: skip

    # --- interface ----------------------------------------------------------

    def drive(self) -> DriveArrays:
        P = self.params
        on_motor = float(P.friction_side == "motor")
        eta_d = np.array(P.eta_d)
        return DriveArrays(
            K_r=np.array(P.K_r), eta_r=np.array(P.eta_r), gear_printed=np.zeros(self.n_joints),
            K_t=np.array(P.K_t), K_e=np.array(P.K_t), R=np.array(P.R), eta_d=eta_d, regen_factor=eta_d,
            I_m=np.array(P.I_m), f_v=on_motor * np.array(P.f_v), f_s=on_motor * np.array(P.f_s),
        )  # fmt: skip

    def kernel_params(self) -> SerialKernel:
        return self._kernel

    def limits(self) -> dict[str, np.ndarray | None]:
        """Joint torque [N m] and motor current [A] limits, (n,) each or None."""
        P = self.params
        effort = np.where(self.pin_model.effortLimit > 0, self.pin_model.effortLimit, np.inf)
        return {"tau_max": np.array(P.tau_max) if P.tau_max is not None else effort,
                "i_max": np.array(P.i_max) if P.i_max is not None else None}  # fmt: skip

    def inverse_kinematics(self, p: np.ndarray) -> np.ndarray:
        """Joint positions (..., n) for tool positions (..., 3) [m], the held orientation, solved from home.

        NaN where the solver does not converge, the pose is singular or beyond the joint limits.
        """
        p = np.asarray(p, dtype=float)
        flat = np.ascontiguousarray(p.reshape(-1, 3))
        out = np.empty((flat.shape[0], self.n_joints))
        _ik_points(self._kernel, flat, out)
        return out.reshape(p.shape[:-1] + (self.n_joints,))

    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """Tool centre point positions (..., 3) [m] for joint positions (..., n)."""
        from .chain import fk

        return fk(self.chain, np.asarray(q, float))[1]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian at the TCP in world axes, (..., 6, n) (rows: linear, angular)."""
        return chain_jacobian(self.chain, np.asarray(q, float))

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia of the links (rotors are on the motor side), (..., n, n)."""
        return chain_mass_matrix(self.chain, np.asarray(q, float))

    def inverse_dynamics(self, q, qd, qdd, friction: bool = False) -> np.ndarray:
        """Joint torques M qdd + C qd + g (+ joint-side friction), (..., n) [N m or N]."""
        q, qd, qdd = np.broadcast_arrays(*(np.asarray(v, float) for v in (q, qd, qdd)))
        tau, _ = chain_inverse_dynamics(self.chain, q, qd, qdd)
        if friction:
            k = self._kernel
            tau = tau + k.f_v * qd + k.f_s * np.where(np.abs(qd) > SPEED_AT_REST, np.sign(qd), 0.0)
        return tau

    def potential_energy(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        """U = -sum_i m_i g . c_i [J] over the bodies' world centres of mass (Pinocchio)."""
        import pinocchio as pin

        q = np.asarray(q, float)
        data = self.pin_model.createData()
        flat = q.reshape(-1, self.n_joints)
        qp = pin_configuration(self.pin_model, flat)
        U = np.array([pin.computePotentialEnergy(self.pin_model, data, x) for x in qp])
        return U.reshape(q.shape[:-1])

    def kinetic_energy(self, q, qd, p, pd) -> np.ndarray:
        """K = 1/2 qd^T M(q) qd [J] of the links (rotors: drive chain)."""
        qd = np.asarray(qd, dtype=float)
        return 0.5 * np.einsum("...i,...ij,...j->...", qd, self.mass_matrix(q), qd)
