"""Placements in parallel give the same numbers, bit for bit, as one thread."""

from __future__ import annotations

import numpy as np
import pytest

from taskenergy import parallel
from taskenergy.cases import cases_for
from taskenergy.optimize import optimize_placement
from taskenergy.robots import get_robot
from taskenergy.sweep import energy_map


@pytest.fixture
def threads(monkeypatch):
    """set_threads, with blocks as small as MIN_BLOCK placements: the maps here are split."""
    monkeypatch.setattr(parallel, "MIN_BLOCK_SAMPLES", 1)
    yield parallel.set_threads
    parallel.set_threads(None)


def _maps(robot_name: str, space: str, tei: bool):
    robot = get_robot(robot_name)
    case = next(iter(cases_for(robot_name).values()))
    task = case.task(20, None, space)
    return energy_map(robot, task, **case.grid(17), tei=tei)


@pytest.mark.parametrize("robot_name, space, tei", [("scara", "operational", True), ("scara", "joint", True),
                                                    ("par4", "operational", False)])  # fmt: skip
def test_maps_are_identical_for_any_thread_count(threads, robot_name, space, tei):
    threads(1)
    one = _maps(robot_name, space, tei)
    threads(2)
    assert parallel.threads() == 2
    two = _maps(robot_name, space, tei)
    assert one.attrs["n_points"] >= 2 * parallel.MIN_BLOCK  # big enough to be split
    for name in one.data_vars:
        np.testing.assert_array_equal(one[name].values, two[name].values, err_msg=name, strict=True)


def test_optimum_is_identical_for_any_thread_count(threads):
    robot = get_robot("scara")
    case = next(iter(cases_for("scara").values()))
    task = case.task(20, None, None)
    bounds = {k: v for k, v in case.values.items() if isinstance(v, tuple)}
    fixed = {k: float(v) for k, v in case.values.items() if not isinstance(v, tuple)}
    results = []
    for n in (1, 2):
        threads(n)
        results.append(optimize_placement(robot, task, bounds, fixed, seed=3, maxiter=15))
    assert results[0].optimum == results[1].optimum and results[0].energy == results[1].energy


def test_bad_thread_count_is_named():
    with pytest.raises(ValueError, match="threads = 0"):
        parallel.set_threads(0)
