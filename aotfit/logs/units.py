"""Unit strings to SI: one pint registry, parsed units cached."""

from __future__ import annotations

import tokenize
from functools import lru_cache
from typing import Any

import numpy as np

from aotfit.errors import LogFormatError
from aotfit.logs.names import _DIM_NAMES, _DIMENSIONLESS, _UNIT_CHARS_RE

_UREG: Any = None


def _ureg() -> Any:
    """Return the module's single pint UnitRegistry, creating it on first use."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


@lru_cache(maxsize=256)
def _unit_info(unit: str) -> tuple[float, float, str] | str:
    """Return (scale, offset, dimensionality) of a unit to SI, or a reason string."""
    if unit in _DIMENSIONLESS:
        return 1.0, 0.0, ""
    if not _UNIT_CHARS_RE.fullmatch(unit) or unit[-1] in "*/^.-(" or unit[0] in "*/^.)":
        return f"unknown unit {unit!r}"
    import pint

    ureg = _ureg()
    try:
        parsed = ureg.parse_units(unit)
        one = ureg.Quantity(1.0, parsed).to_base_units()
        zero = ureg.Quantity(0.0, parsed).to_base_units()
        dims = one.dimensionality
    # pint's expression parser can fail on malformed text in many ways, including bare
    # asserts (e.g. for "mm/"); all of them mean "not a unit" here.
    except (
        pint.errors.PintError,
        ValueError,
        TypeError,
        AttributeError,
        KeyError,
        SyntaxError,
        tokenize.TokenError,
        ZeroDivisionError,
        OverflowError,
        IndexError,
        RecursionError,
        AssertionError,
    ):
        return f"unknown unit {unit!r}"
    scale, offset = float(one.magnitude) - float(zero.magnitude), float(zero.magnitude)
    if not (np.isfinite(scale) and np.isfinite(offset)) or scale == 0.0:
        return f"unknown unit {unit!r}"
    return scale, offset, "" if not dims else str(dims)


@lru_cache(maxsize=64)
def _same_dims(got: str, expected: str) -> bool:
    if not got or not expected:
        return got == expected
    ureg = _ureg()
    return ureg.get_dimensionality(got) == ureg.get_dimensionality(expected)


def _resolve_unit(unit: str, expected: str | None, where: str) -> tuple[float, float]:
    info = _unit_info(unit)
    if isinstance(info, str):
        raise LogFormatError(f"{where}: {info}")
    scale, offset, dims = info
    if expected is not None and not _same_dims(dims, expected):
        shown = f"[{unit}]" if unit not in _DIMENSIONLESS else "no unit (dimensionless)"
        raise LogFormatError(
            f"{where}: expected a unit of {_dim_name(expected)}, got {shown} of {_dim_name(dims)}"
        )
    return scale, offset


def _dim_name(dims: str) -> str:
    for known, label in _DIM_NAMES.items():
        if _same_dims(dims, known):
            return f"{label} {known}" if known else label
    return dims


def _parse_quantity(text: str, expected: str, where: str) -> float:
    """A quantity string such as ``"5 N"`` or ``"500mN"`` in SI (`expected` its dimensionality)."""
    from aotfit.logs.names import _NUMBER_RE, _SI_UNITS

    text = str(text).strip()
    match = _NUMBER_RE.match(text)
    unit = text[match.end() :].strip() if match else ""
    if match is None or not unit:
        raise LogFormatError(
            f"{where}: expected a number with its unit, e.g. '5 {_SI_UNITS.get(expected, '')}', "
            f"got {text!r}"
        )
    value = float(match.group(0))
    scale, offset = _resolve_unit(unit, expected, where)
    result = value * scale + offset
    if not np.isfinite(result):
        raise LogFormatError(f"{where}: expected a finite quantity, got {text!r}")
    return float(result)
