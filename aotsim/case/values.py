"""Checking a case table against its keys (:mod:`aotsim.case.keys`): names, types,
units and limits, each problem a :class:`~aotsim.errors.CaseError` naming the file and key."""

from __future__ import annotations

import copy
import difflib
from pathlib import Path
from typing import Any, Mapping

from aotsim.case.keys import REQUIRED
from aotsim.errors import CaseError
from aotsim.units import parse_quantity


def check_keys(table: Any, allowed: Any, where: str, file: Path | None) -> dict[str, Any]:
    if not isinstance(table, Mapping):
        raise CaseError(
            f"expected a table, got {type(table).__name__}", key=where or None, file=file
        )
    for k in table:
        if k not in allowed:
            hint = difflib.get_close_matches(str(k), list(allowed), n=1, cutoff=0.6)
            tip = f"; did you mean {hint[0]!r}?" if hint else f"; allowed: {', '.join(allowed)}"
            raise CaseError(f"unknown key{tip}", key=f"{where}.{k}" if where else str(k), file=file)
    return dict(table)


def checked_value(spec: dict[str, Any], raw: Any, key: str, file: Path | None) -> Any:
    if raw is None:
        if spec["default"] is REQUIRED:
            raise CaseError("required key missing", key=key, file=file)
        return copy.deepcopy(spec["default"])
    kind = spec["kind"]
    if kind == "s":
        if not isinstance(raw, str):
            raise CaseError(f"expected a string, got {raw!r}", key=key, file=file)
        if spec["choices"] and raw not in spec["choices"]:
            raise CaseError(
                f"expected one of {', '.join(spec['choices'])}, got {raw!r}", key=key, file=file
            )
        return raw
    if kind == "i":
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or raw != int(raw) or raw < 1:
            raise CaseError(f"expected a positive integer, got {raw!r}", key=key, file=file)
        return int(raw)
    if kind == "t":
        table = check_keys(raw, raw, key, file)
        return {
            str(k): parse_quantity(v, "", key=f"{key}.{k}", file=file)
            if not isinstance(v, str)
            else base_si(v, f"{key}.{k}", file)
            for k, v in table.items()
        }
    out = parse_quantity(raw, spec["unit"], key=key, file=file)
    if spec["positive"] and not out > 0:
        raise CaseError(f"must be > 0, got {raw!r}", key=key, file=file)
    if spec["min"] is not None and out < spec["min"]:
        raise CaseError(
            f"must be >= {spec['min']:g} {spec['unit']}, got {raw!r}", key=key, file=file
        )
    if spec["max"] is not None and out > spec["max"]:
        hint = (
            ' (bare numbers are SI: write e.g. "90 deg" or "5 deg/(30 m)")'
            if "rad" in spec["unit"]
            else ""
        )
        raise CaseError(
            f"must be <= {spec['max']:g} {spec['unit']}, got {raw!r}{hint}", key=key, file=file
        )
    return out


def base_si(text: str, key: str, file: Path | None) -> float:
    from aotsim.units import ureg

    try:
        return float(ureg().Quantity(text).to_base_units().magnitude)
    except Exception:
        raise CaseError(f"cannot parse {text!r} as a quantity", key=key, file=file) from None


def checked_table(
    raw: Any, schema: dict[str, dict[str, Any]], where: str, file: Path | None
) -> dict[str, Any]:
    given = check_keys(raw, schema, where, file)
    return {
        k: checked_value(spec, given.get(k), f"{where}.{k}", file) for k, spec in schema.items()
    }
