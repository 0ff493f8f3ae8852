"""Shared fixtures: robots are built once per session (the numba kernels are
compiled on first use and cached, so reusing robots keeps the suite fast)."""

from __future__ import annotations

import numpy as np
import pytest

import taskenergy
from taskenergy.motion import MotionLaw
from taskenergy.tasks import SegmentTask


@pytest.fixture(scope="session")
def par4():
    """The physically consistent default Par4 model."""
    return taskenergy.get_robot("par4")


@pytest.fixture(scope="session")
def robot_factory():
    """robot_factory(name) -> make(variant=None, **overrides): robots built once per session."""
    cache = {}

    def factory(robot_name):
        def make(name=None, **overrides):
            key = (robot_name, name, tuple(sorted(overrides.items())))
            if key not in cache:
                cache[key] = taskenergy.get_robot(robot_name, name, overrides or None)
            return cache[key]

        return make

    return factory


@pytest.fixture(scope="session")
def variant(robot_factory):
    """Factory of (cached) Par4 robots with overrides: variant(arm_gravity="printed")."""
    return robot_factory("par4")


@pytest.fixture(scope="session")
def law():
    """The paper's motion law: trapezoidal speed, T = 0.15 s, t1 = t3 = T/3."""
    return MotionLaw(T=0.15, accel_fraction=1 / 3, decel_fraction=1 / 3)


@pytest.fixture(scope="session")
def task(law):
    """The paper's task: L = 0.15 m, 150 samples."""
    return SegmentTask(L=0.15, law=law, n_samples=150)


@pytest.fixture(scope="session")
def workspace_points():
    """Random points well inside the workspace: x, y in a disc of radius 0.5 m,
    z in [-1.1, -0.75] m (reachable: checked by the kinematics tests)."""
    rng = np.random.default_rng(20200601)
    n = 1500
    rad = 0.5 * np.sqrt(rng.random(n))
    ang = 2 * np.pi * rng.random(n)
    return np.stack([rad * np.cos(ang), rad * np.sin(ang), rng.uniform(-1.1, -0.75, n)], -1)


#: Start and end points of rest-to-rest moves, several with z changing.
MOVES_A = np.array(
    [
        [0.10, 0.05, -0.80],
        [0.30, -0.20, -1.00],
        [0.00, 0.00, -0.90],
        [-0.20, 0.25, -0.85],
        [0.05, -0.30, -1.05],
    ]
)
MOVES_B = np.array(
    [
        [0.20, -0.05, -1.00],  # down and sideways
        [0.20, 0.00, -1.00],  # horizontal
        [0.10, 0.10, -0.90],  # horizontal through the centre region
        [-0.05, 0.20, -1.05],  # down
        [0.00, -0.25, -0.80],  # up
    ]
)


@pytest.fixture(scope="session")
def moves():
    return MOVES_A.copy(), MOVES_B.copy()
