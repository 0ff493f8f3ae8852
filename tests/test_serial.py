"""Serial arms from robot cards: the generic path against the hand-written SCARA,
energy balance, inverse kinematics through Pinocchio, and bad cards."""

from __future__ import annotations

import os

import numpy as np
import pytest

import taskenergy
from taskenergy.cases import cases_for
from taskenergy.errors import InputError
from taskenergy.motion import quintic_profile
from taskenergy.sweep import energy_map, simulate
from taskenergy.tasks import SegmentTask

pin = pytest.importorskip("pinocchio")

CARDS = taskenergy.robots.card.shipped_cards()


@pytest.fixture(scope="module")
def arms():
    cache = {}

    def make(name, **overrides):
        key = (name, tuple(sorted(overrides.items())))
        if key not in cache:
            cache[key] = taskenergy.get_robot(name, None, overrides or None)
        return cache[key]

    return make


# --------------------------------------------------------------------------
# The SCARA as a URDF: the generic path must equal the hand-written model
# --------------------------------------------------------------------------


@pytest.mark.parametrize("space", ["operational", "joint"])
def test_scara_urdf_equals_hand_written_scara_on_a_full_map(arms, space):
    """The paper's SCARA (default reading) as scara.urdf + card: energies, TEI, feasibility and
    the map's minimum equal the hand-written model's on the paper's poly3 map (61 x 181 grid,
    200 samples) to 1e-6 relative.  The singularity tests differ by construction (|sin theta_2|
    there, the smallest singular value of J here): the card's tol is set to the singular value
    at |sin theta_2| = 1e-3 so that both mask the same placements."""
    scara = taskenergy.get_robot("scara")
    generic = arms("scara-urdf", singularity_tol=1.5652477720798797e-4)
    case = cases_for("scara")[f"poly3-{space}"]
    task = case.task()
    ref = energy_map(scara, task, **case.grid(), tei=True)
    gen = energy_map(generic, task, **case.grid(), tei=True)
    np.testing.assert_array_equal(gen.feasible.values, ref.feasible.values)
    assert ref.feasible.values.mean() > 0.5
    for var in ("energy", "E_c", "TEI"):
        a, b = gen[var].values, ref[var].values
        ok = np.isfinite(b)
        assert np.abs(a[ok] - b[ok]).max() <= 1e-6 * np.abs(b[ok]).max(), var
    cell = lambda ds: np.unravel_index(np.nanargmin(ds.energy.values), ds.energy.shape)  # noqa: E731
    assert cell(gen) == cell(ref)
    assert abs(float(gen.energy.min()) / float(ref.energy.min()) - 1) <= 1e-6


def test_scara_urdf_histories_equal_hand_written(arms):
    """One task, every history (q, qd, qdd, tau, current, power) equal to 1e-8 relative."""
    scara, generic = taskenergy.get_robot("scara"), arms("scara-urdf")
    task = cases_for("scara")["poly3-operational"].task()
    a = simulate(generic, task, d=0.5, phi=0.3, theta=1.2, z=-0.15)
    b = simulate(scara, task, d=0.5, phi=0.3, theta=1.2, z=-0.15)
    for name in ("q", "qd", "qdd", "tau", "current", "power"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-8 * max(np.abs(y).max(), 1.0), name


# --------------------------------------------------------------------------
# Inverse kinematics through Pinocchio's forward kinematics
# --------------------------------------------------------------------------


def _frame_pose(robot, q):
    model = robot.pin_model
    data = model.createData()
    fid = model.getFrameId(taskenergy.robots.card.TCP_FRAME)
    out = []
    for x in taskenergy.robots.chain.pin_configuration(model, q):
        pin.framesForwardKinematics(model, data, x)
        out.append(data.oMf[fid].copy())
    return out


@pytest.mark.parametrize("name", ["ur5", "ur10", "panda"])
def test_operational_path_is_the_straight_line_with_the_orientation_held(arms, name):
    """Every sample of an operational-space path, through Pinocchio's forward kinematics:
    position on the straight line within 1e-9 m, orientation the held one within 1e-9 rad;
    held joints at their home value."""
    robot = arms(name)
    case = next(iter(cases_for(name).values()))
    task = case.task(n_samples=60)
    d = float(np.mean(case.values["d"])) if isinstance(case.values["d"], tuple) else case.values["d"]
    res = simulate(robot, task, d=d, phi=float(case.values["phi"]), theta=1.0, z=float(case.values["z"]))
    assert res.feasible
    R_hold = pin.rpy.rpyToMatrix(*robot.params.hold_rpy)
    poses = _frame_pose(robot, res.q)
    pos = np.array([M.translation for M in poses])
    assert np.abs(pos - res.p).max() <= 1e-9
    A, B = res.p[0], res.p[-1]
    u = (B - A) / np.linalg.norm(B - A)
    off_line = (pos - A) - np.outer((pos - A) @ u, u)
    assert np.abs(off_line).max() <= 1e-9
    angles = [np.linalg.norm(pin.log3(R_hold.T @ M.rotation)) for M in poses]
    assert max(angles) <= 1e-9
    for j in robot.params.held_joints:
        k = robot.joint_names.index(j)
        np.testing.assert_array_equal(res.q[:, k], robot.params.home[k])


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_joint_speeds_are_the_derivative_of_the_ik(arms, name):
    """qd and qdd of an operational path equal central differences of the inverse kinematics
    (5-point stencil over 1e-3 s) to 1e-6 relative: the rates and the IK describe one motion."""
    robot = arms(name)
    case = next(iter(cases_for(name).values()))
    d = float(np.mean(case.values["d"]))
    A, B = SegmentTask(L=case.L).endpoints(d, case.values["phi"], 1.0, case.values["z"])
    T, h = case.T, 1e-3
    t = np.array([0.3, 0.5, 0.7]) * T
    stencil = t[:, None] + h * np.array([-2, -1, 0, 1, 2])[None, :]
    s, sd, sdd = quintic_profile(stencil.ravel(), T)
    p = A[0] + s[:, None] * (B - A)[0]
    jt = robot.dynamics_operational(p[None], (sd[:, None] * (B - A)[0])[None], (sdd[:, None] * (B - A)[0])[None])
    assert jt.feasible.all()
    q = jt.q[0].reshape(3, 5, -1)
    qd_fd = (q[:, 0] - 8 * q[:, 1] + 8 * q[:, 3] - q[:, 4]) / (12 * h)
    qdd_fd = (-q[:, 0] + 16 * q[:, 1] - 30 * q[:, 2] + 16 * q[:, 3] - q[:, 4]) / (12 * h * h)
    qd, qdd = jt.qd[0].reshape(3, 5, -1)[:, 2], jt.qdd[0].reshape(3, 5, -1)[:, 2]
    assert np.abs(qd - qd_fd).max() <= 1e-6 * np.abs(qd).max()
    assert np.abs(qdd - qdd_fd).max() <= 1e-4 * np.abs(qdd).max()


# --------------------------------------------------------------------------
# Energy balance on rest-to-rest moves
# --------------------------------------------------------------------------


def _work_balance(robot, A, B, T, n_nodes=60):
    """int tau . qd (Gauss-Legendre), the friction work, the gross work int sum |tau_i qd_i| and
    dU from Pinocchio's potential energy at the end points, for a quintic move A -> B."""
    x, w = np.polynomial.legendre.leggauss(n_nodes)
    t, w = 0.5 * T * (x + 1), 0.5 * T * w
    s, sd, sdd = quintic_profile(t, T)
    dp = B - A
    jt = robot.dynamics_operational((A + s[:, None] * dp)[None], (sd[:, None] * dp)[None], (sdd[:, None] * dp)[None])
    assert jt.feasible.all()
    P = jt.tau[0] * jt.qd[0]
    W, W_f, gross = w @ P.sum(1), w @ (jt.tau_friction[0] * jt.qd[0]).sum(1), w @ np.abs(P).sum(1)
    model, data = robot.pin_model, robot.pin_model.createData()
    q_end = taskenergy.robots.chain.pin_configuration(model, robot.inverse_kinematics(np.stack([A, B])))
    U = [pin.computePotentialEnergy(model, data, qe) for qe in q_end]
    return W, W_f, gross, U[1] - U[0]


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_energy_balance_rest_to_rest(arms, name):
    """int tau . qd = dU + friction work to 1e-6 of the gross work; with g = 0 and no friction,
    int tau . qd = 0 (the kinetic energy returns to zero)."""
    case = next(iter(cases_for(name).values()))
    d = float(np.mean(case.values["d"]))
    A, B = SegmentTask(L=case.L).endpoints(d, case.values["phi"], 0.7, case.values["z"])
    A, B = A[0], B[0] + np.array([0.0, 0.0, 0.05])  # a rising move: gravity does work
    W, W_f, gross, dU = _work_balance(arms(name), A, B, case.T)
    assert abs(dU) > 1e-3 * gross and W_f > 1e-3 * gross
    assert abs(W - dU - W_f) <= 1e-6 * gross
    W0, W_f0, gross0, _ = _work_balance(arms(name, g=0.0, f_v=0.0, f_s=0.0), A, B, case.T)
    assert W_f0 == 0.0
    assert abs(W0) <= 1e-6 * gross0


def test_breakdown_sums_to_energy_for_a_serial_arm(arms):
    """The breakdown terms add up to the drawn energy (shared bus, with rotors on the motor side)."""
    robot = arms("ur5")
    task = next(iter(cases_for("ur5").values())).task(n_samples=80)
    res = simulate(robot, task, d=0.5, phi=0.0, theta=1.0, z=0.2)
    assert res.regeneration == "shared_bus"
    assert abs(sum(res.breakdown.values()) - res.energy) <= 1e-9 * res.energy


# --------------------------------------------------------------------------
# Feasibility and the card's options
# --------------------------------------------------------------------------


def test_unreachable_placements_are_masked_and_counted(arms):
    robot = arms("ur5")
    task = next(iter(cases_for("ur5").values())).task(n_samples=40)
    ds = energy_map(robot, task, d=np.array([0.5, 3.0]), phi=0.0, theta=np.array([0.0, 1.0]), z=0.2)
    assert ds.attrs["n_infeasible"] == 2
    assert np.isnan(ds.energy.sel(d=3.0)).all() and np.isfinite(ds.energy.sel(d=0.5)).all()


def test_joint_limits_mask(arms):
    """Narrowing a joint's speed limit below what the move needs masks it."""
    task = next(iter(cases_for("ur5").values())).task(n_samples=40)
    fast = simulate(arms("ur5"), task, d=0.5, phi=0.0, theta=1.0, z=0.2)
    assert fast.feasible
    limit = 0.5 * np.abs(fast.qd).max(0)
    slow = simulate(arms("ur5", qd_max=tuple(limit)), task, d=0.5, phi=0.0, theta=1.0, z=0.2)
    assert not slow.feasible and np.isnan(slow.energy)


def test_per_joint_override(arms):
    """--set 'K_r[2]=120' changes joint 2's ratio only; a scalar sets every joint."""
    base = arms("ur5")
    one = arms("ur5", **{"K_r[2]": 120.0})
    assert one.params.K_r[1] == 120.0 and one.params.K_r[0] == base.params.K_r[0]
    assert arms("ur5", f_v=0.0).params.f_v == (0.0,) * 6


# --------------------------------------------------------------------------
# Bad cards: one error naming the field
# --------------------------------------------------------------------------


def _card(tmp_path, text):
    src = taskenergy.robots.card.Card.load("scara-urdf")
    (tmp_path / "scara.urdf").write_text(src.urdf.read_text())
    body = src.path.read_text()
    for old, new in text:
        assert old in body, old
        body = body.replace(old, new)
    path = tmp_path / "card.toml"
    path.write_text(body)
    return str(path)


@pytest.mark.parametrize(
    "edit, field",
    [
        ([('file = "scara.urdf"', 'file = "missing.urdf"')], "urdf.file"),
        ([('tool_frame = "tool"', 'tool_frame = "flange"')], "tool_frame"),
        ([("locked_joints = []", 'locked_joints = ["elbow"]'), ("lock_values = []", "lock_values = [0.0]")],
         "locked_joints"),
        ([("K_r = [80.0, 50.0, 50.0]", "K_r = [80.0, 50.0]")], "K_r"),
        ([("I_m = [5e-4, 4e-4, 1e-4]", "I_m = [5e-4, -4e-4, 1e-4]")], "I_m"),
        ([('task_coordinates = "position"', 'task_coordinates = "pose"')], "task_coordinates"),
        ([('regeneration = "per_axis"', 'regeneration = "sometimes"')], "regeneration"),
    ],
    ids=["missing-urdf", "unknown-frame", "unknown-joint", "joint-count", "negative-inertia", "dof", "mode"],
)
def test_bad_card_names_the_field(tmp_path, edit, field):
    with pytest.raises(InputError) as exc:
        taskenergy.get_robot(_card(tmp_path, edit))
    assert field in str(exc.value)


def test_malformed_urdf_is_one_error_and_nothing_on_fd2(tmp_path, capfd):
    """urdfdom writes its parse errors to fd 2 from C++: they must end up folded into the one
    InputError line, not printed, and fd 2 must work normally afterwards."""
    card = _card(tmp_path, [])
    urdf = tmp_path / "scara.urdf"
    urdf.write_text(urdf.read_text().replace("-->", "", 1))  # an unterminated comment
    capfd.readouterr()
    with pytest.raises(InputError) as exc:
        taskenergy.get_robot(card)
    err = capfd.readouterr().err
    assert "Error=" not in err and "urdf_parser" not in err and err == ""
    message = str(exc.value)
    assert "\n" not in message
    assert "urdf" in message and str(urdf) in message
    assert "XML_ERROR_PARSING_COMMENT" in message and "model.cpp" not in message
    os.write(2, b"fd 2 after the load\n")
    assert capfd.readouterr().err == "fd 2 after the load\n"


def test_unknown_robot_lists_the_cards():
    with pytest.raises(InputError) as exc:
        taskenergy.get_robot("ur99")
    assert "ur5" in str(exc.value)


@pytest.mark.parametrize(
    "name, overrides",
    [(c, {}) for c in CARDS]
    + [("ur5", {"base_xyz": (0.1, -0.2, 0.3), "base_rpy": (0.1, 0.2, 0.3), "tool_xyz": (0.0, 0.02, 0.15), "m_p": 2.0})],
    ids=[*CARDS, "ur5-moved-base-tool-payload"],
)
def test_every_card_model_equals_pinocchio(arms, name, overrides):
    """Each card's compiled chain (base pose, tool offset and payload folded in) against Pinocchio's
    model of the same card on 100 random states: RNEA and gravity torques to 1e-9 relative (with the
    rotors as armature), TCP pose and Jacobian to 1e-12."""
    robot = arms(name, **overrides)
    model = robot.pin_model.copy()
    model.armature = np.array(robot.params.K_r) ** 2 * np.array(robot.params.I_m)
    chain = taskenergy.robots.chain.chain_from_pinocchio(model, taskenergy.robots.card.TCP_FRAME)
    data = model.createData()
    fid = model.getFrameId(taskenergy.robots.card.TCP_FRAME)
    rng = np.random.default_rng(11)
    n = robot.n_joints
    lo = np.where(np.isfinite(robot.kernel_params().q_min), robot.kernel_params().q_min, -np.pi)
    hi = np.where(np.isfinite(robot.kernel_params().q_max), robot.kernel_params().q_max, np.pi)
    q = rng.uniform(lo, hi, (100, n))
    qd, qdd = rng.normal(size=(100, n)), rng.normal(scale=5.0, size=(100, n))
    tau, tau_g = taskenergy.robots.chain.inverse_dynamics(chain, q, qd, qdd)
    J = robot.jacobian(q)
    p = robot.forward_kinematics(q)
    for k, x in enumerate(taskenergy.robots.chain.pin_configuration(model, q)):
        ref = pin.rnea(model, data, x, qd[k], qdd[k])
        assert np.abs(tau[k] - ref).max() <= 1e-9 * max(np.abs(ref).max(), 1.0)
        g = pin.computeGeneralizedGravity(model, data, x)
        assert np.abs(tau_g[k] - g).max() <= 1e-9 * max(np.abs(g).max(), 1.0)
        pin.computeJointJacobians(model, data, x)
        pin.framesForwardKinematics(model, data, x)
        assert np.abs(p[k] - data.oMf[fid].translation).max() <= 1e-12
        Jp = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(J[k] - Jp).max() <= 1e-12


def test_base_pose_and_payload(arms):
    """Moving the base moves every TCP position rigidly; a payload m_p at the TCP adds
    J_v^T (0, 0, m_p g) to the gravity torques."""
    xyz, rpy = np.array([0.1, -0.2, 0.3]), np.array([0.1, 0.2, 0.3])
    base, moved = arms("ur5"), arms("ur5", base_xyz=tuple(xyz), base_rpy=tuple(rpy))
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (20, 6))
    R = pin.rpy.rpyToMatrix(*rpy)
    np.testing.assert_allclose(moved.forward_kinematics(q), base.forward_kinematics(q) @ R.T + xyz, atol=1e-12)
    loaded = arms("ur5", m_p=2.0)
    zero = np.zeros((20, 6))
    dtau = loaded.inverse_dynamics(q, zero, zero) - base.inverse_dynamics(q, zero, zero)
    # the payload's gravity torque is J_v^T (0, 0, m_p g) at the TCP
    expect = np.einsum("kji,j->ki", base.jacobian(q)[:, :3], np.array([0.0, 0.0, 2.0 * 9.81]))
    np.testing.assert_allclose(dtau, expect, atol=1e-10)


def test_torque_and_current_limits_are_flagged_and_counted(arms):
    """A placement whose peak |tau| or |i| exceeds the card's tau_max or i_max keeps its energy but is
    flagged (within_limits False) and counted in n_over_limits; within the limits it is not."""
    task = next(iter(cases_for("ur5").values())).task(n_samples=40)
    where = dict(d=np.array([0.4, 0.6]), phi=0.0, theta=np.array([0.0, 1.5]), z=0.2)
    free = energy_map(arms("ur5"), task, **where)
    assert free.attrs["n_over_limits"] == 0 and bool(free.within_limits.all())
    peak = free.peak_torque.max(("d", "theta")).values
    tight = arms("ur5", tau_max=tuple(0.999 * peak))
    ds = energy_map(tight, task, **where)
    np.testing.assert_array_equal(ds.energy.values, free.energy.values)
    assert 1 <= ds.attrs["n_over_limits"] < 4 and not bool(ds.within_limits.all())
    res = simulate(arms("ur5", i_max=(1e-3,) * 6), task, d=0.5, phi=0.0, theta=1.0, z=0.2)
    assert res.feasible and not res.within_limits and np.isfinite(res.energy)


def test_torque_index_is_the_rms_rigid_body_torque(arms):
    """The map's gravity-aware torque index equals sqrt(sum_j int (tau_j - tau_f,j)^2 dt / T) from the
    joint histories integrated by Gauss-Legendre (independent of the map's time grid) to 1e-4; a
    slow move's index tends to the RMS gravity torque along the path."""
    robot = arms("ur5")
    case = next(iter(cases_for("ur5").values()))
    task = case.task(n_samples=300)
    ds = energy_map(robot, task, d=0.5, phi=0.0, theta=1.0, z=0.2)
    A, B = task.endpoints(0.5, 0.0, 1.0, 0.2)
    x, w = np.polynomial.legendre.leggauss(80)
    T = task.law.T
    t, w = 0.5 * T * (x + 1), 0.5 * T * w
    s, sd, sdd = quintic_profile(t, T)
    dp = (B - A)[0]
    jt = robot.dynamics_operational((A[0] + s[:, None] * dp)[None], (sd[:, None] * dp)[None], (sdd[:, None] * dp)[None])
    rigid = jt.tau[0] - jt.tau_friction[0]
    expect = np.sqrt(w @ (rigid**2).sum(1) / T)
    assert abs(float(ds.torque_index) / expect - 1) <= 1e-4
    slow = case.task(n_samples=300)
    slow = slow.model_copy(update={"law": slow.law.model_copy(update={"T": 100.0})})
    ds_slow = energy_map(robot, slow, d=0.5, phi=0.0, theta=1.0, z=0.2)
    gravity = np.sqrt(w @ (jt.tau_gravity[0] ** 2).sum(1) / T)  # same path, any timing
    assert abs(float(ds_slow.torque_index) / gravity - 1) <= 1e-3


ARM_MJCF = """<mujoco model="arm"><compiler angle="radian"/><worldbody>
<body name="link1"><joint name="j1" type="hinge" axis="0 0 1" range="-3 3"/>
 <inertial pos="0.2 0 0" mass="3.0" diaginertia="0.01 0.04 0.04"/>
 <body name="link2" pos="0.4 0 0"><joint name="j2" type="hinge" axis="0 0 1" range="-2.6 2.6"/>
  <inertial pos="0.15 0 0" mass="2.0" diaginertia="0.005 0.02 0.02"/>
  <body name="quill" pos="0.3 0 0"><joint name="j3" type="slide" axis="0 0 -1" range="0 0.3"/>
   <inertial pos="0 0 0" mass="1.0" diaginertia="0.001 0.001 0.001"/>
   <body name="tool"/></body></body></body></worldbody></mujoco>"""

ARM_URDF = """<robot name="arm"><link name="base"/>
<link name="link1"><inertial><origin xyz="0.2 0 0"/><mass value="3.0"/>
 <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial></link>
<link name="link2"><inertial><origin xyz="0.15 0 0"/><mass value="2.0"/>
 <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
<link name="quill"><inertial><mass value="1.0"/>
 <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
<link name="tool"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>
 <limit lower="-3" upper="3" effort="100" velocity="100"/></joint>
<joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.4 0 0"/>
 <axis xyz="0 0 1"/><limit lower="-2.6" upper="2.6" effort="100" velocity="100"/></joint>
<joint name="j3" type="prismatic"><parent link="link2"/><child link="quill"/><origin xyz="0.3 0 0"/>
 <axis xyz="0 0 -1"/><limit lower="0" upper="0.3" effort="100" velocity="100"/></joint>
<joint name="tool_joint" type="fixed"><parent link="quill"/><child link="tool"/></joint></robot>"""


def test_mjcf_card_equals_the_same_arm_in_urdf(tmp_path):
    """A card may name an MJCF file (``.xml``): the same RRP arm written in MJCF and in URDF gives
    the same energies on a small map (MJCF's infinite speed limits, URDF's 100 rad/s: not reached)."""
    src = taskenergy.robots.card.Card.load("scara-urdf").path.read_text()
    maps = []
    for ext, text in ((".xml", ARM_MJCF), (".urdf", ARM_URDF)):
        (tmp_path / f"arm{ext}").write_text(text)
        card = tmp_path / f"arm{ext}.toml"
        card.write_text(src.replace('file = "scara.urdf"', f'file = "arm{ext}"'))
        robot = taskenergy.get_robot(str(card))
        assert robot.joint_names == ("j1", "j2", "j3")
        task = cases_for("scara")["poly3-operational"].task(n_samples=60)
        maps.append(energy_map(robot, task, d=np.linspace(0.3, 0.6, 4), phi=0.0, theta=np.linspace(0, 3, 4), z=-0.1))
    np.testing.assert_array_equal(maps[0].feasible.values, maps[1].feasible.values)
    assert maps[0].feasible.values.any()
    np.testing.assert_allclose(maps[0].energy.values, maps[1].energy.values, rtol=1e-9)
