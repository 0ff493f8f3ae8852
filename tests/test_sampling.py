"""Time sampling chosen by accuracy: the refinement meets its tolerance against
converged references, and spends samples only where a placement needs them."""

from __future__ import annotations

import numpy as np
import pytest

from taskenergy.cases import cases_for
from taskenergy.energy import BREAKDOWN_TERMS
from taskenergy.errors import InputError
from taskenergy.motion import MotionLaw
from taskenergy.pipeline import run_segment
from taskenergy.robots import get_robot
from taskenergy.sampling import MERGE_SAMPLES, MIN_SAMPLES, refine, schedule, start_samples
from taskenergy.sweep import energy_map, simulate
from taskenergy.tasks import SegmentTask


def _trapezoid(f, m: int) -> float:
    t = np.linspace(0.0, 1.0, m)
    y = f(t)
    return float(np.sum((y[1:] + y[:-1]) / 2 * np.diff(t)))


def test_refinement_meets_rtol_on_known_integrals():
    """Integrals of exp(a t) on [0, 1] (exact (e^a - 1)/a): every placement ends within
    rtol of the exact value, and the steeper integrands get more samples."""
    a = np.array([0.5, 2.0, 8.0, 30.0])
    exact = (np.exp(a) - 1) / a
    kept = np.zeros_like(a)

    def evaluate(m, idx):
        m += 1 - m % 2  # odd: every other node is the grid of twice the step
        e = np.array([_trapezoid(lambda t, k=k: np.exp(k * t), m) for k in a[idx]])
        e2 = np.array([_trapezoid(lambda t, k=k: np.exp(k * t), (m + 1) // 2) for k in a[idx]])
        return np.stack([e2 - e]), np.abs(e), e, m

    def keep(idx, e):
        kept[idx] = e

    rtol = 1e-5
    passes = np.zeros(a.size, dtype=int)
    counting = lambda m, idx: (np.add.at(passes, idx, 1), evaluate(m, idx))[1]  # noqa: E731
    ref = refine(a.size, rtol, counting, keep)
    assert np.all(np.abs(kept - exact) / exact <= rtol)
    # the error falls as h^2, so the first estimate predicts the count: exp(30 t) needs 8x the
    # start's samples (three doublings), reached in one more pass, not three
    assert ref.n_samples[-1] >= 8 * ref.n_samples[0] and passes.max() <= 2
    assert np.all(np.diff(ref.n_samples) >= 0) and ref.n_samples[-1] > ref.n_samples[0]
    assert ref.n_samples[0] >= start_samples(rtol) and np.all(ref.error_estimate <= rtol)


def test_a_small_group_joins_the_next_larger_count():
    """Placements predicted to need k doublings of 100 samples run at 100 * 2^k, but a group whose
    extra samples at the next larger count stay below MERGE_SAMPLES runs with that count."""
    pending: dict[int, np.ndarray] = {}
    k = np.array([1] * 1000 + [2] * 5 + [3] * 3)
    schedule(pending, 100, k, np.arange(k.size))
    assert 5 * (800 - 400) < MERGE_SAMPLES < 1000 * (800 - 200)
    assert sorted(pending) == [200, 800]
    assert np.array_equal(np.sort(pending[800]), np.arange(1000, 1008)) and pending[200].size == 1000
    schedule(pending, 200, np.array([1]), np.array([7]))  # 400 asked, 800 pending: it joins that
    assert sorted(pending) == [200, 800] and 7 in pending[800]


def test_par4_map_meets_rtol_against_a_10000_sample_reference():
    """Every energy the map reports (the totals, each motor's E_c, the breakdown terms) is within
    rtol of the energy scale of a 10,000-sample reference, and the estimate is not below the error."""
    robot = get_robot("par4")
    case = cases_for("par4")["1"]
    grid = case.grid(8)
    reference = energy_map(robot, case.task(10_000, None, None), **grid, breakdown=True)
    ds = energy_map(robot, case.task(None, None, None), **grid, rtol=1e-3, breakdown=True)
    scale = np.maximum(np.abs(reference.energy), np.abs(reference.E_c))
    names = ["energy", "E_c", "E_e", "E_r", "E_c_motor", *(v for v in ds.data_vars if v.startswith("breakdown_"))]
    assert len(names) == 5 + 8
    errors = {v: np.abs(ds[v] - reference[v]) / scale for v in names}
    for name, err in errors.items():
        assert float(err.max()) <= 1e-3, name
    assert bool((ds.feasible == reference.feasible).all())
    # the estimate is honest: never below the true error, and not wildly above it
    true = np.max([(err.max("motor") if "motor" in err.dims else err).values for err in errors.values()], axis=0)
    estimate = ds.error_estimate.values
    assert np.all(estimate[np.isfinite(true)] >= true[np.isfinite(true)])
    assert np.nanmedian(estimate / true) < 20
    assert ds.attrs["rtol"] == 1e-3 and ds.attrs["error_estimate"] <= 1e-3
    assert int(ds.n_samples.max()) == ds.attrs["n_samples"] and int(ds.n_samples.min()) >= MIN_SAMPLES


def test_a_trajectory_chooses_its_samples():
    robot = get_robot("scara")
    task = cases_for("scara")["poly3-joint"].task(None, None, None)
    where = {"d": 0.45, "phi": 0.0, "theta": 1.0, "z": -0.1}
    fine = simulate(robot, task.model_copy(update={"n_samples": 20_000}), **where)
    one = simulate(robot, task, **where, rtol=1e-4)
    assert one.n_samples == one.t.size and one.error_estimate <= 1e-4
    assert abs(one.energy - fine.energy) <= 1e-4 * abs(fine.energy)


def test_bad_rtol_is_named():
    robot = get_robot("scara")
    case = cases_for("scara")["poly3-joint"]
    with pytest.raises(InputError, match="rtol"):
        energy_map(robot, case.task(None, None, None), **case.grid(3), rtol=0.0)


@pytest.mark.parametrize(
    "name, space, A, B",
    [
        ("scara", "operational", [[0.35, 0.1, -0.1], [0.3, -0.2, -0.1]], [[0.45, 0.25, -0.1], [0.1, 0.35, -0.1]]),
        ("scara", "joint", [[0.35, 0.1, -0.1]], [[0.45, 0.25, -0.1]]),
        ("par4", "operational", [[0.1, 0.05, -0.9]], [[0.2, -0.05, -0.9]]),
    ],
)
def test_twice_the_step_is_every_other_node(name, space, A, B):
    """E_2h of every reported energy (the totals, each motor's E_c, the breakdown terms), which
    the estimate compares with E_h, is the trapezoidal integral on every other node: the energies
    of a run with half the samples, within 1e-6 of the energy scale (the end samples' one-sided
    limits extrapolate from nearer neighbours), against 1e-4 between the two steps."""
    robot = get_robot(name)
    mode = robot.regeneration
    law = MotionLaw(kind="poly3", T=0.8)
    m = law.embedded_samples(101)
    A, B = np.array(A), np.array(B)
    fine = run_segment(robot, SegmentTask(law=law, n_samples=m, space=space), A, B, coarse=True).energy
    half = run_segment(robot, SegmentTask(law=law, n_samples=(m + 1) // 2, space=space), A, B).energy
    rows = fine.reported(mode)
    assert rows.shape[0] == 4 + robot.n_joints + len(BREAKDOWN_TERMS)
    assert np.array_equal(rows[4:4 + robot.n_joints], fine.E_c.T)
    scale = np.maximum(np.abs(rows[0]), np.abs(rows[1]))
    twice, other = fine.with_twice_the_step().reported(mode), half.reported(mode)
    assert np.max(np.abs(twice - other) / scale) < 1e-6
    assert np.max(np.abs(rows - other) / scale) > 1e-5


def test_the_estimate_bounds_every_reported_energy():
    """A placement's error estimate is the largest |E_2h - E_h| / scale over every energy the map
    reports: each motor's E_c and each breakdown term too, which at some placements change more
    between the two steps than the totals do."""
    robot = get_robot("scara")
    task = SegmentTask(L=0.28, law=MotionLaw(kind="poly3", T=0.8))
    grid = dict(d=np.linspace(0.1, 0.7, 8), phi=0.0, theta=np.linspace(0, np.pi, 8), z=-0.1)
    ds = energy_map(robot, task, **grid, rtol=1e-3, breakdown=True).stack(p=("d", "theta"))
    ok = np.isfinite(ds.error_estimate.values)
    assert ok.sum() > 20
    totals, parts, estimate = [], [], []
    for m in np.unique(ds.n_samples.values[ok]):
        at = ds.isel(p=np.flatnonzero(ok & (ds.n_samples.values == m)))
        A, B = task.endpoints(at.d.values, at.phi.values, at.theta.values, at.z.values)
        e = run_segment(robot, task.model_copy(update={"n_samples": int(m)}), A, B, coarse=True).energy
        h2, mode = e.with_twice_the_step(), robot.regeneration
        scale = np.maximum(np.abs(e.drawn(mode)), np.abs(e.E_c.sum(axis=1)))
        totals.append(np.max(np.abs(h2.reported(mode)[:4] - e.reported(mode)[:4]), axis=0) / scale)
        terms = e.breakdown_of(mode).items()
        changes = [np.abs(h2.E_c - e.E_c).T, *(np.abs(h2.breakdown_of(mode)[k] - v)[None] for k, v in terms)]
        parts.append(np.max(np.vstack(changes), axis=0) / scale)
        estimate.append(at.error_estimate.values)
    totals, parts, estimate = (np.concatenate(x) for x in (totals, parts, estimate))
    assert np.all(estimate >= np.maximum(totals, parts) * (1 - 1e-9))
    assert np.any(parts > totals * 1.5)
