"""Time sampling chosen by accuracy: per placement, the fewest samples whose energies meet a tolerance.

The energies of Eq. 20 are integrals in time, computed by the trapezoidal
rule on phase-wise uniform grids (:meth:`taskenergy.motion.MotionLaw.sample`),
whose error falls as h^2.  Doubling the samples from m to 2m shrinks it by 4,
so E_m - E_2m = 3 e_2m (Richardson).  The positive part in E_c and E_r puts
kinks into the integrands wherever a motor's power changes sign, which makes
the constant of h^2 jump between grids: measured on the Par4 and SCARA maps,
|E_m - E_2m| / 3 underestimates the true error of E_2m by up to 1.5x, and the
gearbox efficiency and the Coulomb friction switch with the power flow and
the speed sign, which puts jumps into the integrand.  So the estimate kept is
|E_m - E_2m| itself, three times the asymptotic one, and a placement is done
when it is below ``SAFETY * rtol``.  Every placement starts at
:data:`START_SAMPLES` and 2 x START_SAMPLES; those whose estimate, relative to
the placement's energy, exceeds ``rtol`` for any reported total (drawn
energy, E_c, E_e, E_r) are recomputed with twice the samples, and so on, up to
:data:`MAX_SAMPLES`.  A placement keeps its finest result.  So a map pays
about 48 samples per placement plus the refinement of the few placements
that need it (paths that pass close to a singularity, where the joint speeds
spike in a short time).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError

#: Fraction of rtol the estimate must reach (margin for the integrand's jumps).
SAFETY = 0.5

#: First sample count, and the most a task may have.
START_SAMPLES = 16
MAX_SAMPLES = 65_536


@dataclass(frozen=True)
class Refinement:
    """Per placement: the samples of the kept result, shape (n,), and the estimated
    relative error of its energies, shape (n,) (NaN where infeasible)."""

    n_samples: np.ndarray
    error_estimate: np.ndarray
    rtol: float

    def summary(self) -> dict[str, float | int | str]:
        """Scalar attributes: rtol, the largest estimate, the range of samples, how many
        placements were refined and how many stopped at MAX_SAMPLES short of rtol."""
        err = self.error_estimate[np.isfinite(self.error_estimate)]
        return {
            "rtol": self.rtol,
            "error_estimate": float(err.max()) if err.size else float("nan"),
            "n_samples": int(self.n_samples.max()),
            "n_samples_min": int(self.n_samples.min()),
            "n_refined": int((self.n_samples > 2 * START_SAMPLES).sum()),
            "n_unconverged": int((err > SAFETY * self.rtol).sum()),
        }


def check_rtol(rtol: float) -> None:
    """Raise ``InputError`` unless 1e-8 <= rtol <= 0.1."""
    if not (np.isfinite(rtol) and 1e-8 <= rtol <= 0.1):
        raise InputError(f"rtol = {rtol}: must be a finite number in [1e-8, 0.1] (relative)")


def richardson_error(coarse: np.ndarray, fine: np.ndarray) -> np.ndarray:
    """Estimated relative error |E_m - E_2m| / scale of the fine energies (a bound
    three times the asymptotic Richardson estimate, see the module notes).

    ``coarse``, ``fine`` : (k, n) energies [J] at m and 2m samples, row 0 the
    drawn energy and row 1 E_c; the scale is max(|energy|, |E_c|) of ``fine``.
    Returns (n,), the largest over the k energies; NaN where either is not finite.
    """
    scale = np.maximum(np.abs(fine[0]), np.abs(fine[1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.max(np.abs(coarse - fine), axis=0) / scale
    ok = np.all(np.isfinite(coarse) & np.isfinite(fine), axis=0)
    return np.where(ok, np.where(scale > 0, err, 0.0), np.nan)


def refine(
    n: int,
    rtol: float,
    evaluate: Callable[[int, np.ndarray], tuple[np.ndarray, Any]],
    keep: Callable[[np.ndarray, Any], None],
) -> Refinement:
    """Refine the samples of ``n`` placements until each one's estimate is below SAFETY * rtol.

    ``evaluate(m, idx)`` computes placements ``idx`` with ``m`` samples and
    returns their (k, len(idx)) energies and a payload; ``keep(idx, payload)``
    stores a payload as those placements' result (a later call overwrites).
    """
    check_rtol(rtol)
    idx = np.arange(n)
    m = START_SAMPLES
    prev, _ = evaluate(m, idx)
    samples, error = np.full(n, 2 * m), np.full(n, np.nan)
    while True:
        m *= 2
        cur, payload = evaluate(m, idx)
        keep(idx, payload)
        est = richardson_error(prev, cur)
        samples[idx], error[idx] = m, est
        again = est > SAFETY * rtol  # NaN (infeasible) is not refined
        if not again.any() or 2 * m > MAX_SAMPLES:
            return Refinement(samples, error, rtol)
        idx, prev = idx[again], cur[:, again]
