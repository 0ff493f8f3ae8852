"""Continuous optimisation of a task's placement (and timing) for least energy.

Both papers stop at grids and name "an optimization routine to compute the
minimum-energy location of a task within the whole robot workspace" as future
work.  :func:`optimize_placement` runs scipy's differential evolution with
``vectorized=True`` (a whole population is one call of the compiled
pipeline), then a bounded Nelder-Mead polish, never returns an infeasible
placement, and reports the set of near-optimal placements it evaluated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .energy import motor_sum
from .errors import InputError
from .indexes import trajectory_energy_index
from .motion import MotionLaw, check_phases
from .provenance import map_attrs
from .cycles import task_energy
from .robots.base import RobotModel
from .tasks import PLACEMENT_VARIABLES, SegmentTask

if TYPE_CHECKING:
    import xarray as xr

#: Timing variables the optimiser may free besides the placement.
TIMING_VARIABLES = {"T": ("s", 1e-3, 1e3), "accel_fraction": ("-", 1e-3, 0.5)}

Measure = Literal["energy", "E_c", "E_e", "E_bus"]

#: Value given to infeasible candidates (far above any energy of these robots).
PENALTY = 1e9


def task_with_timing(task, T: float | None, accel_fraction: float | None):
    """``task`` with its execution time and/or acceleration fraction (t1/T = t3/T) replaced."""
    if T is None and accel_fraction is None:
        return task
    if not isinstance(task, SegmentTask):
        raise InputError("T and accel_fraction can be optimised for single segments only")
    law = task.law.model_dump()
    if T is not None:
        law["T"] = float(T)
    if accel_fraction is not None:
        law["accel_fraction"] = law["decel_fraction"] = float(accel_fraction)
    return task.model_copy(update={"law": MotionLaw(**law)})


@dataclass
class Evaluator:
    """Counts and records every trajectory evaluation of one optimisation."""

    robot: RobotModel
    task: SegmentTask
    names: list[str]
    fixed: dict[str, float]
    measure: Measure = "energy"
    objective: Literal["energy", "tei"] = "energy"
    evaluations: int = 0
    points: list[np.ndarray] = field(default_factory=list)
    values: list[np.ndarray] = field(default_factory=list)

    def _columns(self, X: np.ndarray) -> dict[str, np.ndarray]:
        cols = {name: X[i] for i, name in enumerate(self.names)}
        n = X.shape[1]
        return {k: cols.get(k, np.full(n, self.fixed.get(k, np.nan))) for k in (*PLACEMENT_VARIABLES, *TIMING_VARIABLES)}

    def _task_for(self, T: float, frac: float) -> SegmentTask:
        return task_with_timing(self.task, None if np.isnan(T) else T, None if np.isnan(frac) else frac)

    def _law_for(self, T: float, frac: float) -> MotionLaw:
        """The task's law with a candidate's timing (NaN: the task's own).  Not validated again
        (~30 us a candidate, as long as its share of the compiled call): :func:`check_fixed` and
        :meth:`energy` keep T and t1/T = t3/T inside :data:`TIMING_VARIABLES`, which lie inside
        the law's own ranges (t1/T = t3/T <= 0.5, so t1 + t3 <= T)."""
        update = {} if np.isnan(T) else {"T": float(T)}
        if not np.isnan(frac):
            update |= {"accel_fraction": float(frac), "decel_fraction": float(frac)}
        return self.task.law.model_copy(update=update)

    def energy(self, X: np.ndarray) -> np.ndarray:
        """Objective values (S,) for candidates X (n_vars, S); infeasible -> NaN.

        The whole population is one call of the compiled pipeline; with free timing variables
        each candidate has its own law (:func:`~taskenergy.pipeline.run_segment`'s ``laws``).
        """
        X = np.atleast_2d(X)
        c = self._columns(X)
        where = [c[k] for k in ("d", "phi", "theta", "z")]
        if any(k in self.names for k in TIMING_VARIABLES):
            for k, (unit, lo, hi) in TIMING_VARIABLES.items():  # what the unvalidated laws rely on
                if k in self.names and not np.all((c[k] >= lo) & (c[k] <= hi)):
                    raise InputError(f"{k}: candidates outside [{lo}, {hi}] {unit}")
            task, laws = self.task, [self._law_for(T, frac) for T, frac in zip(c["T"], c["accel_fraction"])]
        else:
            task, laws = self._task_for(c["T"][0], c["accel_fraction"][0]), None
        out = self._evaluate(task, where, laws)
        self.evaluations += X.shape[1]
        self.points.append(X.T.copy())
        self.values.append(out.copy())
        return out

    def _evaluate(self, task: SegmentTask, where: list[np.ndarray], laws: list[MotionLaw] | None) -> np.ndarray:
        if self.objective == "tei":  # a segment's: check_problem refuses the TEI of a cycle
            return trajectory_energy_index(self.robot, task, *task.endpoints(*where), laws=laws)[0]
        return self._measure(task_energy(self.robot, task, *where, breakdown=False, laws=laws))

    def _measure(self, e) -> np.ndarray:
        if self.measure == "energy":
            return e.drawn(self.robot.regeneration)
        if self.measure == "E_bus":
            return e.E_bus_c
        return motor_sum(getattr(e, self.measure))

    def penalised(self, X: np.ndarray) -> np.ndarray:
        v = self.energy(X)
        return np.where(np.isfinite(v), v, PENALTY)

    def history(self) -> tuple[np.ndarray, np.ndarray]:
        """All evaluated points (N, n_vars) and their values (N,)."""
        return np.concatenate(self.points), np.concatenate(self.values)


@dataclass
class OptimumResult:
    """Result of :func:`optimize_placement`.

    optimum : the best feasible values of every placement and timing variable
        (free and fixed) [m, rad, s, -]; energy : its objective [J] (or TEI);
    evaluations : trajectory evaluations used; near_optimal : evaluated
        feasible points within ``tolerance`` of the optimum, best first;
    region : per free variable, the (min, max) over the near-optimal points.
    """

    optimum: dict[str, float]
    energy: float
    measure: str
    objective: str
    evaluations: int
    tolerance: float
    near_optimal: list[dict[str, float]]
    region: dict[str, tuple[float, float]]
    seed: int
    bounds: dict[str, tuple[float, float]]


#: Objectives and measures :func:`optimize_placement` accepts, its default first.
OBJECTIVES = ("energy", "tei")
MEASURES = ("energy", "E_c", "E_e", "E_bus")
#: The default band above the optimum [relative] whose placements count as near-optimal.
TOLERANCE = 0.02
#: The default bounds of a Pareto front's free acceleration fraction t1/T = t3/T.
ACCEL_BOUNDS = (0.05, 0.5)


def check_fixed(fixed: dict[str, float]) -> None:
    """Raise ``InputError`` naming a fixed variable that is unknown, not finite or out of range."""
    allowed = {**PLACEMENT_VARIABLES, **TIMING_VARIABLES}
    for name, value in fixed.items():
        if name not in allowed:
            raise InputError(f"fixed.{name}: unknown variable; allowed: {sorted(allowed)}")
        unit, a, b = allowed[name]
        if not (np.isfinite(value) and a <= value <= b):
            raise InputError(f"fixed.{name} = {value}: need a finite value in [{a}, {b}] {unit}")


def check_bounds(bounds: dict[str, tuple[float, float]]) -> None:
    """Raise ``InputError`` naming a variable whose bounds are unknown or empty."""
    allowed = {**PLACEMENT_VARIABLES, **TIMING_VARIABLES}
    for name, (lo, hi) in bounds.items():
        if name not in allowed:
            raise InputError(f"bounds.{name}: unknown variable; allowed: {sorted(allowed)}")
        unit, a, b = allowed[name]
        if not (np.isfinite(lo) and np.isfinite(hi) and a <= lo < hi <= b):
            raise InputError(f"bounds.{name} = {lo}:{hi}: need {a} <= low < high <= {b} {unit}")


def check_problem(
    task: SegmentTask, bounds: dict[str, tuple[float, float]], fixed: dict[str, float], objective: str = OBJECTIVES[0],
    measure: str = MEASURES[0], tolerance: float = TOLERANCE,
) -> None:
    """Raise ``InputError`` naming what :func:`optimize_placement` cannot search: an unknown
    objective or measure, a tolerance that is not a finite number > 0, bad bounds or fixed values
    (:func:`check_bounds`, :func:`check_fixed`), no free variable, one both free and fixed, a
    placement variable neither free nor fixed, an acceleration fraction for a law without one, or,
    for a cycle, the TEI or a timing variable (raised inside the search, scipy hid the message)."""
    if objective not in OBJECTIVES:
        raise InputError(f"objective = {objective!r}: allowed {list(OBJECTIVES)}")
    if measure not in MEASURES:
        raise InputError(f"measure = {measure!r}: allowed {list(MEASURES)}")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance = {tolerance}: must be a finite number > 0 (relative)")
    check_bounds(bounds)
    check_fixed(fixed)
    if not bounds:
        raise InputError("bounds: none, so nothing to optimise (every variable is fixed); free at least one")
    both = [k for k in bounds if k in fixed]
    if both:
        raise InputError(f"{both[0]}: both bounded and fixed; a variable is free or fixed, not both")
    missing = [k for k in PLACEMENT_VARIABLES if k not in bounds and k not in fixed]
    if missing:
        raise InputError(f"placement variables {missing} need a bound or a fixed value")
    if isinstance(task, SegmentTask):
        check_phases(task.law.kind, ["accel_fraction"] if "accel_fraction" in {**bounds, **fixed} else [])
    if not isinstance(task, SegmentTask):
        if objective == "tei":
            raise InputError("objective = 'tei': the TEI is defined for single segments, not for cycles")
        timing = [f"{'bounds' if k in bounds else 'fixed'}.{k}" for k in TIMING_VARIABLES if k in bounds or k in fixed]
        if timing:
            raise InputError(f"{timing[0]}: T and accel_fraction are optimised for single segments; "
                             "a cycle's segments and dwells keep their own times")  # fmt: skip


#: Candidates of the grid that :func:`scan_bounds` lays over the bounds.
SCAN_POINTS = 4096


def scan_bounds(ev: Evaluator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The best point (n_vars,) of a regular grid of about :data:`SCAN_POINTS` candidates over the
    box lo..hi (each (n_vars,)), evaluated as one population by ``ev``: where the search found no
    feasible candidate, a small feasible region (a task near the top of Par4's workspace: 5 of
    105 cells of a map) that its random population missed, and the polish starts there.  With
    none feasible either, the grid's first point, and the optimisation reports nothing found."""
    k = max(2, int(SCAN_POINTS ** (1.0 / lo.size)))
    grid = np.meshgrid(*(np.linspace(a, b, k) for a, b in zip(lo, hi)), indexing="ij")
    X = np.stack([g.ravel() for g in grid])
    return X[:, int(np.argmin(ev.penalised(X)))]


def optimize_placement(
    robot: RobotModel,
    task: SegmentTask,
    bounds: dict[str, tuple[float, float]],
    fixed: dict[str, float] | None = None,
    *,
    objective: Literal["energy", "tei"] = "energy",
    measure: Measure = "energy",
    seed: int = 0,
    tolerance: float = TOLERANCE,
    popsize: int = 10,
    maxiter: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> OptimumResult:
    """Minimise the energy of ``task`` over the variables in ``bounds``.

    Parameters
    ----------
    bounds : variable -> (low, high) for the free variables, any of d [m],
        phi [rad], theta [rad], z [m], T [s], accel_fraction (t1/T = t3/T).
    fixed : values of the placement variables that are not free.
    objective : "energy", or "tei" to search on the Trajectory Energy Index
        and then polish on the energy from the TEI optimum.
    measure : which energy: the robot's drawn ``energy`` (its regeneration
        mode), ``E_c``, ``E_e`` or ``E_bus`` (shared DC bus).
    seed : random seed; the same seed gives the same answer.
    tolerance : relative band above the optimum that counts as near-optimal.
    popsize, maxiter : differential-evolution population factor and generations
        (default 30 generations per free variable).
    progress : called as progress(generation, maxiter) after each generation.
    """
    fixed = dict(fixed or {})
    check_problem(task, bounds, fixed, objective, measure, tolerance)
    names = list(bounds)
    generations = maxiter or 30 * len(names)
    done = iter(range(1, generations + 1))

    def generation(intermediate_result: object) -> None:
        if progress is not None:
            progress(next(done, generations), generations)

    lo = np.array([bounds[k][0] for k in names])
    hi = np.array([bounds[k][1] for k in names])
    ev = Evaluator(robot, task, names, fixed, measure, objective)
    from scipy.optimize import differential_evolution, minimize  # here: the other commands need no scipy

    de = differential_evolution(
        ev.penalised, list(zip(lo, hi)), seed=seed, popsize=popsize, maxiter=generations,
        callback=generation, vectorized=True, updating="deferred", polish=False, tol=1e-6, init="latinhypercube",
        strategy="randtobest1bin",
    )  # fmt: skip
    x0 = de.x if de.fun < PENALTY else scan_bounds(ev, lo, hi)  # the search found nothing feasible
    if objective == "tei":
        ev.objective = "energy"
    polish = minimize(
        lambda x: float(ev.penalised(x[:, None])[0]), x0, method="Nelder-Mead",
        bounds=list(zip(lo, hi)), options={"xatol": 1e-5, "fatol": 1e-6, "maxfev": 400},
    )  # fmt: skip
    pts, vals = ev.history()
    if objective == "tei":  # only energy evaluations count for the optimum and its region
        n_tei = pts.shape[0] - polish.nfev
        pts, vals = pts[n_tei:], vals[n_tei:]
    ok = np.isfinite(vals)
    if not ok.any():
        raise InputError("no feasible placement found inside the bounds")
    best = int(np.argmin(np.where(ok, vals, np.inf)))
    e_best = float(vals[best])
    near = np.flatnonzero(ok & (vals <= e_best * (1 + tolerance)))
    near = near[np.argsort(vals[near])]
    full = {**fixed, **dict(zip(names, pts[best]))}
    return OptimumResult(
        optimum={k: float(v) for k, v in full.items()},
        energy=e_best,
        measure=measure,
        objective=objective,
        evaluations=ev.evaluations,
        tolerance=tolerance,
        near_optimal=[{**dict(zip(names, map(float, pts[i]))), "energy": float(vals[i])} for i in near],
        region={k: (float(pts[near, i].min()), float(pts[near, i].max())) for i, k in enumerate(names)},
        seed=seed,
        bounds=dict(bounds),
    )


def front_bounds(
    task: SegmentTask, bounds: dict[str, tuple[float, float]], fixed: dict[str, float], T_values: np.ndarray,
    free_accel: bool, accel_bounds: tuple[float, float], **kwargs: Any,
) -> dict[str, tuple[float, float]]:
    """The bounds of each optimisation of :func:`pareto_front` (``bounds``, with ``accel_bounds``
    for t1/T when ``free_accel`` and the law is trapezoidal), after refusing with ``InputError``
    what the front cannot be: execution times T_values [s] empty or outside :data:`TIMING_VARIABLES`,
    T bounded or fixed (the front sets it), t1/T both free and bounded or fixed, or a problem
    :func:`check_problem` refuses (``kwargs`` those of :func:`optimize_placement`)."""
    lo, hi = TIMING_VARIABLES["T"][1:]
    if T_values.size == 0 or not np.all(np.isfinite(T_values) & (T_values >= lo) & (T_values <= hi)):
        raise InputError(f"execution times {T_values.tolist()}: need at least one, each finite in [{lo}, {hi}] s")
    given = {**bounds, **fixed}
    if "T" in given:
        raise InputError(f"{'bounds' if 'T' in bounds else 'fixed'}.T: the front sets T itself, one optimisation per "
                         "execution time; leave T out")  # fmt: skip
    free = free_accel and task.law.kind == "trapezoidal"
    if free and "accel_fraction" in given:
        raise InputError(f"{'bounds' if 'accel_fraction' in bounds else 'fixed'}.accel_fraction: free_accel "
                         "optimises it over accel_bounds; turn free_accel off to bound or fix it")  # fmt: skip
    b = {**bounds, "accel_fraction": accel_bounds} if free else dict(bounds)
    check_problem(task, b, fixed, **{k: kwargs[k] for k in ("objective", "measure", "tolerance") if k in kwargs})
    return b


def pareto_front(
    robot: RobotModel,
    task: SegmentTask,
    bounds: dict[str, tuple[float, float]],
    fixed: dict[str, float] | None,
    T_values: np.ndarray,
    *,
    free_accel: bool = True,
    accel_bounds: tuple[float, float] = ACCEL_BOUNDS,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
    **kwargs: object,
) -> xr.Dataset:
    """Minimum energy against execution time: one placement optimisation per T.

    With ``free_accel`` the acceleration fraction t1/T = t3/T (trapezoidal law)
    is optimised too; the paper's t1 = t3 = T/3 is optimal only for constant
    inertia.  Returns a Dataset over ``T`` [s] with the minimum ``energy`` [J],
    the optimal placement and ``accel_fraction``, and the evaluations used.
    ``progress(k, n)`` is called after the k-th of n execution times.  A law without acceleration
    phases (poly3, poly5) has no ``accel_fraction`` in the result.
    """
    T_values = np.asarray(T_values, dtype=float)
    b = front_bounds(task, bounds, fixed or {}, T_values, free_accel, accel_bounds, **kwargs)
    trapezoidal = task.law.kind == "trapezoidal"
    rows = []
    for k, T in enumerate(T_values):
        law = task.law.model_copy(update={"T": float(T)})
        res = optimize_placement(robot, task.model_copy(update={"law": law}), b, fixed, seed=seed, **kwargs)
        frac = {"accel_fraction": res.optimum.get("accel_fraction", law.accel_fraction)} if trapezoidal else {}
        rows.append({**res.optimum, **frac, "energy": res.energy, "evaluations": res.evaluations})
        if progress:
            progress(k + 1, T_values.size)
    keys = [k for k in (*PLACEMENT_VARIABLES, "accel_fraction") if k in rows[0]]
    units = {**{k: v[0] for k, v in PLACEMENT_VARIABLES.items()}, "accel_fraction": "-"}
    data = {k: ("T", np.array([r[k] for r in rows]), {"units": units[k]}) for k in keys}
    data["energy"] = ("T", np.array([r["energy"] for r in rows]), {"units": "J", "long_name": "minimum energy"})
    data["evaluations"] = ("T", np.array([r["evaluations"] for r in rows]))
    import xarray as xr

    return xr.Dataset(data, coords={"T": ("T", np.asarray(T_values, float), {"units": "s"})},
                      attrs=map_attrs(robot, task) | {"free_accel": int(free_accel and trapezoidal), "seed": seed})  # fmt: skip
