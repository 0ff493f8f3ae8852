"""Errors that name the offending field and its allowed range."""

from __future__ import annotations

import types
import typing
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError, ValidationInfo, field_validator


class InputError(ValueError):
    """Bad user input: a parameter, task or grid value outside its allowed range."""


def describe_validation_error(exc: ValidationError, where: str) -> InputError:
    """Turn a pydantic ``ValidationError`` into one readable, one-line ``InputError``.

    Each part names the field (``where.field``), the value given and the rule
    it broke, e.g. ``par4.r_u = -1.0: Input should be greater than 0``; a rule across fields
    (a model validator) gives its own message, which names them, without the whole input;
    several parts are joined by "; ".
    """
    parts = []
    for err in exc.errors():
        msg = err["msg"].removeprefix("Value error, ")
        if not err["loc"]:  # a rule across fields (a model validator): its message names them
            parts.append(f"{where}: {msg}")
            continue
        field = ".".join(str(p) for p in err["loc"])
        parts.append(f"{where}.{field} = {err.get('input', 'missing')!r}: {msg}")
    return InputError("; ".join(parts))


def _admits_bool(annotation: Any) -> bool:
    """Whether a field annotation accepts a bool (``bool``, ``Any`` or a union with either)."""
    if annotation is bool or annotation is Any:
        return True
    if typing.get_origin(annotation) in (typing.Union, types.UnionType, typing.Annotated):
        return any(_admits_bool(a) for a in typing.get_args(annotation))
    return False


class StrictInput(BaseModel):
    """Frozen input model: no unknown fields, no NaN or infinity, no bool where a number belongs.

    Pydantic's lax mode would read ``True`` as 1 for a mass; here that is an error.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        items = value if isinstance(value, (list, tuple)) else (value,)
        field = cls.model_fields[info.field_name] if info.field_name else None
        if field is not None and any(isinstance(v, bool) for v in items) and not _admits_bool(field.annotation):
            raise ValueError("a boolean is not a number here")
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
