"""Par4 position kinematics (Par4 paper, Eqs. 1-6) against independent geometry."""

from __future__ import annotations

import numpy as np
import pytest

from _physics import closure_coefficients, elbow_points, elbow_side, inverse_kinematics, platform_points
from taskenergy.indexes import trajectory_energy_index
from taskenergy.pipeline import run_segment
from taskenergy.tasks import SegmentTask, segment_endpoints


def _with_rotation(p, vartheta=0.0):
    X = np.zeros(p.shape[:-1] + (4,))
    X[..., :3] = p
    X[..., 3] = vartheta
    return X


def test_workspace_sample_is_reachable(par4, workspace_points):
    q = par4.inverse_kinematics(workspace_points)
    assert q.shape == workspace_points.shape[:-1] + (4,)
    assert np.all(np.isfinite(q)), "points inside r < 0.5 m, z in [-1.1, -0.75] m must be reachable"


def test_ik_fk_round_trip(par4, workspace_points):
    """FK(IK(p)) = p to 1e-10 m, and the FK's rotation comes back as vartheta = 0."""
    q = par4.inverse_kinematics(workspace_points)
    p = par4.forward_kinematics(q)
    assert np.all(np.isfinite(p))
    err = np.linalg.norm(p - workspace_points, axis=-1)
    assert err.max() <= 1e-10, f"round-trip error {err.max():.3g} m"
    assert np.abs(par4.last_vartheta).max() <= 1e-9


def test_fk_of_other_joint_values_is_a_closed_pose(par4, workspace_points):
    """FK of perturbed joints: a pose (x, y, z, vartheta != 0) that closes every leg."""
    rng = np.random.default_rng(3)
    q = par4.inverse_kinematics(workspace_points[:200]) + rng.normal(scale=0.02, size=(200, 4))
    p = par4.forward_kinematics(q)
    vt = par4.last_vartheta
    ok = np.all(np.isfinite(p), -1)
    assert ok.mean() > 0.9
    assert np.abs(vt[ok]).max() > 1e-4  # the rotation is really solved for
    # independent check of the closure with the rotated platform (Eqs. 1-2, 5)
    A, B = elbow_points(par4.params, q[ok]), platform_points(par4.params, p[ok], vt[ok])
    assert np.abs(np.linalg.norm(B - A, axis=-1) - par4.params.r_l).max() < 1e-9


def test_ik_solves_closure_equation(par4, workspace_points):
    """Eq. 3 residual of the IK solution ~ 0 (scale r_l^2 = 0.68 m^2)."""
    q = par4.inverse_kinematics(workspace_points)
    res = par4.closure_residuals(q, _with_rotation(workspace_points))
    assert np.abs(res).max() < 1e-11


def test_ik_gives_forearm_length_geometrically(par4, workspace_points):
    """|B_i - A_i(q_i)| = r_l with A, B built here from the leg geometry (Eqs. 1-2, 5)."""
    P = par4.params
    q = par4.inverse_kinematics(workspace_points)
    A, B = elbow_points(P, q), platform_points(P, workspace_points)
    assert np.abs(np.linalg.norm(B - A, axis=-1) - P.r_l).max() < 1e-11


def test_closure_residual_is_eq1(par4, workspace_points):
    """closure_residuals(q, X) = |B - A(q)|^2 - r_l^2 for arbitrary q and vartheta."""
    P = par4.params
    rng = np.random.default_rng(4)
    p = workspace_points[:100]
    q = rng.uniform(-0.5, 1.5, (100, 4))
    vt = rng.uniform(-0.5, 0.5, 100)
    res = par4.closure_residuals(q, _with_rotation(p, vt))
    A, B = elbow_points(P, q), platform_points(P, p, vt)
    expect = np.sum((B - A) ** 2, -1) - P.r_l**2
    np.testing.assert_allclose(res, expect, rtol=0, atol=1e-12)


def test_printed_arcsin_ik_does_not_solve_closure(variant, workspace_points):
    """Eq. 6 as printed (2 arcsin) is not a solution of Eq. 3."""
    r = variant(ik_formula="printed-arcsin")
    p = workspace_points[:300]
    q = r.inverse_kinematics(p)
    ok = np.all(np.isfinite(q), -1)
    res = np.abs(r.closure_residuals(q[ok], _with_rotation(p[ok])))
    assert np.median(res.max(-1)) > 1e-3
    # and its FK does not return the commanded point
    back = r.forward_kinematics(q[ok][:50])
    assert np.nanmedian(np.linalg.norm(back - p[ok][:50], axis=-1)) > 1e-3


def test_elbow_branch_is_outside(par4, workspace_points):
    """The chosen root has the elbow outside the line P_i B_i; the other root of
    Eq. 3 is a genuine, different assembly with the elbow inside."""
    P = par4.params
    p = workspace_points
    q = par4.inverse_kinematics(p)
    assert np.all(elbow_side(P, q, p) < 0), "IK elbow must lie outside the line P_i B_i"

    I, L, K = closure_coefficients(P, p)
    disc = I * I - K * K + L * L
    t_other = (-I + np.sqrt(disc)) / (K - L)
    q_other = 2 * np.arctan(t_other)
    # the other root also closes the loop ...
    res = par4.closure_residuals(q_other, _with_rotation(p))
    assert np.abs(res).max() < 1e-11
    A = elbow_points(P, q_other)
    assert np.abs(np.linalg.norm(platform_points(P, p) - A, axis=-1) - P.r_l).max() < 1e-11
    # ... but is a different configuration, mirrored across P_i B_i
    assert np.abs(q_other - q).min() > 0.1
    assert np.all(elbow_side(P, q_other, p) > 0)


def test_unreachable_point_is_nan(par4):
    q = par4.inverse_kinematics(np.array([[2.0, 0.0, -0.9], [0.0, 0.0, -3.0], [0.1, 0.0, -0.9]]))
    assert np.all(np.isnan(q[:2]))
    assert np.all(np.isfinite(q[2]))


def _condition_measures(P, p):
    """Smallest |det J_X| / prod(column norms) and |J_q,ii| / (r_u r_l) along the positions p
    (n, 3) at vartheta = 0, from Eqs. 1-5 here: the closure |B_i - A_i|^2 = r_l^2 has the
    gradients 2 (B_i - A_i) . dB_i/dX in X = (x, y, z, vartheta) (row i of J_X) and
    -2 (B_i - A_i) . dA_i/dq_i in q_i (J_q,ii), dB/dvartheta and dA/dq by central differences."""
    q, h = inverse_kinematics(P, p), 1e-6
    r = platform_points(P, p) - elbow_points(P, q)
    dB = (platform_points(P, p, h) - platform_points(P, p, -h)) / (2 * h)
    dA = (elbow_points(P, q + h) - elbow_points(P, q - h)) / (2 * h)
    JX = np.concatenate([r, np.sum(r * dB, -1, keepdims=True)], -1)
    parallel = np.abs(np.linalg.det(JX)) / np.prod(np.linalg.norm(JX, axis=-2), -1)
    serial = np.abs(np.sum(r * dA, -1)) / (P.r_u * P.r_l)
    return parallel.min(), serial.min()


@pytest.mark.parametrize(
    "placement, limiting",
    [((0.6, 0.7, 0.3, -1.0), "parallel"), ((0.5, 0.8, 0.0, -0.6), "serial")],
)
def test_singularity_masks_follow_condition_measures(variant, law, placement, limiting):
    """A straight move is masked exactly when ``singularity_tol`` exceeds the smallest
    condition measure along its samples, in the energy and the TEI: one move whose parallel
    measure (J_X) limits it and one whose serial measure (J_q) does."""
    task = SegmentTask(L=0.15, law=law, n_samples=150)
    A, B = (e.reshape(1, 3) for e in segment_endpoints(*placement, task.L))
    s = task.law.sample(task.n_samples)[1]
    measures = dict(zip(("parallel", "serial"), _condition_measures(variant().params, A + s[:, None] * (B - A))))
    smallest = measures[limiting]
    assert smallest == min(measures.values()) and 1.01 * smallest < 0.5
    for tol, feasible in ((0.99 * smallest, True), (1.01 * smallest, False)):
        robot = variant(singularity_tol=tol)
        assert run_segment(robot, task, A, B).energy.feasible[0] == feasible
        assert trajectory_energy_index(robot, task, A, B)[1][0] == feasible
