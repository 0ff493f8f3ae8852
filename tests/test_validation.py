"""Bad parameters and tasks are refused with an InputError that names the field."""

from __future__ import annotations

import numpy as np
import pytest

import taskenergy
from taskenergy.cycles import CycleTask
from taskenergy.errors import InputError
from taskenergy.motion import MotionLaw
from taskenergy.sweep import energy_map, simulate
from taskenergy.tasks import SegmentTask


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"r_u": -1}, "r_u"),
        ({"r_l": 0.0}, "r_l"),
        ({"OP": -0.2}, "OP"),
        ({"eta_d": 1.2}, "eta_d"),
        ({"eta_d": 0.0}, "eta_d"),
        ({"K_r": 0.5}, "K_r"),
        ({"m_p": -0.1}, "m_p"),
        ({"g": -9.81}, "g"),
        ({"R": -1.0}, "R"),
        ({"K_t": 0.0}, "K_t"),
        ({"regeneration": "sometimes"}, "regeneration"),
        ({"arm_gravity": "upside-down"}, "arm_gravity"),
        ({"no_such_parameter": 1.0}, "no_such_parameter"),
    ],
)
def test_bad_robot_parameter_is_named(overrides, field):
    with pytest.raises(InputError) as exc:
        taskenergy.get_robot("par4", None, overrides)
    assert field in str(exc.value)


def test_bad_parameter_in_with_overrides(par4):
    with pytest.raises(InputError, match="r_u"):
        par4.with_overrides(r_u=-1.0)


def test_parameters_are_frozen(par4):
    with pytest.raises(Exception):
        par4.params.r_u = 1.0
    assert par4.params.r_u == 0.375


def test_unknown_variant():
    with pytest.raises(InputError, match="no-such-variant"):
        taskenergy.get_robot("par4", "no-such-variant")


def test_unknown_robot():
    with pytest.raises(InputError, match="par99"):
        taskenergy.get_robot("par99")


def test_overrides_win_over_variant():
    r = taskenergy.get_robot("par4", "printed", {"arm_gravity": "potential"})
    assert r.params.arm_gravity == "potential" and r.params.ik_formula == "printed-arcsin"


@pytest.mark.parametrize(
    "values, field",
    [
        ({"L": 0.0}, "L"),
        ({"L": -0.1}, "L"),
        ({"n_samples": 1}, "n_samples"),
        ({"n_samples": 2}, "n_samples"),
        ({"n_samples": 8}, "task.n_samples = 8: need at least 9"),  # trapezoidal: 3 nodes per phase
        ({"law": {"T": 0.0}}, "T"),
        ({"law": {"T": -0.15}}, "T"),
        ({"law": {"accel_fraction": 0.6, "decel_fraction": 0.5}}, "accel_fraction + decel_fraction"),
        ({"bogus": 1}, "bogus"),
    ],
)
def test_bad_task_is_named(values, field):
    with pytest.raises(InputError) as exc:
        SegmentTask(**values)
    assert field in str(exc.value)


@pytest.mark.parametrize(
    "values, field",
    [
        ({"T": 0.0}, "T"),
        ({"T": -1.0}, "T"),
        ({"accel_fraction": 0.0}, "accel_fraction"),
        ({"decel_fraction": 1.0}, "decel_fraction"),
        ({"accel_fraction": 0.7, "decel_fraction": 0.4}, "accel_fraction + decel_fraction"),
    ],
)
def test_bad_motion_law_is_named(values, field):
    with pytest.raises(InputError) as exc:
        MotionLaw(**values)
    assert field in str(exc.value)


def test_triangular_law_is_allowed():
    """t1 + t3 = T (no cruise) is a valid law."""
    law = MotionLaw(accel_fraction=0.5, decel_fraction=0.5)
    s, sd, _ = law.profile(np.array([0.0, law.T / 2, law.T]))
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0], atol=1e-15)
    assert sd[1] == pytest.approx(2.0 / law.T)


@pytest.mark.parametrize("bad", [dict(d=-0.1), dict(phi=10.0), dict(z=np.nan), dict(theta=np.inf)])
def test_bad_placement_is_named(par4, task, bad):
    pl = {"d": 0.2, "phi": 0.0, "theta": 0.0, "z": -0.9, **bad}
    (name,) = bad
    with pytest.raises(InputError, match=name):
        simulate(par4, task, **pl)
    grid = {**pl, name: [pl[name]]}
    with pytest.raises(InputError, match=name):
        energy_map(par4, task, **grid)


@pytest.mark.parametrize(
    "change, named",
    [
        ({"n_samples": 8}, "cycle: n_samples = 8: need at least 9"),  # trapezoidal moves: 3 per phase
        ({"segments": [{"law": {"T": 0.1}}] * 2}, "cycle: segments: need 1 or"),
        ({"waypoints": [{"x": 0.1, "y": 0.0, "z": 0.0}] * 2, "segments": [{"law": {"T": 0.1}}]},
         "a move needs two distinct"),
    ],
)
def test_bad_cycle_names_its_rule_in_one_line(change, named):
    """A rule across a cycle's fields is refused with its own message, not the whole input."""
    with pytest.raises(InputError) as exc:
        CycleTask(**(CycleTask.builtin("adept").model_dump() | change))
    assert named in str(exc.value) and "{" not in str(exc.value) and "\n" not in str(exc.value)


# --------------------------------------------------------------------------
# Files read as written: one line naming the field by its full path
# --------------------------------------------------------------------------

STUDY = """
robot = "scara"
variant = "paper"
keep_maps = false
[task]
case = "poly3-joint"
samples = 30
T = 0.8
reverse = false
[placements]
d = 0.5
theta = [0.0, 1.0, 2]
phi = 0.0
z = -0.1
[design]
m_p = [0.0, 1.0]
"""

CYCLE = """
name = "two-points"
[[waypoints]]
x = -0.05
dwell = 0.1
[[waypoints]]
x = 0.05
[[segments]]
law = { kind = "trapezoidal", T = 0.2 }
"""


def _load(tmp_path, kind, edits):
    """A study, cycle or robot card (the shipped scara-urdf) with ``edits`` (old, new) applied
    once each, read from a file by the loader the CLI uses."""
    from taskenergy.robots.card import Card
    from taskenergy.study import load_study

    if kind == "card":
        src = Card.load("scara-urdf")
        (tmp_path / "scara.urdf").write_text(src.urdf.read_text())
        text = src.path.read_text()
    else:
        text = {"study": STUDY, "cycle": CYCLE}[kind]
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / f"{kind}.toml"
    path.write_text(text)
    return {"study": load_study, "cycle": CycleTask.find, "card": taskenergy.get_robot}[kind](str(path))


def _refused(tmp_path, kind, edits) -> str:
    with pytest.raises(InputError) as exc:
        _load(tmp_path, kind, edits)
    return str(exc.value)


@pytest.mark.parametrize(
    "kind, old, new, message",
    [
        ("study", "samples = 30", 'samples = "30"', "study.task.samples = '30': a string is not a number here"),
        ("study", "T = 0.8", 'T = "0.8"', "study.task.T = '0.8': a string is not a number here"),
        ("study", "reverse = false", 'reverse = "yes"', "study.task.reverse = 'yes': a string is not a boolean here"),
        ("study", "reverse = false", "reverse = 1", "study.task.reverse = 1: a number is not a boolean here"),
        ("study", "samples = 30", "samples = true", "study.task.samples = True: a boolean is not a number here"),
        ("study", "keep_maps = false", 'keep_maps = "true"', "study.keep_maps = 'true': a string is not a boolean here"),
        ("cycle", "x = -0.05", 'x = "-0.05"', "cycle.waypoints[0].x = '-0.05': a string is not a number here"),
        ("card", "\ng = 9.81", '\ng = "9.81"', "scara-urdf.g = '9.81': a string is not a number here"),
        ("card", "K_r = [80.0, 50.0, 50.0]", 'K_r = ["80", "50", "50"]',
         "scara-urdf.K_r = ['80', '50', '50']: a string is not a number here"),
    ],
)
def test_a_string_or_number_of_the_wrong_kind_is_refused(tmp_path, kind, old, new, message):
    """Pydantic's lax mode would read "30" as 30 and "yes" or 1 as true: each is one error."""
    assert _refused(tmp_path, kind, [(old, new)]) == message


@pytest.mark.parametrize(
    "kind, old, new, check",
    [
        ("study", "T = 0.8", "T = 1", lambda s: s.task.T == 1.0 and s.task_for({}).law.T == 1.0),
        ("study", "reverse = false", "reverse = true", lambda s: s.task.reverse is True),
        ("study", "keep_maps = false", "keep_maps = true", lambda s: s.keep_maps is True),
        ("study", "samples = 30", 'samples = 30\nlaw = "poly5"\nspace = "joint"',
         lambda s: s.task_for({}).law.kind == "poly5" and s.task_for({}).space == "joint"),
        ("cycle", "x = -0.05", "x = -1", lambda c: c.waypoints[0].x == -1.0),
        ("cycle", 'kind = "trapezoidal"', 'kind = "poly3"', lambda c: c.segments[0].law.kind == "poly3"),
        ("card", "\ng = 9.81", "\ng = 10", lambda r: r.params.g == 10.0),
        ("card", "K_r = [80.0, 50.0, 50.0]", "K_r = [80, 50, 50]", lambda r: r.params.K_r == (80.0, 50.0, 50.0)),
        ("card", 'friction_side = "motor"', 'friction_side = "joint"', lambda r: r.params.friction_side == "joint"),
    ],
)
def test_values_of_their_own_kind_still_load(tmp_path, kind, old, new, check):
    """Ints where floats belong (TOML's T = 1), booleans, words and Literal choices as before."""
    assert check(_load(tmp_path, kind, [(old, new)]))


@pytest.mark.parametrize(
    "kind, edits, message",
    [
        ("study", [(STUDY, "")],
         "study.robot: required, not given; study.placements: required, not given; study.design: required, not given"),
        ("study", [('robot = "scara"\n', "")], "study.robot: required, not given"),
        ("cycle", [('[[segments]]\nlaw = { kind = "trapezoidal", T = 0.2 }\n', "")], "cycle.segments: required, not given"),
        ("card", [("K_r = [80.0, 50.0, 50.0]", "")], "scara-urdf.K_r: required, not given"),
    ],
)
def test_a_missing_key_is_named_without_its_table(tmp_path, kind, edits, message):
    """A key not given is "required, not given", not the whole parent table as its value."""
    text = _refused(tmp_path, kind, edits)
    assert text == message and "{" not in text and "\n" not in text


@pytest.mark.parametrize(
    "kind, old, new, message",
    [
        ("cycle", "x = 0.05", "x = 0.05\ndwell = -0.1",
         "cycle.waypoints[1].dwell = -0.1: Input should be greater than or equal to 0"),
        ("cycle", 'kind = "trapezoidal"', 'kind = "poly7"',
         "cycle.segments[0].law.kind = 'poly7': Input should be 'trapezoidal', 'poly3' or 'poly5'"),
        ("cycle", "T = 0.2 }", "T = 0.2, accel_fraction = 0.6, decel_fraction = 0.6 }",
         "cycle.segments[0].law: accel_fraction + decel_fraction = 1.2 must be <= 1 (t1 + t3 <= T)"),
        ("study", "samples = 30", "samples = 2", "study.task.samples = 2: Input should be greater than or equal to 3"),
        ("study", "samples = 30", "samples = 30\ncolour = 1", "study.task.colour = 1: Extra inputs are not permitted"),
        ("card", "I_m = [5e-4, 4e-4, 1e-4]", "I_m = [5e-4, -4e-4, 1e-4]",
         "scara-urdf.I_m[1] = -0.0004: Input should be greater than or equal to 0"),
    ],
)
def test_a_nested_field_is_named_by_its_full_path_once(tmp_path, kind, old, new, message):
    """A field of a nested table is one part with its whole path (``[i]`` for list entries),
    not the parent's table followed by the nested model's own message."""
    assert _refused(tmp_path, kind, [(old, new)]) == message


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: SegmentTask(law={"T": 0.0}), "task.law.T = 0.0: Input should be greater than or equal to 0.001"),
        (lambda: SegmentTask(law={"T": 0.2, "accel_fraction": 0.7, "decel_fraction": 0.7}),
         "task.law: accel_fraction + decel_fraction = 1.4 must be <= 1 (t1 + t3 <= T)"),
        (lambda: taskenergy.get_robot("par4", None, {"tau_max": -1.0}),
         "par4.tau_max = -1.0: Input should be greater than 0"),
        (lambda: taskenergy.get_robot("par4", None, {"tau_max": (1.0, -1.0)}),
         "par4.tau_max[1] = -1.0: Input should be greater than 0"),
    ],
)
def test_a_nested_model_or_union_branch_is_named_by_its_path(make, message):
    """A model built directly names nested fields alike; a value of a union field (one limit,
    or one per joint) is named once, by the branch it fits, not once per branch."""
    with pytest.raises(InputError) as exc:
        make()
    assert str(exc.value) == message
