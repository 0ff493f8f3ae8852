"""Errors that name the offending field and its allowed range."""

from __future__ import annotations

import collections.abc
import functools
import re
import types
import typing
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError, ValidationInfo, field_validator


class InputError(ValueError):
    """Bad user input: a parameter, task or grid value outside its allowed range."""


#: A part of an error's location that names a branch of a union, not a field: pydantic's name
#: of the branch's schema, e.g. ``constrained-float`` or ``tuple[constrained-float, ...]``
#: (not a per-joint key such as ``k_r[1]`` or ``kr[1]``).
_UNION_BRANCH = re.compile(r"float|int|str|bool|none|[a-z]+(-[a-z]+)+|[a-z]+(-[a-z]+)*\[(?!\d+\]$).*\]")


def describe_validation_error(exc: ValidationError, where: str) -> InputError:
    """Turn a pydantic ``ValidationError`` into one readable, one-line ``InputError``.

    Each part names the field by its full path (``where.field``, ``where.list[i].field``),
    the value given and the rule it broke, e.g. ``par4.r_u = -1.0: Input should be greater
    than 0`` or ``cycle.waypoints[0].dwell = -0.1: ...``; a field not given is
    ``study.robot: required, not given``.  A table (a nested model's input) is never shown:
    a rule across fields (a model validator) gives its own message, which names them,
    e.g. ``cycle: segments: need 1 or 6 entries ...`` or ``cycle.segments[0].law:
    accel_fraction + decel_fraction = 1.1 must be <= 1 ...``.  Several parts are joined by "; ".
    """
    parts = []
    for err in _one_branch_per_union(exc.errors()):
        msg = err["msg"].removeprefix("Value error, ")
        path = where + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err["loc"])
        if err["type"] == "missing":
            parts.append(f"{path}: required, not given")
        elif not err["loc"] or _is_table(err.get("input")):
            parts.append(f"{path}: {msg}")
        else:
            parts.append(f"{path} = {err['input']!r}: {msg}")
    return InputError("; ".join(dict.fromkeys(parts)))


def _is_table(value: Any) -> bool:
    """Whether an error's input is a table (or a list of tables), which a message does not repeat."""
    items = value if isinstance(value, (list, tuple)) else (value,)
    return any(isinstance(v, (dict, BaseModel)) for v in items)


def _one_branch_per_union(errors: list[Any]) -> list[Any]:
    """The errors without the union branch names in their locations, keeping of a value that fits
    no branch of a union only the branches of its type (``tau_max = -1``: "greater than 0", not
    also "a valid tuple"); pydantic reports each branch, under its name."""
    split = []  # (error, location of the union, branch name): (error, None, None) outside unions
    for err in errors:
        loc = err["loc"]
        at = next((i for i, p in enumerate(loc) if _is_branch(p)), None)
        split.append((err, None, None) if at is None else (err, loc[:at], loc[at]))
    # a branch fits the value's type when its error is more than a type mismatch of the value itself
    fitting = {(union, branch) for err, union, branch in split if union is not None and not (
        len(err["loc"]) == len(union) + 1 and err["type"].endswith(("_type", "_parsing")))}  # fmt: skip
    fitted = {union for union, _ in fitting}
    kept = []
    for err, union, branch in split:
        if union is None or union not in fitted or (union, branch) in fitting:
            kept.append(err | {"loc": tuple(p for p in err["loc"] if not _is_branch(p))})
    return kept


def _is_branch(part: str | int) -> bool:
    """Whether a part of an error's location names a union branch (:data:`_UNION_BRANCH`)."""
    return isinstance(part, str) and _UNION_BRANCH.fullmatch(part) is not None


#: The kinds of scalar value a field may refuse, by Python type (bool before int: a bool is an int).
_KINDS = ((bool, "boolean"), (int, "number"), (float, "number"), (str, "string"))


def _kind(value: Any) -> str | None:
    """``"boolean"``, ``"number"`` or ``"string"`` for a scalar value of that type, else None."""
    return next((name for t, name in _KINDS if isinstance(value, t)), None)


def _admitted_kinds(annotation: Any, entry: bool = False) -> set[str] | None:
    """The kinds of scalar value (:func:`_kind`) a field annotation admits, as the field's value
    or (``entry``) as an entry of a list or tuple value; None when it admits any value (``Any``,
    a model, a path, a mapping: left to pydantic).

    ``float`` admits ints (TOML's ``T = 1``); a ``Literal`` admits the kinds of its choices.
    """
    origin = typing.get_origin(annotation)
    if annotation is Any:
        return None
    if origin is typing.Annotated:
        return _admitted_kinds(typing.get_args(annotation)[0], entry)
    if origin in (typing.Union, types.UnionType):
        kinds = [_admitted_kinds(a, entry) for a in typing.get_args(annotation)]
        return None if None in kinds else set().union(*kinds)
    if origin in (list, tuple, set, frozenset, collections.abc.Sequence):
        if not entry:
            return set()
        kinds = [_admitted_kinds(a) for a in typing.get_args(annotation) if a is not Ellipsis]
        return None if None in kinds or not kinds else set().union(*kinds)
    if entry or annotation is type(None):
        return set()
    if origin is typing.Literal:
        kinds = {_kind(a) for a in typing.get_args(annotation)}
        return None if None in kinds else kinds
    kind = next((name for t, name in _KINDS if annotation is t), None)
    return None if kind is None else {kind}


@functools.cache
def _field_kinds(model: type[BaseModel], field: str, entry: bool) -> set[str] | None:
    """:func:`_admitted_kinds` of a model's field (once per model class and field)."""
    return _admitted_kinds(model.model_fields[field].annotation, entry)


class StrictInput(BaseModel):
    """Frozen input model: no unknown fields, no NaN or infinity, and numbers and booleans as given.

    Pydantic's lax mode would read ``True`` or ``"1"`` as 1 for a mass and ``1`` or ``"yes"``
    as true for a flag; here each is an error.  Ints stay numbers where floats belong.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _numbers_and_booleans_as_given(cls, value: Any, info: ValidationInfo) -> Any:
        """Refuse a boolean or string where a number belongs, and a number or string where a
        boolean belongs (in the value or in an entry of a list or tuple value)."""
        if info.field_name is None or value is None:
            return value
        entry = isinstance(value, (list, tuple))
        admitted = _field_kinds(cls, info.field_name, entry)
        wanted = [k for k in ("number", "boolean") if admitted is not None and k in admitted]
        for v in value if entry else (value,):
            kind = _kind(v)
            if wanted and kind is not None and kind not in admitted:
                raise ValueError(f"a {kind} is not a {' or a '.join(wanted)} here")
        return value


class ValidatedModel(StrictInput):
    """A :class:`StrictInput` whose constructor raises :class:`InputError` naming the field."""

    #: Prefix of the field names in error messages, e.g. "task".
    input_name: ClassVar[str] = "input"

    def __init__(self, **values: Any) -> None:
        try:
            super().__init__(**values)
        except ValidationError as exc:
            raise describe_validation_error(exc, self.input_name) from None

    # Only the outermost model's constructor converts: pydantic validates a nested model without
    # calling its __init__, so a nested error keeps its location (``cycle.waypoints[0].dwell``)
    # instead of coming back as the parent field's value error with the whole table as its input.
    __init__.__pydantic_base_init__ = True  # type: ignore[attr-defined]
