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
    monkeypatch.setattr(parallel, "MIN_BLOCK_SECONDS", 0.0)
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


@pytest.mark.parametrize("n", [100, 1000])  # equal blocks; shrinking blocks
def test_the_caller_takes_blocks_and_every_row_runs_once(threads, n):
    """The calling thread works on blocks too, and the blocks cover the rows exactly once,
    whichever thread ran them; where each can hold MIN_BLOCK rows, the later blocks are smaller."""
    import threading

    threads(2)
    seen, who, sizes = np.zeros(n, dtype=int), [], {}

    def run(rows):
        who.append(threading.current_thread())
        seen[rows] += 1
        sizes[rows.start] = rows.stop - rows.start
        if len(who) == 1:  # hold the first block until another thread has begun one
            for _ in range(2000):
                if len(who) > 1:
                    break
                threading.Event().wait(0.001)

    for _ in range(5):
        who.clear()
        parallel.for_blocks(n, run, samples=1)
        assert threading.current_thread() in who and len(set(who)) == 2
    np.testing.assert_array_equal(seen, 5)
    in_order = [sizes[a] for a in sorted(sizes)]
    assert len(in_order) == 8 and min(in_order) >= parallel.MIN_BLOCK
    if n == 100:  # 100 // 36 < 8: equal blocks
        assert max(in_order) - min(in_order) <= 1
    else:
        assert in_order == sorted(in_order, reverse=True) and in_order[0] > 2 * in_order[-1]


def test_an_error_in_a_block_is_raised_after_the_blocks_begun_end(threads):
    import threading
    import time

    threads(2)
    ended, lock = [], threading.Lock()

    def run(rows):
        if rows.start == 0:
            raise ZeroDivisionError("block 0")
        time.sleep(0.01)
        with lock:
            ended.append(rows.start)

    with pytest.raises(ZeroDivisionError, match="block 0"):
        parallel.for_blocks(100, run, samples=1)
    done = len(ended)
    time.sleep(0.05)
    assert len(ended) == done  # nothing still running, and nothing begun after the error
    assert done <= 1  # only a block begun beside block 0 ran: the rest were not taken


def test_a_costly_kind_of_work_is_split_where_a_cheap_one_is_not(monkeypatch):
    """Blocks are sized by what a sample of the same kind of work last cost: 40 rows of 10 samples
    (400, far below MIN_BLOCK_SAMPLES) run whole the first time, and on both threads once a
    batch of that kind is known to take 0.5 ms (1.25 us a sample, a UR5's is ~1.7 us); at a
    few ns a sample they stay whole.  The same rows are computed either way."""
    import threading
    import time

    monkeypatch.setattr(parallel, "_per_sample", {})
    parallel.set_threads(2)
    try:
        for kind, pause, split in (("costly", 5e-4, True), ("cheap", 0.0, False)):
            for first in (True, False):
                seen, who = np.zeros(40, dtype=int), set()

                def run(rows, pause=pause):
                    who.add(threading.current_thread())
                    seen[rows] += 1
                    time.sleep(pause)

                parallel.for_blocks(40, run, samples=10, kind=kind)
                np.testing.assert_array_equal(seen, 1)
                assert len(who) == (2 if split and not first else 1), (kind, first)
            if not split:
                assert parallel._per_sample["cheap"] < 1e-6
    finally:
        parallel.set_threads(None)
