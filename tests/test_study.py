"""Design studies: the same store whatever the scheduler, after an interruption or a killed
worker; each design's minimum is the map's; failures reported, bad files refused by key."""

from __future__ import annotations

import os
import re
import shutil
import signal
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from taskenergy import cli_study  # noqa: F401  (registers the study commands)
from taskenergy import study as st
from taskenergy._jit import cache_folder
from taskenergy.cases import cases_for
from taskenergy.cli import app
from taskenergy.cycles import CycleTask
from taskenergy.errors import InputError
from taskenergy.motion import MotionLaw
from taskenergy.optimize import optimize_placement
from taskenergy.robots import get_robot
from taskenergy.summary import extrema
from taskenergy.sweep import energy_map

#: 3 x 2 x 2 = 12 designs, each a 5 x 5 map of 10-sample moves, 2 designs a block: 6 blocks.
STUDY = """
robot = "scara"
variant = "paper"
block = 2
[task]
case = "poly3-joint"
samples = {samples}
[placements]
d = [0.35, 0.65, {points}]
theta = [0.0, 3.1416, {points}]
phi = 0.0
z = -0.1
[reference]
d = 0.5
phi = 0.0
theta = 1.5708
z = -0.1
[design]
m_p = [0.0, 1.0, 2.0]
"k_r[1]" = [0.0125, 0.01]
T = [0.6, 0.8]
"""

SMALL = STUDY.format(samples=10, points=5)
#: The same designs with ~0.1 s of work each, so that a killed worker dies inside a block.
SLOW = STUDY.format(samples=5000, points=15)


def store_files(path: Path) -> dict[str, bytes]:
    """Every file of a store, by relative path: metadata, chunks, attributes."""
    return {str(f.relative_to(path)): f.read_bytes() for f in sorted(path.rglob("*")) if f.is_file()}


@pytest.fixture(scope="module")
def cluster():
    """A 2-worker LocalCluster (processes, one thread each) reached by its tcp:// address;
    its workers use this process's kernel cache."""
    from dask.distributed import LocalCluster

    env = {"NUMBA_CACHE_DIR": str(cache_folder()), "NUMBA_NUM_THREADS": "1"}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40, env=env) as c:  # fmt: skip
        yield c


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The small study computed synchronously, in this process."""
    out = tmp_path_factory.mktemp("sync") / "s.zarr"
    report = st.run_study(st.parse_study(SMALL), out, scheduler="synchronous")
    assert (report.blocks, report.computed, report.failures) == (6, 6, [])
    return out


def test_local_cluster_gives_the_same_store(reference, tmp_path):
    out = tmp_path / "l.zarr"
    report = st.run_study(st.parse_study(SMALL), out, scheduler="local", workers=2)
    assert report.computed == 6
    assert store_files(out) == store_files(reference)


def test_interrupted_then_resumed_gives_the_same_store(reference, cluster, tmp_path):
    out, written = tmp_path / "i.zarr", []

    def stop_after_two(k, failure):
        written.append(k)
        if len(written) == 2:
            raise KeyboardInterrupt

    study = st.parse_study(SMALL)
    with pytest.raises(KeyboardInterrupt):
        st.run_study(study, out, scheduler=cluster.scheduler_address, progress=stop_after_two)
    assert int(st.open_study(out).done.sum()) == 2 * 2
    report = st.run_study(study, out, scheduler=cluster.scheduler_address)
    assert (report.skipped, report.computed) == (2, 4)
    assert store_files(out) == store_files(reference)


def test_killed_worker_costs_only_its_block(cluster, tmp_path):
    import threading

    from dask.distributed import Client

    study = st.parse_study(SLOW)
    st.run_study(study, tmp_path / "s.zarr", scheduler="synchronous")
    killed: list[int] = []

    def kill_a_busy_worker(client: Client, running: threading.Event) -> None:
        """SIGKILL the first worker seen holding a block of the study, while the run goes on."""
        while running.is_set() and not killed:
            busy = [w for w, keys in client.processing().items() if any(str(k).startswith("study-") for k in keys)]
            if busy:
                pid = client.run(os.getpid, workers=busy[:1])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.005)

    running = threading.Event()
    running.set()
    with Client(cluster.scheduler_address) as client:
        killer = threading.Thread(target=kill_a_busy_worker, args=(client, running))
        killer.start()
        try:
            report = st.run_study(study, tmp_path / "k.zarr", scheduler=cluster.scheduler_address)
        finally:
            running.clear()
            killer.join()
    assert killed, "no worker was seen holding a block"
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    assert (report.computed, report.failures) == (6, [])
    assert store_files(tmp_path / "k.zarr") == store_files(tmp_path / "s.zarr")


def test_design_minimum_is_the_maps(reference):
    ds = st.open_study(reference)
    robot = get_robot("scara", "paper", {"m_p": 2.0, "k_r[1]": 0.01})
    base = cases_for("scara")["poly3-joint"].task(10)
    task = base.model_copy(update={"law": MotionLaw(kind="poly3", T=0.8)})
    grid = {"d": np.linspace(0.35, 0.65, 5), "theta": np.linspace(0.0, 3.1416, 5), "phi": 0.0, "z": -0.1}
    row = extrema(energy_map(robot, task, **grid))[0]
    design = ds.sel(m_p=2.0, k_r_1=0.01, T=0.8)
    for key in ("E_min", "d_min", "theta_min", "E_max"):
        assert float(design[key]) == row[key], key
    at_ref = energy_map(robot, task, d=0.5, phi=0.0, theta=1.5708, z=-0.1)
    assert float(design.E_ref) == float(at_ref.energy)
    assert bool(design.done) and float(design.feasible_fraction) > 0
    assert ds.attrs["study_file"] == SMALL and ds.attrs["variant"] == "paper"


def test_kept_maps_are_the_designs_maps(tmp_path):
    st.run_study(st.parse_study("keep_maps = true\n" + SMALL), tmp_path / "m.zarr", scheduler="synchronous")
    design = st.open_study(tmp_path / "m.zarr").sel(m_p=1.0, k_r_1=0.0125, T=0.6)
    robot = get_robot("scara", "paper", {"m_p": 1.0})
    task = cases_for("scara")["poly3-joint"].task(10).model_copy(update={"law": MotionLaw(kind="poly3", T=0.6)})
    ds = energy_map(robot, task, d=np.linspace(0.35, 0.65, 5), theta=np.linspace(0.0, 3.1416, 5), phi=0.0, z=-0.1)
    assert design.energy.dims == ("d", "theta")
    np.testing.assert_array_equal(design.energy.values, ds.energy.values)
    np.testing.assert_array_equal(design.feasible.values, ds.feasible.values)


def test_failing_block_is_reported_and_the_rest_written(reference, tmp_path, monkeypatch):
    compute = st.evaluate_design

    def fails_at_one_design(study, robot, task):
        if robot.params.m_p == 1.0 and robot.params.k_r[0] == 0.01 and task.law.T == 0.8:
            raise RuntimeError("drive model blew up")
        return compute(study, robot, task)

    monkeypatch.setattr(st, "evaluate_design", fails_at_one_design)
    out, study = tmp_path / "f.zarr", st.parse_study(SMALL)
    report = st.run_study(study, out, scheduler="synchronous")
    assert report.computed == 5 and len(report.failures) == 1
    failure = report.failures[0]
    assert failure.designs == "m_p = 1.0, k_r_1 = 0.01, T = 0.6..0.8"
    assert "drive model blew up" in failure.error
    ds, ref = st.open_study(out), st.open_study(reference)
    assert int(ds.done.sum()) == 10 and not ds.done.sel(m_p=1.0, k_r_1=0.01).any()
    written = ds.done.values
    np.testing.assert_array_equal(ds.E_min.values[written], ref.E_min.values[written])
    monkeypatch.undo()
    again = st.run_study(study, out, scheduler="synchronous")
    assert (again.skipped, again.computed) == (5, 1)
    assert store_files(out) == store_files(reference)


def test_optimize_study_equals_the_optimiser(tmp_path):
    text = SMALL.replace('d = [0.35, 0.65, 5]', 'd = "0.35:0.65"').replace('theta = [0.0, 3.1416, 5]',
                                                                          'theta = "0.0:3.1416"')  # fmt: skip
    text = text.replace("[design]\nm_p = [0.0, 1.0, 2.0]", "[design]\nm_p = [0.0, 2.0]").replace(
        '"k_r[1]" = [0.0125, 0.01]\nT = [0.6, 0.8]\n', "").replace("z = -0.1\n[ref", "z = -0.1\noptimize = true\n[ref")  # fmt: skip
    st.run_study(st.parse_study(text), tmp_path / "o.zarr", scheduler="synchronous")
    ds = st.open_study(tmp_path / "o.zarr")
    robot = get_robot("scara", "paper", {"m_p": 2.0})
    res = optimize_placement(robot, cases_for("scara")["poly3-joint"].task(10),
                             {"d": (0.35, 0.65), "theta": (0.0, 3.1416)}, {"phi": 0.0, "z": -0.1})  # fmt: skip
    assert float(ds.E_min.sel(m_p=2.0)) == res.energy
    assert float(ds.d_min.sel(m_p=2.0)) == res.optimum["d"]


def test_rtol_study_equals_the_rtol_map(tmp_path):
    """[task] rtol: each design's E_min is the minimum of `energy_map(..., rtol=)`, E_ref that of
    `simulate(..., rtol=)` at the reference, and the store keeps rtol and the error estimate."""
    from taskenergy.sweep import simulate

    text = SMALL.replace("samples = 10", "rtol = 1e-3").replace("T = [0.6, 0.8]", "T = [0.8]")
    text = text.replace("m_p = [0.0, 1.0, 2.0]", "m_p = [2.0]")
    st.run_study(st.parse_study(text), tmp_path / "r.zarr", scheduler="synchronous")
    ds = st.open_study(tmp_path / "r.zarr").sel(m_p=2.0, k_r_1=0.01, T=0.8)
    robot = get_robot("scara", "paper", {"m_p": 2.0, "k_r[1]": 0.01})
    task = cases_for("scara")["poly3-joint"].task()
    grid = dict(d=np.linspace(0.35, 0.65, 5), theta=np.linspace(0.0, 3.1416, 5), phi=0.0, z=-0.1)
    ref_map = energy_map(robot, task, rtol=1e-3, **grid)
    assert float(ds.E_min) == extrema(ref_map)[0]["E_min"]
    assert float(ds.error_estimate) == ref_map.attrs["error_estimate"] <= 0.5e-3
    at = simulate(robot, task, d=0.5, phi=0.0, theta=1.5708, z=-0.1, rtol=1e-3)
    assert float(ds.E_ref) == pytest.approx(at.energy, rel=1e-12)
    assert ds.attrs["rtol"] == 1e-3
    with pytest.raises(InputError, match="study.task.rtol.*study.design.samples"):
        st.parse_study(text.replace("T = [0.8]", "samples = [10, 20]"))


CYCLE = """
robot = "scara"
[task]
cycle = "{cycle}"
samples = 20
[placements]
d = [0.35, 0.6, 4]
theta = [0.0, 3.0, 4]
phi = 0.0
z = -0.1
[design]
time_scale = [0.8, 1.0]
m_p = [0.0, 2.0]
"""


def test_cycle_study_equals_the_cycle_map(tmp_path):
    """[task] cycle (a file next to the study file) with a time_scale axis: each E_min is the minimum of
    the energy map of that cycle, scaled; a cycle edited since refuses to resume."""
    adept = resources.files("taskenergy").joinpath("data/cycles/adept.toml").read_text()
    (tmp_path / "my.toml").write_text(adept)
    (tmp_path / "s.toml").write_text(CYCLE.format(cycle="my.toml"))
    study = st.load_study(tmp_path / "s.toml")
    st.run_study(study, tmp_path / "c.zarr", scheduler="synchronous")
    ds = st.open_study(tmp_path / "c.zarr")
    cycle = CycleTask(**(CycleTask.builtin("adept").scaled(0.8).model_dump() | {"n_samples": 20}))
    grid = dict(d=np.linspace(0.35, 0.6, 4), theta=np.linspace(0.0, 3.0, 4), phi=0.0, z=-0.1)
    expect = extrema(energy_map(get_robot("scara", None, {"m_p": 2.0}), cycle, **grid))[0]["E_min"]
    assert float(ds.E_min.sel(time_scale=0.8, m_p=2.0)) == expect
    assert ds.attrs["cycle"] == "adept" and ds.attrs["cycle_time"] == pytest.approx(0.7)
    (tmp_path / "my.toml").write_text(adept.replace("dwell = 0.05", "dwell = 0.06", 1))
    with pytest.raises(InputError, match="different study"):
        st.run_study(st.load_study(tmp_path / "s.toml"), tmp_path / "c.zarr", scheduler="synchronous")


@pytest.mark.parametrize(("old", "new", "named"), [
    ("samples = 20", "L = 0.2", "study.task.L"),
    ("time_scale = [0.8, 1.0]", "T = [0.8, 1.0]", "study.design.T"),
    ("samples = 20", "rtol = 1e-3", "study.task.rtol"),
    ("samples = 20", 'case = "poly3-joint"', "study.task.case"),
    ('cycle = "adept"\n', "", "study.design.time_scale"),
    ('cycle = "adept"', 'cycle = "nope"', "study.task.cycle"),
    ("time_scale = [0.8, 1.0]", 'time_scale = ["0.8", "1.0"]', "study.design.time_scale = '0.8'"),
])  # fmt: skip
def test_bad_cycle_study_is_one_error_naming_the_key(old, new, named):
    text = CYCLE.format(cycle="adept")
    assert old in text
    with pytest.raises(InputError) as err:
        st.parse_study(text.replace(old, new, 1))
    assert named in str(err.value) and "\n" not in str(err.value)


BAD = [
    ('robot = "scara"', 'robot = "scarab"', "study.robot: unknown robot 'scarab'"),
    ('variant = "paper"', 'variant = "nopaper"', "study.variant = 'nopaper': robot 'scara' has no such variant"),
    ("block = 2", "block = 0", "study.block"),
    ("block = 2", "colour = 2", "study.colour"),
    ("samples = 10", "samples = 2", "study.task.samples"),
    ("case = \"poly3-joint\"", 'case = "nope"', "study.task.case"),
    ("d = [0.35, 0.65, 5]", "d = [0.35, 0.65]", "study.placements.d"),
    ("d = [0.35, 0.65, 5]", "d = [-0.35, 0.65, 5]", "study.placements.d"),
    ("d = [0.35, 0.65, 5]", 'd = "0.35:0.65"', "study.placements.d"),
    ("d = [0.35, 0.65, 5]", "d = [0.5, 0.5, 5]", "study.placements.d = [0.5, 0.5, 5]: expected [start, stop, n], "
                                                 "start and stop finite and different"),
    ("d = [0.35, 0.65, 5]\ntheta = [0.0, 3.1416, 5]", 'd = "0.65:0.35"\ntheta = 1.0\noptimize = true',
     "study.placements.d = 0.65:0.35: need 0.0 <= low < high"),
    ("z = -0.1\n[ref", "[ref", "study.placements: missing ['z']"),
    ("theta = 1.5708", "theta = true", "study.reference.theta"),
    ("m_p = [0.0, 1.0, 2.0]", "m_p = [0.0, -1.0]", "study.design.m_p = -1.0"),
    ("m_p = [0.0, 1.0, 2.0]", "m_x = [0.0, 1.0]", "study.design.m_x"),
    ("m_p = [0.0, 1.0, 2.0]", "m_p = []", "study.design"),
    ("m_p = [0.0, 1.0, 2.0]", 'm_p = [0.0, "heavy"]', "study.design.m_p"),
    ("m_p = [0.0, 1.0, 2.0]", 'm_p = ["0.0", "1.0"]', "study.design.m_p = 0.0: scara.m_p = '0.0': a string"),
    ("T = [0.6, 0.8]", "T = [0.6, 0.0]", "study.design.T = 0.0"),
    ("T = [0.6, 0.8]", 'T = ["0.6", "0.8"]', "study.design.T = '0.6': a string is not a number"),
    ("T = [0.6, 0.8]", 'reverse = ["yes", "no"]', "study.design.reverse = 'yes': a string is not a boolean"),
    ("samples = 10", "samples = 10\naccel = 0.5",
     "study.task.accel: only the trapezoidal law has acceleration phases, not 'poly3'"),
    ("T = [0.6, 0.8]", "decel = [0.2, 0.3]", "study.design.decel = 0.2: decel: only the trapezoidal law"),
    ('"k_r[1]" = [0.0125, 0.01]', '"k_r[4]" = [0.0125]', "study.design.k_r[4]"),
    ("block = 2", "block = 2\nkeep_maps = true\n[x", "not valid TOML"),
    ("samples = 10", "samples = 10\nrtol = 1e-3", "study.task.rtol"),
    ("samples = 10", "rtol = 0.5", "study.task.rtol"),
]


@pytest.mark.parametrize(("old", "new", "named"), BAD)
def test_bad_study_file_is_one_error_naming_the_key(old, new, named):
    assert old in SMALL
    with pytest.raises(InputError) as err:
        st.parse_study(SMALL.replace(old, new, 1))
    assert named in str(err.value) and "\n" not in str(err.value)


def test_cli_study_threads_change_nothing_but_the_time(tmp_path, monkeypatch):
    """``--threads`` spreads a block's placements: the store's numbers are the same bits for 1
    and 2 threads; 0 threads is refused in one line naming the option."""
    from taskenergy import parallel, pipeline

    runner = CliRunner()
    study_file = tmp_path / "s.toml"
    study_file.write_text(SMALL.replace("m_p = [0.0, 1.0, 2.0]", "m_p = [0.0, 2.0]"))
    stores, seen = [], []
    spread = pipeline.for_blocks
    monkeypatch.setattr(pipeline, "for_blocks", lambda *a, **kw: (seen.append(parallel.threads()), spread(*a, **kw))[1])
    for threads in ("1", "2"):
        stores.append(tmp_path / f"t{threads}.zarr")
        res = runner.invoke(app, ["study", str(study_file), "--out", str(stores[-1]), "--scheduler", "synchronous",
                                  "--threads", threads])  # fmt: skip
        assert res.exit_code == 0, res.output
    assert 1 in seen and 2 in seen and parallel.threads() == parallel.default_threads()  # restored after
    one, two = (st.open_study(p) for p in stores)
    for name in one.data_vars:
        np.testing.assert_array_equal(one[name].values, two[name].values, err_msg=name)
    res = runner.invoke(app, ["study", str(study_file), "--out", str(tmp_path / "t0.zarr"), "--threads", "0"])
    assert res.exit_code == 2 and "--threads" in res.output and res.output.count("\n") == 1


def test_cli_study_resumes_plots_and_refuses_bad_input(tmp_path):
    runner = CliRunner()
    study_file = tmp_path / "s.toml"
    study_file.write_text(SMALL.replace("m_p = [0.0, 1.0, 2.0]", "m_p = [0.0]"))
    out, fig = tmp_path / "s.zarr", tmp_path / "s.png"
    args = ["study", str(study_file), "--out", str(out), "--scheduler", "synchronous"]
    res = runner.invoke(app, [*args, "--plot", str(fig)])
    assert res.exit_code == 0, res.output
    assert "2 blocks computed" in res.output and fig.stat().st_size > 0
    res = runner.invoke(app, args)
    assert res.exit_code == 0 and "0 blocks computed, 2 already done" in res.output
    res = runner.invoke(app, ["study-plot", str(out), "--out", str(tmp_path / "p.svg")])
    assert res.exit_code == 0 and (tmp_path / "p.svg").exists()
    for bad, named in ((["--scheduler", "tcp:/nowhere"], "--scheduler"), (["--workers", "0"], "--workers"),
                       (["--workers", "2"], "--workers")):  # fmt: skip
        res = runner.invoke(app, [*args, *bad])
        assert res.exit_code == 2 and named in res.output and "Traceback" not in res.output
    study_file.write_text(SMALL.replace("m_p = [0.0, 1.0, 2.0]", "m_p = [-1.0]"))
    res = runner.invoke(app, [*args, "--restart"])
    assert res.exit_code == 2 and res.output.count("\n") == 1 and "study.design.m_p" in res.output
    study_file.write_text(SMALL)
    res = runner.invoke(app, ["study", str(study_file), "--out", str(tmp_path)])
    assert res.exit_code == 2 and "--out" in res.output


#: A study of a robot card given by a path relative to the study file: 2 designs, 1 a block.
CARD_STUDY = """
robot = "k2/scara-urdf.toml"
block = 1
[task]
samples = 10
[placements]
d = [0.35, 0.65, 3]
theta = [0.0, 3.1416, 3]
phi = 0.0
z = -0.1
[design]
m_p = [0.0, 1.0]
"""


def test_resume_refuses_an_edited_robot_card(tmp_path, monkeypatch):
    """The card path is the study file's folder's, kept resolved; a card or URDF edited between
    an interrupted run and its resume is refused in one line (the robot's definition is part of
    what a store is resumed on), an unchanged one resumes."""
    from taskenergy.robots.card import Card

    shipped = Card.load("scara-urdf")
    (tmp_path / "k2").mkdir()
    card, urdf = tmp_path / "k2" / "scara-urdf.toml", tmp_path / "k2" / "scara.urdf"
    card.write_text(shipped.path.read_text())
    urdf.write_text(shipped.urdf.read_text())
    (tmp_path / "s.toml").write_text(CARD_STUDY)
    monkeypatch.chdir(tmp_path / "k2")  # not the study file's folder
    out = tmp_path / "k.zarr"

    def stop_after_one(k, failure):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        st.run_study(st.load_study(tmp_path / "s.toml"), out, scheduler="synchronous", progress=stop_after_one)
    assert st.open_study(out).attrs["robot_file"] == str(card.resolve())
    for path, old, new in ((card, "\ng = 9.81", "\ng = 20.0"), (urdf, 'mass value="1.0"', 'mass value="1.5"')):
        text = path.read_text()
        assert old in text
        path.write_text(text.replace(old, new, 1))
        with pytest.raises(InputError, match=r"different study: the robot's model .* robot_definition") as err:
            st.run_study(st.load_study(tmp_path / "s.toml"), out, scheduler="synchronous")
        assert "\n" not in str(err.value)
        path.write_text(text)
    report = st.run_study(st.load_study(tmp_path / "s.toml"), out, scheduler="synchronous")
    assert (report.skipped, report.computed) == (1, 1)


def test_study_file_not_text_or_a_folder_is_one_error(tmp_path):
    (tmp_path / "bin.toml").write_bytes(b"\x7fELF\x02\x01\x01\x00\xd0\xff\xfe" * 20)
    with pytest.raises(InputError, match=r"^study file .*bin.toml: not a UTF-8 TOML file$"):
        st.load_study(tmp_path / "bin.toml")
    with pytest.raises(InputError, match=r"^study file .*: is a folder, expected a study TOML file$"):
        st.load_study(tmp_path)


@pytest.mark.parametrize(("damage", "problem"), [
    (lambda out: shutil.rmtree(out / "done"), "array 'done' is missing"),
    (lambda out: (out / "E_min" / "zarr.json").write_text("garbage"), "array 'E_min' is unreadable: JSONDecodeError"),
])  # fmt: skip
def test_damaged_store_is_one_error(reference, tmp_path, damage, problem):
    """A store with an array gone or its metadata unreadable: resuming it, summarising or plotting
    it is one line naming the store (no KeyError or JSONDecodeError traceback), exit code 2."""
    out = tmp_path / "s.zarr"
    shutil.copytree(reference, out)
    damage(out)
    message = f"{out}: not a complete taskenergy study store ({problem}"
    with pytest.raises(InputError, match=re.escape(message)):
        st.run_study(st.parse_study(SMALL), out, scheduler="synchronous")
    (tmp_path / "s.toml").write_text(SMALL)
    for args in (["study", str(tmp_path / "s.toml"), "--out", str(out), "--scheduler", "synchronous"],
                 ["study-plot", str(out), "--out", str(tmp_path / "p.png")]):  # fmt: skip
        res = CliRunner().invoke(app, args)
        assert res.exit_code == 2 and res.output.count("\n") == 1 and message in " ".join(res.output.split())


def test_local_cluster_workers_ignore_ctrl_c():
    """Ctrl-C reaches the workers too: they ignore it (the client stops the cluster), instead of
    each logging a traceback."""
    from dask.distributed import default_client

    with st._scheduler("local", 1):
        ignored = default_client().run(lambda: signal.getsignal(signal.SIGINT) is signal.SIG_IGN)
    assert list(ignored.values()) == [True]


def test_cli_interrupt_and_unreachable_scheduler_are_one_line(tmp_path, monkeypatch):
    """Ctrl-C before the store is made says nothing was written (exit 130); a tcp:// address where
    no scheduler answers names --scheduler (exit 2)."""
    (tmp_path / "s.toml").write_text(SMALL)
    args = ["study", str(tmp_path / "s.toml"), "--out", str(tmp_path / "s.zarr")]

    def interrupted(study):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(st, "warm_kernels", interrupted)
        res = CliRunner().invoke(app, [*args, "--scheduler", "synchronous"])
    assert res.exit_code == 130 and res.output.count("\n") == 1 and "nothing written" in res.output
    assert not (tmp_path / "s.zarr").exists()
    monkeypatch.setattr(st, "CONNECT_TIMEOUT", "1s")
    res = CliRunner().invoke(app, [*args, "--scheduler", "tcp://127.0.0.1:1"])
    assert res.exit_code == 2 and res.output.count("\n") == 1
    assert "--scheduler tcp://127.0.0.1:1: no Dask scheduler reached" in res.output


def test_store_opens_with_xarray_as_the_docs_say(reference):
    """docs/studies.md's ``xarray.open_zarr(path, consolidated=False)`` opens a store without a
    warning (the stores have no consolidated metadata)."""
    import warnings

    import xarray as xr

    docs = (Path(__file__).parents[1] / "docs" / "studies.md").read_text()
    assert "xarray.open_zarr(path, consolidated=False)" in docs
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert "E_min" in xr.open_zarr(reference, consolidated=False)
