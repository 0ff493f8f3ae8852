"""Continuous placement optimum against the papers' grids, Pareto fronts and the Adept cycle.

Run: python examples/beyond_the_papers.py   (about a minute on two cores)
Prints, for each robot, the optimiser's energy and evaluations against the
best cell of the paper's grid maps; the optimum over the whole Par4 workspace
with z free; energy against cycle time with the optimal acceleration
fraction; and the Adept-cycle energy at the best and at a poor placement,
move by move.
"""

from __future__ import annotations

import time

import numpy as np

from taskenergy import get_robot
from taskenergy.cases import cases_for
from taskenergy.cycles import CycleTask, cycle_energy
from taskenergy.optimize import optimize_placement, pareto_front
from taskenergy.sweep import energy_map


def grid_vs_optimum(robot_name: str, case_names: list[str], variant: str | None = None) -> None:
    robot = get_robot(robot_name, variant)
    for name in case_names:
        case = cases_for(robot_name)[name]
        task = case.task()
        ds = energy_map(robot, task, **case.grid())
        bounds = {k: v for k, v in case.values.items() if isinstance(v, tuple)}
        fixed = {k: float(v) for k, v in case.values.items() if not isinstance(v, tuple)}
        t0 = time.perf_counter()
        res = optimize_placement(robot, task, bounds, fixed, seed=0)
        wall = time.perf_counter() - t0
        print(f"{robot_name} {name}: grid min {float(ds.energy.min()):.4f} J over {ds.attrs['n_points']} cells; "
              f"optimum {res.energy:.4f} J after {res.evaluations} evaluations in {wall:.1f} s at "
              + ", ".join(f"{k}={v:.4g}" for k, v in res.optimum.items()))  # fmt: skip


def whole_workspace() -> None:
    robot = get_robot("par4")
    task = cases_for("par4")["1"].task()
    b = {"d": (0.0, 0.65), "phi": (0.0, np.pi / 2), "theta": (0.0, np.pi), "z": (-1.23, -0.73)}
    t0 = time.perf_counter()
    res = optimize_placement(robot, task, b, seed=0)
    best = min(float(energy_map(robot, cases_for("par4")[c].task(), **cases_for("par4")[c].grid()).energy.min())
               for c in ("1", "2"))  # fmt: skip
    print(f"par4 whole workspace (z free): {res.energy:.4f} J after {res.evaluations} evaluations "
          f"in {time.perf_counter() - t0:.1f} s at " + ", ".join(f"{k}={v:.4g}" for k, v in res.optimum.items())
          + f"; best cell of the Case 1 and 2 maps: {best:.4f} J")  # fmt: skip


def pareto(robot_name: str, law: str) -> None:
    robot = get_robot(robot_name)
    case = next(iter(cases_for(robot_name).values()))
    task = case.task(law=law)
    bounds = {k: v for k, v in case.values.items() if isinstance(v, tuple)}
    fixed = {k: float(v) for k, v in case.values.items() if not isinstance(v, tuple)}
    Ts = np.linspace(task.law.T, 4 * task.law.T, 4)
    ds = pareto_front(robot, task, bounds, fixed, Ts, seed=0)
    for T in Ts:
        row = ds.sel(T=T)
        print(f"{robot_name} pareto ({law}) T={T:.3f} s: {float(row.energy):.4f} J, "
              f"t1/T={float(row.accel_fraction):.3f}, d={float(row.d):.3f}, theta={float(row.theta):.3f}")


def adept(robot_name: str, scale: float, z: float, bounds: dict[str, tuple[float, float]]) -> None:
    robot = get_robot(robot_name)
    cycle = CycleTask.builtin("adept").scaled(scale)
    res = optimize_placement(robot, cycle, bounds, {"z": z}, seed=0, maxiter=30)
    coarse = energy_map(robot, cycle, z=z, **{k: np.linspace(*b, 7) for k, b in bounds.items()})
    worst = coarse.energy.where(coarse.energy == coarse.energy.max(), drop=True)
    poor = {k: float(worst[k].values.ravel()[0]) for k in ("d", "phi", "theta")} | {"z": z}
    for label, where in (("best", res.optimum), ("poor", poor)):
        ce = cycle_energy(robot, cycle, *(where[k] for k in ("d", "phi", "theta", "z")))
        mode = robot.regeneration
        moves = " + ".join(f"{float(m.drawn(mode)[0]):.2f}" for m in ce.moves)
        dwell = sum(float(d.drawn(mode)[0]) for d in ce.dwells if d is not None)
        print(f"{robot_name} Adept cycle ({cycle.duration():.2f} s) {label} at "
              + ", ".join(f"{k}={v:.3g}" for k, v in where.items())
              + f": {float(ce.total.drawn(mode)[0]):.2f} J = moves {moves} + dwells {dwell:.3f} J")  # fmt: skip


if __name__ == "__main__":
    grid_vs_optimum("par4", ["1"])
    grid_vs_optimum("scara", ["poly3-joint", "poly5-joint", "poly3-operational", "poly5-operational"], "paper")
    whole_workspace()
    pareto("par4", "trapezoidal")
    pareto("scara", "trapezoidal")
    adept("par4", 1.0, -1.0, {"d": (0.0, 0.4), "phi": (0.0, np.pi / 2), "theta": (0.0, np.pi)})
    adept("scara", 4.0, -0.15, {"d": (0.2, 0.65), "phi": (0.0, np.pi / 2), "theta": (0.0, np.pi)})
