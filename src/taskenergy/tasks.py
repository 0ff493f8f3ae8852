"""Tasks and their placement in the robot workspace.

A task is a straight rest-to-rest segment of length L followed with a motion
law.  It is placed by (d, phi, theta, z): its midpoint C at distance d from the
base axis, at angle phi from the x axis and at height z; its direction at
angle theta from the segment OC.  The end effector travels from P_A to P_B.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator

from .errors import InputError, ValidatedModel
from .motion import MotionLaw

#: Placement variables, their unit and allowed range.
PLACEMENT_VARIABLES = {
    "d": ("m", 0.0, 1e3),
    "phi": ("rad", -2 * np.pi, 2 * np.pi),
    "theta": ("rad", -2 * np.pi, 2 * np.pi),
    "z": ("m", -1e3, 1e3),
}


class SegmentTask(ValidatedModel):
    """A straight move of length ``L`` [m] timed by ``law``, sampled ``n_samples`` times."""

    input_name: ClassVar[str] = "task"

    L: float = Field(0.150, gt=0, le=1e3, description="path length [m]")
    law: MotionLaw = MotionLaw()
    n_samples: int = Field(150, ge=3, le=100_000, description="time samples per trajectory")
    reverse: bool = Field(False, description="travel from P_B to P_A instead of P_A to P_B")
    space: Literal["operational", "joint"] = Field(
        "operational",
        description="plan the law on the straight line (operational) or between the "
        "inverse kinematics of the end points (joint)",
    )

    @field_validator("n_samples")
    @classmethod
    def _enough_for_the_law(cls, n: int, info: ValidationInfo) -> int:
        law = info.data.get("law")  # validated before: declared above
        if law is not None and n < law.min_samples():
            raise ValueError(f"need at least {law.min_samples()} for a {law.kind} law (3 per phase)")
        return n

    def time_grid(self) -> np.ndarray:
        """Time samples [s], shape (n_samples,)."""
        return self.law.time_grid(self.n_samples)

    def endpoints(self, d, phi, theta, z, trig=None) -> tuple[np.ndarray, np.ndarray]:
        """Start and end points (n, 3) [m] of the task placed at (d, phi, theta, z).

        Eq. 21's P_A -> P_B, or P_B -> P_A when ``reverse``; ``trig`` as for :func:`segment_endpoints`.
        """
        A, B = segment_endpoints(d, phi, theta, z, self.L, trig)
        return (B, A) if self.reverse else (A, B)

    def operational_trajectory(
        self, A: np.ndarray, B: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Straight-line positions, velocities and accelerations from A to B.

        A, B : arrays, shape (n, 3) [m].  Returns p, pd, pdd, each of shape
        (n, n_samples, 3) [m, m/s, m/s^2].
        """
        _, s, sd, sdd, _ = self.law.sample(self.n_samples)
        delta = (B - A)[:, None, :]
        p = A[:, None, :] + s[None, :, None] * delta
        return p, sd[None, :, None] * delta, sdd[None, :, None] * delta


def check_placement(**values: np.ndarray | float) -> None:
    """Raise ``InputError`` naming any placement variable outside its range."""
    for name, value in values.items():
        if name not in PLACEMENT_VARIABLES:
            raise InputError(
                f"unknown placement variable {name!r}; allowed: {list(PLACEMENT_VARIABLES)}"
            )
        unit, lo, hi = PLACEMENT_VARIABLES[name]
        arr = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(arr)) or np.any(arr < lo) or np.any(arr > hi):
            raise InputError(
                f"placement.{name} = {value!r}: must be finite and in [{lo}, {hi}] {unit}"
            )


def placement_trig(phi: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, ...]:
    """The angles' part of Eq. 21 (Par4 paper): cos phi, sin phi, cos(theta + phi), sin(theta + phi),
    arrays broadcast from phi, theta [rad].  A grid of placements evaluates it on its axes
    (:meth:`taskenergy.sweep.Grid.trig_at`): numpy's sin and cos are libm's where the CPU has no
    AVX-512, 15 ns a value."""
    return np.cos(phi), np.sin(phi), np.cos(theta + phi), np.sin(theta + phi)


def segment_endpoints(
    d: np.ndarray, phi: np.ndarray, theta: np.ndarray, z: np.ndarray, L: float,
    trig: tuple[np.ndarray, ...] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points of a placed segment: Par4 paper, Eq. 21.

    P_A = C - r (cos(theta+phi), sin(theta+phi)), P_B = C + r (...), with
    C = d (cos phi, sin phi), r = L/2 and z_A = z_B = z.

    Parameters
    ----------
    d, phi, theta, z : arrays broadcastable to shape (n,) [m, rad, rad, m].
    L : segment length [m].
    trig : :func:`placement_trig` of phi, theta if known (each broadcastable to (n,)), else None.

    Returns
    -------
    A, B : arrays, shape (n, 3) [m].
    """
    d, phi, theta, z = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float)) for v in (d, phi, theta, z)))
    cos_phi, sin_phi, cos_dir, sin_dir = placement_trig(phi, theta) if trig is None else trig
    r = 0.5 * L
    A, B = np.empty(d.shape + (3,)), np.empty(d.shape + (3,))
    for i, (c, u) in enumerate(((d * cos_phi, cos_dir), (d * sin_phi, sin_dir))):
        A[..., i], B[..., i] = c - r * u, c + r * u  # by column: np.stack of the rows cost twice as much
    A[..., 2], B[..., 2] = z, z
    return A, B
