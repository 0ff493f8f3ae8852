"""The compiled pipeline: placement -> path -> robot dynamics -> drives -> energy.

A fused kernel walks a batch of placed tasks and, inside, their time samples:
it builds the path from the normalised motion law (a straight line in
operational space, or a straight line in joint space between the inverse
kinematics of the end points), calls the robot's compiled hook
(:func:`~taskenergy.robots.base.operational_trajectory` or
:func:`~taskenergy.robots.base.joint_trajectory`), runs each joint's drive
chain (:func:`~taskenergy.energy.sample_power`) and integrates with the
trapezoidal rule phase by phase (see :meth:`MotionLaw.sample`).  Nothing of size (placements x samples) is allocated unless
per-sample histories are asked for.

The per-trajectory steps (energy integration, histories, masking) are
``routine``s, compiled once and called, not inlined into each fused kernel:
they run once per placement, so inlining them bought no speed (measured) and
cost a quarter of the first compile.  The robots' hooks are called so too.
On a first run a child process compiles the routines while the kernel
compiles (:func:`_prebuild_routines`, :func:`taskenergy._jit.prebuild`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from llvmlite import ir
from numba import typeof, types
from numba.extending import intrinsic

from ._jit import entry, kernel, prebuild, routine
from .drives import SPEED_AT_REST
from .energy import BREAKDOWN_TERMS, EnergyArrays, sample_power, split_power
from .motion import MotionLaw, sample_laws
from .parallel import for_blocks
from .robots.base import WORK_ROWS, RobotModel, joint_trajectory, operational_trajectory
from .tasks import SegmentTask

N_PARTS = len(BREAKDOWN_TERMS) - 1

#: Names of the per-sample histories, in the order of the ``hist`` axis.
HISTORY = ("q", "qd", "qdd", "tau", "current", "power")

#: Rows of the per-trajectory scratch buffer of :func:`_trajectory_energy`: the summed power of
#: all drives, and one drive's power, squared rigid-body torque and current.
SCRATCH_ROWS = 4

#: The kernels' loops over time samples run whole vectors of this many samples (8 float64 in a
#: 512-bit register, two 256-bit ones) and leave the rest to scalar code, one sample at a time:
#: a SCARA operational trajectory of 199 samples cost 7.2 ns a sample, one of 200 5.5 ns, Par4
#: Case 1 150 samples 36.8 ns, 152 samples 33.6 (2026-12-17).  So the kernels see the samples
#: padded to a multiple of it (:func:`vector_padded`).
VECTOR_SAMPLES = 8


def vector_padded(s: np.ndarray, sd: np.ndarray, sdd: np.ndarray, *weights: np.ndarray) -> tuple[np.ndarray, ...]:
    """The law's samples s, sd, sdd (..., n) and quadrature ``weights`` (each (..., n)) padded
    along the last axis to the next multiple of :data:`VECTOR_SAMPLES` (..., m): the last sample
    repeated, with weight 0.

    A padded sample is the end point again, so the kernels compute for it what they compute for
    the last sample (the same reach, singularity and peaks) and add nothing to any integral;
    what depends on the count of samples (the one-sided limits at the end, the histories) takes
    the true n (:func:`_trajectory_energy`).
    """
    m = -(-s.shape[-1] // VECTOR_SAMPLES) * VECTOR_SAMPLES - s.shape[-1]
    if m == 0:
        return (s, sd, sdd, *weights)
    ends = tuple(np.concatenate((x, np.repeat(x[..., -1:], m, axis=-1)), axis=-1) for x in (s, sd, sdd))
    return ends + tuple(np.concatenate((w, np.zeros(w.shape[:-1] + (m,))), axis=-1) for w in weights)


def law_samples(task: SegmentTask, laws: Sequence[MotionLaw] | None = None,
                coarse: bool = False) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:  # fmt: skip
    """The times t (n,) [s] of ``task``'s law and the kernels' law rows (s, sd, sdd, w, w2), each
    (n_laws, m), padded (:func:`vector_padded`): one row for ``task.law``, or one per law of
    ``laws`` (each with ``task.n_samples`` samples, :func:`~taskenergy.motion.sample_laws`; t is
    then the first law's).  w2 the weights of twice the step with ``coarse``
    (:meth:`MotionLaw.coarse_weights`), else zeros."""
    n = task.n_samples
    if laws is None:
        t, *rows = (x[None] for x in task.law.sample(n))
        w2 = task.law.coarse_weights(n)[None] if coarse else np.zeros_like(rows[-1])
    else:
        t, *rows = sample_laws(laws, n)
        w2 = np.stack([law.coarse_weights(n) for law in laws]) if coarse else np.zeros_like(rows[-1])
    return t[0], vector_padded(*rows, w2)


@kernel
def law_row(a, s):
    """The row of the law rows s (n_laws, m) (:func:`law_samples`) of placement ``a`` of a kernel's
    batch: its own, or the one all share."""
    return a if s.shape[0] > 1 else 0


@routine
def _mark_infeasible(res, hist, pos, a):
    for m in range(len(res)):
        res[m][a] = np.nan
    if hist.shape[0] > 0:
        hist[a] = np.nan
        pos[a] = np.nan


@intrinsic
def magnitude_bits(typingctx, x):
    """|x| of a float64 as the int64 of its IEEE 754 bits, whose order is that of the magnitudes.

    With the sign bit clear the bits read as an integer grow with the value (the exponent above
    the mantissa), and a NaN sorts above +inf.  So the peak |x| of a row is an integer maximum,
    which LLVM vectorises inside the loop that computes x; a float maximum it vectorises only
    without NaN (``nnan``, which the kernels must not assume), and kept in a row of its own it
    costs the stores and a scalar pass (SCARA maps 10-12 % of their time, 2026-12-16).
    """
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        bits = builder.bitcast(args[0], ir.IntType(64))
        return builder.and_(bits, ir.Constant(ir.IntType(64), (1 << 63) - 1))

    return types.int64(types.float64), codegen


@intrinsic
def bits_value(typingctx, bits):
    """The float64 whose IEEE 754 bits are the int64 ``bits``: the inverse of :func:`magnitude_bits`."""
    if bits != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@kernel
def _integrands(b, j, k, c):
    """The integrands of joint j at sample k of the histories b (6, n_joints, n): the drive chain
    (:func:`sample_power`) and the breakdown terms [W], the squared rigid-body torque [N^2 m^2]
    and the current [A]; ``c`` the joint's drive constants (K_r, eta_r, gear_printed, I_m, f_v,
    f_s, K_t, K_e, R, eta_d, regen).

    Returns (P, P_c, P_r, copper, friction, gravity, kinetic, gearbox, driver, emf, tau_sq, i);
    P = P_c - P_r (Eq. 19) = copper + friction + gravity + kinetic + gearbox + driver + emf.
    """
    Kr, er, gp, Ij, fv, fs, Kt, Ke, Rj, ed, rg = c
    qd, qdd, tau, tau_g, tau_f = b[1, j, k], b[2, j, k], b[3, j, k], b[4, j, k], b[5, j, k]
    P, i, copper, shaft, vi, fric_m, rotor = sample_power(qd, qdd, tau, Kr, er, gp, Ij, fv, fs, Kt, Ke, Rj, ed, rg)
    P_c, P_r = split_power(P)
    rigid = tau - tau_f
    return (
        P, P_c, P_r, copper, tau_f * qd + fric_m, tau_g * qd, (tau - tau_g - tau_f) * qd + rotor,
        shaft - tau * qd, P - vi, vi - copper - shaft - fric_m - rotor, rigid * rigid, i,
    )  # fmt: skip


@kernel
def _limit_at_rest(b, j, k, nb, nb2, Kr):
    """Joint speed and joint friction torque (qd [rad/s], tau_f [N m]) of the one-sided limit at
    a rest end point, or (NaN, NaN) when sample k is not one.

    At t = 0 and t = T of a rest-to-rest move q' = 0, so the Coulomb terms and
    the gearbox's direction (:func:`~taskenergy.drives.rest_sign`) take their
    holding values; an instant later they take those of the motion.  The
    integrals of Eq. 20 run over the motion, so the end samples get the limit
    from inside: the speed sign of the neighbour ``nb`` (at a magnitude twice
    :data:`~taskenergy.drives.SPEED_AT_REST`, whose power is nil) and the joint
    friction extrapolated linearly from ``nb``, ``nb2``.  Without this the
    trapezoidal rule converges only as h, not h^2 (docs/model-notes.md).
    """
    qd_k, qd_nb = b[1, j, k], b[1, j, nb]
    if not (abs(Kr * qd_k) <= SPEED_AT_REST < abs(Kr * qd_nb)):
        return np.nan, np.nan
    tau_f = 2.0 * b[5, j, nb] - b[5, j, nb2] if nb2 != nb else b[5, j, nb]
    return np.sign(qd_nb) * 2.0 * SPEED_AT_REST / Kr, tau_f


@kernel
def _breakdown_sums(b, j, c, w):
    """The breakdown terms of joint j (copper, friction, gravity, kinetic, gearbox, driver, emf)
    [J] integrated with the weights w (m,) over the histories b (:func:`_integrands`).

    A loop of its own, run only when the terms are asked for: 7 more sums in the loop of the
    energies slowed a SCARA map by 12 %; the sums in registers, not in an array.
    """
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = 0.0
    for k in range(w.shape[0]):
        wk = w[k]
        _, _, _, t0, t1, t2, t3, t4, t5, t6, _, _ = _integrands(b, j, k, c)
        s0 += wk * t0
        s1 += wk * t1
        s2 += wk * t2
        s3 += wk * t3
        s4 += wk * t4
        s5 += wk * t5
        s6 += wk * t6
    return s0, s1, s2, s3, s4, s5, s6


@routine
def _trajectory_energy(robot, b, w, w2, dr, res, scratch, a, n_t):
    """Integrate the drive chain of placement ``a`` (Par4 paper, Eqs. 16-20).

    ``robot``, the robot's kernel parameters, is not read: it gives each robot kind its own
    compiled copy, so that the copy of a serial arm keeps its module's vector width
    (:data:`taskenergy._jit.NARROW_MODULES`; a UR5 map 1.04-1.05x the time with the 512-bit copy).

    b : (6, n_joints, m) joint histories from the robot hook, of which the first ``n_t`` are the
    trajectory's samples and the rest its last sample again (:func:`vector_padded`); w : (m,)
    trapezoidal weights (0 beyond n_t); w2 : (m,) those of every other node (twice the step,
    :meth:`MotionLaw.coarse_weights`, or zeros), for the error estimate;
    dr : drive constants (K_r, eta_r, gear_printed, I_m, f_v, f_s, K_t, K_e,
    R, eta_d, regen), each (n_joints,); res : (E_c, E_e, E_r, E_bus, parts,
    peak_tau, peak_i, tau_sq, coarse) result rows to fill, parts (n, 7) the breakdown
    terms (or (n, 0): none computed), coarse (n, 2 n_joints + 2 [+ 7]) the same with w2: E_c
    and E_r of each motor, the bus's E_c and E_r [and the breakdown terms, if coarse has their
    columns] (:meth:`~taskenergy.energy.EnergyArrays.with_twice_the_step`);
    scratch : (:data:`SCRATCH_ROWS`, n).
    Joint by joint along the samples, two loops: the drive chain into ``scratch`` (one long
    chain of dependent operations a sample, which the processor overlaps across samples
    better in a loop of its own; docs/model-notes.md, "Loops the latency bounds"), then the
    sums and the peaks (as integers, :func:`magnitude_bits`) in registers, so that both
    vectorise; the end samples at rest enter with their one-sided limits
    (:func:`_limit_at_rest`), also in the peaks (the torque and current an instant after the
    start and before the stop).
    """
    K_r, eta_r, gear_printed, I_m, f_v, f_s, K_t, K_e, R, eta_d, regen = dr
    E_c, E_e, E_r, E_bus, parts, peak_tau, peak_i, tau_sq, coarse = res
    n_j, n_m = b.shape[1], b.shape[2]
    bus, power, torque_sq, current = scratch[0, :n_m], scratch[1, :n_m], scratch[2, :n_m], scratch[3, :n_m]
    breakdown = parts.shape[1] > 0
    twice = 2 if coarse.shape[1] > 2 * n_j + 2 else 1  # the breakdown terms with w, and with w2
    for m in range(parts.shape[1]):
        parts[a, m] = 0.0
    for m in range(2 * n_j + 2, coarse.shape[1]):
        coarse[a, m] = 0.0
    bus[:] = 0.0
    for j in range(n_j):
        ec = er = ee = sq = ec2 = er2 = 0.0
        top_tau = top_i = 0  # the peaks' bits
        # constants in locals: loop-invariant for the compiler (no aliasing with scratch)
        c = (K_r[j], eta_r[j], gear_printed[j], I_m[j], f_v[j], f_s[j], K_t[j], K_e[j], R[j], eta_d[j], regen[j])
        # the end samples at rest enter with their one-sided limits (qd, tau, tau_friction)
        ends = (0, n_t - 1)
        held = ((b[1, j, 0], b[3, j, 0], b[5, j, 0]), (b[1, j, n_t - 1], b[3, j, n_t - 1], b[5, j, n_t - 1]))
        for e, (k, nb, nb2) in enumerate(((0, min(1, n_t - 1), min(2, n_t - 1)),
                                          (n_t - 1, max(n_t - 2, 0), max(n_t - 3, 0)))):  # fmt: skip
            qd_lim, tau_f_lim = _limit_at_rest(b, j, k, nb, nb2, K_r[j])
            if not np.isnan(qd_lim):  # the rigid-body torque stays, the friction takes its limit
                b[3, j, k] = held[e][1] - held[e][2] + tau_f_lim
                b[5, j, k] = tau_f_lim
                b[1, j, k] = qd_lim
        for k in range(n_t, n_m):  # the padding repeats the last sample as it enters (its weight is 0)
            b[1, j, k], b[3, j, k], b[5, j, k] = b[1, j, n_t - 1], b[3, j, n_t - 1], b[5, j, n_t - 1]
        for k in range(n_m):
            P, _, _, _, _, _, _, _, _, _, rigid_sq, i = _integrands(b, j, k, c)
            power[k], torque_sq[k], current[k] = P, rigid_sq, i
        for k in range(n_m):
            wk, P = w[k], power[k]
            P_c, P_r = split_power(P)
            ec += wk * P_c
            er += wk * P_r
            ee += wk * P
            ec2 += w2[k] * P_c
            er2 += w2[k] * P_r
            bus[k] += P
            sq += wk * torque_sq[k]
            top_tau = max(top_tau, magnitude_bits(b[3, j, k]))
            top_i = max(top_i, magnitude_bits(current[k]))
        for second in range(twice if breakdown else 0):  # a loop of its own (_breakdown_sums)
            dst, first = (coarse, 2 * n_j + 2) if second else (parts, 0)
            s0, s1, s2, s3, s4, s5, s6 = _breakdown_sums(b, j, c, w2 if second else w)
            dst[a, first] += s0
            dst[a, first + 1] += s1
            dst[a, first + 2] += s2
            dst[a, first + 3] += s3
            dst[a, first + 4] += s4
            dst[a, first + 5] += s5
            dst[a, first + 6] += s6
        for e in range(2):  # the holding values back: the histories show the state at t = 0 and T
            b[1, j, ends[e]] = held[e][0]
            b[3, j, ends[e]] = held[e][1]
            b[5, j, ends[e]] = held[e][2]
        # element-wise: numba drops tuple-target stores into arrays unpacked from a tuple
        E_c[a, j] = ec
        E_r[a, j] = er
        E_e[a, j] = ee
        tau_sq[a, j] = sq
        peak_tau[a, j] = bits_value(top_tau)
        peak_i[a, j] = bits_value(top_i)
        coarse[a, j] = ec2
        coarse[a, n_j + j] = er2
    bus_c = bus_r = bus_c2 = bus_r2 = 0.0
    for k in range(n_m):
        bus_c += w[k] * max(bus[k], 0.0)
        bus_r += w[k] * max(-bus[k], 0.0)
        bus_c2 += w2[k] * max(bus[k], 0.0)
        bus_r2 += w2[k] * max(-bus[k], 0.0)
    E_bus[a, 0] = bus_c
    E_bus[a, 1] = bus_r
    coarse[a, 2 * n_j] = bus_c2
    coarse[a, 2 * n_j + 1] = bus_r2


@kernel
def _copy_rows(src, dst):
    """dst[:] = src[:, :n] for dst (m, n), src (m, >= n), element by element: an array assignment
    compiles numba's shape-mismatch error message, seconds of first-run compile for one copy."""
    for i in range(dst.shape[0]):
        for k in range(dst.shape[1]):
            dst[i, k] = src[i, k]


@routine
def _store_history(b, dr, hist, a):
    """Per-sample histories of placement ``a``: q, qd, qdd, tau from the hook; current and power
    (the first hist.shape[1] samples of b: not its padding)."""
    K_r, eta_r, gear_printed, I_m, f_v, f_s, K_t, K_e, R, eta_d, regen = dr
    for j in range(b.shape[1]):
        for k in range(hist.shape[1]):
            P, i, _, _, _, _, _ = sample_power(
                b[1, j, k], b[2, j, k], b[3, j, k], K_r[j], eta_r[j], gear_printed[j], I_m[j], f_v[j], f_s[j],
                K_t[j], K_e[j], R[j], eta_d[j], regen[j],
            )
            for m in range(4):
                hist[a, k, m, j] = b[m, j, k]
            hist[a, k, 4, j] = i
            hist[a, k, 5, j] = P


@kernel
def operational_line(
    A: np.ndarray, B: np.ndarray, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray, a: int, path: np.ndarray
) -> None:
    """Straight operational-space path of placement ``a`` from A[a] to B[a] (n, 3) [m] along the law s(t).

    Writes path (3, 3, n_t): position, velocity, acceleration [m, m/s, m/s^2]; x, y, z rows.
    """
    x, y, z = A[a, 0], A[a, 1], A[a, 2]
    dx, dy, dz = B[a, 0] - x, B[a, 1] - y, B[a, 2] - z
    for k in range(s.shape[0]):  # one loop, the nine rows in its body: one entry per placement
        sk, sdk, sddk = s[k], sd[k], sdd[k]
        path[0, 0, k], path[0, 1, k], path[0, 2, k] = x + sk * dx, y + sk * dy, z + sk * dz
        path[1, 0, k], path[1, 1, k], path[1, 2, k] = sdk * dx, sdk * dy, sdk * dz
        path[2, 0, k], path[2, 1, k], path[2, 2, k] = sddk * dx, sddk * dy, sddk * dz


@entry
@kernel
def _operational_kernel(robot, A, B, s, sd, sdd, w, w2, n, dr, res, ok, hist, pos):
    n_p, n_j, n_t = A.shape[0], res[0].shape[1], s.shape[1]
    store = hist.shape[0] > 0
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    path = np.zeros((3, 3, n_t))  # position, velocity, acceleration; x, y, z rows
    b = np.zeros((6, n_j, n_t))  # q, qd, qdd, tau, tau_gravity, tau_friction
    scratch = np.zeros((SCRATCH_ROWS, n_t))
    p, pd, pdd = path[0], path[1], path[2]
    for a in range(n_p):
        r = law_row(a, s)
        operational_line(A, B, s[r], sd[r], sdd[r], a, path)
        ok[a] = operational_trajectory(robot, p, pd, pdd, work, b, store)
        if not ok[a]:
            _mark_infeasible(res, hist, pos, a)
            continue
        _trajectory_energy(robot, b, w[r], w2[r], dr, res, scratch, a, n)
        if store:
            _copy_rows(p, pos[a])
            _store_history(b, dr, hist, a)


@kernel
def joint_line(qA, qB, s, sd, sdd, a, path):
    """Straight joint-space path of placement ``a`` from qA[a] to qB[a] (n, n_joints) along the law s(t).

    Writes q, qd, qdd into the first rows of path (r, n_joints, n_t), as many as it has: r = 6
    for the dynamics (the hook's output, rows 0-2 the path, :func:`joint_trajectory`), 2 for the
    TEI, which needs no qdd.  False when an end point is unreachable (NaN).
    """
    good = True
    rates = path.shape[0]
    for j in range(qA.shape[1]):
        dq = qB[a, j] - qA[a, j]
        good = good and np.isfinite(dq)
        for k in range(s.shape[0]):
            path[0, j, k] = qA[a, j] + s[k] * dq
            if rates > 1:
                path[1, j, k] = sd[k] * dq
            if rates > 2:
                path[2, j, k] = sdd[k] * dq
    return good


@entry
@kernel
def _joint_kernel(robot, qA, qB, s, sd, sdd, w, w2, n, dr, res, ok, hist, pos):
    n_p, n_j, n_t = qA.shape[0], qA.shape[1], s.shape[1]
    store = hist.shape[0] > 0
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    b = np.zeros((6, n_j, n_t))  # q, qd, qdd (the path), tau, tau_gravity, tau_friction
    scratch = np.zeros((SCRATCH_ROWS, n_t))
    p = np.zeros((3, n_t))
    q, qd, qdd = b[0], b[1], b[2]
    for a in range(n_p):
        r = law_row(a, s)
        good = joint_line(qA, qB, s[r], sd[r], sdd[r], a, b)
        ok[a] = good and joint_trajectory(robot, q, qd, qdd, work, b, p, store)
        if not ok[a]:
            _mark_infeasible(res, hist, pos, a)
            continue
        _trajectory_energy(robot, b, w[r], w2[r], dr, res, scratch, a, n)
        if store:
            _copy_rows(p, pos[a])
            _store_history(b, dr, hist, a)


def _prebuild_routines(robot, w, w2, dr, res, hist, pos) -> None:
    """Start compiling the per-trajectory routines that both fused kernels call, with the types
    the kernels give them, while the kernel itself compiles (:func:`~taskenergy._jit.prebuild`;
    a first run only).  b (6, n_joints, n) and scratch (SCRATCH_ROWS, n) are the kernels' own C arrays."""
    b, scratch, a = types.float64[:, :, ::1], types.float64[:, ::1], types.intp
    robot, w, w2, dr, res, hist, pos = (typeof(v) for v in (robot, w[0], w2[0], dr, res, hist, pos))
    prebuild(_trajectory_energy, (robot, b, w, w2, dr, res, scratch, a, types.int64))
    prebuild(_store_history, (b, dr, hist, a))
    prebuild(_mark_infeasible, (res, hist, pos, a))


@dataclass
class PipelineResult:
    """Energies of n placed tasks and, if asked for, their time histories.

    energy : :class:`~taskenergy.energy.EnergyArrays`;
    history : dict name -> array (n, n_samples, n_joints) for the names in
        :data:`HISTORY` [rad, rad/s, rad/s^2, N m, A, W], plus ``p``
        (n, n_samples, 3) [m], the end-effector path; or empty;
    A, B : (n, 3) [m] start and end points.
    """

    energy: EnergyArrays
    history: dict[str, np.ndarray]
    A: np.ndarray
    B: np.ndarray


def joint_endpoints(robot: RobotModel, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions (n, n_joints) of the end points; NaN rows where unreachable.

    One call for both: a call costs ~45 us of Python and typing besides the solves (a SCARA's
    625 points, 2026-12-16), which the GIL serialises across the blocks of a map.
    """
    q = robot.inverse_kinematics(np.stack((A, B)))
    return q[0], q[1]


def run_pipeline(
    robot: RobotModel,
    task: SegmentTask,
    d: np.ndarray,
    phi: np.ndarray,
    theta: np.ndarray,
    z: np.ndarray,
    history: bool = False,
    coarse: bool = False,
    breakdown: bool = True,
    trig: tuple[np.ndarray, ...] | None = None,
    laws: Sequence[MotionLaw] | None = None,
) -> PipelineResult:
    """Energy of the task placed at each (d, phi, theta, z), arrays of shape (n,); ``history``,
    ``coarse``, ``breakdown`` and ``laws`` as for :func:`run_segment`, ``trig`` for
    :func:`~taskenergy.tasks.segment_endpoints`."""
    return run_segment(robot, task, *task.endpoints(d, phi, theta, z, trig), history=history, coarse=coarse,
                       breakdown=breakdown, laws=laws)  # fmt: skip


def result_rows(n: int, n_joints: int, breakdown: bool, coarse: bool) -> tuple[np.ndarray, ...]:
    """The result rows :func:`_trajectory_energy` fills for n placements, zeros: (E_c, E_e, E_r,
    E_bus, parts, peak_tau, peak_i, tau_sq, coarse), shapes as it documents; the breakdown terms'
    columns only with ``breakdown``, and their coarse ones only with ``coarse`` too."""
    per_motor = tuple(np.zeros((n, n_joints)) for _ in range(3))
    parts = np.zeros((n, N_PARTS if breakdown else 0))
    peaks = tuple(np.zeros((n, n_joints)) for _ in range(3))
    twice = np.zeros((n, 2 * n_joints + 2 + (N_PARTS if breakdown and coarse else 0)))
    return (*per_motor, np.zeros((n, 2)), parts, *peaks, twice)


def run_segment(
    robot: RobotModel, task: SegmentTask, A: np.ndarray, B: np.ndarray, history: bool = False,
    coarse: bool = False, breakdown: bool = True, laws: Sequence[MotionLaw] | None = None,
) -> PipelineResult:
    """Energy of rest-to-rest moves from A to B, each (n, 3) [m], with the law of ``task``, or
    with ``laws``, one per move (n,), all of one kind: a population of candidates, each with its
    own timing, in one call of the compiled pipeline (:func:`law_samples`).

    ``task.L`` is not used: the length is |B - A| (zero for a dwell at rest).  With ``coarse``
    (``task.n_samples`` from :meth:`MotionLaw.embedded_samples`) the energies, and the breakdown
    terms if asked for, are also integrated with twice the step, into ``energy.coarse``.  Without
    ``breakdown`` the energy terms are not integrated (``energy.breakdown`` is empty); the energies
    are the same bits.
    """
    n, n_j = A.shape[0], robot.n_joints
    if laws is not None and len(laws) != n:
        raise ValueError(f"laws: one per move, got {len(laws)} for {n} moves")
    t, (s, sd, sdd, w, w2) = law_samples(task, laws, coarse)
    own = s.shape[0] > 1  # each move its own law row
    res = result_rows(n, n_j, breakdown, coarse)
    E_c, E_e, E_r, E_bus, parts, peak_tau, peak_i, tau_sq, _ = res
    ok = np.zeros(n, dtype=np.bool_)
    hist = np.zeros((n, t.size, len(HISTORY), n_j) if history else (0, 0, 0, 0))
    pos = np.zeros((n, 3, t.size) if history else (0, 3, 0))
    k, dr = robot.kernel_inputs
    compiled = _joint_kernel if task.space == "joint" else _operational_kernel
    if not compiled.overloads:  # not loaded by this process yet: it may be a first run (`signatures` took 22 us)
        _prebuild_routines(k, w, w2, dr, tuple(r[:0] for r in res), hist, pos)
    joint = task.space == "joint"

    def block(rows: slice) -> None:  # the end points' inverse kinematics too runs in the block's thread
        start, end = joint_endpoints(robot, A[rows], B[rows]) if joint else (A[rows], B[rows])
        rows_of_laws = tuple(x[rows] if own else x for x in (s, sd, sdd, w, w2))
        compiled(k, start, end, *rows_of_laws, t.size, dr, tuple(r[rows] for r in res), ok[rows], hist[rows], pos[rows])

    for_blocks(n, block, t.size, kind=("energy", type(robot), n_j, task.space, history, breakdown, coarse))
    energy = EnergyArrays(
        E_c, E_e, E_r, E_bus[:, 0], E_bus[:, 1],
        {name: parts[:, m] for m, name in enumerate(BREAKDOWN_TERMS[:-1])} if breakdown else {},
        peak_tau, peak_i, ok, tau_sq, res[-1] if coarse else np.zeros((n, 0)),
    )  # fmt: skip
    hists = {name: hist[:, :, m, :] for m, name in enumerate(HISTORY)} if history else {}
    if history:
        hists["p"] = pos.transpose(0, 2, 1)
    return PipelineResult(energy, hists, A, B)


def hold_energy(robot: RobotModel, P: np.ndarray, T: float, space: str, breakdown: bool = True) -> EnergyArrays:
    """Energies of holding the end effector at rest at P (n, 3) [m] for T [s].

    The drives' currents at rest carry only the static load (gravity on the
    vertical axis, for the SCARA the quill), so this is the holding power
    times T; a dwell of a cycle is exactly this.  ``space`` ("operational" or
    "joint") picks the compiled kernel: both give the holding power, and the
    caller's own space compiles nothing more on a first run; ``breakdown`` as for
    :func:`run_segment`.
    """
    rest = SegmentTask(L=1.0, law=MotionLaw(kind="poly3", T=T), n_samples=3, space=space)  # any law: at rest
    return run_segment(robot, rest, P, P, breakdown=breakdown).energy
