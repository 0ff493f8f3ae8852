"""Errors that name the offending field and its allowed range."""

from __future__ import annotations

from pydantic import ValidationError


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
