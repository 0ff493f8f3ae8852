"""Command-line interface: ``taskenergy robots|show|trajectory|map|reproduce``.

The library is SI throughout; so is the CLI: lengths in m, angles in rad,
times in s, energies in J.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, Optional

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table
from rich.text import Text
from typer.core import TyperGroup

from . import __version__, heap
from ._jit import cache_folder, is_cached
from .cases import available_papers, cases_for, load_paper
from .energy import BREAKDOWN_DOC
from .errors import InputError
from .files import check_output_dir, check_output_file
from .motion import MIN_FRACTION, T_MAX, T_MIN, MotionLaw, check_phases
from .optimize import ACCEL_BOUNDS, MEASURES, OBJECTIVES, TIMING_VARIABLES, TOLERANCE
from .parallel import set_threads
from .provenance import comment_lines, flat, provenance, task_record
from .robots import RobotModel, get_robot, robot_names
from .sampling import MAX_SAMPLES
from .summary import extrema, tei_summary
from .sweep import check_memory, energy_map, simulate
from .tasks import PLACEMENT_VARIABLES, SegmentTask, check_placement

LAWS = ("trapezoidal", "poly3", "poly5")
#: Relative tolerance of the energies when no sample count is given (issue 9).
DEFAULT_RTOL = 1e-4
SPACES = ("operational", "joint")

class Real:
    """Parser of a finite number in an interval, with its SI unit: NaN, inf and
    out-of-range values are refused at the edge, naming the option and the range."""

    __name__ = "float"

    def __init__(self, low: float | None = None, high: float | None = None, unit: str = "",
                 open_low: bool = False, open_high: bool = False) -> None:  # fmt: skip
        self.low, self.high, self.unit, self.open_low, self.open_high = low, high, unit, open_low, open_high

    def describe(self) -> str:
        lo = "(" if self.open_low or self.low is None else "["
        hi = ")" if self.open_high or self.high is None else "]"
        a = "-inf" if self.low is None else f"{self.low:g}"
        b = "inf" if self.high is None else f"{self.high:g}"
        return f"a finite number in {lo}{a}, {b}{hi}" + (f" {self.unit}" if self.unit else "")

    def __call__(self, value: Any) -> float:
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{value!r}: expected {self.describe()}") from None
        below = self.low is not None and (x <= self.low if self.open_low else x < self.low)
        above = self.high is not None and (x >= self.high if self.open_high else x > self.high)
        if not math.isfinite(x) or below or above:
            raise ValueError(f"{value!r}: expected {self.describe()}")
        return x


class Whole:
    """Parser of an integer in [low, high]."""

    __name__ = "integer"

    def __init__(self, low: int, high: int) -> None:
        self.low, self.high = low, high

    def __call__(self, value: Any) -> int:
        try:
            n = int(str(value).strip())
        except ValueError:
            raise ValueError(f"{value!r}: expected an integer in [{self.low}, {self.high}]") from None
        if not self.low <= n <= self.high:
            raise ValueError(f"{value!r}: expected an integer in [{self.low}, {self.high}]")
        return n


class OneOf:
    """Parser of one name out of a fixed list."""

    __name__ = "name"

    def __init__(self, *names: str) -> None:
        self.names = names

    def __call__(self, value: Any) -> str:
        if value not in self.names:
            raise ValueError(f"{value!r}: allowed {', '.join(self.names)}")
        return str(value)


class OneLineErrors(TyperGroup):
    """Every error a user can cause ends in one line on stderr: usage errors and
    input errors with exit code 2, a file that cannot be read or written, or
    memory that runs out, with exit code 1 — never a traceback."""

    def main(self, args: Any = None, prog_name: str | None = None, complete_var: str | None = None,
             standalone_mode: bool = True, **extra: Any) -> Any:  # fmt: skip
        code = 0
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
            code = rv if isinstance(rv, int) else 0
        except typer.TyperException as exc:  # typer's usage errors (its vendored click's)
            if type(exc).__name__ == "NoArgsIsHelpError":
                print(exc.format_message())
            else:
                _error(exc.format_message().replace("Value error, ", ""))
            code = exc.exit_code
        except typer.Abort:
            _error("aborted")
            code = 1
        except MemoryError:
            _error("out of memory: use a coarser grid or fewer samples")
            code = 1
        except OSError as exc:
            _error(f"{exc.filename or 'file'}: {exc.strerror or exc}")
            code = 1
        if standalone_mode:
            sys.exit(code)
        return code


app = typer.Typer(
    cls=OneLineErrors,
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    help="Where to put a robot task so that the robot spends the least energy doing it (SI units throughout).",
)
# no emoji codes: a user's ':b:' (in --d a:b:c) must come back verbatim, not as an emoji
console = Console(highlight=False, emoji=False)
err_console = Console(stderr=True, highlight=False, soft_wrap=True, emoji=False)

#: Work (placements x samples) above which a sweep shows a progress bar (~1 s).
PROGRESS_THRESHOLD = 2_000_000

RobotArg = Annotated[
    str, typer.Argument(help=f"robot: {', '.join(robot_names())}, or the path of a robot card (.toml)")
]
VariantOpt = Annotated[
    Optional[str], typer.Option("--variant", help="named variant of the robot's parameter file")
]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", help="override a parameter by its paper symbol: NAME=VALUE or NAME[i]=VALUE (SI units)"),
]
SamplesOpt = Annotated[Optional[int], typer.Option("--samples", parser=Whole(3, 100_000),
                                                   help="time samples per trajectory, 3..100000 (default: the robot paper's)")]  # fmt: skip
LawOpt = Annotated[Optional[str], typer.Option("--law", parser=OneOf(*LAWS),
                                               help="motion law: trapezoidal, poly3 or poly5 (default: the robot paper's)")]  # fmt: skip
SpaceOpt = Annotated[Optional[str], typer.Option("--space", parser=OneOf(*SPACES),
                                                 help="plan in operational or joint space (default: the robot paper's)")]  # fmt: skip
RtolOpt = Annotated[Optional[float], typer.Option(parser=Real(1e-8, 0.1, "(relative)"), help="relative tolerance of every reported energy (totals, per motor, breakdown terms; relative to the placement's energy): each placement gets the fewest samples that meet it (default 1e-4 unless --samples is given)")]
ThreadsOpt = Annotated[Optional[int], typer.Option(parser=Whole(1, 4 * (os.cpu_count() or 1)), help="threads for the placements (default: NUMBA_NUM_THREADS, the cores); results are identical for any count")]
SeedOpt = Annotated[int, typer.Option(parser=Whole(0, 2**32 - 1), help="random seed (same seed, same answer)")]
ANGLE = Real(-2 * math.pi, 2 * math.pi, "rad")


def _error(message: str) -> None:
    """One line on stderr: ``error: <message>`` (newlines folded)."""
    err_console.print(f"error: {' '.join(message.split())}", style="red", markup=False)


def _say(text: str, style: str | None = None) -> None:
    """A line on stdout, printed as given (no markup: brackets are units)."""
    console.print(text, style=style, markup=False)


def _table(title: str, *columns: str) -> Table:
    """A rich table whose title and headers are plain text ([m], [J] stay visible)."""
    table = Table(title=Text(title))
    for c in columns:
        table.add_column(Text(c))
    return table


def _row(table: Table, *cells: str, style: str | None = None) -> None:
    table.add_row(*(Text(c) for c in cells), style=style)


def _parse_value(text: str) -> Any:
    """An override value: a number, a list of numbers (a,b,c), true/false, or a word."""
    if "," in text:
        return tuple(_parse_value(part.strip()) for part in text.strip("()[]").split(","))
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def _pairs(items: list[str] | None, option: str, form: str) -> list[tuple[str, str, str]]:
    """(item, NAME, VALUE) of each NAME=VALUE given to a repeatable option, stripped; a NAME
    given twice is refused (the later would silently win)."""
    out: list[tuple[str, str, str]] = []
    seen: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise InputError(f"{option} {item!r}: expected {form}")
        if name in seen:
            raise InputError(f"{option}: {name} given twice ({seen[name]!r} and {item!r}); give it once")
        seen[name] = item
        out.append((item, name, value))
    return out


def _overrides(sets: list[str] | None) -> dict[str, Any]:
    """The --set overrides; a parameter set whole and by entry (k_r=... and k_r[1]=...) is refused,
    as one of the two would silently win."""
    out = {key: _parse_value(value) for _, key, value in _pairs(sets, "--set", "NAME=VALUE")}
    whole = [key for key in out if "[" not in key]
    for key in out:
        if "[" in key and key.partition("[")[0].strip() in whole:
            raise InputError(f"--set: {key.partition('[')[0].strip()} given whole and as {key}; give one")
    return out


def _robot(name: str, variant: str | None, sets: list[str] | None) -> RobotModel:
    return get_robot(name, variant, _overrides(sets))


def _jsonable(obj: Any) -> Any:
    """Arrays to lists and NaN to null, recursively."""
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (float, np.floating)):
        return None if not math.isfinite(obj) else float(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _command() -> str:
    """The command line that made an output, for its provenance."""
    return " ".join(["taskenergy", *sys.argv[1:]]) if Path(sys.argv[0]).name.startswith("taskenergy") else ""


def _record(robot: RobotModel, task: Any, **extra: Any) -> dict[str, Any]:
    """Provenance of a CLI output: robot, variant, overrides, task, version, command."""
    return provenance(robot, task, **extra, command=_command())


def _write_json(path: Path, doc: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(doc), indent=1))
    _say(f"wrote {path}")


def _save_figure(fig: Any, path: Path, record: dict[str, Any]) -> None:
    from .plots import save_figure

    save_figure(fig, path, provenance=flat(record))
    _say(f"wrote {path}")


def _save_map(ds: Any, path: Path) -> None:
    from .files import save_map

    ds.attrs["command"] = _command()
    _say(f"wrote {save_map(ds, path)}")


@contextmanager
def _progress(total: int, label: str, show: bool = True) -> Iterator[Any]:
    """A rich progress bar over ``total`` steps (on a terminal, when ``show``),
    yielding ``advance(n=1, total=None)`` (``total`` resets the bar's length); else a no-op."""
    if not show or not console.is_terminal:
        yield lambda n=1, total=None: None
        return
    with Progress(
        TextColumn(label), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeRemainingColumn(), console=console, transient=True,
    ) as bar:  # fmt: skip
        task = bar.add_task(label, total=total)
        yield lambda n=1, total=None: bar.update(task, advance=n, total=total)


@contextmanager
def _computing(robot: RobotModel, what: str) -> Iterator[None]:
    """A spinner while ``what`` runs; says so when the robot's kernels compile first."""
    module = type(robot).__module__.rsplit(".", 1)[-1]
    cold = not is_cached(module) or not is_cached("pipeline")
    if cold:
        console.print(f"compiling kernels, first run only (about 10 s per robot and planning space, "
                      f"20-35 s for a 6-joint arm; cached in {cache_folder()})", style="dim", markup=False)  # fmt: skip
    if not console.is_terminal:
        yield
        return
    with console.status(Text(f"{what} ...")):
        yield


def _fail(exc: Exception) -> None:
    _error(str(exc))
    raise typer.Exit(2)


def _version(value: bool) -> None:
    if value:
        print(f"taskenergy {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[Optional[bool], typer.Option("--version", callback=_version, is_eager=True,
                                                    help="print the version and exit")] = None,  # fmt: skip
) -> None:
    """taskenergy: energy models, task-placement maps and their optima."""
    heap.keep_freed()  # a command may make many maps, sweeps or cycles in this process


@app.command()
def version() -> None:
    """Print the version."""
    print(f"taskenergy {__version__}")


@app.command()
def robots() -> None:
    """List the built-in robot models and the shipped robot cards, with their variants."""
    table = _table("robots", "robot", "model", "joints", "regeneration", "variants", "cases")
    for name in robot_names():
        r = get_robot(name)
        cases = ", ".join(cases_for(name))
        _row(table, name, r.file.title, str(r.n_joints), r.regeneration, ", ".join(r.file.variants), cases)
    console.print(table)
    _say("A robot card of your own: pass its path instead of a name (docs/cards.md).")


@app.command()
def show(
    robot: RobotArg,
    variant: VariantOpt = None,
    set_: SetOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
) -> None:
    """Every parameter of a robot with its paper symbol, value and unit."""
    try:
        r = _robot(robot, variant, set_)
    except InputError as exc:
        _fail(exc)
    rows = r.params.table()
    sources = getattr(getattr(r, "card", None), "sources", {})
    for row in rows:
        row["source"] = sources.get(row["name"], "")
    if as_json:
        print(json.dumps(_jsonable({**provenance(r), "source": r.file.source, "parameters": rows}), indent=1))
        return
    columns = ["name", "symbol", "value", "unit", "description"] + (["source"] if sources else [])
    table = _table(f"{r.file.title} ({r.file.source}), variant {r.variant or 'default'}", *columns)
    for row in rows:
        _row(table, *(str(row[c]) for c in columns))
    console.print(table)
    if sources:
        _say(f"URDF: {r.card.urdf}\njoints: {', '.join(r.joint_names)}")


def _case_task(case: Any, samples: int | None, law: str | None, space: str | None, length: float | None,
               time: float | None, accel: float | None = None, decel: float | None = None,
               reverse: bool | None = None) -> SegmentTask:  # fmt: skip
    """The case's task with every option the user gave replaced (None: the case's)."""
    task = case.task(samples, law, space)
    check_phases(task.law.kind, [option for option, v in (("--accel", accel), ("--decel", decel)) if v is not None])
    given = {k: v for k, v in (("T", time), ("accel_fraction", accel), ("decel_fraction", decel)) if v is not None}
    motion = MotionLaw(**(task.law.model_dump() | given))
    given = {k: v for k, v in (("L", length), ("reverse", reverse)) if v is not None}
    return SegmentTask(**(task.model_dump() | given | {"law": motion}))


def _tolerance(samples: int | None, rtol: float | None) -> float | None:
    """The energy tolerance: --rtol, or 1e-4 when neither --rtol nor --samples is given."""
    if samples is not None and rtol is not None:
        raise InputError("--samples and --rtol: give one (a fixed sample count, or a tolerance that chooses it)")
    return DEFAULT_RTOL if samples is None and rtol is None else rtol


def _limits_note(robot: RobotModel) -> str | None:
    """Which limits the robot's parameters give, or a warning that none are checked."""
    given = [k for k, v in robot.limits().items() if v is not None]
    if given:
        return None
    return ("not checked: this robot's parameters give no torque or current limits "
            "(set them with --set tau_max=... --set i_max=...)")  # fmt: skip


#: Ranges of the task options: a robot cell is metres, not kilometres (beyond, the
#: products of the law overflow and nothing physical is left to compute).
Distance = Real(0.0, 1e3, "m")
Height = Real(-1e3, 1e3, "m")
Length = Real(0.0, 1e3, "m", open_low=True)
Duration = Real(T_MIN, T_MAX, "s")
Fraction = Real(MIN_FRACTION, 1.0, "(fraction of T)", open_high=True)


@app.command()
def trajectory(
    robot: RobotArg,
    d: Annotated[float, typer.Option(parser=Distance, help="distance of the task midpoint from the axis [m], in [0, 1000]")],
    theta: Annotated[float, typer.Option(parser=ANGLE, help="orientation of the task from the segment d [rad]")],
    phi: Annotated[Optional[float], typer.Option(parser=ANGLE, help="angle of the midpoint from the x axis [rad] (default: the robot paper's, if fixed)")] = None,
    z: Annotated[Optional[float], typer.Option(parser=Height, help="height of the task [m] (default: the robot paper's, if fixed)")] = None,
    length: Annotated[Optional[float], typer.Option(parser=Length, help="path length L [m], in (0, 1000] (default: the robot paper's)")] = None,
    time: Annotated[Optional[float], typer.Option(parser=Duration, help="execution time T [s], in [0.001, 1000] (default: the robot paper's)")] = None,
    accel: Annotated[Optional[float], typer.Option(parser=Fraction, help="acceleration time t1/T, in [1e-6, 1) (trapezoidal law; default 1/3)")] = None,
    decel: Annotated[Optional[float], typer.Option(parser=Fraction, help="deceleration time t3/T, in [1e-6, 1) (trapezoidal law; default 1/3)")] = None,
    law: LawOpt = None,
    space: SpaceOpt = None,
    samples: SamplesOpt = None,
    rtol: RtolOpt = None,
    reverse: Annotated[Optional[bool], typer.Option("--reverse/--forward", help="travel P_B -> P_A / P_A -> P_B (default: the robot paper's case)")] = None,
    variant: VariantOpt = None,
    set_: SetOpt = None,
    json_file: Annotated[Optional[Path], typer.Option("--json", help="write histories, energies and provenance")] = None,
    csv_file: Annotated[Optional[Path], typer.Option("--csv", help="write the time histories (provenance in # lines)")] = None,
    plot: Annotated[Optional[Path], typer.Option(help="write a figure of the histories (png, pdf, svg, ...)")] = None,
    threads: ThreadsOpt = None,
) -> None:
    """Execute one placed task (Par4 paper, Figs. 6-7): torques, currents, power, energy."""
    set_threads(threads)
    try:
        for path, option, figure in ((json_file, "--json", False), (csv_file, "--csv", False), (plot, "--plot", True)):
            if path is not None:
                check_output_file(path, option, figure)
        r = _robot(robot, variant, set_)
        base = _default_case(robot)
        phi, z = (_paper_value(base, name, value) for name, value in (("phi", phi), ("z", z)))
        task = _case_task(base, samples, law, space, length, time, accel, decel, reverse)
        rtol = _tolerance(samples, rtol)
        with _computing(r, "computing the trajectory"):
            res = simulate(r, task, d=d, phi=phi, theta=theta, z=z, rtol=rtol)
        task = task.model_copy(update={"n_samples": res.n_samples})
    except InputError as exc:
        _fail(exc)
    placement = {"d": d, "phi": phi, "theta": theta, "z": z}
    record = _record(r, task, placement=placement, rtol=rtol, error_estimate=res.error_estimate)
    limits = _limits_note(r)
    if not res.feasible:
        _say("the task is unreachable or crosses a singularity: energies are NaN", "yellow")
    elif not res.within_limits:
        _say("NOT FEASIBLE FOR THIS ROBOT: the task exceeds a joint torque or motor current limit; "
             "the drives could not follow it and the energies below are not physical", "bold yellow")  # fmt: skip
    law_ = task.law
    table = _table(
        f"{r.name} ({r.variant or 'default'}; {law_.kind}, {task.space} space, T = {law_.T:g} s, L = {task.L:g} m, "
        f"{record['task']['direction']}): d = {d:g} m, phi = {phi:g} rad, theta = {theta:g} rad, z = {z:g} m",
        "quantity", "value", "meaning",
    )  # fmt: skip
    _row(table, "energy [J]", f"{res.energy:.4f}", f"drawn by the drives (regeneration: {res.regeneration})")
    for key, doc in (("E_c", "consumed"), ("E_e", "net electric"), ("E_r", "recovered")):
        _row(table, f"{key} [J]", f"{getattr(res, key):.4f}", doc)
    for j, e in enumerate(res.E_c_motor):
        _row(table, f"E_c motor {j + 1} [J]", f"{e:.4f}", "consumed by this motor")
    _row(table, "E_hold [J]", f"{res.E_hold:.4f}", "drawn holding the start point at rest for T (gravity load)")
    chosen = f"chosen for rtol {rtol:g}: estimated error {res.error_estimate:.2g}" if rtol is not None else "given"
    _row(table, "samples", str(res.n_samples), chosen)
    for key, value in res.breakdown.items():
        _row(table, f"  {key} [J]", f"{value:.4f}", BREAKDOWN_DOC[key])
    units = r.joint_units("tau")
    peaks = np.nanmax(np.abs(res.tau), axis=0) if res.feasible else np.full(r.n_joints, np.nan)
    for j, (name, unit) in enumerate(zip(r.joint_names, units)):
        _row(table, f"peak |tau| {name} [{unit}]", f"{peaks[j]:.4g}", "peak joint force or torque")
    i_peak = np.nanmax(np.abs(res.current), axis=0) if res.feasible else np.full(r.n_joints, np.nan)
    _row(table, "peak |i| [A]", ", ".join(f"{v:.4g}" for v in i_peak), "peak motor currents")
    verdict = "not checked" if limits else ("yes" if res.within_limits else "NO")
    _row(table, "within limits", verdict, limits or "peak torques and currents vs tau_max, i_max",
         style=None if res.within_limits else "bold yellow")  # fmt: skip
    console.print(table)
    if json_file:
        _write_json(json_file, {
            **record, "feasible": res.feasible, "within_limits": res.within_limits,
            "limits_checked": limits is None, "regeneration": res.regeneration,
            "units": {"q": r.joint_units("q"), "qd": r.joint_units("qd"), "qdd": r.joint_units("qdd"),
                      "tau": r.joint_units("tau"), "current": "A", "power": "W", "energy": "J", "t": "s", "p": "m"},
            "t": res.t, "p": res.p, "q": res.q, "qd": res.qd, "qdd": res.qdd, "tau": res.tau,
            "current": res.current, "power": res.power,
            "E_c": res.E_c, "E_e": res.E_e, "E_r": res.E_r, "energy": res.energy,
            "E_c_motor": res.E_c_motor, "E_hold": res.E_hold, "breakdown": res.breakdown,
        })  # fmt: skip
    if csv_file:
        _write_csv(csv_file, r, res, record)
    if plot:
        from .plots import plot_trajectory

        _save_figure(plot_trajectory(res, r, task=task), plot, record)


def _write_csv(path: Path, robot: RobotModel, res: Any, record: dict[str, Any]) -> None:
    """Time histories, one row per sample, units in the header, provenance in # lines."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = [res.t[:, None], res.p, res.q, res.qd, res.qdd, res.tau, res.current, res.power]
    header = ["t [s]", "x [m]", "y [m]", "z [m]"]
    for key in ("q", "qd", "qdd", "tau"):
        header += [f"{key}{j + 1} [{u}]" for j, u in enumerate(robot.joint_units(key))]
    for key, unit in (("i", "A"), ("P", "W")):
        header += [f"{key}{j + 1} [{unit}]" for j in range(robot.n_joints)]
    with path.open("w", newline="") as fh:
        fh.write("\n".join(comment_lines(record)) + "\n")
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows(np.hstack(cols).tolist())
    _say(f"wrote {path}")


def _default_case(robot: str) -> Any:
    """The first paper case of a robot: the defaults of its task options."""
    cases = cases_for(robot)
    if not cases:
        raise InputError(f"robot {robot!r} has no paper case to take task defaults from")
    return next(iter(cases.values()))


def _paper_value(case: Any, name: str, value: float | None) -> float:
    """``value``, or the case's fixed value of placement variable ``name``."""
    if value is not None:
        return value
    fixed = case.values.get(name)
    if not isinstance(fixed, float):
        raise InputError(f"--{name} is required: the paper's case {case.name!r} sweeps {name} over {fixed}")
    return fixed


def _print_extrema(title: str, rows: list[dict[str, Any]]) -> None:
    keys = list(rows[0])
    table = _table(title, *keys)
    for row in rows:
        _row(table, *(f"{row[k]:.4g}" for k in keys))
    console.print(table)


def _parse_grid(name: str, text: str) -> float | np.ndarray:
    """A placement value for ``map``: VALUE, or START:STOP:N (N evenly spaced values)."""
    parts = text.split(":")
    try:
        if len(parts) == 1:
            return float(parts[0])
        if len(parts) == 3 and 2 <= int(parts[2]) <= 1_000_000:
            start, stop = float(parts[0]), float(parts[1])
            if np.isfinite(start) and np.isfinite(stop) and start != stop:
                return np.linspace(start, stop, int(parts[2]))
    except ValueError:
        pass
    raise InputError(f"--{name} {text!r}: expected VALUE or START:STOP:N, START and STOP finite and "
                     "different, 2 <= N <= 1000000 (SI units)")  # fmt: skip


def _case(robot: str, case: str | None) -> Any:
    """A named case of the robot's paper or card (default: the first)."""
    cases = cases_for(robot)
    if case is not None and case not in cases:
        raise InputError(f"--case {case!r}: allowed {sorted(cases)} for robot {robot!r}")
    return cases[case] if case is not None else _default_case(robot)


GridOpt = Annotated[Optional[str], typer.Option(help="VALUE, or START:STOP:N (SI units; default: the case's)")]
GridPointsOpt = Annotated[Optional[int], typer.Option(parser=Whole(2, 1_000_000),
                                                      help="values per swept variable, >= 2 (default: the paper's)")]  # fmt: skip


@app.command("map")
def map_(
    robot: RobotArg,
    case: Annotated[Optional[str], typer.Option(help="a named case of the robot's paper or card, e.g. 1 (Table 3); default: the first")] = None,
    d: GridOpt = None,
    phi: GridOpt = None,
    theta: GridOpt = None,
    z: GridOpt = None,
    length: Annotated[Optional[float], typer.Option(parser=Length, help="path length L [m] (default: the case's)")] = None,
    time: Annotated[Optional[float], typer.Option(parser=Duration, help="execution time T [s] (default: the case's)")] = None,
    grid: GridPointsOpt = None,
    samples: SamplesOpt = None,
    rtol: RtolOpt = None,
    law: LawOpt = None,
    space: SpaceOpt = None,
    tei: Annotated[bool, typer.Option(help="also map the Trajectory Energy Index")] = False,
    variant: VariantOpt = None,
    set_: SetOpt = None,
    out: Annotated[Optional[Path], typer.Option(help="folder for the NetCDF map and PNG figures")] = None,
    threads: ThreadsOpt = None,
) -> None:
    """Energy map of a case (the paper's or the card's), any variable overridden: extrema, NetCDF, figure."""
    set_threads(threads)
    try:
        if out is not None:
            check_output_dir(out, "--out")
        r = _robot(robot, variant, set_)
        c = _case(robot, case)
        coords = c.grid(grid)
        for name, text in (("d", d), ("phi", phi), ("theta", theta), ("z", z)):
            if text is not None:
                coords[name] = _parse_grid(name, text)
        check_placement(**coords)
        swept = [name for name, v in coords.items() if np.size(v) > 1]
        if out is not None and not swept:
            raise InputError("--out: a map of one placement has no figure; sweep a variable (START:STOP:N) "
                             "or use trajectory")  # fmt: skip
        task = _case_task(c, samples, law, space, length, time)
        panels = c.panels if c.panels is not None and np.size(coords[c.panels]) > 1 else None
        n = int(np.prod([np.size(v) for v in coords.values()]))
        check_memory(n, r.n_joints)
        rtol = _tolerance(samples, rtol)
        with _computing(r, f"computing the map of case {c.name}"), \
                _progress(n, f"case {c.name}", n * task.n_samples >= PROGRESS_THRESHOLD) as advance:  # fmt: skip
            ds = energy_map(r, task, **coords, tei=tei, progress=advance, rtol=rtol)
    except InputError as exc:
        _fail(exc)
    what = f"{r.name} case {c.name} ({r.variant or 'default'}; {task.law.kind}, {task.space} space)"
    _print_extrema(f"{what}: {c.description} [J, m, rad, %]", extrema(ds, panel=panels))
    if tei:
        _print_extrema(f"{what}: energy and TEI minima [J, kg^0.5, m, rad, %]", [tei_summary(ds)])
    _say(f"{ds.attrs['n_infeasible']} of {ds.attrs['n_points']} placements infeasible (NaN)")
    if rtol is not None:
        _say(f"time samples chosen per placement for rtol {rtol:g}: {ds.attrs['n_samples_min']} .. "
             f"{ds.attrs['n_samples']} ({ds.attrs['n_refined']} placements refined beyond "
             f"the first pass's {ds.attrs['n_samples_start']}); largest estimated error {ds.attrs['error_estimate']:.2g}")  # fmt: skip
        if ds.attrs["n_unconverged"]:
            _say(f"{ds.attrs['n_unconverged']} placements did not reach rtol within {MAX_SAMPLES} samples "
                 "(paths close to a singularity; variable error_estimate)", "yellow")  # fmt: skip
    if ds.attrs["n_over_limits"]:
        _say(f"{ds.attrs['n_over_limits']} feasible placements exceed a joint torque or motor current limit "
             "(variable within_limits)", "yellow")  # fmt: skip
    note = _limits_note(r)
    if note:
        _say(f"torque and current limits: {note}", "dim")
    hint = _variant_hint(r, c)
    if hint:
        _say(hint, "dim")
    if out:
        from .plots import plot_map

        stem = out / f"{r.name}_case{c.name}"
        _save_map(ds, stem.with_suffix(".nc"))
        figure_panels = panels if len(swept) > 2 else None  # two swept variables are the figure's axes
        for var in ("energy", "TEI") if tei else ("energy",):
            path = stem.with_name(f"{stem.name}_{var}.png") if tei else stem.with_suffix(".png")
            _save_figure(plot_map(ds, var=var, panel=figure_panels), path, dict(ds.attrs))
        if set(ds.energy.dims) == {"d", "theta"}:
            _write_task_figures(r, task, ds, stem)


def _variant_hint(robot: RobotModel, case: Any) -> str | None:
    """Why this map's energies differ from the paper's table, when the variant differs."""
    if case.table is None or robot.name not in available_papers():
        return None
    paper = load_paper(robot.name)
    if paper.variant is None or robot.variant == paper.variant:
        return None
    return (f"model variant {robot.variant or 'default'}: the paper's Table {case.table} corresponds to "
            f"--variant {paper.variant} (its printed reading); the energies differ by design, "
            "see docs/model-notes.md, and `taskenergy reproduce` compares both")  # fmt: skip


def _write_task_figures(robot: RobotModel, task: SegmentTask, ds: Any, stem: Path) -> None:
    """Optimal orientation per distance (SCARA paper, Fig. 7) and inertia ellipses
    along the minimum- and maximum-energy tasks (Fig. 9) of a (d, theta) map."""
    from .plots import plot_inertia_ellipses, plot_optimal_orientations

    record = dict(ds.attrs)
    _save_figure(plot_optimal_orientations(ds, robot), stem.with_name(f"{stem.name}_orientations.png"), record)
    row = extrema(ds)[0]
    where = {
        f"{label} energy": {"d": row[f"d_{k}"], "phi": float(ds.phi), "theta": row[f"theta_{k}"], "z": float(ds.z)}
        for label, k in (("maximum", "max"), ("minimum", "min"))
    }
    _save_figure(plot_inertia_ellipses(robot, task, where), stem.with_name(f"{stem.name}_ellipses.png"), record)


def _comparison_table(rep: Any, table_name: str) -> Table:
    """One row per map; each cell 'ours / paper', energies with the relative error."""
    from .reproduce import RELATIVE_KEYS

    rows = [r for r in rep.rows if r.table == table_name]
    keys = list(rows[0].paper)
    extra = [k for k in rows[0].ours if k not in rows[0].paper]
    table = _table(f"{rep.paper.key}: Table {table_name}, ours / paper (variant: {rep.variant}; J, m, rad, %)",
                   "map", *keys, *extra)  # fmt: skip
    for r in rows:
        cells = []
        for k in keys:
            cell = f"{r.ours[k]:.3g} / {r.paper[k]:.3g}"
            if k in RELATIVE_KEYS:
                cell += f" ({100 * r.rel_error(k):+.1f}%)"
            cells.append(cell)
        _row(table, r.map, *cells, *(f"{r.ours[k]:.3g}" for k in extra))
    return table


@app.command()
def reproduce(
    paper: Annotated[Optional[str], typer.Argument(help=f"paper key: {', '.join(available_papers())}; all if omitted")] = None,
    variant: Annotated[str, typer.Option(help="'paper' (the reading named in the paper file), 'default', or a variant name")] = "paper",
    grid: GridPointsOpt = None,
    samples: Annotated[Optional[int], typer.Option(parser=Whole(3, 100_000), help="time samples per trajectory, 3..100000 (default: the paper case's)")] = None,
    out: Annotated[Optional[Path], typer.Option(help="folder for tables, NetCDF maps and PNG figures")] = None,
    json_file: Annotated[Optional[Path], typer.Option("--json", help="write the comparison as JSON")] = None,
    threads: ThreadsOpt = None,
) -> None:
    """Recompute a paper's maps and print ours beside the published tables."""
    set_threads(threads)
    from . import reproduce as rp

    try:
        if out is not None:
            check_output_dir(out, "--out")
        if json_file is not None:
            check_output_file(json_file, "--json")
        if paper is not None and paper not in available_papers():
            raise InputError(f"paper {paper!r}: allowed {available_papers()}")
        keys = [paper] if paper else available_papers()
        reps, defaults = [], {}
        for key in keys:
            chosen = None if variant == "default" else variant
            rep = rp.reproduce(key, chosen, grid, samples, progress=_announce(key, variant))
            reps.append(rep)
            if rep.variant != "default":
                defaults[key] = rp.reproduce(key, None, grid, samples, progress=_announce(key, "default"))
    except InputError as exc:
        _fail(exc)
    lines = []
    for rep in reps:
        _say(rep.paper.title, "bold")
        _say(f"model variant used: {rep.variant}", "bold")
        for name in dict.fromkeys(r.table for r in rep.rows):
            console.print(_comparison_table(rep, name))
        lines.append(f"{rep.paper.key} ({rep.variant}): {_mean_errors(rep)}")
        base = defaults.get(rep.paper.key)
        if base:
            lines.append(f"{rep.paper.key} (default, physically consistent model): {_mean_errors(base)}")
        lines += [f"  {'PASS' if ok else 'FAIL'}: {text}" for text, ok in rep.claims()]
        lines += [f"  {text}" for text in rep.verdict()]
    _say("\n".join(lines))
    if json_file:
        maps = {f"{rep.paper.key} {rep.variant} case {name}": dict(ds.attrs)
                for rep in (*reps, *defaults.values()) for name, ds in rep.maps.items()}  # fmt: skip
        _write_json(json_file, rp.to_json(reps, defaults) | {"provenance": {
            "taskenergy": __version__, "command": _command(), "variant": variant, "grid": grid, "samples": samples,
            "maps": maps,  # each map's own record: robot, parameters, law, space, samples, direction
        }})  # fmt: skip
    if out:
        _write_reproduction(out, reps, lines)


def _announce(key: str, variant: str) -> Callable[[str, int, int], None]:
    """Progress of ``reproduce``: one line before each sweep (each takes seconds)."""
    return lambda label, i, n: _say(f"{key} ({variant}): map {i}/{n} ({label})", "dim")


def _mean_errors(rep: Any) -> str:
    from .reproduce import RELATIVE_KEYS

    keys = [k for k in RELATIVE_KEYS if k in rep.rows[0].paper]
    return "mean |rel. error| " + ", ".join(f"{k} {100 * rep.mean_abs_rel_error(k):.1f} %" for k in keys)


def _write_reproduction(out: Path, reps: list[Any], summary: list[str]) -> None:
    from .files import save_map
    from .plots import plot_map, save_figure

    out.mkdir(parents=True, exist_ok=True)
    record = Console(record=True, width=200, file=io.StringIO())
    for rep in reps:
        for name in dict.fromkeys(r.table for r in rep.rows):
            record.print(_comparison_table(rep, name))
        for case_name, ds in rep.maps.items():
            stem = out / f"{rep.paper.key}_case{case_name}"
            save_map(ds, stem.with_suffix(".nc"))
            panel = rep.paper.cases[case_name].panels
            attrs = flat(dict(ds.attrs))
            save_figure(plot_map(ds, panel=panel), stem.with_suffix(".png"), provenance=attrs)
            if "TEI" in ds:
                save_figure(plot_map(ds, var="TEI", panel=panel), stem.with_name(f"{stem.name}_TEI.png"), provenance=attrs)
    record.print("\n".join(summary), markup=False)
    (out / "tables.txt").write_text(record.export_text())
    _say(f"wrote tables.txt, NetCDF maps and PNG figures to {out}/")


def _parse_bounds(items: list[str] | None) -> dict[str, tuple[float, float]]:
    form = "NAME=LOW:HIGH (SI units)"
    out = {}
    for item, name, rng in _pairs(items, "--bounds", form):
        lo, sep, hi = rng.partition(":")
        try:
            if not sep:
                raise ValueError
            out[name] = (float(lo), float(hi))
        except ValueError:
            raise InputError(f"--bounds {item!r}: expected {form}") from None
    return out


def _parse_fixed(items: list[str] | None) -> dict[str, float]:
    allowed = [*PLACEMENT_VARIABLES, *TIMING_VARIABLES]
    form = "NAME=VALUE with a number (SI units)"
    out = {}
    for item, name, value in _pairs(items, "--fix", form):
        if name not in allowed:
            raise InputError(f"--fix {item!r}: unknown variable {name!r}; allowed: {allowed}")
        try:
            out[name] = float(value)
        except ValueError:
            raise InputError(f"--fix {item!r}: expected {form}") from None
    return out


def _case_problem(
    robot: str, case: str | None, bounds: list[str] | None, fix: list[str] | None
) -> tuple[Any, dict[str, tuple[float, float]], dict[str, float]]:
    """The case (default: the robot paper's first) and its ranges as bounds, overridden."""
    c = _case(robot, case)
    # a case's range may run downwards (the Par4 paper's z = -0.73 .. -1.23 m): a bound is its interval
    b = {k: (min(v), max(v)) for k, v in c.values.items() if isinstance(v, tuple)}
    f = {k: float(v) for k, v in c.values.items() if not isinstance(v, tuple)}
    free, held = _parse_bounds(bounds), _parse_fixed(fix)
    # the user's override the case's (a bound frees a case's value, a fixed value holds a case's
    # range); a variable the user gives both ways stays in both, for check_problem to refuse
    b = {k: v for k, v in b.items() if k not in held} | free
    f = {k: v for k, v in f.items() if k not in free} | held
    return c, b, f


BoundsOpt = Annotated[Optional[list[str]], typer.Option("--bounds", help="free variable NAME=LOW:HIGH (d [m], phi [rad], theta [rad], z [m], T [s], accel_fraction)")]
FixOpt = Annotated[Optional[list[str]], typer.Option("--fix", help="fixed variable NAME=VALUE (d [m], phi [rad], theta [rad], z [m], T [s], accel_fraction)")]
CaseOpt = Annotated[Optional[str], typer.Option(help="paper case whose ranges are the default bounds")]


CycleOpt = Annotated[Optional[str], typer.Option("--cycle", help="a built-in cycle (adept) or a cycle TOML file instead of the case's single move")]
ScaleOpt = Annotated[Optional[float], typer.Option("--time-scale", parser=Real(0.0, 1e3, "", open_low=True), help="multiply every segment time and dwell of the cycle, in (0, 1000] (default: 1)")]


def _load_cycle(spec: str, scale: float | None, law: str | None = None, space: str | None = None) -> Any:
    """A cycle from an existing file path, else by built-in name; law/space applied to every move,
    its times multiplied by ``scale`` (None: as the cycle gives them)."""
    from .cycles import CycleTask

    cycle = CycleTask.find(spec)
    cycle = cycle.with_motion(law, space) if (law, space) != (None, None) else cycle
    return cycle.scaled(scale) if scale is not None else cycle


@app.command()
def cycle(
    robot: RobotArg,
    task: Annotated[str, typer.Option("--task", help="built-in cycle name (adept) or a cycle TOML file")] = "adept",
    d: Annotated[float, typer.Option(parser=Distance, help="distance of the cycle frame from the axis [m]")] = 0.2,
    phi: Annotated[float, typer.Option(parser=ANGLE, help="angle of the frame origin from the x axis [rad]")] = 0.0,
    theta: Annotated[float, typer.Option(parser=ANGLE, help="orientation of the cycle's x axis from the segment d [rad]")] = 0.0,
    z: Annotated[Optional[float], typer.Option(parser=Height, help="height of the frame [m] (default: the robot paper's)")] = None,
    time_scale: ScaleOpt = None,
    law: Annotated[Optional[str], typer.Option("--law", parser=OneOf(*LAWS), help="motion law of every move (default: the cycle file's)")] = None,
    space: Annotated[Optional[str], typer.Option("--space", parser=OneOf(*SPACES), help="planning space of every move (default: the cycle file's)")] = None,
    variant: VariantOpt = None,
    set_: SetOpt = None,
    json_file: Annotated[Optional[Path], typer.Option("--json", help="write the energies and provenance as JSON")] = None,
    threads: ThreadsOpt = None,
) -> None:
    """Energy of a multi-segment cycle (e.g. the Adept cycle), move by move."""
    set_threads(threads)
    from .cycles import cycle_energy

    try:
        if json_file is not None:
            check_output_file(json_file, "--json")
        r = _robot(robot, variant, set_)
        cyc = _load_cycle(task, time_scale, law, space)
        zz = z if z is not None else float(np.mean(_default_case(robot).grid()["z"]))
        with _computing(r, f"computing cycle {cyc.name}"):
            ce = cycle_energy(r, cyc, d, phi, theta, zz)
    except InputError as exc:
        _fail(exc)
    mode = r.regeneration
    table = _table(f"{robot} ({r.variant or 'default'}): cycle {cyc.name!r} at d = {d:g} m, phi = {phi:g} rad, "
                   f"theta = {theta:g} rad, z = {zz:g} m",
                   "step", "law, space", "time [s]", "energy [J]", "E_c [J]", "dumped [J]")  # fmt: skip
    rows = []
    for k, wp in enumerate(cyc.waypoints):
        if ce.dwells[k] is not None:
            rows.append((f"dwell at waypoint {k}", "at rest", wp.dwell, ce.dwells[k]))
        if k < len(ce.moves):
            seg = cyc.moves[k]
            rows.append((f"move {k} -> {k + 1}", f"{seg.law.kind}, {seg.space}", seg.law.T, ce.moves[k]))
    for name, how, T, e in rows:
        _row(table, name, how, f"{T:.3g}", f"{float(e.drawn(mode)[0]):.4g}", f"{float(e.E_c.sum()):.4g}",
             f"{float(e.dumped(mode)[0]):.4g}")  # fmt: skip
    total = ce.total
    _row(table, "cycle", "", f"{cyc.duration():.3g}", f"{float(total.drawn(mode)[0]):.4g}",
         f"{float(total.E_c.sum()):.4g}", f"{float(total.dumped(mode)[0]):.4g}", style="bold")  # fmt: skip
    console.print(table)
    if not bool(total.feasible[0]):
        _say("some move is unreachable or singular: NaN", "yellow")
    if json_file:
        placement = {"d": d, "phi": phi, "theta": theta, "z": zz}
        _write_json(json_file, {
            **_record(r, cyc, placement=placement), "regeneration": mode,
            "energy": float(total.drawn(mode)[0]), "cycle_time": cyc.duration(),
            "steps": [{"step": name, "motion": how, "time": T, "energy": float(e.drawn(mode)[0]),
                       "breakdown": {k: float(v[0]) for k, v in e.breakdown_of(mode).items()}} for name, how, T, e in rows],
        })  # fmt: skip


@app.command()
def optimize(
    robot: RobotArg,
    case: CaseOpt = None,
    bounds: BoundsOpt = None,
    fix: FixOpt = None,
    objective: Annotated[str, typer.Option(parser=OneOf(*OBJECTIVES), help="energy, or tei (search on the TEI, polish on energy)")] = "energy",
    measure: Annotated[str, typer.Option(parser=OneOf(*MEASURES), help="energy (the robot's regeneration mode), E_c, E_e or E_bus")] = "energy",
    seed: SeedOpt = 0,
    tolerance: Annotated[float, typer.Option(parser=Real(0.0, 1.0, "(relative)", open_low=True), help="near-optimal band above the optimum, relative, in (0, 1]")] = TOLERANCE,
    cycle_task: CycleOpt = None,
    time_scale: ScaleOpt = None,
    law: LawOpt = None,
    space: SpaceOpt = None,
    samples: SamplesOpt = None,
    variant: VariantOpt = None,
    set_: SetOpt = None,
    json_file: Annotated[Optional[Path], typer.Option("--json", help="write the optimum, its task and provenance as JSON")] = None,
    plot: Annotated[Optional[Path], typer.Option(help="write a map around the optimum with the near-optimal region")] = None,
    threads: ThreadsOpt = None,
) -> None:
    """Minimum-energy placement of a task over continuous bounds (differential evolution + polish)."""
    set_threads(threads)
    from time import perf_counter

    from .optimize import check_problem, optimize_placement, task_with_timing

    try:
        for path, option, figure in ((json_file, "--json", False), (plot, "--plot", True)):
            if path is not None:
                check_output_file(path, option, figure)
        r = _robot(robot, variant, set_)
        if time_scale is not None and cycle_task is None:
            raise InputError("--time-scale: scales a cycle's times; give --cycle too")
        c, b, f = _case_problem(robot, case, bounds, fix)
        free = [k for k in b if k in PLACEMENT_VARIABLES]
        if plot is not None and len(free) < 2:
            raise InputError(f"--plot: the map around the optimum needs two free placement variables; free: {free}")
        task = _load_cycle(cycle_task, time_scale, law, space) if cycle_task else c.task(samples, law, space)
        check_problem(task, b, f, objective, measure, tolerance)
        t0 = perf_counter()
        with _computing(r, "optimising"), _progress(1, "generations") as advance:
            res = optimize_placement(r, task, b, f, objective=objective, measure=measure, seed=seed,  # type: ignore[arg-type]
                                     tolerance=tolerance, progress=lambda k, n: advance(1, n))  # fmt: skip
        wall = perf_counter() - t0
    except InputError as exc:
        _fail(exc)
    e = run_placement(r, task, res.optimum)
    what = f"cycle {task.name}" if cycle_task else f"{task.law.kind}, {task.space} space"
    held = ", ".join(f"{k} = {v:g}" for k, v in f.items() if k not in b) or "none"
    table = _table(f"{robot} ({r.variant or 'default'}): minimum-{res.measure} placement ({what}); held: {held}",
                   "quantity", "value")  # fmt: skip
    for k, v in res.optimum.items():
        _row(table, k, f"{v:.5g}")
    _row(table, res.measure, f"{res.energy:.5g} J")
    for k, v in e.breakdown_of(r.regeneration).items():
        _row(table, f"  {k}", f"{float(v[0]):.4g} J")
    _row(table, "evaluations", str(res.evaluations))
    _row(table, "wall time", f"{wall:.2f} s")
    _row(table, f"near-optimal (within {100 * res.tolerance:g} %)", f"{len(res.near_optimal)} evaluated placements")
    for k, (lo, hi) in res.region.items():
        _row(table, f"  {k} range", f"{lo:.4g} .. {hi:.4g}")
    console.print(table)
    best = task_with_timing(task, res.optimum.get("T"), res.optimum.get("accel_fraction"))
    record = _record(r, best, placement={k: res.optimum[k] for k in PLACEMENT_VARIABLES})
    if json_file:
        _write_json(json_file, {
            **record, "optimum": res.optimum, "energy": res.energy,
            "measure": res.measure, "objective": res.objective, "evaluations": res.evaluations,
            "wall_time": wall, "seed": res.seed, "tolerance": res.tolerance, "bounds": res.bounds, "fixed": f,
            "breakdown": {k: float(v[0]) for k, v in e.breakdown_of(r.regeneration).items()},
            "region": res.region, "near_optimal": res.near_optimal,
        })  # fmt: skip
    if plot:
        from .plots import plot_optimum

        _save_figure(plot_optimum(r, task, res), plot, record)


def run_placement(robot: RobotModel, task: Any, where: dict[str, float]) -> Any:
    """Energies of one placement given as a dict (timing variables applied to the law)."""
    from .cycles import task_energy
    from .optimize import task_with_timing

    task = task_with_timing(task, where.get("T"), where.get("accel_fraction"))
    return task_energy(robot, task, *(np.array([where[k]]) for k in ("d", "phi", "theta", "z")))


@app.command()
def pareto(
    robot: RobotArg,
    case: CaseOpt = None,
    bounds: BoundsOpt = None,
    fix: FixOpt = None,
    t_max: Annotated[Optional[float], typer.Option(parser=Duration, help="longest execution time [s], > the case's T (default: 4 x the paper's)")] = None,
    points: Annotated[int, typer.Option(parser=Whole(1, 1000), help="number of execution times, 1..1000")] = 7,
    free_accel: Annotated[bool, typer.Option(help="optimise t1/T = t3/T too (trapezoidal law)")] = True,
    seed: SeedOpt = 0,
    law: LawOpt = None,
    space: SpaceOpt = None,
    samples: SamplesOpt = None,
    variant: VariantOpt = None,
    set_: SetOpt = None,
    out: Annotated[Optional[Path], typer.Option(help="folder for the table, NetCDF and plot")] = None,
    threads: ThreadsOpt = None,
) -> None:
    """Minimum energy against execution time (Pareto front), with the optimal acceleration fraction."""
    set_threads(threads)
    from .optimize import front_bounds, pareto_front

    try:
        if out is not None:
            check_output_dir(out, "--out")
        r = _robot(robot, variant, set_)
        c, b, f = _case_problem(robot, case, bounds, fix)
        task = c.task(samples, law, space)
        T0 = task.law.T
        if t_max is not None and not t_max > T0:
            raise InputError(f"--t-max {t_max:g}: must be > the case's execution time T = {T0:g} s")
        Ts = np.linspace(T0, t_max if t_max is not None else 4 * T0, points)
        front_bounds(task, b, f, Ts, free_accel, ACCEL_BOUNDS)
        with _computing(r, "Pareto front"), _progress(points, "execution times") as advance:
            ds = pareto_front(r, task, b, f, Ts, free_accel=free_accel, seed=seed, progress=lambda k, n: advance(1))
    except InputError as exc:
        _fail(exc)
    df = ds.to_dataframe().reset_index()
    units = ", ".join(dict.fromkeys(ds[c].attrs["units"] for c in df.columns if "units" in ds[c].attrs))
    table = _table(f"{robot} ({r.variant or 'default'}): minimum energy against execution time "
                   f"({task.law.kind}, {task.space} space, L = {task.L:g} m) [{units}]", *df.columns)  # fmt: skip
    for row in df.itertuples(index=False):
        _row(table, *(f"{v:.4g}" for v in row))
    console.print(table)
    if out:
        from .plots import plot_pareto

        out.mkdir(parents=True, exist_ok=True)
        _save_map(ds, out / f"{r.name}_pareto.nc")
        record = _record(r, task, bounds=b, fixed=f, free_accel=free_accel, seed=seed)
        path = out / f"{r.name}_pareto.csv"
        path.write_text("\n".join(comment_lines(record)) + "\n" + df.to_csv(index=False))
        _say(f"wrote {path}")
        _save_figure(plot_pareto(ds), out / f"{r.name}_pareto.png", record)

from . import cli_study  # noqa: E402,F401  (registers the study commands)


def run() -> None:
    """The ``taskenergy`` console script: :data:`app`, then the process ends at once.

    Every output is written and closed when a command returns, so nothing is left for the
    interpreter's tear-down (freeing every module and the compiled code) but time: 0.35 s of a
    1.4 s warm ``trajectory`` (2026-12-16).  The exit code is typer's; stdout and stderr are
    flushed first.  A child compiling ahead finishes its compile into the cache and ends when
    its stdin closes.
    """
    try:
        app()
        code = 0
    except SystemExit as stop:
        code = stop.code
    if isinstance(code, str):  # sys.exit("message"), as Python prints it
        print(code, file=sys.stderr)
        code = 1
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BrokenPipeError:  # the reader has gone (``| head``): nothing more to say to it
        code = code or 1
    os._exit(code or 0)
