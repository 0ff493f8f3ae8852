"""Bad parameters and tasks are refused with an InputError that names the field."""

from __future__ import annotations

import numpy as np
import pytest

import taskenergy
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
        ({"segments": [{}, {}]}, "cycle: segments: need 1 or"),
        ({"waypoints": [{"x": 0.1, "y": 0.0, "z": 0.0}] * 2, "segments": [{}]}, "a move needs two distinct"),
    ],
)
def test_bad_cycle_names_its_rule_in_one_line(change, named):
    """A rule across a cycle's fields is refused with its own message, not the whole input."""
    from taskenergy.cycles import CycleTask

    with pytest.raises(InputError) as exc:
        CycleTask(**(CycleTask.builtin("adept").model_dump() | change))
    assert named in str(exc.value) and "{" not in str(exc.value) and "\n" not in str(exc.value)
