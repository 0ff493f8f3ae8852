"""Robot models behind one interface (:class:`~taskenergy.robots.base.RobotModel`)."""

from __future__ import annotations

from typing import Any

from ..errors import InputError
from .base import JointTrajectory, RobotModel
from .par4 import Par4
from .scara import Scara

#: The built-in robot models by name.
ROBOTS: dict[str, type[RobotModel]] = {"par4": Par4, "scara": Scara}


def get_robot(
    name: str, variant: str | None = None, overrides: dict[str, Any] | None = None
) -> RobotModel:
    """A built-in robot by name, optionally a named variant, with parameter overrides."""
    if name not in ROBOTS:
        raise InputError(f"unknown robot {name!r}; allowed: {sorted(ROBOTS)}")
    return ROBOTS[name](variant, overrides)


__all__ = ["ROBOTS", "JointTrajectory", "RobotModel", "get_robot"]
