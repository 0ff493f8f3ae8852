"""Compiled kinematics and inverse dynamics of a serial chain taken from a Pinocchio model.

A :class:`Chain` holds the constant data of an n-joint serial arm (joint
placements, axes, inertias, armature, gravity, tool frame) as plain arrays;
:func:`chain_from_pinocchio` extracts it from a ``pinocchio.Model``.  The
compiled per-sample functions

* :func:`tool_pose` — forward kinematics of the tool frame,
* :func:`tool_jacobian` — the tool pose and its geometric Jacobian,
* :func:`tool_bias_acceleration` — the tool acceleration at zero joint
  acceleration (``Jdot qd``); :func:`tool_bias_from_work` the same reusing
  the joint frames a preceding :func:`tool_jacobian` left in ``w``,
* :func:`rnea` — inverse dynamics (recursive Newton-Euler) with its gravity
  part from the same pass,
* :func:`crba` — the joint-space inertia matrix (composite rigid body
  algorithm),

follow Pinocchio's conventions exactly (the tests compare them with
``pin.rnea``, ``pin.crba``, ``pin.getFrameJacobian`` ... to round-off).
They allocate nothing: scalar code over 3-vectors and 3x3 matrices plus a
caller-provided scratch array ``w``, so a robot hook can inline them in its
per-sample loop.  :func:`fk`, :func:`jacobian`, :func:`bias_acceleration`,
:func:`inverse_dynamics` and :func:`mass_matrix` are batch wrappers for
Python.

Conventions
-----------
Joint i (0-based, n joints, parent of joint 0 = the world) has the world
placement ``T_i = T_{i-1} (R0_i, p0_i) J_i(q_i)`` where ``J_i`` rotates by
``q_i`` about ``axis_i`` (revolute and continuous joints) or translates by
``q_i axis_i`` (prismatic).  Body i is rigidly attached to joint frame i.  A
continuous joint's coordinate is its angle ``q_i`` [rad]; Pinocchio's
``(cos q_i, sin q_i)`` pair is made by :func:`pin_configuration`.  Results
are in world axes, at the tool point (Pinocchio's ``LOCAL_WORLD_ALIGNED``);
6-vectors are (linear, angular).

Work buffer
-----------
``w`` is a C-contiguous float64 array of shape
``(chain_work_rows(n), CHAIN_WORK_COLS)`` = ``(n, 32)``, allocated once by
the caller (e.g. per trajectory batch) and reused for every sample; its
contents are scratch, overwritten by every call.  Row i holds joint i's
intermediate quantities: world rotation (columns 0-8, row-major), origin
(9-11) and axis (12-14) for the kinematic functions and :func:`crba`, which
adds the composite-inertia force (15-20) and motion subspace (25-30); the
local placement (0-11) and body wrenches (12-23) for :func:`rnea`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import entry, kernel
from ..errors import InputError
from ..sincos import sincos

#: Columns of the per-sample scratch array ``w`` (its rows: :func:`chain_work_rows`).
CHAIN_WORK_COLS = 32

REVOLUTE = 0
PRISMATIC = 1


#: Pinocchio joint types a chain accepts: type name -> (kind, fixed axis or None).
#: ``None``: an unaligned axis, read from the joint's motion subspace.
_JOINT_TYPES = {
    "JointModelRX": (REVOLUTE, (1.0, 0.0, 0.0)),
    "JointModelRY": (REVOLUTE, (0.0, 1.0, 0.0)),
    "JointModelRZ": (REVOLUTE, (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnaligned": (REVOLUTE, None),
    "JointModelRUBX": (REVOLUTE, (1.0, 0.0, 0.0)),
    "JointModelRUBY": (REVOLUTE, (0.0, 1.0, 0.0)),
    "JointModelRUBZ": (REVOLUTE, (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnboundedUnaligned": (REVOLUTE, None),
    "JointModelPX": (PRISMATIC, (1.0, 0.0, 0.0)),
    "JointModelPY": (PRISMATIC, (0.0, 1.0, 0.0)),
    "JointModelPZ": (PRISMATIC, (0.0, 0.0, 1.0)),
    "JointModelPrismaticUnaligned": (PRISMATIC, None),
}


class Chain(NamedTuple):
    """Constant data of an n-joint serial chain (SI units; joint i's frame, 0-based).

    Attributes
    ----------
    R0 : (n, 3, 3) rotation of joint i's frame in its parent joint's frame at
        q_i = 0 (Pinocchio ``model.jointPlacements[i+1].rotation``; the parent
        of joint 0 is the world).
    p0 : (n, 3) translation of that placement [m].
    kind : (n,) int64, 0 revolute (also continuous), 1 prismatic.
    axis : (n, 3) unit joint axis in joint frame i.
    mass : (n,) mass of body i [kg].
    com : (n, 3) centre of mass of body i in joint frame i [m].
    I_c : (n, 3, 3) rotational inertia about the centre of mass, joint-frame axes [kg m^2].
    armature : (n,) armature [kg m^2 or kg], added as ``armature * qdd`` to the
        torque and to the diagonal of the inertia matrix.
    gravity : (3,) gravity acceleration in the world frame [m/s^2].
    R_tool : (3, 3) rotation of the tool frame in the last joint's frame.
    p_tool : (3,) translation of the tool frame in the last joint's frame [m].
    """

    R0: np.ndarray
    p0: np.ndarray
    kind: np.ndarray
    axis: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    I_c: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray
    R_tool: np.ndarray
    p_tool: np.ndarray


# --------------------------------------------------------------------------
# Building a chain from Pinocchio
# --------------------------------------------------------------------------


def chain_from_pinocchio(model, tool_frame: str, armature: np.ndarray | None = None) -> Chain:
    """The :class:`Chain` of a serial Pinocchio model, with the tool at frame ``tool_frame``.

    Parameters
    ----------
    model : pinocchio.Model whose joints 1..njoints-1 form one serial chain
        (``model.parents[i] == i - 1``), each a one-DOF revolute, continuous
        (revolute unbounded) or prismatic joint, aligned or unaligned.  Lock
        other joints first, e.g. with ``pinocchio.buildReducedModel``.
    tool_frame : name of a frame attached to the last joint (``frame.parentJoint``);
        its placement gives ``R_tool``, ``p_tool``.
    armature : (n,) armature [kg m^2 or kg], >= 0; default ``model.armature``.

    Returns
    -------
    Chain, with C-contiguous arrays ready for the compiled functions.

    Raises
    ------
    InputError : the model is not a serial chain of supported joints (naming
        the joint and its type), the tool frame does not exist (listing the
        frames) or is not attached to the last joint, or the armature is bad.
    """
    n = model.njoints - 1
    if n < 1:
        raise InputError("the model has no joints besides the universe")
    names = list(model.names)
    for i in range(1, model.njoints):
        if model.parents[i] != i - 1:
            raise InputError(
                f"the model is not a serial chain: joint {names[i]!r} has parent "
                f"{names[model.parents[i]]!r}, expected {names[i - 1]!r}"
            )
    R0 = np.zeros((n, 3, 3))
    p0 = np.zeros((n, 3))
    kind = np.zeros(n, dtype=np.int64)
    axis = np.zeros((n, 3))
    mass = np.zeros(n)
    com = np.zeros((n, 3))
    I_c = np.zeros((n, 3, 3))
    q_neutral = None
    for i in range(1, model.njoints):
        joint = model.joints[i]
        jtype = joint.shortname()
        if jtype not in _JOINT_TYPES or joint.nv != 1:
            raise InputError(
                f"joint {names[i]!r} has type {jtype} (nq = {joint.nq}, nv = {joint.nv}); "
                f"a chain takes only one-DOF revolute, continuous or prismatic joints: "
                f"{sorted(_JOINT_TYPES)}"
            )
        k, fixed_axis = _JOINT_TYPES[jtype]
        if fixed_axis is None:  # unaligned: the axis is the joint's motion subspace
            if q_neutral is None:
                import pinocchio as pin

                q_neutral = pin.neutral(model)
            jdata = joint.createData()
            joint.calc(jdata, q_neutral)
            S = np.asarray(jdata.S).reshape(6)
            fixed_axis = S[3:] if k == REVOLUTE else S[:3]
        placement = model.jointPlacements[i]
        inertia = model.inertias[i]
        R0[i - 1] = placement.rotation
        p0[i - 1] = placement.translation
        kind[i - 1] = k
        axis[i - 1] = fixed_axis
        mass[i - 1] = inertia.mass
        com[i - 1] = inertia.lever
        I_c[i - 1] = inertia.inertia

    if not model.existFrame(tool_frame):
        raise InputError(
            f"unknown tool frame {tool_frame!r}; the model's frames: {[f.name for f in model.frames]}"
        )
    frame = model.frames[model.getFrameId(tool_frame)]
    if frame.parentJoint != n:
        raise InputError(
            f"tool frame {tool_frame!r} is attached to joint {names[frame.parentJoint]!r}, "
            f"not to the last joint {names[n]!r}; frames on the last joint: "
            f"{[f.name for f in model.frames if f.parentJoint == n]}"
        )

    arm = np.array(model.armature if armature is None else armature, dtype=float).reshape(-1)
    if arm.shape != (n,) or not np.all(np.isfinite(arm)) or np.any(arm < 0):
        raise InputError(f"armature must be {n} finite values >= 0, got {arm.tolist()}")

    return Chain(
        R0=R0,
        p0=p0,
        kind=kind,
        axis=axis,
        mass=mass,
        com=com,
        I_c=I_c,
        armature=arm,
        gravity=np.array(model.gravity.linear, dtype=float),
        R_tool=np.ascontiguousarray(frame.placement.rotation, dtype=float),
        p_tool=np.array(frame.placement.translation, dtype=float),
    )


def pin_configuration(model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration vector(s) of chain coordinates ``q``.

    Parameters
    ----------
    model : the pinocchio.Model the chain was built from.
    q : (..., n) joint coordinates [rad or m], one per joint.

    Returns
    -------
    (..., model.nq): ``q_i`` for one-coordinate joints, ``(cos q_i, sin q_i)``
    for continuous (revolute unbounded) joints.
    """
    q = np.asarray(q, dtype=float)
    n = model.njoints - 1
    if q.shape[-1:] != (n,):
        raise InputError(f"q must have {n} coordinates in its last axis, got shape {q.shape}")
    out = np.empty(q.shape[:-1] + (model.nq,))
    for i in range(1, model.njoints):
        joint = model.joints[i]
        if joint.nq == 1:
            out[..., joint.idx_q] = q[..., i - 1]
        elif joint.nq == 2:
            out[..., joint.idx_q] = np.cos(q[..., i - 1])
            out[..., joint.idx_q + 1] = np.sin(q[..., i - 1])
        else:
            raise InputError(f"joint {model.names[i]!r} has {joint.nq} coordinates")
    return out


# --------------------------------------------------------------------------
# Scalar helpers (3-vectors and row-major 3x3 matrices as tuples)
# --------------------------------------------------------------------------


@kernel
def chain_work_rows(n):
    """Rows of the scratch array ``w`` for an n-joint chain (its columns: ``CHAIN_WORK_COLS``)."""
    return max(n, 1)


@kernel
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@kernel
def _times_axis_rotation(m00, m01, m02, m10, m11, m12, m20, m21, m22, ex, ey, ez, cq, sq):
    """M Rot(e, q), row-major entries, for M given by its entries and the unit axis e.

    Rot(e, q) = cq E + sq [e]x + (1 - cq) e e^T (Rodrigues); an axis along
    +-x, +-y or +-z (exactly zero other components) takes a 12-multiply
    column rotation instead of the general 9 x 3 product.
    """
    if ex == 0.0 and ey == 0.0:  # z: columns 0, 1 rotate
        s = sq * ez
        r00, r01, r02 = m00 * cq + m01 * s, m01 * cq - m00 * s, m02
        r10, r11, r12 = m10 * cq + m11 * s, m11 * cq - m10 * s, m12
        r20, r21, r22 = m20 * cq + m21 * s, m21 * cq - m20 * s, m22
    elif ey == 0.0 and ez == 0.0:  # x: columns 1, 2 rotate
        s = sq * ex
        r00, r01, r02 = m00, m01 * cq + m02 * s, m02 * cq - m01 * s
        r10, r11, r12 = m10, m11 * cq + m12 * s, m12 * cq - m11 * s
        r20, r21, r22 = m20, m21 * cq + m22 * s, m22 * cq - m21 * s
    elif ex == 0.0 and ez == 0.0:  # y: columns 2, 0 rotate
        s = sq * ey
        r00, r01, r02 = m00 * cq - m02 * s, m01, m02 * cq + m00 * s
        r10, r11, r12 = m10 * cq - m12 * s, m11, m12 * cq + m10 * s
        r20, r21, r22 = m20 * cq - m22 * s, m21, m22 * cq + m20 * s
    else:
        t = 1.0 - cq
        txy, txz, tyz = t * ex * ey, t * ex * ez, t * ey * ez
        j00, j01, j02 = cq + t * ex * ex, txy - sq * ez, txz + sq * ey
        j10, j11, j12 = txy + sq * ez, cq + t * ey * ey, tyz - sq * ex
        j20, j21, j22 = txz - sq * ey, tyz + sq * ex, cq + t * ez * ez
        r00 = m00 * j00 + m01 * j10 + m02 * j20
        r01 = m00 * j01 + m01 * j11 + m02 * j21
        r02 = m00 * j02 + m01 * j12 + m02 * j22
        r10 = m10 * j00 + m11 * j10 + m12 * j20
        r11 = m10 * j01 + m11 * j11 + m12 * j21
        r12 = m10 * j02 + m11 * j12 + m12 * j22
        r20 = m20 * j00 + m21 * j10 + m22 * j20
        r21 = m20 * j01 + m21 * j11 + m22 * j21
        r22 = m20 * j02 + m21 * j12 + m22 * j22
    return r00, r01, r02, r10, r11, r12, r20, r21, r22


@kernel
def _mul_rm(a00, a01, a02, a10, a11, a12, a20, a21, a22, B):
    """A B for A given by its entries and B a (3, 3) array, row-major entries."""
    b00, b01, b02 = B[0, 0], B[0, 1], B[0, 2]
    b10, b11, b12 = B[1, 0], B[1, 1], B[1, 2]
    b20, b21, b22 = B[2, 0], B[2, 1], B[2, 2]
    return (
        a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21, a00 * b02 + a01 * b12 + a02 * b22,
        a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21, a10 * b02 + a11 * b12 + a12 * b22,
        a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21, a20 * b02 + a21 * b12 + a22 * b22,
    )  # fmt: skip


# --------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------


@kernel
def _world_kinematics(c, q, w):
    """World placement of every joint frame: w[i, 0:9] rotation (row-major), 9:12 origin, 12:15 axis.

    T_i = T_{i-1} (R0_i, p0_i) J_i(q_i); the world axis is u_i = R_i axis_i
    (a rotation leaves its own axis unchanged).  Returns the last joint's
    rotation and origin as 12 scalars.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    ox, oy, oz = 0.0, 0.0, 0.0
    for i in range(q.shape[0]):
        p0 = c.p0[i]
        e = c.axis[i]
        ex, ey, ez = e[0], e[1], e[2]
        ox, oy, oz = (
            ox + r00 * p0[0] + r01 * p0[1] + r02 * p0[2],
            oy + r10 * p0[0] + r11 * p0[1] + r12 * p0[2],
            oz + r20 * p0[0] + r21 * p0[1] + r22 * p0[2],
        )
        m00, m01, m02, m10, m11, m12, m20, m21, m22 = _mul_rm(r00, r01, r02, r10, r11, r12, r20, r21, r22, c.R0[i])
        ux = m00 * ex + m01 * ey + m02 * ez
        uy = m10 * ex + m11 * ey + m12 * ez
        uz = m20 * ex + m21 * ey + m22 * ez
        if c.kind[i] == REVOLUTE:
            sq, cq = sincos(q[i])
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = _times_axis_rotation(
                m00, m01, m02, m10, m11, m12, m20, m21, m22, ex, ey, ez, cq, sq
            )
        else:
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = m00, m01, m02, m10, m11, m12, m20, m21, m22
            qi = q[i]
            ox, oy, oz = ox + qi * ux, oy + qi * uy, oz + qi * uz
        row = w[i]
        row[0], row[1], row[2], row[3], row[4] = r00, r01, r02, r10, r11
        row[5], row[6], row[7], row[8] = r12, r20, r21, r22
        row[9], row[10], row[11] = ox, oy, oz
        row[12], row[13], row[14] = ux, uy, uz
    return r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz


@kernel
def _tool_from_last(c, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz, R, p):
    """Tool pose T_{n-1} (R_tool, p_tool) into R, p; returns the tool position."""
    R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2], R[2, 0], R[2, 1], R[2, 2] = _mul_rm(
        r00, r01, r02, r10, r11, r12, r20, r21, r22, c.R_tool
    )
    t = c.p_tool
    px = ox + r00 * t[0] + r01 * t[1] + r02 * t[2]
    py = oy + r10 * t[0] + r11 * t[1] + r12 * t[2]
    pz = oz + r20 * t[0] + r21 * t[1] + r22 * t[2]
    p[0], p[1], p[2] = px, py, pz
    return px, py, pz


@kernel
def tool_pose(c, q, w, R, p):
    """Forward kinematics: the tool frame's pose in the world.

    Composition of the joint placements T_i = T_{i-1} (R0_i, p0_i) J_i(q_i)
    (Pinocchio's ``forwardKinematics`` / ``updateFramePlacements``), then the
    tool placement.

    Parameters
    ----------
    c : Chain with n joints.
    q : (n,) joint coordinates [rad or m].
    w : (chain_work_rows(n), CHAIN_WORK_COLS) float64 scratch.
    R : (3, 3) written: tool orientation in the world.
    p : (3,) written: tool position in the world [m].
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz = _world_kinematics(c, q, w)
    _tool_from_last(c, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz, R, p)


@kernel
def tool_jacobian(c, q, w, R, p, J):
    """Tool pose and geometric Jacobian in world axes at the tool point.

    Column j of the geometric Jacobian (Siciliano et al., Robotics: Modelling,
    Planning and Control (2009), Sec. 3.1.3, Eq. 3.30) is
    ``(u_j x (p - o_j), u_j)`` for a revolute joint and ``(u_j, 0)`` for a
    prismatic one, with u_j, o_j joint j's world axis and origin; this is
    Pinocchio's ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)``.

    Parameters
    ----------
    c, q, w : as in :func:`tool_pose`.
    R, p : (3, 3), (3,) written: the tool pose as in :func:`tool_pose`.
    J : (6, n) written: rows 0-2 map qd to the tool point's linear velocity
        [m/s], rows 3-5 to the angular velocity [rad/s] (v = J qd).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz = _world_kinematics(c, q, w)
    px, py, pz = _tool_from_last(c, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz, R, p)
    for j in range(q.shape[0]):
        row = w[j]
        ux, uy, uz = row[12], row[13], row[14]
        if c.kind[j] == REVOLUTE:
            vx, vy, vz = _cross(ux, uy, uz, px - row[9], py - row[10], pz - row[11])
            J[0, j], J[1, j], J[2, j] = vx, vy, vz
            J[3, j], J[4, j], J[5, j] = ux, uy, uz
        else:
            J[0, j], J[1, j], J[2, j] = ux, uy, uz
            J[3, j], J[4, j], J[5, j] = 0.0, 0.0, 0.0


@kernel
def tool_bias_acceleration(c, q, qd, w, out6):
    """Classical acceleration of the tool at zero joint acceleration, ``Jdot qd``.

    Outward recursion of angular velocity and acceleration and of the
    classical acceleration of the joint origins (Siciliano et al. (2009),
    Sec. 7.5, Eqs. 7.107-7.109, here in world axes and with qdd = 0):
    ``omegad_i = omegad_{i-1} + omega_{i-1} x u_i qd_i``,
    ``a_i = a_{i-1} + omegad_{i-1} x d_i + omega_{i-1} x (omega_{i-1} x d_i)
    (+ 2 omega_{i-1} x u_i qd_i, prismatic)``, d_i = o_i - o_{i-1}, and last
    the tool point.  Equals Pinocchio's ``getFrameClassicalAcceleration(...,
    LOCAL_WORLD_ALIGNED)`` with ``a = 0``; gravity is not included.

    Parameters
    ----------
    c, q, w : as in :func:`tool_pose`.
    qd : (n,) joint velocities [rad/s or m/s].
    out6 : (6,) written: the tool point's linear acceleration [m/s^2] (the
        second time derivative of its position, centripetal and Coriolis
        terms included) and the angular acceleration [rad/s^2].
    """
    _world_kinematics(c, q, w)
    tool_bias_from_work(c, qd, w, out6)


@kernel
def tool_bias_from_work(c, qd, w, out6):
    """:func:`tool_bias_acceleration` reusing the joint frames already in ``w``.

    For the operational-space loop: after :func:`tool_pose` or
    :func:`tool_jacobian` at q (e.g. the last Newton step of inverse
    kinematics), ``w`` holds every joint's world rotation, origin and axis;
    this skips recomputing them (about 150 ns for 6 joints).  ``w`` must be
    untouched since that call (no :func:`rnea` or :func:`crba` in between:
    :func:`crba` keeps the frames, :func:`rnea` overwrites them).

    Parameters
    ----------
    c : Chain with n joints.
    qd : (n,) joint velocities [rad/s or m/s].
    w : scratch written by :func:`tool_pose` / :func:`tool_jacobian` at the same q.
    out6 : (6,) written, as in :func:`tool_bias_acceleration`.
    """
    n = qd.shape[0]
    last = w[n - 1]
    r00, r01, r02, r10, r11, r12 = last[0], last[1], last[2], last[3], last[4], last[5]
    r20, r21, r22 = last[6], last[7], last[8]
    wx, wy, wz = 0.0, 0.0, 0.0  # angular velocity of the parent
    dwx, dwy, dwz = 0.0, 0.0, 0.0  # angular acceleration of the parent
    ax, ay, az = 0.0, 0.0, 0.0  # classical acceleration of the parent's origin
    bx, by, bz = 0.0, 0.0, 0.0  # parent's origin
    for i in range(n):
        row = w[i]
        dx, dy, dz = row[9] - bx, row[10] - by, row[11] - bz
        bx, by, bz = row[9], row[10], row[11]
        tx, ty, tz = _cross(wx, wy, wz, dx, dy, dz)
        sx, sy, sz = _cross(dwx, dwy, dwz, dx, dy, dz)
        vx, vy, vz = _cross(wx, wy, wz, tx, ty, tz)
        ax, ay, az = ax + sx + vx, ay + sy + vy, az + sz + vz
        v = qd[i]
        ux, uy, uz = row[12] * v, row[13] * v, row[14] * v
        tx, ty, tz = _cross(wx, wy, wz, ux, uy, uz)
        if c.kind[i] == REVOLUTE:
            dwx, dwy, dwz = dwx + tx, dwy + ty, dwz + tz
            wx, wy, wz = wx + ux, wy + uy, wz + uz
        else:
            ax, ay, az = ax + 2.0 * tx, ay + 2.0 * ty, az + 2.0 * tz
    t = c.p_tool
    dx = r00 * t[0] + r01 * t[1] + r02 * t[2]
    dy = r10 * t[0] + r11 * t[1] + r12 * t[2]
    dz = r20 * t[0] + r21 * t[1] + r22 * t[2]
    tx, ty, tz = _cross(wx, wy, wz, dx, dy, dz)
    sx, sy, sz = _cross(dwx, dwy, dwz, dx, dy, dz)
    vx, vy, vz = _cross(wx, wy, wz, tx, ty, tz)
    out6[0], out6[1], out6[2] = ax + sx + vx, ay + sy + vy, az + sz + vz
    out6[3], out6[4], out6[5] = dwx, dwy, dwz


# --------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------


@kernel
def _inward_wrench(child, row, off, fx, fy, fz, nx, ny, nz):
    """One inward step of the Newton-Euler recursion: the wrench (f, n) that the child body
    receives, brought into this frame (child rows 0-11: R, p of the child in this frame) and added
    to this body's own wrench ``row[off:off + 6]``: f <- F_i + R f, n <- N_i + R n + p x (R f)."""
    r00, r01, r02, r10, r11, r12 = child[0], child[1], child[2], child[3], child[4], child[5]
    r20, r21, r22, px, py, pz = child[6], child[7], child[8], child[9], child[10], child[11]
    tx = r00 * fx + r01 * fy + r02 * fz
    ty = r10 * fx + r11 * fy + r12 * fz
    tz = r20 * fx + r21 * fy + r22 * fz
    sx, sy, sz = _cross(px, py, pz, tx, ty, tz)
    return (
        row[off] + tx, row[off + 1] + ty, row[off + 2] + tz,
        row[off + 3] + r00 * nx + r01 * ny + r02 * nz + sx,
        row[off + 4] + r10 * nx + r11 * ny + r12 * nz + sy,
        row[off + 5] + r20 * nx + r21 * ny + r22 * nz + sz,
    )  # fmt: skip


@kernel
def rnea(c, q, qd, qdd, w, tau, tau_g):
    """Inverse dynamics by the recursive Newton-Euler algorithm, with the gravity part.

    tau = M(q) qdd + C(q, qd) qd + g(q) + armature qdd.  Classical
    Newton-Euler in the joint frames (Luh, Walker & Paul, ASME J. Dyn. Syst.
    Meas. Control 102 (1980) 69-76; Siciliano et al. (2009), Sec. 7.5; the
    spatial-vector form is Featherstone, Rigid Body Dynamics Algorithms
    (2008), Table 5.1): outwards the angular velocity and acceleration and the
    classical acceleration of each frame origin, starting from -gravity at
    the base; per body the Newton-Euler wrench about its centre of mass;
    inwards the wrench each body receives from its parent, projected on the
    joint axis.  Alongside runs a gravity-only acceleration (-gravity rotated
    into each frame, no velocities), whose wrenches give tau_g = g(q), the
    same as ``rnea(q, 0, 0)`` (Pinocchio's ``computeGeneralizedGravity``).

    Parameters
    ----------
    c, q, w : as in :func:`tool_pose`.
    qd, qdd : (n,) joint velocities and accelerations [rad/s, rad/s^2 or m/s, m/s^2].
    tau : (n,) written: joint torques [N m] or forces [N].
    tau_g : (n,) written: their gravity part [N m or N].
    """
    n = q.shape[0]
    g = c.gravity
    wx, wy, wz = 0.0, 0.0, 0.0  # angular velocity of the parent, parent axes
    dwx, dwy, dwz = 0.0, 0.0, 0.0  # angular acceleration
    ax, ay, az = -g[0], -g[1], -g[2]  # classical acceleration of the parent origin (+ -gravity)
    gx, gy, gz = ax, ay, az  # the same with gravity only
    for i in range(n):
        p0 = c.p0[i]
        e = c.axis[i]
        ex, ey, ez = e[0], e[1], e[2]
        R0 = c.R0[i]
        r00, r01, r02 = R0[0, 0], R0[0, 1], R0[0, 2]
        r10, r11, r12 = R0[1, 0], R0[1, 1], R0[1, 2]
        r20, r21, r22 = R0[2, 0], R0[2, 1], R0[2, 2]
        if c.kind[i] == REVOLUTE:
            sq, cq = sincos(q[i])
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = _times_axis_rotation(
                r00, r01, r02, r10, r11, r12, r20, r21, r22, ex, ey, ez, cq, sq
            )
            px, py, pz = p0[0], p0[1], p0[2]
        else:
            qi = q[i]
            px = p0[0] + qi * (r00 * ex + r01 * ey + r02 * ez)
            py = p0[1] + qi * (r10 * ex + r11 * ey + r12 * ez)
            pz = p0[2] + qi * (r20 * ex + r21 * ey + r22 * ez)
        row = w[i]
        row[0], row[1], row[2], row[3], row[4] = r00, r01, r02, r10, r11
        row[5], row[6], row[7], row[8] = r12, r20, r21, r22
        row[9], row[10], row[11] = px, py, pz
        # acceleration of this frame's origin, parent axes
        tx, ty, tz = _cross(wx, wy, wz, px, py, pz)
        sx, sy, sz = _cross(dwx, dwy, dwz, px, py, pz)
        vx, vy, vz = _cross(wx, wy, wz, tx, ty, tz)
        bx, by, bz = ax + sx + vx, ay + sy + vy, az + sz + vz
        # into this frame's axes: v <- R^T v
        wx, wy, wz = r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz, r02 * wx + r12 * wy + r22 * wz
        dwx, dwy, dwz = (
            r00 * dwx + r10 * dwy + r20 * dwz,
            r01 * dwx + r11 * dwy + r21 * dwz,
            r02 * dwx + r12 * dwy + r22 * dwz,
        )
        ax, ay, az = r00 * bx + r10 * by + r20 * bz, r01 * bx + r11 * by + r21 * bz, r02 * bx + r12 * by + r22 * bz
        gx, gy, gz = r00 * gx + r10 * gy + r20 * gz, r01 * gx + r11 * gy + r21 * gz, r02 * gx + r12 * gy + r22 * gz
        v, a = qd[i], qdd[i]
        tx, ty, tz = _cross(wx, wy, wz, ex * v, ey * v, ez * v)
        if c.kind[i] == REVOLUTE:
            dwx, dwy, dwz = dwx + tx + ex * a, dwy + ty + ey * a, dwz + tz + ez * a
            wx, wy, wz = wx + ex * v, wy + ey * v, wz + ez * v
        else:
            ax, ay, az = ax + 2.0 * tx + ex * a, ay + 2.0 * ty + ey * a, az + 2.0 * tz + ez * a
        # Newton-Euler wrench of body i about its frame origin
        m = c.mass[i]
        cm = c.com[i]
        cx, cy, cz = cm[0], cm[1], cm[2]
        tx, ty, tz = _cross(wx, wy, wz, cx, cy, cz)
        sx, sy, sz = _cross(dwx, dwy, dwz, cx, cy, cz)
        vx, vy, vz = _cross(wx, wy, wz, tx, ty, tz)
        fx, fy, fz = m * (ax + sx + vx), m * (ay + sy + vy), m * (az + sz + vz)
        I = c.I_c[i]
        i00, i01, i02, i11, i12, i22 = I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]
        hx = i00 * wx + i01 * wy + i02 * wz
        hy = i01 * wx + i11 * wy + i12 * wz
        hz = i02 * wx + i12 * wy + i22 * wz
        tx, ty, tz = _cross(wx, wy, wz, hx, hy, hz)
        sx, sy, sz = _cross(cx, cy, cz, fx, fy, fz)
        row[12], row[13], row[14] = fx, fy, fz
        row[15] = i00 * dwx + i01 * dwy + i02 * dwz + tx + sx
        row[16] = i01 * dwx + i11 * dwy + i12 * dwz + ty + sy
        row[17] = i02 * dwx + i12 * dwy + i22 * dwz + tz + sz
        fx, fy, fz = m * gx, m * gy, m * gz
        row[18], row[19], row[20] = fx, fy, fz
        row[21], row[22], row[23] = _cross(cx, cy, cz, fx, fy, fz)
    # inwards: wrench on body i from its parent, frame i axes, about origin i
    row = w[n - 1]
    fx, fy, fz, nx, ny, nz = row[12], row[13], row[14], row[15], row[16], row[17]
    hx, hy, hz, kx, ky, kz = row[18], row[19], row[20], row[21], row[22], row[23]
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            child = w[i + 1]
            row = w[i]
            fx, fy, fz, nx, ny, nz = _inward_wrench(child, row, 12, fx, fy, fz, nx, ny, nz)
            hx, hy, hz, kx, ky, kz = _inward_wrench(child, row, 18, hx, hy, hz, kx, ky, kz)
        e = c.axis[i]
        if c.kind[i] == REVOLUTE:
            tau[i] = e[0] * nx + e[1] * ny + e[2] * nz + c.armature[i] * qdd[i]
            tau_g[i] = e[0] * kx + e[1] * ky + e[2] * kz
        else:
            tau[i] = e[0] * fx + e[1] * fy + e[2] * fz + c.armature[i] * qdd[i]
            tau_g[i] = e[0] * hx + e[1] * hy + e[2] * hz


@kernel
def crba(c, q, w, M):
    """Joint-space inertia matrix by the composite rigid body algorithm.

    Featherstone, Rigid Body Dynamics Algorithms (2008), Sec. 6.2, with every
    quantity in world axes about the world origin (so composite inertias add
    without transforms): body i's spatial inertia (mass m, first moment
    h = m c, rotational inertia I_O about the origin), summed from the tip
    into the composite inertia of the subtree of joint i; then
    ``M_ji = S_j . (I^c_i S_i)`` for j <= i with the motion subspace
    S = (o x u, u) revolute, (u, 0) prismatic, plus the armature on the
    diagonal.  Equals Pinocchio's ``crba`` (both triangles filled).

    Parameters
    ----------
    c, q, w : as in :func:`tool_pose`.
    M : (n, n) written: the symmetric inertia matrix [kg m^2, kg m, kg].
    """
    n = q.shape[0]
    _world_kinematics(c, q, w)
    cm_, cx_, cy_, cz_ = 0.0, 0.0, 0.0, 0.0  # composite mass and first moment
    c00, c11, c22, c01, c02, c12 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0  # composite I_O
    for i in range(n - 1, -1, -1):
        row = w[i]
        r00, r01, r02, r10, r11, r12 = row[0], row[1], row[2], row[3], row[4], row[5]
        r20, r21, r22 = row[6], row[7], row[8]
        ox, oy, oz, ux, uy, uz = row[9], row[10], row[11], row[12], row[13], row[14]
        m = c.mass[i]
        cm = c.com[i]
        # centre of mass in the world
        px = ox + r00 * cm[0] + r01 * cm[1] + r02 * cm[2]
        py = oy + r10 * cm[0] + r11 * cm[1] + r12 * cm[2]
        pz = oz + r20 * cm[0] + r21 * cm[1] + r22 * cm[2]
        # R I_c R^T, then the parallel-axis shift to the world origin
        a00, a01, a02, a10, a11, a12, a20, a21, a22 = _mul_rm(r00, r01, r02, r10, r11, r12, r20, r21, r22, c.I_c[i])
        mp2 = m * (px * px + py * py + pz * pz)
        c00 += a00 * r00 + a01 * r01 + a02 * r02 + mp2 - m * px * px
        c11 += a10 * r10 + a11 * r11 + a12 * r12 + mp2 - m * py * py
        c22 += a20 * r20 + a21 * r21 + a22 * r22 + mp2 - m * pz * pz
        c01 += a00 * r10 + a01 * r11 + a02 * r12 - m * px * py
        c02 += a00 * r20 + a01 * r21 + a02 * r22 - m * px * pz
        c12 += a10 * r20 + a11 * r21 + a12 * r22 - m * py * pz
        cm_ += m
        cx_, cy_, cz_ = cx_ + m * px, cy_ + m * py, cz_ + m * pz
        # motion subspace of joint i and the force F = I^c_i S_i
        if c.kind[i] == REVOLUTE:
            vx, vy, vz = _cross(ox, oy, oz, ux, uy, uz)
            wx, wy, wz = ux, uy, uz
        else:
            vx, vy, vz = ux, uy, uz
            wx, wy, wz = 0.0, 0.0, 0.0
        row[25], row[26], row[27], row[28], row[29], row[30] = vx, vy, vz, wx, wy, wz
        tx, ty, tz = _cross(wx, wy, wz, cx_, cy_, cz_)
        fx, fy, fz = cm_ * vx + tx, cm_ * vy + ty, cm_ * vz + tz
        tx, ty, tz = _cross(cx_, cy_, cz_, vx, vy, vz)
        nx = c00 * wx + c01 * wy + c02 * wz + tx
        ny = c01 * wx + c11 * wy + c12 * wz + ty
        nz = c02 * wx + c12 * wy + c22 * wz + tz
        M[i, i] = vx * fx + vy * fy + vz * fz + wx * nx + wy * ny + wz * nz + c.armature[i]
        row[15], row[16], row[17], row[18], row[19], row[20] = fx, fy, fz, nx, ny, nz
    # M_ji = S_j . F_i for j < i
    for i in range(n):
        F = w[i]
        fx, fy, fz, nx, ny, nz = F[15], F[16], F[17], F[18], F[19], F[20]
        for j in range(i):
            S = w[j]
            mji = S[25] * fx + S[26] * fy + S[27] * fz + S[28] * nx + S[29] * ny + S[30] * nz
            M[j, i] = mji
            M[i, j] = mji


# --------------------------------------------------------------------------
# Batch wrappers
# --------------------------------------------------------------------------


@entry
@kernel
def _fk_batch(c, q, R, p):
    w = np.zeros((chain_work_rows(q.shape[1]), CHAIN_WORK_COLS))
    for k in range(q.shape[0]):
        tool_pose(c, q[k], w, R[k], p[k])


@entry
@kernel
def _jacobian_batch(c, q, J):
    w = np.zeros((chain_work_rows(q.shape[1]), CHAIN_WORK_COLS))
    R = np.empty((3, 3))
    p = np.empty(3)
    for k in range(q.shape[0]):
        tool_jacobian(c, q[k], w, R, p, J[k])


@entry
@kernel
def _bias_batch(c, q, qd, out):
    w = np.zeros((chain_work_rows(q.shape[1]), CHAIN_WORK_COLS))
    for k in range(q.shape[0]):
        tool_bias_acceleration(c, q[k], qd[k], w, out[k])


@entry
@kernel
def _rnea_batch(c, q, qd, qdd, tau, tau_g):
    w = np.zeros((chain_work_rows(q.shape[1]), CHAIN_WORK_COLS))
    for k in range(q.shape[0]):
        rnea(c, q[k], qd[k], qdd[k], w, tau[k], tau_g[k])


@entry
@kernel
def _crba_batch(c, q, M):
    w = np.zeros((chain_work_rows(q.shape[1]), CHAIN_WORK_COLS))
    for k in range(q.shape[0]):
        crba(c, q[k], w, M[k])


def _rows(c: Chain, *arrays: np.ndarray) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Leading shape and (m, n) C-contiguous float64 copies of (..., n) joint arrays."""
    n = c.mass.shape[0]
    shape = np.shape(arrays[0])
    out = []
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.shape != shape or a.shape[-1:] != (n,):
            raise InputError(f"joint arrays must have the same shape (..., {n}), got {a.shape}")
        out.append(np.ascontiguousarray(a.reshape(-1, n)))
    return shape[:-1], out


def fk(c: Chain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool poses of joint coordinates q (..., n): R (..., 3, 3), p (..., 3) [m] (see :func:`tool_pose`)."""
    lead, (q2,) = _rows(c, q)
    R = np.empty((q2.shape[0], 3, 3))
    p = np.empty((q2.shape[0], 3))
    _fk_batch(c, q2, R, p)
    return R.reshape(lead + (3, 3)), p.reshape(lead + (3,))


def jacobian(c: Chain, q: np.ndarray) -> np.ndarray:
    """Geometric tool Jacobians (..., 6, n), world axes at the tool point (see :func:`tool_jacobian`)."""
    lead, (q2,) = _rows(c, q)
    J = np.empty((q2.shape[0], 6, q2.shape[1]))
    _jacobian_batch(c, q2, J)
    return J.reshape(lead + J.shape[1:])


def bias_acceleration(c: Chain, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Tool accelerations at qdd = 0, ``Jdot qd`` (..., 6) [m/s^2, rad/s^2] (see :func:`tool_bias_acceleration`)."""
    lead, (q2, qd2) = _rows(c, q, qd)
    out = np.empty((q2.shape[0], 6))
    _bias_batch(c, q2, qd2, out)
    return out.reshape(lead + (6,))


def inverse_dynamics(
    c: Chain, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Joint torques tau and their gravity part tau_g, both (..., n) [N m or N] (see :func:`rnea`)."""
    lead, (q2, qd2, qdd2) = _rows(c, q, qd, qdd)
    tau = np.empty_like(q2)
    tau_g = np.empty_like(q2)
    _rnea_batch(c, q2, qd2, qdd2, tau, tau_g)
    return tau.reshape(lead + tau.shape[1:]), tau_g.reshape(lead + tau.shape[1:])


def mass_matrix(c: Chain, q: np.ndarray) -> np.ndarray:
    """Joint-space inertia matrices (..., n, n), armature included (see :func:`crba`)."""
    lead, (q2,) = _rows(c, q)
    n = q2.shape[1]
    M = np.empty((q2.shape[0], n, n))
    _crba_batch(c, q2, M)
    return M.reshape(lead + (n, n))


__all__ = [
    "CHAIN_WORK_COLS",
    "Chain",
    "bias_acceleration",
    "chain_from_pinocchio",
    "chain_work_rows",
    "crba",
    "fk",
    "inverse_dynamics",
    "jacobian",
    "mass_matrix",
    "pin_configuration",
    "rnea",
    "tool_bias_acceleration",
    "tool_bias_from_work",
    "tool_jacobian",
    "tool_pose",
]
