"""The command line as a hostile user meets it: every input checked at the edge,
one line and exit code 2 for bad input, never a traceback; provenance that
replays; units that stay visible."""

from __future__ import annotations

import contextlib
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from taskenergy import __version__
from taskenergy.cli import app

runner = CliRunner()

#: Cheap base invocations: one placement, or a 2 x 2 grid of 10-sample trajectories.
BASE = {
    "trajectory": ["trajectory", "par4", "--d", "0.1", "--phi", "0.5", "--theta", "1.0"],
    "map": ["map", "scara", "--grid", "2", "--samples", "10"],
    "cycle": ["cycle", "par4"],
    "optimize": ["optimize", "scara", "--samples", "10", "--fix", "theta=0.5"],
    "pareto": ["pareto", "scara", "--samples", "10", "--points", "1", "--fix", "theta=0.5"],
    "show": ["show", "par4"],
}

#: Options each command takes a value for, and what they mean.
OPTIONS = {
    "trajectory": ["--threads", "--d", "--theta", "--phi", "--z", "--length", "--time", "--accel", "--decel", "--law",
                   "--space", "--samples", "--set", "--json", "--csv", "--plot", "--variant"],
    "map": ["--threads", "--case", "--d", "--theta", "--length", "--time", "--grid", "--samples", "--law", "--space",
            "--set", "--out", "--variant"],
    "cycle": ["--threads", "--task", "--d", "--phi", "--theta", "--z", "--time-scale", "--law", "--space", "--set", "--json"],
    "optimize": ["--threads", "--case", "--bounds", "--fix", "--objective", "--measure", "--seed", "--tolerance", "--cycle",
                 "--time-scale", "--law", "--space", "--samples", "--set", "--json", "--plot"],
    "pareto": ["--threads", "--case", "--bounds", "--fix", "--t-max", "--points", "--seed", "--law", "--space", "--samples",
               "--set", "--out"],
    "show": ["--variant", "--set"],
}  # fmt: skip


def _hostile_values(tmp: Path) -> st.SearchStrategy[str]:
    """Input classes: non-numbers, NaN, +-inf, zero, negative, huge, booleans, unknown
    names, malformed NAME=VALUE, and output paths that cannot be written."""
    a_file = tmp / "a_file.txt"
    a_file.write_text("x")
    binary = tmp / "binary.toml"
    binary.write_bytes(bytes(range(256)))
    numbers = st.sampled_from(["nan", "-nan", "inf", "-inf", "0", "-0", "-1", "1e308", "-1e308", "1e-320",
                               "99999999999999999999", "3", "0.5", "1e3", "2"])  # fmt: skip
    words = st.sampled_from(["", " ", "abc", "true", "False", "speed", "watts", "none", "None", "[m]", "x=y",
                             "q=1", "z=abc", "d=1:0", "d=nan:1", "d=0:inf", "T=0:1", "m_p=inf", "m_p=true",
                             "m_p=nan", "m_p=-1", "m_p=", "=1", "K_r[9]=3", "K_r[0]=3", "tau_max=1,2",
                             "nonexistent_param=1", "tei", "joint", "poly5", "1", "adept", "2:1:5", "0:1:1",
                             "0:1:100000000"])  # fmt: skip
    paths = st.sampled_from([str(a_file / "sub" / "x.json"), str(tmp), str(tmp / "x.unknownsuffix"),
                             str(binary), str(a_file), "/proc/version/x.png"])  # fmt: skip
    junk = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)
    return st.one_of(numbers, words, paths, junk, st.floats().map(repr), st.integers().map(str))


def _one_line_error(result) -> bool:
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    return len(lines) == 1 and lines[0].startswith("error: ")


@pytest.fixture(scope="module")
def hostile_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("hostile")


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_no_traceback_for_any_typed_input(data, hostile_dir):
    """Every command, one option with a hostile value: exit 0, 1 or 2, never an
    unhandled exception, and code 2 comes with exactly one 'error:' line."""
    command = data.draw(st.sampled_from(sorted(OPTIONS)))
    option = data.draw(st.sampled_from(OPTIONS[command]))
    value = data.draw(_hostile_values(hostile_dir))
    args = [*BASE[command], option, value]
    with contextlib.chdir(hostile_dir):  # relative output paths land there
        result = runner.invoke(app, args)
    assert result.exit_code in (0, 1, 2), (args, result.output)
    assert result.exception is None or isinstance(result.exception, SystemExit), (args, result.exception)
    assert "Traceback" not in result.output, args
    if result.exit_code == 2:
        assert _one_line_error(result), (args, result.stderr)


#: The issue's "silent wrong results" and "tracebacks", each now one line, exit 2,
#: naming the option or field.
REFUSED = [
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--time", "0"], "--time"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--time", "1e-300"], "--time"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--length", "0"], "--length"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--samples", "0"], "--samples"),
    (["map", "par4", "--samples", "0"], "--samples"),
    (["reproduce", "--samples", "0"], "--samples"),
    (["reproduce", "--samples", "8"], "task.n_samples"),  # a trapezoidal law takes 3 per phase
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--samples", "6"], "task.n_samples"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--accel", "1e-7"], "--accel"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--set", "m_p=inf"], "m_p"),
    (["map", "par4", "--set", "m_p=inf"], "m_p"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--set", "m_p=true"], "m_p"),
    (["optimize", "par4", "--objective", "speed"], "--objective"),
    (["optimize", "par4", "--fix", "speed=1"], "--fix"),
    (["optimize", "par4", "--fix", "z=abc"], "--fix"),
    (["optimize", "par4", "--fix", "theta=0.5", "--fix", "theta=0.7"], "theta given twice"),
    (["optimize", "par4", "--bounds", "d=0:0.2", "--bounds", "d=0:0.3"], "d given twice"),
    (["map", "par4", "--set", "m_p=1", "--set", "m_p=2"], "m_p given twice"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--time", "inf"], "--time"),
    (["map", "par4", "--grid", "100000"], "GiB"),
    (["optimize", "par4", "--measure", "watts"], "--measure"),
    (["optimize", "par4", "--tolerance", "-1"], "--tolerance"),
    (["pareto", "par4", "--points", "0"], "--points"),
    (["pareto", "par4", "--t-max", "nan"], "--t-max"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--plot", "{tmp}/x.unknown"], "--plot"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--json", "{tmp}"], "--json"),
    (["trajectory", "par4", "--d", "0.1", "--theta", "0", "--phi", "0", "--json", "{file}/x.json"], "--json"),
    (["map", "scara", "--out", "{file}"], "--out"),
    (["map", "scara", "--out", "/proc/taskenergy-out"], "cannot make a folder in /proc"),
    (["map", "par4", "--d", "a:b:c"], "--d 'a:b:c'"),
    (["cycle", "par4", "--task", "{binary}"], "UTF-8"),
    # a cycle's timing or TEI: tracebacks from inside scipy's search until 2026-12-25
    (["optimize", "par4", "--case", "1", "--cycle", "adept", "--bounds", "T=0.1:1"], "bounds.T"),
    (["optimize", "par4", "--case", "1", "--cycle", "adept", "--fix", "accel_fraction=0.2"], "fixed.accel_fraction"),
    (["optimize", "par4", "--case", "1", "--cycle", "adept", "--objective", "tei"], "objective = 'tei'"),
    # found by a smoke run over every command, 2026-12-25: tracebacks, or a conflict silently resolved
    (["optimize", "scara", "--fix", "d=0.5", "--fix", "theta=1.0"], "bounds: none"),
    (["pareto", "scara", "--fix", "d=0.5", "--fix", "theta=1.0"], "bounds: none"),
    (["pareto", "scara", "--bounds", "T=0.5:1"], "bounds.T"),
    (["pareto", "scara", "--fix", "T=1"], "fixed.T"),
    (["pareto", "scara", "--law", "trapezoidal", "--fix", "accel_fraction=0.3"], "fixed.accel_fraction"),
    (["pareto", "scara", "--t-max", "0.8"], "--t-max 0.8: must be >"),
    (["optimize", "scara", "--bounds", "d=0.3:0.6", "--fix", "d=0.4"], "d: both bounded and fixed"),
    (["pareto", "scara", "--bounds", "d=0.3:0.6", "--fix", "d=0.4"], "d: both bounded and fixed"),
    (["optimize", "scara", "--law", "poly3", "--bounds", "accel_fraction=0.1:0.5"], "accel_fraction: only the trapezoidal"),
    (["optimize", "scara", "--time-scale", "2"], "--time-scale"),
    (["trajectory", "scara", "--d", "0.5", "--theta", "0", "--law", "poly3", "--accel", "0.2"], "--accel"),
    (["map", "scara", "--set", "k_r[1]=0.01", "--set", "k_r=0.02"], "k_r given whole"),
    (["map", "scara", "--d", "0.3:0.3:3"], "--d '0.3:0.3:3'"),
    (["map", "scara", "--d", "0.3:inf:3"], "--d '0.3:inf:3'"),
    (["map", "scara", "--d", "0.5", "--theta", "1", "--out", "{tmp}/m"], "--out: a map of one placement"),
]  # fmt: skip


@pytest.mark.parametrize("args, named", REFUSED, ids=[" ".join(a[:1] + a[-2:]) for a, _ in REFUSED])
def test_bad_input_is_refused_before_computing(args, named, tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "binary.nc").write_bytes(b"CDF\x01\x00\xff\xfe")
    args = [a.format(tmp=tmp_path, file=tmp_path / "file", binary=tmp_path / "binary.nc") for a in args]
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    assert _one_line_error(result), result.stderr
    assert named in result.stderr
    assert "compiling" not in result.output and "wrote" not in result.output  # refused before any work


def test_version():
    for args in (["--version"], ["version"]):
        result = runner.invoke(app, args)
        assert result.exit_code == 0 and result.stdout.strip() == f"taskenergy {__version__}"


def test_units_are_visible_in_help_and_tables():
    help_text = runner.invoke(app, ["trajectory", "--help"]).stdout
    assert "[m]" in help_text and "[rad]" in help_text and "[s]" in help_text
    table = runner.invoke(app, ["trajectory", "scara", "--d", "0.4", "--theta", "0.5"]).stdout
    assert "energy [J]" in table and "peak |tau| q3 [N]" in table and "peak |tau| theta1 [N m]" in table


@pytest.mark.parametrize("command", ["optimize", "pareto"])
def test_a_case_whose_range_runs_downwards_bounds_the_search(tmp_path, command):
    """Par4 Case 3 gives z from -0.73 down to -1.23 m: the search runs inside that interval (it
    was refused as bounds whose low end is above the high end)."""
    args = [command, "par4", "--case", "3", "--samples", "20", "--fix", "theta=1.0"]
    if command == "optimize":
        args += ["--json", str(tmp_path / "opt.json")]
    else:
        args += ["--points", "2", "--t-max", "0.3", "--out", str(tmp_path)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    if command == "optimize":
        doc = json.loads((tmp_path / "opt.json").read_text())
        zs, bound = [doc["optimum"]["z"]], doc["bounds"]["z"]
    else:
        lines = (tmp_path / "par4_pareto.csv").read_text().splitlines()
        bound = json.loads(next(x for x in lines if x.startswith("# bounds.z:")).split(":", 1)[1])
        rows = [x.split(",") for x in lines if not x.startswith("#")]
        zs = [float(r[rows[0].index("z")]) for r in rows[1:]]
    assert bound == [-1.23, -0.73] and len(zs) and all(-1.23 <= z <= -0.73 for z in zs)


def test_replayed_optimum_gives_the_same_energy(tmp_path):
    """The JSON of an optimum carries the task (with the paper case's direction of
    travel); `trajectory` run from it reproduces the optimum's energy to 1e-12."""
    out = tmp_path / "opt.json"
    args = ["optimize", "par4", "--case", "1", "--samples", "40", "--fix", "phi=0.5", "--set", "m_p=0.3",
            "--json", str(out)]  # fmt: skip
    assert runner.invoke(app, args).exit_code == 0
    doc = json.loads(out.read_text())
    task, where = doc["task"], doc["placement"]
    assert task["direction"] == "P_B -> P_A"  # the paper's case 1 travels backwards
    replay = tmp_path / "replay.json"
    args = ["trajectory", doc["robot"], *(x for k in ("d", "phi", "theta", "z") for x in (f"--{k}", repr(where[k]))),
            "--length", repr(task["L"]), "--time", repr(task["law"]["T"]), "--law", task["law"]["kind"],
            "--accel", repr(task["law"]["accel_fraction"]), "--decel", repr(task["law"]["decel_fraction"]),
            "--samples", str(task["n_samples"]), "--space", task["space"],
            "--reverse" if task["reverse"] else "--forward",
            *(x for k, v in doc["overrides"].items() for x in ("--set", f"{k}={v}")), "--json", str(replay)]  # fmt: skip
    assert runner.invoke(app, args).exit_code == 0
    energy = json.loads(replay.read_text())["energy"]
    assert math.isclose(energy, doc["energy"], rel_tol=1e-12, abs_tol=0.0)
    # the direction matters: the forward task spends a different energy
    forward = [a if a != "--reverse" else "--forward" for a in args]
    runner.invoke(app, forward)
    assert abs(json.loads(replay.read_text())["energy"] - doc["energy"]) > 1e-6 * doc["energy"]


def test_overrides_are_recorded_in_every_output(tmp_path):
    import xarray as xr

    args = ["map", "scara", "--grid", "3", "--samples", "10", "--set", "m_p=0.7", "--out", str(tmp_path)]
    assert runner.invoke(app, args).exit_code == 0
    (nc,) = tmp_path.glob("scara_case*.nc")
    ds = xr.load_dataset(nc, engine="scipy")
    assert json.loads(ds.attrs["overrides"]) == {"m_p": 0.7}
    assert ds.attrs["variant"] == "default" and ds.attrs["taskenergy"] == __version__
    assert ds.attrs["direction"] in ("P_A -> P_B", "P_B -> P_A") and ds.attrs["n_samples"] == 10
    csv_path = tmp_path / "t.csv"
    args = ["trajectory", "scara", "--d", "0.4", "--theta", "0.5", "--set", "m_p=0.7", "--csv", str(csv_path)]
    assert runner.invoke(app, args).exit_code == 0
    lines = csv_path.read_text().splitlines()
    assert '# overrides: {"m_p": 0.7}' in lines
    header = next(line for line in lines if not line.startswith("#"))
    assert "q3 [m]" in header and "tau3 [N]" in header and "qd3 [m/s]" in header and "q1 [rad]" in header


def test_maps_out_of_reach_or_of_one_variable_give_nan_and_figures(tmp_path):
    """Tracebacks until 2026-12-25: the TEI summary of a map with no feasible placement
    (also in ``reproduce`` on a coarse grid), the figure of a map over one variable; and the
    ``reproduce --json`` record of how its maps were made."""
    far = runner.invoke(app, ["map", "scara", "--d", "2:3:3", "--theta", "0:3:3", "--samples", "20", "--tei"])
    assert far.exit_code == 0, far.output
    assert "9 of 9 placements infeasible" in far.stdout
    line = runner.invoke(app, ["map", "scara", "--d", "0.3:0.6:3", "--theta", "1", "--samples", "20", "--out", str(tmp_path)])
    assert line.exit_code == 0, line.output
    (figure,) = tmp_path.glob("scara_case*.png")
    assert figure.stat().st_size > 0
    doc_path = tmp_path / "rep.json"
    rep = runner.invoke(app, ["reproduce", "scara", "--grid", "2", "--samples", "20", "--json", str(doc_path)])
    assert rep.exit_code == 0, rep.output
    record = json.loads(doc_path.read_text())["provenance"]
    assert record["taskenergy"] == __version__ and (record["grid"], record["samples"]) == (2, 20)
    assert record["maps"] and all(m["n_samples"] == 20 and m["robot"] == "scara" for m in record["maps"].values())


def test_limits_flag_an_impossible_trajectory(tmp_path):
    """--time 0.002 (a 2 ms move) is flagged: unchecked without limits, NOT within them with limits set."""
    out = tmp_path / "t.json"
    base = ["trajectory", "scara", "--d", "0.4", "--theta", "0.5", "--time", "0.002", "--json", str(out)]
    result = runner.invoke(app, base)
    assert result.exit_code == 0 and "not checked" in result.stdout
    assert json.loads(out.read_text())["limits_checked"] is False
    result = runner.invoke(app, [*base, "--set", "tau_max=1000", "--set", "i_max=50"])
    doc = json.loads(out.read_text())
    assert "NOT FEASIBLE" in result.stdout and doc["limits_checked"] and doc["within_limits"] is False


def test_cycle_takes_law_and_space(tmp_path):
    energies = {}
    for law, space in (("poly5", "operational"), ("trapezoidal", "joint")):
        out = tmp_path / f"{law}.json"
        args = ["cycle", "scara", "--d", "0.45", "--law", law, "--space", space, "--json", str(out)]
        assert runner.invoke(app, args).exit_code == 0
        doc = json.loads(out.read_text())
        assert {s["law"]["kind"] for s in doc["task"]["segments"]} == {law}
        assert {s["space"] for s in doc["task"]["segments"]} == {space}
        energies[law] = doc["energy"]
    assert np.isfinite(list(energies.values())).all() and energies["poly5"] != energies["trapezoidal"]


def _console_script(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The ``taskenergy`` console script (``cli.run``, which ends the process without the
    interpreter's tear-down) in a process of its own, its output piped."""
    code = "from taskenergy.cli import run; run()"
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, capture_output=True, text=True)


def test_console_script_exit_codes_and_complete_output(tmp_path):
    """Through the console script: the whole piped output and the files are there, bad input is
    one line and exit 2, ``--version`` exit 0."""
    shown = _console_script("show", "scara", "--json", cwd=tmp_path)
    assert shown.returncode == 0 and json.loads(shown.stdout)["robot"] == "scara"
    done = _console_script("trajectory", "scara", "--d", "0.5", "--phi", "0", "--theta", "1.0", "--z", "-0.1",
                           "--samples", "20", "--json", "t.json", "--csv", "t.csv", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "t.json").read_text())["robot"] == "scara"
    assert (tmp_path / "t.csv").read_text().rstrip().count("\n") > 20
    bad = _console_script("trajectory", "scara", "--d", "0.5", "--phi", "0", "--theta", "1.0", "--z", "-0.1",
                          "--samples", "1", cwd=tmp_path)  # fmt: skip
    lines = [line for line in bad.stderr.splitlines() if line.strip()]
    assert bad.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ") and "--samples" in lines[0]
    version = _console_script("--version", cwd=tmp_path)
    assert version.returncode == 0 and version.stdout.strip() == f"taskenergy {__version__}"
