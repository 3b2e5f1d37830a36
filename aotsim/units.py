"""Unit handling shared by the case reader and the CSV readers.

Everything inside aotsim is SI (m, s, kg, N, Pa, rad). Input may carry units:

* case-file values are either bare numbers, taken to be in SI already, or
  strings such as ``"14.25 m/h"`` or ``"5 deg/(30 m)"`` parsed with pint;
* CSV columns carry their unit in brackets in the header, ``md [ft]``.

The pint registry is created on first use (building it takes ~0.3 s) and shared.
Angles are dimensionless in pint, so ``"90 deg"`` is accepted wherever radians
are expected, and a bare number there is radians.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from os import PathLike
from typing import Any

import numpy as np

from aotsim.errors import CaseError

__all__ = [
    "STANDARD_GRAVITY",
    "ureg",
    "parse_quantity",
    "split_header",
    "ColumnSpec",
    "read_csv_table",
]

#: Standard acceleration of gravity g [m/s²] used for all weights.
STANDARD_GRAVITY: float = 9.80665

_UREG: Any = None
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_ ]*?)\s*(?:\[(.*)\])?\s*$")


def ureg() -> Any:
    """Return the module-wide :class:`pint.UnitRegistry`, creating it lazily."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


def _describe(unit: str) -> str:
    dim = ureg().Quantity(1.0, unit).dimensionality
    text = str(dim)
    return "dimensionless" if text == "dimensionless" else text


def parse_quantity(
    value: Any,
    dimension: str,
    key: str | None = None,
    file: str | PathLike[str] | None = None,
) -> float:
    """Convert a number or a unit string to a float in SI.

    Parameters
    ----------
    value : float, int or str
        A bare number (taken to be in ``dimension`` already) or a string
        with a magnitude and a unit, e.g. ``"30 kN"``, ``"1.35 g/cm^3"``.
    dimension : str
        The SI unit the result is expressed in, e.g. ``"N"``, ``"m/s"``,
        ``"kg/m**3"``, ``"rad/m"``, ``""`` (dimensionless). It also fixes the
        dimension the value must have.
    key : str, optional
        Dotted key named in error messages.
    file : str or path-like, optional
        File named in error messages.

    Returns
    -------
    float
        Magnitude in the SI unit ``dimension``.

    Raises
    ------
    CaseError
        If the value is not a number or a parsable quantity, has the wrong
        dimension, or is not finite.
    """
    if isinstance(value, bool):
        raise CaseError(f"expected a number or unit string, got {value!r}", key=key, file=file)
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        u = ureg()
        try:
            q = u.Quantity(value)
        except Exception as exc:  # pint raises several unrelated types
            raise CaseError(
                f"cannot parse {value!r} as a quantity ({exc.__class__.__name__}: {exc})",
                key=key,
                file=file,
            ) from None
        target = u.Quantity(1.0, dimension) if dimension else u.Quantity(1.0)
        if not isinstance(q, u.Quantity):  # pure number inside a string, "0.25"
            q = u.Quantity(float(q))
        if q.dimensionality != target.dimensionality:
            raise CaseError(
                f"expected a quantity of dimension {_describe(dimension)} "
                f"(e.g. in {dimension or 'plain numbers'}), got {value!r} "
                f"of dimension {q.dimensionality}",
                key=key,
                file=file,
            )
        out = float(q.to(target.units).magnitude)
    else:
        raise CaseError(
            f"expected a number or unit string, got {type(value).__name__} {value!r}",
            key=key,
            file=file,
        )
    if not math.isfinite(out):
        raise CaseError(f"value must be finite, got {value!r}", key=key, file=file)
    return out


def split_header(text: str) -> tuple[str, str | None]:
    """Split a CSV column header ``"md [ft]"`` into ``("md", "ft")``.

    The name is lower-cased and stripped; the unit is ``None`` when the header
    has no brackets.
    """
    m = _HEADER.match(text)
    if m is None:
        return text.strip().lower(), None
    unit = m.group(2)
    return m.group(1).strip().lower(), (unit.strip() if unit is not None else None)


@dataclass(frozen=True)
class ColumnSpec:
    """One expected CSV column.

    Attributes
    ----------
    name : str
        Canonical column name.
    si_unit : str or None
        SI unit the values are converted to; ``None`` for a text column.
    default_unit : str or None
        Unit assumed when the header has no brackets.
    required : bool
        Whether a missing column is an error.
    aliases : tuple of str
        Other accepted header names.
    """

    name: str
    si_unit: str | None
    default_unit: str | None = None
    required: bool = True
    aliases: tuple[str, ...] = ()


def read_csv_table(
    path: str | PathLike[str], columns: tuple[ColumnSpec, ...]
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Read a small CSV file with unit-bracketed headers into SI arrays.

    Blank lines and lines starting with ``#`` are skipped. Extra columns are
    ignored.

    Parameters
    ----------
    path : str or path-like
        CSV file.
    columns : tuple of ColumnSpec
        Expected columns.

    Returns
    -------
    data : dict of str to numpy.ndarray
        Float arrays (SI) for numeric columns, object arrays for text columns;
        missing optional columns are absent.
    lines : numpy.ndarray of int
        1-based file line number of every row (for error messages).

    Raises
    ------
    CaseError
        Unreadable file, missing column, bad unit or non-numeric cell, naming
        the file, line and column.
    """
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            raw = list(enumerate(csv.reader(fh), start=1))
    except OSError as exc:
        raise CaseError(f"cannot read file ({exc.strerror})", file=path) from None
    rows = [(n, r) for n, r in raw if r and any(c.strip() for c in r)]
    rows = [(n, r) for n, r in rows if not r[0].lstrip().startswith("#")]
    if not rows:
        raise CaseError("file is empty", file=path)
    head_line, header = rows[0]
    parsed = [split_header(h) for h in header]
    names = [p[0] for p in parsed]
    data: dict[str, np.ndarray] = {}
    body = rows[1:]
    lines = np.array([n for n, _ in body], dtype=int)
    for spec in columns:
        found = [i for i, n in enumerate(names) if n == spec.name or n in spec.aliases]
        if not found:
            if spec.required:
                raise CaseError(
                    f"missing column {spec.name!r} (header has {', '.join(names)})",
                    key=spec.name,
                    file=path,
                    line=head_line,
                )
            continue
        col = found[0]
        cells = []
        for n, r in body:
            if col >= len(r):
                raise CaseError("row has too few cells", key=spec.name, file=path, line=n)
            cells.append(r[col].strip())
        if spec.si_unit is None:
            data[spec.name] = np.array(cells, dtype=object)
            continue
        unit = parsed[col][1] or spec.default_unit or spec.si_unit
        factor = parse_quantity(f"1 {unit}", spec.si_unit, key=header[col].strip(), file=path)
        values = np.empty(len(cells))
        for k, (cell, (n, _)) in enumerate(zip(cells, body)):
            try:
                values[k] = float(cell)
            except ValueError:
                raise CaseError(
                    f"expected a number, got {cell!r}", key=spec.name, file=path, line=n
                ) from None
            if not math.isfinite(values[k]):
                raise CaseError(
                    f"value must be finite, got {cell!r}", key=spec.name, file=path, line=n
                )
        data[spec.name] = values * factor
    return data, lines
