"""Errors that name the offending field and its allowed range."""

from __future__ import annotations

from typing import Any, ClassVar, Self

from pydantic import BaseModel, ConfigDict, ValidationError


class InputError(ValueError):
    """Bad user input: a parameter, task or grid value outside its allowed range."""


def describe_validation_error(exc: ValidationError, where: str) -> InputError:
    """Turn a pydantic ``ValidationError`` into one readable ``InputError``.

    Each line names the field (``where.field``), the value given and the rule
    it broke, e.g. ``par4.r_u = -1.0: Input should be greater than 0``.
    """
    lines = []
    for err in exc.errors():
        field = ".".join(str(p) for p in err["loc"]) or "(root)"
        value = err.get("input", "missing")
        lines.append(f"{where}.{field} = {value!r}: {err['msg']}")
    return InputError("invalid input:\n  " + "\n  ".join(lines))


class ValidatedModel(BaseModel):
    """A frozen input model whose :meth:`build` raises :class:`InputError` naming the field."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    #: Prefix of the field names in error messages, e.g. "task".
    input_name: ClassVar[str] = "input"

    @classmethod
    def build(cls, **values: Any) -> Self:
        """Validated constructor that raises an ``InputError`` naming the field."""
        try:
            return cls(**values)
        except ValidationError as exc:
            raise describe_validation_error(exc, cls.input_name) from None
