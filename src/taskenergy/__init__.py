"""taskenergy: where to put a robot task so that the robot spends the least energy.

Robot models (kinematics, dynamics, drives), tasks and motion laws go in;
torques, currents, power, energy, energy maps and their optima come out.
"""

from .robots import ROBOTS, get_robot

__version__ = "0.1.0"
__all__ = ["ROBOTS", "get_robot", "__version__"]
