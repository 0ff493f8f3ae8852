"""Inertia-ellipsoid energy indexes: the Local and Trajectory Energy Indexes (SCARA paper).

G = J^-T M J^-1 is the operational-space inertia (Eq. 3); its ellipse
v^T G v = 1 has semi-axes a = 1/sqrt(lambda_1) >= b = 1/sqrt(lambda_2).  The
LEI of a direction of motion u is 1/|P - E| with E where u meets the ellipse
(Eq. 6), which equals sqrt(u^T G u) (Eq. 11 in closed form); the TEI is its
time mean along a trajectory (Eq. 7).  Generic over robots: each robot
provides G through its :func:`~taskenergy.robots.base.task_inertia` hook and
u^T G u along a move through :func:`~taskenergy.robots.base.direction_inertia`
(operational space) and :func:`~taskenergy.robots.base.motion_inertia` (joint space).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from ._jit import entry, kernel
from .parallel import for_blocks
from .motion import MotionLaw
from .pipeline import joint_endpoints, joint_line, law_row, law_samples
from .robots.base import AUX_ROWS, WORK_ROWS, RobotModel, direction_inertia, lei_square, motion_inertia
from .tasks import SegmentTask

#: "sqrt": LEI = 1/|P - E| = sqrt(u^T G u) [sqrt(kg)], the geometry of Eq. 6;
#: "square": u^T G u [kg], the text's "square of the eigenvalues" reading.
LeiForm = Literal["sqrt", "square"]


def ellipse_axes(Gxx, Gxy, Gyy):
    """Semi-axes a >= b [1/sqrt(kg)] and major-axis angle phi [rad] of v^T G v = 1.

    SCARA paper, Section 2.1-2.2: a = 1/sqrt(lambda_1), b = 1/sqrt(lambda_2)
    for the eigenvalues lambda_1 <= lambda_2 of G, phi = atan(v_1y / v_1x) of
    the eigenvector of lambda_1.
    """
    mean = 0.5 * (Gxx + Gyy)
    rad = np.sqrt(0.25 * (Gxx - Gyy) ** 2 + Gxy * Gxy)
    lam1, lam2 = mean - rad, mean + rad
    phi = 0.5 * np.arctan2(-2.0 * Gxy, Gyy - Gxx)
    return 1.0 / np.sqrt(lam1), 1.0 / np.sqrt(lam2), phi


@kernel
def lei_ellipse(a, b, phi, theta):
    """Local Energy Index from the ellipse axes: SCARA paper, Eqs. 8-11.

    LEI = [a^2 cos^2 beta + b^2 sin^2 beta]^(-1/2), beta = atan(a/b tan(theta - phi))
    (Eq. 10), for motion in direction theta [rad].  Minimum 1/a at theta = phi.
    """
    beta = np.arctan(a / b * np.tan(theta - phi))
    return 1.0 / np.sqrt(a * a * np.cos(beta) ** 2 + b * b * np.sin(beta) ** 2)


@kernel
def _lei(m, square):
    """The LEI [sqrt(kg)] from its square m = u^T G u [kg] (SCARA paper, Eq. 6), or m itself if
    ``square`` (the "square" reading, :data:`LeiForm`)."""
    return m if square else np.sqrt(m)


@kernel
def _tei_mean(m, w, square):
    """Time mean of the LEI along one path: SCARA paper, Eq. 7 (trapezoidal rule).

    m : (n,) u^T G u [kg] at the samples, the LEI's square (Eq. 6); w : (n,) the weights.
    """
    acc = 0.0
    for k in range(w.shape[0]):
        acc += w[k] * _lei(m[k], square)
    return acc / w.sum()


@entry
@kernel
def _tei_operational(robot, A, B, s, w, square, n_j, tei, ok):
    """TEI of straight operational-space paths from A to B (n, 3): direction constant; s, w the
    law rows (:func:`~taskenergy.pipeline.law_samples`).

    The LEI's square along the path comes from the robot's
    :func:`direction_inertia` hook: u^T G u in the move's direction u; n_j the robot's joints.
    """
    n_p, n_t = A.shape[0], s.shape[1]
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    aux = np.zeros((AUX_ROWS + n_j, n_t))
    P = np.zeros((3, n_t))
    m = np.zeros(n_t)
    for a in range(n_p):
        r = law_row(a, s)
        sr = s[r]
        dx, dy, dz = B[a, 0] - A[a, 0], B[a, 1] - A[a, 1], B[a, 2] - A[a, 2]
        norm = np.sqrt(dx * dx + dy * dy)
        for k in range(n_t):
            P[0, k], P[1, k], P[2, k] = A[a, 0] + sr[k] * dx, A[a, 1] + sr[k] * dy, A[a, 2] + sr[k] * dz
        ok[a] = norm > 0.0 and direction_inertia(robot, P, dx / norm, dy / norm, work, aux, m)
        tei[a] = _tei_mean(m, w[r], square) if ok[a] else np.nan


@entry
@kernel
def _tei_joint(robot, qA, qB, s, sd, sdd, w, square, tei, ok):
    """TEI of straight joint-space paths between qA and qB (n, n_joints).

    The LEI's square along the motion comes from the robot's
    :func:`motion_inertia` hook: G along the tool path, in the direction of
    the tool's velocity J(q) (qB - qA), exact at every sample.
    """
    n_p, n_j, n_t = qA.shape[0], qA.shape[1], s.shape[1]
    work = np.zeros((WORK_ROWS, max(n_t, 16)))
    path = np.zeros((2, n_j, n_t))  # q, qd: no qdd (joint_line)
    aux = np.zeros((AUX_ROWS + n_j, n_t))
    dq = np.zeros(n_j)
    m = np.zeros(n_t)
    for a in range(n_p):
        r = law_row(a, s)
        for j in range(n_j):
            dq[j] = qB[a, j] - qA[a, j]
        ok[a] = (joint_line(qA, qB, s[r], sd[r], sdd[r], a, path)
                 and motion_inertia(robot, path[0], path[1], dq, work, aux, m))  # fmt: skip
        tei[a] = _tei_mean(m, w[r], square) if ok[a] else np.nan


def trajectory_energy_index(
    robot: RobotModel,
    task: SegmentTask,
    A: np.ndarray,
    B: np.ndarray,
    lei: LeiForm = "sqrt",
    laws: Sequence[MotionLaw] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """TEI of tasks from A to B (n, 3) [m]: SCARA paper, Eq. 7; ``laws`` one law per task in
    place of ``task.law``, as for :func:`~taskenergy.pipeline.run_segment`.

    The direction of motion is the path tangent at every sample, rest
    included (t0, tf).  In joint space the path is the end-effector image of
    the straight joint-space line (forward kinematics), and its tangent the
    direction of J(q) (qB - qA) (the robot's :func:`motion_inertia` hook).

    Returns TEI (n,) [sqrt(kg), or kg for ``lei="square"``] and feasible (n,).
    """
    _, (s, sd, sdd, w, _) = law_samples(task, laws)
    n = A.shape[0]
    own = s.shape[0] > 1  # each task its own law row
    tei = np.empty(n)
    ok = np.zeros(n, dtype=np.bool_)
    square = lei == "square"
    k, _ = robot.kernel_inputs
    if task.space == "operational":
        def block(rows: slice) -> None:
            s_, w_ = (x[rows] if own else x for x in (s, w))
            _tei_operational(k, A[rows], B[rows], s_, w_, square, robot.n_joints, tei[rows], ok[rows])
    else:
        def block(rows: slice) -> None:  # the end points' inverse kinematics in the block's thread
            s_, sd_, sdd_, w_ = (x[rows] if own else x for x in (s, sd, sdd, w))
            _tei_joint(k, *joint_endpoints(robot, A[rows], B[rows]), s_, sd_, sdd_, w_, square, tei[rows], ok[rows])

    for_blocks(n, block, s.shape[1], kind=("tei", type(robot), robot.n_joints, task.space))
    return tei, ok
