"""Time sampling chosen by accuracy: the refinement meets its tolerance against
converged references, and spends samples only where a placement needs them."""

from __future__ import annotations

import numpy as np
import pytest

from taskenergy.cases import cases_for
from taskenergy.errors import InputError
from taskenergy.robots import get_robot
from taskenergy.sampling import MERGE_SAMPLES, MIN_SAMPLES, refine, schedule, start_samples
from taskenergy.sweep import energy_map, simulate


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
        return np.stack([e, e]), np.stack([e2, e2]), e, m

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
    robot = get_robot("par4")
    case = cases_for("par4")["1"]
    grid = case.grid(8)
    reference = energy_map(robot, case.task(10_000, None, None), **grid)
    ds = energy_map(robot, case.task(None, None, None), **grid, rtol=1e-3)
    scale = np.maximum(np.abs(reference.energy), np.abs(reference.E_c))
    for name in ("energy", "E_c", "E_e", "E_r"):
        assert float(np.nanmax(np.abs(ds[name] - reference[name]) / scale)) <= 1e-3, name
    assert bool((ds.feasible == reference.feasible).all())
    # the estimate is honest: never below the true error, and not wildly above it
    true = np.max([np.abs(ds[v] - reference[v]).values / scale.values for v in ("energy", "E_c", "E_e", "E_r")], axis=0)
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
