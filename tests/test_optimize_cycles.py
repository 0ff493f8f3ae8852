"""Placement optimisation and multi-segment cycles (beyond the papers)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from taskenergy.cycles import CycleTask, cycle_energy
from taskenergy.errors import InputError
from taskenergy.motion import MotionLaw
from taskenergy import parallel
from taskenergy.cycles import task_energy
from taskenergy.indexes import trajectory_energy_index
from taskenergy.optimize import Evaluator, optimize_placement, pareto_front, task_with_timing
from taskenergy.robots import get_robot
from taskenergy.pipeline import run_pipeline, run_segment
from taskenergy.sweep import energy_map
from taskenergy.tasks import SegmentTask

FAST = SegmentTask(n_samples=40)


def _energy_at(robot, task, opt):
    return run_pipeline(robot, task, *(np.array([opt[k]]) for k in ("d", "phi", "theta", "z"))).energy


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    d_hi=st.floats(0.3, 1.5),
    z=st.floats(-1.3, -0.6),
    seed=st.integers(0, 10_000),
)
@example(d_hi=0.4375, z=-0.609375, seed=1)  # 5 of 105 cells feasible: the search missed them (CI, 2026-12-25)
def test_optimum_is_always_feasible(par4, d_hi, z, seed):
    """Whatever the bounds (part of them unreachable), the optimum is a feasible placement."""
    bounds = {"d": (0.0, d_hi), "theta": (0.0, np.pi)}
    try:
        res = optimize_placement(par4, FAST, bounds, {"phi": 0.3, "z": z}, seed=seed, popsize=5, maxiter=8)
    except InputError:
        # allowed only when nothing inside the bounds is reachable
        ds = energy_map(par4, FAST, d=np.linspace(0, d_hi, 15), phi=0.3, theta=np.linspace(0, np.pi, 7), z=z)
        assert ds.attrs["n_infeasible"] == ds.attrs["n_points"]
        return
    e = _energy_at(par4, FAST, res.optimum)
    assert bool(e.feasible[0]) and np.isfinite(res.energy)
    assert e.drawn(par4.regeneration)[0] == pytest.approx(res.energy, rel=1e-12)
    for k, (lo, hi) in bounds.items():
        assert lo <= res.optimum[k] <= hi
    assert all(p["energy"] <= res.energy * (1 + res.tolerance) for p in res.near_optimal)


def test_same_seed_same_answer(par4):
    b = {"d": (0.0, 0.65), "theta": (0.0, np.pi)}
    r1 = optimize_placement(par4, FAST, b, {"phi": 0.0, "z": -0.8}, seed=7, popsize=5, maxiter=10)
    r2 = optimize_placement(par4, FAST, b, {"phi": 0.0, "z": -0.8}, seed=7, popsize=5, maxiter=10)
    assert r1.optimum == r2.optimum and r1.energy == r2.energy and r1.evaluations == r2.evaluations


def test_optimum_beats_the_grid(par4):
    """The continuous optimum is no worse than the best cell of a grid over the same bounds,
    with fewer evaluations than the grid (the paper's 50 x 50)."""
    ds = energy_map(par4, FAST, d=np.linspace(0, 0.65, 50), phi=0.0, theta=np.linspace(0, np.pi, 50), z=-0.8)
    res = optimize_placement(par4, FAST, {"d": (0.0, 0.65), "theta": (0.0, np.pi)}, {"phi": 0.0, "z": -0.8})
    assert res.energy <= float(ds.energy.min()) + 1e-9
    assert res.evaluations < ds.attrs["n_points"]


@pytest.mark.parametrize(("name", "space", "objective"), [
    ("par4", "operational", "energy"), ("par4", "joint", "energy"), ("scara", "operational", "energy"),
    ("scara", "joint", "tei"), ("scara", "operational", "tei"),
])  # fmt: skip
def test_a_population_with_free_timing_is_each_candidate_alone(name, space, objective):
    """With T and t1/T free every candidate has its own law, and the population is still one call
    of the compiled pipeline: each candidate's energy (or TEI) is, bit for bit, that of its own
    task evaluated alone.  Unreachable candidates are NaN in both.  480 candidates of 40 samples:
    two blocks on two threads (:func:`taskenergy.parallel.for_blocks`), each with its laws' rows."""
    robot = get_robot(name)
    T, z = (0.15, -0.8) if name == "par4" else (0.8, -0.1)
    task = SegmentTask(L=0.15, law=MotionLaw(kind="trapezoidal", T=T), n_samples=40, space=space)
    rng = np.random.default_rng(3)
    X = np.stack([rng.uniform(0.0, 0.9, 480), rng.uniform(0, np.pi, 480), rng.uniform(0.5, 2.0, 480) * T,
                  rng.uniform(0.05, 0.5, 480)])  # fmt: skip
    ev = Evaluator(robot, task, ["d", "theta", "T", "accel_fraction"], {"phi": 0.3, "z": z}, objective=objective)
    with parallel.using_threads(2):
        together = ev.energy(X)
    alone = []
    for d, theta, T_i, frac in X.T:
        own = task_with_timing(task, T_i, frac)
        where = (np.array([d]), 0.3, theta, z)
        if objective == "tei":
            alone.append(trajectory_energy_index(robot, own, *own.endpoints(*where))[0][0])
        else:
            alone.append(task_energy(robot, own, *where, breakdown=False).drawn(robot.regeneration)[0])
    assert np.array_equal(together, np.array(alone), equal_nan=True)
    finite = together[np.isfinite(together)]
    assert 0 < finite.size < together.size and np.unique(finite).size == finite.size
    X[2, 7] = 0.0  # the candidates' laws are not validated one by one: the population is, whole
    with pytest.raises(InputError, match=r"T: candidates outside \[0.001, 1000.0\] s"):
        ev.energy(X)


def test_bad_bounds_name_the_variable(par4):
    with pytest.raises(InputError, match="bounds.dd"):
        optimize_placement(par4, FAST, {"dd": (0, 1)}, {})
    with pytest.raises(InputError, match="bounds.d"):
        optimize_placement(par4, FAST, {"d": (0.5, 0.1)}, {"phi": 0, "theta": 0, "z": -0.8})
    with pytest.raises(InputError, match="need a bound or a fixed value"):
        optimize_placement(par4, FAST, {"d": (0.0, 0.5)}, {"phi": 0})
    # a scipy traceback, or a conflict one side silently won, until 2026-12-25
    placed = {"d": 0.2, "phi": 0.0, "theta": 0.0, "z": -0.8}
    with pytest.raises(InputError, match="bounds: none"):
        optimize_placement(par4, FAST, {}, placed)
    with pytest.raises(InputError, match="d: both bounded and fixed"):
        optimize_placement(par4, FAST, {"d": (0.0, 0.5)}, placed)
    poly = FAST.model_copy(update={"law": MotionLaw(kind="poly5", T=0.15)})
    with pytest.raises(InputError, match="accel_fraction: only the trapezoidal law .* not 'poly5'"):
        optimize_placement(par4, poly, {"accel_fraction": (0.1, 0.4)}, placed)
    front = dict(T_values=np.array([0.15, 0.3]), free_accel=True)
    for bounds, fixed, field in (({"T": (0.1, 1)}, {}, "bounds.T"), ({}, {"T": 0.2}, "fixed.T"),
                                 ({}, {"accel_fraction": 0.2}, "fixed.accel_fraction")):  # fmt: skip
        with pytest.raises(InputError, match=field):
            pareto_front(par4, FAST, bounds, placed | fixed, **front)
    with pytest.raises(InputError, match="bounds: none"):
        pareto_front(par4, poly, {}, placed, **front)  # poly5: no acceleration fraction to free


def test_one_segment_cycle_is_the_segment(par4):
    """The cycle (-L/2, 0, 0) -> (L/2, 0, 0) placed at (d, phi, theta, z) is Eq. 21's task."""
    task = SegmentTask(L=0.15, law=MotionLaw(T=0.15), n_samples=90)
    cyc = CycleTask(waypoints=[{"x": -0.075}, {"x": 0.075}], segments=[{"law": {"T": 0.15}}], n_samples=90)
    where = (np.array([0.1, 0.4]), np.array([0.3, 1.0]), np.array([0.7, 2.0]), np.array([-0.9, -1.0]))
    a = cycle_energy(par4, cyc, *where).total
    b = run_pipeline(par4, task, *where).energy
    np.testing.assert_allclose(a.E_c, b.E_c, rtol=1e-12)
    np.testing.assert_allclose(a.E_bus_c, b.E_bus_c, rtol=1e-12)


def test_cycle_energy_is_the_sum_of_its_moves(par4):
    """A cycle's energy equals the sum of its rest-to-rest moves and dwells, run separately."""
    cyc = CycleTask.builtin("adept")
    where = (0.2, 0.3, 1.0, -0.95)
    ce = cycle_energy(par4, cyc, *where)
    P = cyc.place(*where)[0]
    total = 0.0
    for k, seg in enumerate(cyc.moves):
        e = run_segment(par4, SegmentTask(law=seg.law, n_samples=cyc.n_samples), P[None, k], P[None, k + 1]).energy
        total += float(e.drawn(par4.regeneration)[0])
    for k, wp in enumerate(cyc.waypoints):
        if wp.dwell:
            hold = SegmentTask(law=MotionLaw(kind="poly3", T=wp.dwell), n_samples=3)
            total += float(run_segment(par4, hold, P[None, k], P[None, k]).energy.drawn(par4.regeneration)[0])
    assert float(ce.total.drawn(par4.regeneration)[0]) == pytest.approx(total, rel=1e-12)
    # a climbing move stores potential energy: its gravity term is m g dz (+ arms)
    up = ce.moves[0].breakdown["gravity"][0]
    assert up > (2 * par4.params.m_C + par4.params.m_p) * par4.params.g * 0.025 * 0.5


def test_dwell_costs_the_holding_power(par4):
    """At rest the drives only hold gravity: the dwell energy is constant power x time."""
    cyc = CycleTask.builtin("adept")
    e1 = cycle_energy(par4, cyc, 0.2, 0.0, 0.0, -0.9).dwells[0]
    e2 = cycle_energy(par4, cyc.scaled(2.0), 0.2, 0.0, 0.0, -0.9).dwells[0]
    assert float(e2.E_c.sum()) == pytest.approx(2 * float(e1.E_c.sum()), rel=1e-12)
    assert float(e1.breakdown["friction"][0]) == 0.0 and float(e1.breakdown["copper"][0]) > 0


@pytest.mark.parametrize(("name", "P"), [("par4", (0.1, 0.2, -0.9)), ("scara", (0.4, 0.1, -0.1)), ("ur5", (0.4, 0.1, 0.3))])
def test_holding_costs_the_same_in_either_space(name, P):
    """At rest a joint-space and an operational-space plan are the same standstill: the holding
    energies agree (hold_energy runs the caller's space so that a first run compiles one kernel)."""
    import taskenergy
    from taskenergy.pipeline import hold_energy

    robot = taskenergy.get_robot(name)
    at = np.array([P])
    op, joint = (hold_energy(robot, at, 0.7, space) for space in ("operational", "joint"))
    assert op.feasible[0] and joint.feasible[0] and float(op.E_c.sum()) > 0
    tiny = 1e-12 * float(op.E_c.sum())  # a joint that holds nothing: round-off of zero
    np.testing.assert_allclose(joint.E_c, op.E_c, rtol=1e-10, atol=tiny)
    np.testing.assert_allclose(joint.E_r, op.E_r, rtol=1e-10, atol=tiny)


ONE_MOVE = '[[waypoints]]\nx = 0.0\n[[waypoints]]\nx = 0.1\n'


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('name = "x"\n[[waypoints]]\nx = 0.0\n[[segments]]\nlaw = { T = 0.1 }\n', "waypoints"),
        (ONE_MOVE.replace("x = 0.1", "x = 0.1\ndwell = -1") + "[[segments]]\nlaw = { T = 0.1 }\n", "dwell"),
        (ONE_MOVE + "[[segments]]\nlaw = { T = -0.1 }\n", "T"),
        (ONE_MOVE.replace("x = 0.1", "x = 0.0") + "[[segments]]\nlaw = { T = 0.1 }\n", "distinct"),
        ("[[waypoints\n", "bad.toml"),
        # a move's time or law was assumed (0.15 s, trapezoidal) until 2026-12-25
        (ONE_MOVE + '[[segments]]\nlaw = { kind = "poly5" }\n', "T: required"),
        (ONE_MOVE + '[[segments]]\nspace = "joint"\n', "law.*required"),
        (ONE_MOVE + '[[segments]]\nlaw = { kind = "poly5", T = 0.1, accel_fraction = 0.2 }\n', "only the trapezoidal"),
    ],
)
def test_bad_cycle_files_name_the_field(tmp_path, text, field):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(InputError, match=field):
        CycleTask.from_toml(bad)


def test_unknown_builtin_cycle():
    with pytest.raises(InputError, match="unknown built-in cycle"):
        CycleTask.builtin("nope")
