"""Serial-chain kinematics and dynamics (taskenergy.robots.chain) against Pinocchio.

References: Pinocchio's own algorithms on the same models (rnea,
computeGeneralizedGravity, crba, frame placements, LOCAL_WORLD_ALIGNED frame
Jacobian and classical acceleration), and central finite differences of our
forward kinematics for the Jacobian.  Robots: UR5, UR10, Panda (fingers
locked) from example-robot-data and a hand-written 7-joint arm with every
supported joint type (prismatic aligned and unaligned, continuous aligned
and unaligned, revolute aligned, unaligned and along -y).
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from taskenergy._jit import kernel  # noqa: E402
from taskenergy.errors import InputError  # noqa: E402
from taskenergy.robots import chain as ch  # noqa: E402
from taskenergy.robots.card import data_package_roots  # noqa: E402

N_STATES = 120


def _robots_dir() -> Path | None:
    """example-robot-data's robots folder, found as the robot cards find it."""
    roots = data_package_roots("example-robot-data")
    return roots[0] / "robots" if roots else None


ROBOTS_DIR = _robots_dir()


def _link(name, m, xyz, rpy, ixx, ixy, ixz, iyy, iyz, izz):
    return (
        f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{m}"/>'
        f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>'
        "</inertial></link>"
    )


def _joint(name, kind, parent, child, xyz, rpy, axis, limits=True):
    limit = '<limit lower="-0.4" upper="0.5" effort="10" velocity="1"/>' if limits else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>'
    )


def _unit(*v):
    v = np.array(v, dtype=float)
    return "%.17g %.17g %.17g" % tuple(v / np.linalg.norm(v))


#: A 7-joint arm: revolute z, prismatic unaligned, continuous x, revolute
#: unaligned, continuous unaligned, prismatic y, revolute about -y; inertias
#: with off-diagonal terms in rotated inertial frames; a rotated tool frame.
TEST_ARM = (
    '<robot name="test_arm"><link name="base"/>'
    + _link("l1", 2.0, "0.01 0.02 0.1", "0.1 0.2 0.3", 0.03, 0.001, -0.002, 0.04, 0.003, 0.02)
    + _joint("j1", "revolute", "base", "l1", "0.1 0 0.2", "0.3 -0.2 0.1", "0 0 1")
    + _link("l2", 1.5, "0.0 0.1 0.05", "0 0 0", 0.02, 0, 0, 0.025, 0, 0.01)
    + _joint("j2", "prismatic", "l1", "l2", "0 0.05 0.3", "0 0.4 0", _unit(-0.2, 0.6, 0.4))
    + _link("l3", 1.0, "0.05 0 0", "0.2 0 0", 0.01, 0.001, 0, 0.02, 0, 0.015)
    + _joint("j3", "continuous", "l2", "l3", "0.2 0 0", "0 0 0.5", "1 0 0", limits=False)
    + _link("l4", 0.8, "0 0 0.1", "0 0 0", 0.01, 0, 0.002, 0.011, 0, 0.005)
    + _joint("j4", "revolute", "l3", "l4", "0 0.1 0.1", "0.5 0 0", _unit(0.3, -0.5, 0.7))
    + _link("l5", 0.5, "0 0.03 0", "0 0 0", 0.004, 0, 0, 0.003, 0, 0.002)
    + _joint("j5", "continuous", "l4", "l5", "0.1 0 0", "0 0 0", _unit(-0.2, 0.6, 0.4), limits=False)
    + _link("l6", 0.3, "0.02 0 0", "0 0 0", 0.002, 0, 0, 0.003, 0, 0.002)
    + _joint("j6", "prismatic", "l5", "l6", "0 0 0.1", "0 0 0", "0 1 0")
    + _link("l7", 0.4, "0.01 0.02 0.03", "0.3 0.1 0", 0.003, 0.0002, 0, 0.002, 0, 0.004)
    + _joint("j7", "revolute", "l6", "l7", "0.05 0 0.05", "0 0.2 0", "0 -1 0")
    + '<link name="tool"/><joint name="tj" type="fixed"><parent link="l7"/><child link="tool"/>'
    '<origin xyz="0.05 0.02 0.1" rpy="0.1 0.2 0.3"/></joint></robot>'
)

#: A tree: two joints on link l1.
TREE = (
    '<robot name="tree"><link name="base"/>'
    + _link("l1", 1.0, "0 0 0", "0 0 0", 0.01, 0, 0, 0.01, 0, 0.01)
    + _joint("j1", "revolute", "base", "l1", "0 0 0", "0 0 0", "0 0 1")
    + _link("l2a", 1.0, "0 0 0", "0 0 0", 0.01, 0, 0, 0.01, 0, 0.01)
    + _joint("j2a", "revolute", "l1", "l2a", "0.1 0 0", "0 0 0", "0 1 0")
    + _link("l2b", 1.0, "0 0 0", "0 0 0", 0.01, 0, 0, 0.01, 0, 0.01)
    + _joint("jb", "revolute", "l1", "l2b", "-0.1 0 0", "0 0 0", "0 1 0")
    + "</robot>"
)


def _build(name):
    """(model, tool frame) of a robot by name."""
    if name == "test_arm":
        return pin.buildModelFromXML(TEST_ARM), "tool"
    if ROBOTS_DIR is None:
        pytest.skip("example-robot-data not found")
    if name in ("ur5", "ur10"):
        return pin.buildModelFromUrdf(str(ROBOTS_DIR / f"ur_description/urdf/{name}_robot.urdf")), "tool0"
    full = pin.buildModelFromUrdf(str(ROBOTS_DIR / "panda_description/urdf/panda.urdf"))
    locked = [full.getJointId(j) for j in ("panda_finger_joint1", "panda_finger_joint2")]
    return pin.buildReducedModel(full, locked, pin.neutral(full)), "panda_hand_tcp"


class Case:
    """A robot, its chain with random armature and N_STATES random states."""

    def __init__(self, name, seed):
        rng = np.random.default_rng(seed)
        self.name = name
        self.model, self.tool = _build(name)
        self.model.armature = rng.uniform(0.01, 0.5, self.model.nv)
        self.data = self.model.createData()
        self.fid = self.model.getFrameId(self.tool)
        self.chain = ch.chain_from_pinocchio(self.model, self.tool)
        n = self.model.nv
        lo, hi = np.full(n, -np.pi), np.full(n, np.pi)
        for i in range(1, self.model.njoints):
            joint = self.model.joints[i]
            if joint.nq == 1:
                lo[i - 1] = max(lo[i - 1], self.model.lowerPositionLimit[joint.idx_q])
                hi[i - 1] = min(hi[i - 1], self.model.upperPositionLimit[joint.idx_q])
        self.q = rng.uniform(lo, hi, (N_STATES, n))
        self.qd = rng.uniform(-2.0, 2.0, (N_STATES, n))
        self.qdd = rng.uniform(-5.0, 5.0, (N_STATES, n))
        self.qpin = ch.pin_configuration(self.model, self.q)


#: Robots and the seeds of their random states.
SEEDS = {"ur5": 11, "ur10": 12, "panda": 13, "test_arm": 14}


@pytest.fixture(scope="module", params=list(SEEDS))
def case(request):
    return Case(request.param, SEEDS[request.param])


def test_test_arm_covers_every_joint_type():
    model, tool = _build("test_arm")
    types = [j.shortname() for j in model.joints[1:]]
    assert types == [
        "JointModelRZ",
        "JointModelPrismaticUnaligned",
        "JointModelRUBX",
        "JointModelRevoluteUnaligned",
        "JointModelRevoluteUnboundedUnaligned",
        "JointModelPY",
        "JointModelRevoluteUnaligned",
    ]
    c = ch.chain_from_pinocchio(model, tool)
    assert c.kind.tolist() == [0, 1, 0, 0, 0, 1, 0]
    np.testing.assert_allclose(c.axis[6], [0.0, -1.0, 0.0])
    np.testing.assert_allclose(np.linalg.norm(c.axis, axis=1), 1.0, atol=1e-15)
    q = np.array([0.1, 0.2, 0.3, 0.4, -2.5, 0.05, 0.7])
    qp = ch.pin_configuration(model, q)
    assert qp.shape == (model.nq,)
    j5 = model.joints[5]
    np.testing.assert_allclose(qp[j5.idx_q : j5.idx_q + 2], [np.cos(-2.5), np.sin(-2.5)])


def _rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1.0)


def test_rnea_and_gravity_match_pinocchio(case):
    tau, tau_g = ch.inverse_dynamics(case.chain, case.q, case.qd, case.qdd)
    m, d = case.model, case.data
    err = max(_rel(tau[k], pin.rnea(m, d, case.qpin[k], case.qd[k], case.qdd[k])) for k in range(N_STATES))
    err_g = max(_rel(tau_g[k], pin.computeGeneralizedGravity(m, d, case.qpin[k])) for k in range(N_STATES))
    assert err <= 1e-9 and err_g <= 1e-9, (err, err_g)


def test_armature_enters_torque_and_inertia(case):
    """rnea with armature a: tau(a) - tau(0) = a * qdd; M(a) - M(0) = diag(a)."""
    bare = ch.chain_from_pinocchio(case.model, case.tool, armature=np.zeros(case.model.nv))
    q, qd, qdd = case.q[:10], case.qd[:10], case.qdd[:10]
    tau, _ = ch.inverse_dynamics(case.chain, q, qd, qdd)
    tau0, _ = ch.inverse_dynamics(bare, q, qd, qdd)
    np.testing.assert_allclose(tau - tau0, case.model.armature * qdd, atol=1e-12)
    dM = ch.mass_matrix(case.chain, q) - ch.mass_matrix(bare, q)
    np.testing.assert_allclose(dM, np.broadcast_to(np.diag(case.model.armature), dM.shape), atol=1e-12)


def test_crba_matches_pinocchio(case):
    M = ch.mass_matrix(case.chain, case.q)
    err = 0.0
    for k in range(N_STATES):
        Mp = pin.crba(case.model, case.data, case.qpin[k])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        err = max(err, _rel(M[k], Mp))
    assert err <= 1e-10, err
    np.testing.assert_array_equal(M, np.swapaxes(M, 1, 2))


def test_pose_and_jacobian_match_pinocchio(case):
    R, p = ch.fk(case.chain, case.q)
    J = ch.jacobian(case.chain, case.q)
    m, d = case.model, case.data
    err = np.zeros(3)
    for k in range(N_STATES):
        pin.framesForwardKinematics(m, d, case.qpin[k])
        pin.computeJointJacobians(m, d, case.qpin[k])
        Jp = pin.getFrameJacobian(m, d, case.fid, pin.LOCAL_WORLD_ALIGNED)
        oMf = d.oMf[case.fid]
        err = np.maximum(
            err,
            [np.abs(R[k] - oMf.rotation).max(), np.abs(p[k] - oMf.translation).max(), np.abs(J[k] - Jp).max()],
        )
    assert np.all(err <= 1e-12), err


def test_bias_acceleration_matches_pinocchio(case):
    b = ch.bias_acceleration(case.chain, case.q, case.qd)
    m, d = case.model, case.data
    err = 0.0
    for k in range(N_STATES):
        pin.forwardKinematics(m, d, case.qpin[k], case.qd[k], 0.0 * case.qd[k])
        pin.updateFramePlacements(m, d)
        ref = pin.getFrameClassicalAcceleration(m, d, case.fid, pin.LOCAL_WORLD_ALIGNED).vector
        err = max(err, np.abs(b[k] - ref).max())
    assert err <= 1e-10, err


def test_jacobian_matches_finite_differences(case):
    """Columns of J against central differences of the tool position and orientation."""
    q = case.q[:20]
    n = q.shape[1]
    h = 1e-6
    steps = h * np.eye(n)
    R, p = ch.fk(case.chain, np.stack([q[:, None, :] + steps, q[:, None, :] - steps], axis=2))  # (20, n, 2, ...)
    R0, _ = ch.fk(case.chain, q)
    J = ch.jacobian(case.chain, q)
    v = (p[:, :, 0] - p[:, :, 1]) / (2 * h)  # (20, n, 3)
    Om = np.einsum("knab,kcb->knac", (R[:, :, 0] - R[:, :, 1]) / (2 * h), R0)  # Rdot R^T
    skew = 0.5 * (Om - np.swapaxes(Om, -1, -2))  # the rotation log's first order, skew part
    w = np.stack([skew[..., 2, 1], skew[..., 0, 2], skew[..., 1, 0]], -1)
    np.testing.assert_allclose(np.swapaxes(J[:, :3], 1, 2), v, atol=5e-9)
    np.testing.assert_allclose(np.swapaxes(J[:, 3:], 1, 2), w, atol=5e-9)


@kernel
def _bias_after_jacobian(c, q, qd, out):
    w = np.zeros((ch.chain_work_rows(q.shape[1]), ch.CHAIN_WORK_COLS))
    R = np.empty((3, 3))
    p = np.empty(3)
    J = np.empty((6, q.shape[1]))
    for k in range(q.shape[0]):
        ch.tool_jacobian(c, q[k], w, R, p, J)
        ch.tool_bias_from_work(c, qd[k], w, out[k])


def test_bias_from_work_reuses_the_jacobian_frames():
    c = Case("test_arm", 3)
    out = np.empty((N_STATES, 6))
    _bias_after_jacobian(c.chain, c.q, c.qd, out)
    np.testing.assert_allclose(out, ch.bias_acceleration(c.chain, c.q, c.qd), rtol=0, atol=1e-13)


def test_large_angles_and_batch_shapes():
    """Angles beyond the inline sine's range (|q| > 16, the libm branch) and in every quadrant;
    (..., n) leading shapes."""
    c = Case("test_arm", 5)
    q = c.q[:8].copy()
    revolute = c.chain.kind == 0
    q[:, revolute] += np.array([-1e3, -20.0, -15.9, -4.0, 4.0, 15.9, 20.0, 1e3])[:, None]
    R, p = ch.fk(c.chain, q.reshape(2, 4, -1))
    assert R.shape == (2, 4, 3, 3) and p.shape == (2, 4, 3)
    for k, qk in enumerate(ch.pin_configuration(c.model, q)):
        pin.framesForwardKinematics(c.model, c.data, qk)
        oMf = c.data.oMf[c.fid]
        np.testing.assert_allclose(R.reshape(8, 3, 3)[k], oMf.rotation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(p.reshape(8, 3)[k], oMf.translation, rtol=0, atol=1e-12)


def test_per_sample_functions_do_not_allocate():
    """The inlined per-sample functions use no NumPy call, no @ and no array literal."""
    names = [
        "tool_pose", "tool_jacobian", "tool_bias_acceleration", "tool_bias_from_work", "rnea", "crba",
        "_world_kinematics", "_tool_from_last", "_times_axis_rotation", "_mul_rm", "_cross",
    ]  # fmt: skip
    for name in names:
        tree = ast.parse(inspect.getsource(getattr(ch, name).py_func))
        for node in ast.walk(tree):
            assert not (isinstance(node, ast.Name) and node.id in ("np", "numpy")), name
            assert not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult)), name
            assert not isinstance(node, (ast.List, ast.ListComp, ast.Dict, ast.Set)), name


# --------------------------------------------------------------------------
# chain_from_pinocchio errors
# --------------------------------------------------------------------------


def test_branching_model_is_rejected():
    model = pin.buildModelFromXML(TREE)
    with pytest.raises(InputError, match="not a serial chain: joint 'jb'"):
        ch.chain_from_pinocchio(model, "l2b")


def test_unknown_tool_frame_is_rejected():
    model, _ = _build("test_arm")
    with pytest.raises(InputError, match=r"unknown tool frame 'flange'.*'tool'"):
        ch.chain_from_pinocchio(model, "flange")


def test_tool_frame_on_another_joint_is_rejected():
    model, _ = _build("test_arm")
    with pytest.raises(InputError, match="tool frame 'l3' is attached to joint 'j3'"):
        ch.chain_from_pinocchio(model, "l3")


def test_unsupported_joint_is_rejected():
    planar = TEST_ARM.replace('name="j6" type="prismatic"', 'name="j6" type="planar"')
    with pytest.raises(InputError, match="joint 'j6' has type JointModelPlanar"):
        ch.chain_from_pinocchio(pin.buildModelFromXML(planar), "tool")
    floating = TEST_ARM.replace('name="j1" type="revolute"', 'name="j1" type="floating"')
    with pytest.raises(InputError, match="joint 'j1' has type JointModelFreeFlyer"):
        ch.chain_from_pinocchio(pin.buildModelFromXML(floating), "tool")


def test_bad_armature_is_rejected():
    model, tool = _build("test_arm")
    with pytest.raises(InputError, match="armature"):
        ch.chain_from_pinocchio(model, tool, armature=-np.ones(model.nv))
    with pytest.raises(InputError, match="armature"):
        ch.chain_from_pinocchio(model, tool, armature=np.ones(3))
