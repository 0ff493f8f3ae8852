"""Rest-to-rest motion laws: normalised path coordinate s(t) in [0, 1].

A law gives s, ds/dt and d2s/dt2 on a time grid; a task turns them into a
path (a straight line in operational space here).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any, ClassVar, Literal, NamedTuple

import numpy as np
from pydantic import Field, model_validator

from .errors import InputError, ValidatedModel


class Samples(NamedTuple):
    """A sampled motion law: times t [s], s [-], ds/dt [1/s], d2s/dt2 [1/s^2]
    and trapezoidal quadrature weights w [s], each of shape (n,)."""

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    w: np.ndarray


#: Shortest and longest execution time of a move [s].  Below a millisecond no robot moves (the
#: accelerations L/T^2 of a 0.1 m move pass 10^5 m/s^2) and the law's samples overflow for tiny T.
T_MIN, T_MAX = 1e-3, 1e3

#: Shortest acceleration or deceleration phase of a trapezoidal law, as a fraction of T.  A phase
#: shorter than 1e-12 T is taken for a rounding remnant and dropped (:meth:`MotionLaw.phases`),
#: which for these phases would start the move at cruise speed, not at rest (accel_fraction
#: 1e-300 drew 6.3 J with a kinetic term of -7.7 J, 2026-12-16).  At 1e-6 the phase's
#: acceleration is ~3e5 times that of the papers' law (accel_fraction 1/3).
MIN_FRACTION = 1e-6

#: The fields of a :class:`MotionLaw` that set its timing (the profiles' arguments besides its kind).
TIMING_FIELDS = ("T", "accel_fraction", "decel_fraction")


def check_phases(kind: str, given: Sequence[str]) -> None:
    """Raise ``InputError`` naming the first of ``given`` (the acceleration or deceleration
    fractions a user gave, by the names they were given under) unless the law ``kind`` has
    acceleration phases: only the trapezoidal law does, and a poly law would ignore them."""
    if given and kind != "trapezoidal":
        raise InputError(f"{given[0]}: only the trapezoidal law has acceleration phases, not {kind!r}")


class MotionLaw(ValidatedModel):
    """A rest-to-rest time law.

    Attributes
    ----------
    kind : "trapezoidal" — trapezoidal speed profile (Par4 paper, Section 4);
        "poly3", "poly5" — cubic and quintic rest-to-rest polynomials (SCARA
        paper, Section 4.1).
    T : total time [s], > 0.
    accel_fraction : t1 / T, the acceleration time as a fraction of T, in
        [:data:`MIN_FRACTION`, 1) (trapezoidal law only).
    decel_fraction : t3 / T, the deceleration time as a fraction of T, in [:data:`MIN_FRACTION`, 1);
        t1 + t3 <= T (trapezoidal law only).
    """

    input_name: ClassVar[str] = "motion"

    kind: Literal["trapezoidal", "poly3", "poly5"] = "trapezoidal"
    T: float = Field(0.150, ge=T_MIN, le=T_MAX, description="execution time [s]")
    accel_fraction: float = Field(1 / 3, ge=MIN_FRACTION, lt=1, description="t1/T")
    decel_fraction: float = Field(1 / 3, ge=MIN_FRACTION, lt=1, description="t3/T")

    @model_validator(mode="after")
    def _phases_fit(self) -> MotionLaw:
        if self.accel_fraction + self.decel_fraction > 1 + 1e-12:
            raise ValueError(
                f"accel_fraction + decel_fraction = "
                f"{self.accel_fraction + self.decel_fraction:.4g} must be <= 1 (t1 + t3 <= T)"
            )
        return self


    def phases(self) -> list[tuple[float, float]]:
        """Intervals [s] inside which the acceleration is smooth (it may jump between them)."""
        if self.kind != "trapezoidal":
            return [(0.0, self.T)]
        t1, t2 = self.accel_fraction * self.T, (1.0 - self.decel_fraction) * self.T
        edges = [0.0, t1, t2, self.T]
        return [(a, b) for a, b in zip(edges[:-1], edges[1:]) if b - a > 1e-12 * self.T]

    def sample(self, n_samples: int) -> Samples:
        """Time samples of the law with quadrature weights for the integrals of Eq. 20.

        Each phase of :meth:`phases` gets its own uniform grid (at least 2
        nodes, about in proportion to its duration); a node on a phase
        boundary appears twice, once with each one-sided acceleration, so the
        trapezoidal rule integrates every phase separately and stays second
        order although the acceleration jumps.  Fresh arrays, copies of the
        ones kept for the law and count (:func:`_kept`): a refinement pass asks
        again for the counts of the pass before.
        """
        return Samples(*(a.copy() for a in _kept(self, "_sample", n_samples)))

    def _sample(self, n_samples: int) -> Samples:
        return Samples(*(a[0] for a in sample_laws((self,), n_samples)))

    def min_samples(self) -> int:
        """The fewest samples :meth:`sample` takes: 3 per phase (:meth:`_counts`)."""
        return 3 * len(self.phases())

    def _counts(self, n_samples: int) -> list[int]:
        """Nodes per phase (of :meth:`phases`) of :meth:`sample`: about in proportion to the duration,
        at least 3 (two steps: a short phase then has an even number of steps without a count of
        about 2.5 / fraction samples, which :meth:`embedded_samples` would otherwise climb to)."""
        # Python's round(), like numpy's, rounds half to even; in plain Python, 1-3 phases take a
        # tenth of numpy's time (32 us, 2026-12-17)
        counts = [max(3, round(n_samples * (b - a) / self.T)) for a, b in self.phases()]
        counts[counts.index(max(counts))] += n_samples - sum(counts)
        if n_samples < 3 * len(counts):
            raise InputError(f"task.n_samples = {n_samples}: need at least {3 * len(counts)} for this law")
        while min(counts) < 3:  # the largest phase gave up more than it had above 3: the others give the rest
            counts[counts.index(min(counts))] += 1
            counts[counts.index(max(counts))] -= 1
        return counts

    def embedded_samples(self, n_samples: int) -> int:
        """The fewest samples >= ``n_samples`` whose every phase has an even number of steps, so
        that every other node of :meth:`sample` is a grid of twice the step (:meth:`coarse_weights`)."""
        return _kept(self, "_embedded_samples", n_samples)

    def _embedded_samples(self, n_samples: int) -> int:
        n = max(n_samples, self.min_samples())
        while any(m % 2 == 0 for m in self._counts(n)):
            n += 1
        return n

    def coarse_weights(self, n_samples: int) -> np.ndarray:
        """Trapezoidal weights [s], shape (n_samples,), of every other node of :meth:`sample`'s
        grid, phase by phase (zero on the nodes left out): the same integrals with twice the step,
        for the error estimate of :mod:`taskenergy.sampling`.  Needs :meth:`embedded_samples`."""
        return _kept(self, "_coarse_weights", n_samples).copy()

    def _coarse_weights(self, n_samples: int) -> np.ndarray:
        parts = []
        for (a, b), m in zip(self.phases(), self._counts(n_samples)):
            if m % 2 == 0:
                raise ValueError(f"n_samples = {n_samples}: a phase has an odd number of steps; see embedded_samples")
            w = np.zeros(m)
            w[::2] = _trapezoid_weights(np.linspace(a, b, m)[::2])
            parts.append(w)
        return np.concatenate(parts)

    def time_grid(self, n_samples: int) -> np.ndarray:
        """Time samples [s], shape (n_samples,), from 0 to T (see :meth:`sample`)."""
        return self.sample(n_samples).t

    def profile(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s [-], ds/dt [1/s], d2s/dt2 [1/s^2] at times ``t`` (n,)."""
        return _profiles(self.kind, t, {name: getattr(self, name) for name in TIMING_FIELDS})


@functools.lru_cache(maxsize=64)
def _kept(law: MotionLaw, method: str, n_samples: int) -> Any:
    """``law.method(n_samples)``, computed once per law, method and count: 20-290 us of numpy
    each (2026-12-16), paid again by every pass of a refinement (:mod:`taskenergy.sampling`).
    The callers hand out copies, so that no caller can change what another one gets."""
    return getattr(law, method)(n_samples)


def sample_laws(laws: Sequence[MotionLaw], n_samples: int) -> Samples:
    """:meth:`MotionLaw.sample` of several laws of one kind at once: arrays of shape (n_laws, n_samples).

    For a population of candidates, each with its own timing (:mod:`taskenergy.optimize`): one
    numpy pass over all of them, where a law at a time cost ~270 us of Python (2026-12-17).  Row i
    is ``laws[i].sample(n_samples)``, bit for bit: each phase's grid is numpy's ``linspace``
    (j x step + start, the end point exact), and the profile sees the same numbers.
    """
    if len({law.kind for law in laws}) != 1:
        raise ValueError(f"sample_laws: one kind of law at a time, got {sorted({law.kind for law in laws})}")
    # the phases' grids end to end and the profile evaluated once, over them and their nodes moved
    # inside each phase: a trapezoidal law's three phases took 540 us in six calls (2026-12-17); a
    # node shared by two phases adds 0 to the weights
    phases = [p for law in laws for p in law.phases()]
    counts = [m for law in laws for m in law._counts(n_samples)]
    first = np.cumsum([0] + counts[:-1])
    # per node: its phase's start, end, step and first node, in one repeat
    start, end, step, offset = np.repeat(
        [(a, b, (b - a) / (m - 1), k) for (a, b), m, k in zip(phases, counts, first)], counts, axis=0).T
    t = (np.arange(first[-1] + counts[-1], dtype=float) - offset) * step + start
    last = first + np.array(counts) - 1
    t[last] = end[last]
    eps = 1e-9 * (end - start)
    inside = np.clip(t, start + eps, end - eps)  # for the one-sided acceleration of each phase
    shape = (len(laws), n_samples)
    t, inside = t.reshape(shape), inside.reshape(shape)
    per_law = {name: np.array([getattr(law, name) for law in laws])[:, None] for name in TIMING_FIELDS}
    pos, vel, acc = _profiles(laws[0].kind, np.stack((t, inside)), per_law)
    return Samples(t, pos[0], vel[0], acc[1], _trapezoid_weights(t))


def _profiles(kind: str, t: np.ndarray, law: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The profile of the law ``kind`` at times t [s], with the timing ``law`` (:data:`TIMING_FIELDS`:
    floats, or arrays broadcastable to t): s [-], ds/dt [1/s], d2s/dt2 [1/s^2]."""
    if kind == "poly3":
        return cubic_profile(t, law["T"])
    if kind == "poly5":
        return quintic_profile(t, law["T"])
    T = law["T"]
    return trapezoidal_profile(t, T, law["accel_fraction"] * T, law["decel_fraction"] * T)


def _trapezoid_weights(t: np.ndarray) -> np.ndarray:
    """Weights [s] of the trapezoidal rule on the nodes t (..., m) [s], along the last axis."""
    half = np.diff(t) / 2
    w = np.zeros(t.shape)
    w[..., :-1] += half
    w[..., 1:] += half
    return w


def trapezoidal_profile(
    t: np.ndarray, T: float, t1: float, t3: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Trapezoidal speed law (Par4 paper, Section 4), normalised to s(0)=0, s(T)=1.

    Constant acceleration for ``t1``, cruise, constant deceleration for ``t3``;
    the cruise speed is ``1 / (T - (t1 + t3) / 2)``.  At an inner phase
    boundary the acceleration takes the value of the phase that starts there;
    at t = 0 and t = T that of the first and last phase (one-sided limits, so
    the trapezoidal rule of Eq. 20 sees the move, not the rest around it).

    Parameters
    ----------
    t : array, shape (n,) [s]; T, t1, t3 : [s], t1 + t3 <= T.

    Returns
    -------
    s, sd, sdd : arrays, shape (n,) [-, 1/s, 1/s^2].
    """
    t = np.clip(np.asarray(t, dtype=float), 0.0, T)
    v = 1.0 / (T - 0.5 * (t1 + t3))
    a1, a3 = v / t1, v / t3
    t2 = T - t3
    acc = t < t1
    dec = t >= t2
    cruise = ~(acc | dec)
    s = np.where(acc, 0.5 * a1 * t**2, 0.0)
    s = np.where(cruise, 0.5 * a1 * t1**2 + v * (t - t1), s)
    s = np.where(dec, 1.0 - 0.5 * a3 * (T - t) ** 2, s)
    sd = np.where(acc, a1 * t, np.where(dec, a3 * (T - t), v))
    sdd = np.where(acc, a1, np.where(dec, -a3, 0.0))
    return s, sd, sdd


def cubic_profile(t: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest cubic law s = 3 tau^2 - 2 tau^3, tau = t/T (SCARA paper, "poly3").

    t : (n,) [s]; returns s, ds/dt, d2s/dt2, each (n,) [-, 1/s, 1/s^2].
    """
    u = np.clip(np.asarray(t, dtype=float) / T, 0.0, 1.0)
    return 3 * u**2 - 2 * u**3, (6 * u - 6 * u**2) / T, (6 - 12 * u) / T**2


def quintic_profile(t: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest quintic law s = 10 tau^3 - 15 tau^4 + 6 tau^5 (SCARA paper, "poly5").

    Zero speed and acceleration at both ends.  t : (n,) [s]; returns s,
    ds/dt, d2s/dt2, each (n,) [-, 1/s, 1/s^2].
    """
    u = np.clip(np.asarray(t, dtype=float) / T, 0.0, 1.0)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    return s, (30 * u**2 - 60 * u**3 + 30 * u**4) / T, (60 * u - 180 * u**2 + 120 * u**3) / T**2
