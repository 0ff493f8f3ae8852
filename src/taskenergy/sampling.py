"""Time sampling chosen by accuracy: per placement, the fewest samples whose energies meet a tolerance.

The energies of Eq. 20 are integrals in time, computed by the trapezoidal
rule on phase-wise uniform grids (:meth:`taskenergy.motion.MotionLaw.sample`),
whose error falls as h^2 (the rest end points enter with their one-sided
limits, see :mod:`taskenergy.pipeline`).  The same kernel pass also
integrates with every other node, twice the step
(:meth:`~taskenergy.motion.MotionLaw.coarse_weights`): E_2h - E_h = 3 e_h
(Richardson), an estimate that costs no extra dynamics.  The kinks where a
motor's power changes sign inside a step make the constant of h^2 differ
between the two grids, so the estimate kept is |E_2h - E_h| itself, three
times the asymptotic one, and a placement is done when it is at most
``rtol`` for every energy it reports (the totals: drawn energy, E_c, E_e, E_r;
E_c of each motor; the breakdown terms when asked for:
:meth:`~taskenergy.energy.EnergyArrays.reported`), relative to the
placement's energy.  The first pass uses
:func:`start_samples`, the count that meets rtol on typical moves of the
papers' robots.  A placement that does not meet it is recomputed with the
count its estimate predicts (the error falls as h^2: sqrt(estimate / rtol)
times the samples, rounded up to a power-of-two multiple, at least twice), and
so on, up to :data:`MAX_SAMPLES` (paths close to a singularity, where the joint
speeds spike in a short time).  Placements predicted to need the same count
share one pass; a group too small to repay a pass of its own
(:data:`MERGE_SAMPLES`) joins the next larger count.  A placement keeps its
finest result.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError

#: Fewest samples of the first pass, and the most a task may have.
MIN_SAMPLES = 33
MAX_SAMPLES = 65_536

#: Extra placement-samples below which a group of placements is computed with the next larger
#: group's count rather than in a pass of its own: a pass pays ~0.12 ms of Python (end points,
#: buffers, bookkeeping; 116 us for 8 SCARA placements, 2026-12-16), about what 2^14 SCARA
#: placement-samples take.
MERGE_SAMPLES = 2**14

#: Trapezoidal error constant of the first pass: it assumes a relative error ERROR_CONSTANT / n^2.
#: The papers' maps span 0.4-3 (Par4 Case 1: 2.9e-4 at 100 samples, the largest of the map;
#: SCARA poly3: 1e-5 to 1e-3).  A first pass too fine costs every placement samples, one too
#: coarse costs refinement passes; 2 took the least time over the five maps of
#: benchmarks/bench_speed.py at rtol 1e-3 (against 1.5 and 3; docs/model-notes.md, "Time
#: sampling chosen by accuracy").  The tolerance holds whatever the constant: only the start moves.
ERROR_CONSTANT = 2.0


def start_samples(rtol: float) -> int:
    """Samples of the first pass: the n whose estimate 3 ERROR_CONSTANT / n^2 (three times the
    assumed error) is rtol, within [MIN_SAMPLES, MAX_SAMPLES]."""
    n = math.ceil(math.sqrt(3.0 * ERROR_CONSTANT / rtol))
    return int(min(MAX_SAMPLES, max(MIN_SAMPLES, n)))


@dataclass(frozen=True)
class Refinement:
    """Per placement: the samples of the kept result, shape (n,), and the estimated
    relative error of its energies, shape (n,) (NaN where infeasible); ``start``
    the samples of the first pass."""

    n_samples: np.ndarray
    error_estimate: np.ndarray
    rtol: float
    start: int

    def summary(self) -> dict[str, float | int | str]:
        """Scalar attributes: rtol, the largest estimate, the range of samples, how many
        placements were refined and how many stopped at MAX_SAMPLES short of rtol."""
        err = self.error_estimate[np.isfinite(self.error_estimate)]
        return {
            "rtol": self.rtol,
            "error_estimate": float(err.max()) if err.size else float("nan"),
            "n_samples": int(self.n_samples.max()),
            "n_samples_min": int(self.n_samples.min()),
            "n_samples_start": self.start,
            "n_refined": int((self.n_samples > self.start).sum()),
            "n_unconverged": int((err > self.rtol).sum()),
        }


def check_rtol(rtol: float) -> None:
    """Raise ``InputError`` unless 1e-8 <= rtol <= 0.1."""
    if not (np.isfinite(rtol) and 1e-8 <= rtol <= 0.1):
        raise InputError(f"rtol = {rtol}: must be a finite number in [1e-8, 0.1] (relative)")


def richardson_error(difference: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Estimated relative error |E_2h - E_h| / scale (a bound three times the asymptotic
    Richardson estimate, see the module notes).

    ``difference`` : (k, n) E_2h - E_h [J] of k energies with twice the step and with the step;
    ``scale`` : (n,) [J] the placements' energy scale, max(|energy|, |E_c|) with the step.
    Returns (n,), the largest over the k energies; NaN where any is not finite.
    """
    # reduced along its rows: a transposed (n, k) array reduces along axis 0 in runs of k, 10x
    # the time (0.6 against 0.06 ms for 10,000 x 7, 2026-12-17), so a copy in C order first
    difference = np.ascontiguousarray(difference)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.max(np.abs(difference), axis=0) / scale
    ok = np.all(np.isfinite(difference), axis=0) & np.isfinite(scale)
    return np.where(ok, np.where(scale > 0, err, 0.0), np.nan)


def predicted_doublings(error: np.ndarray, rtol: float) -> np.ndarray:
    """Doublings k >= 1 of the sample count that bring an estimate ``error`` (n,) to ``rtol``:
    the error falls as h^2, so by 4^k; int (n,)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.ceil(0.5 * np.log2(error / rtol))
    return np.clip(np.nan_to_num(k, nan=1.0, posinf=64.0), 1, 64).astype(int)


def schedule(pending: dict[int, np.ndarray], m: int, k: np.ndarray, ids: np.ndarray) -> None:
    """Add placements ``ids`` (n,), predicted to need k (n,) doublings of m samples, to ``pending``
    (sample count -> placements) at m 2^k; a group joins the next larger pending count when the
    samples that adds are fewer than :data:`MERGE_SAMPLES`."""
    for doublings in np.unique(k)[::-1]:
        members, count = ids[k == doublings], m << int(doublings)
        larger = min((c for c in pending if c > count), default=None)
        if larger is not None and members.size * (larger - count) < MERGE_SAMPLES:
            count = larger
        pending[count] = np.concatenate((pending[count], members)) if count in pending else members


def refine(
    n: int,
    rtol: float,
    evaluate: Callable[[int, np.ndarray], tuple[np.ndarray, np.ndarray, Any, int]],
    keep: Callable[[np.ndarray, Any], None],
) -> Refinement:
    """Refine the samples of ``n`` placements until each one's estimate is at most rtol.

    ``evaluate(m, idx)`` computes placements ``idx`` with about ``m`` samples and
    returns, for k energies, their (k, len(idx)) change E_2h - E_h with twice the step, the
    placements' energy scale (len(idx),) (:func:`richardson_error`), a payload and the samples
    it used; ``keep(idx, payload)`` stores a payload as those placements' result (a later call
    overwrites).  A placement's sample count only grows, so the result kept is its finest.
    """
    check_rtol(rtol)
    samples, error = np.zeros(n, dtype=int), np.full(n, np.nan)
    first = start_samples(rtol)
    pending = {first: np.arange(n)}  # sample count asked for -> placements; the smallest runs next
    start = 0
    while pending:
        m = min(pending)
        idx = pending.pop(m)
        difference, scale, payload, used = evaluate(m, idx)
        keep(idx, payload)
        est = richardson_error(difference, scale)
        samples[idx], error[idx] = used, est
        start = start or used
        again = est > rtol  # NaN (infeasible) is not refined
        k = np.minimum(predicted_doublings(est[again], rtol), (MAX_SAMPLES // m).bit_length() - 1)
        schedule(pending, m, k[k > 0], idx[again][k > 0])
    return Refinement(samples, error, rtol, start)
