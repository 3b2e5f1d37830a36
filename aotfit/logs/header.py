"""The header line: ``name [unit]`` / ``name (unit)`` cells to canonical fields with SI scales.

A cell is placed on a canonical column by, in this order: the caller's column map
(a profile's ``[columns]`` or ``--column canonical=Header``), the canonical name
itself, the alias table (:data:`aotfit.logs.names._ALIASES`). A cell none of
them places keeps its own (normalised) name and is listed as *unplaced*, so that
a log lacking a required column can say which headers could have been it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from aotfit.errors import LogFormatError
from aotfit.logs.names import (
    _ALIASES,
    _AMBIGUOUS_FRICTION,
    _NAME_RE,
    _NUMBER_RE,
    _SI_UNITS,
    CANONICAL_COLUMNS,
    _normal_name,
)
from aotfit.logs.units import _dim_name, _resolve_unit, _unit_info

#: canonical -> (header as the user wrote it, where the mapping comes from)
ColumnMap = Mapping[str, tuple[str, str]]


@dataclass
class _Field:
    name: str  # canonical
    raw: str  # the cell as written
    unit: str  # as written (or from the profile), "-" for dimensionless
    scale: float
    offset: float
    pending: bool = False  # a unit-less 'friction': the coefficient if its values are small
    placed: bool = True  # a known (canonical) column


def _split_cell(cell: str, where: str) -> tuple[str, str, bool]:
    """``(name, unit, explicit)`` of one header cell or metadata key.

    The unit comes in square brackets (``time [s]``) or, at the end of the cell,
    in parentheses (``Time (s)``, ``Displ(microns)``); ``unit`` is ``"-"`` when
    there is none or it is empty, and ``explicit`` says whether brackets or
    parentheses were written at all.
    """
    text = cell.strip()
    if "[" in text or "]" in text or not text.endswith(")"):
        match = _NAME_RE.fullmatch(text)
        if match is None:
            raise LogFormatError(f"{where}: expected 'name [unit]', got {text!r}")
        unit = (match.group("unit") or "").strip()
        return match.group("name"), unit or "-", match.group("unit") is not None
    depth = 0
    for index in range(len(text) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(text[index], 0)
        if depth == 0:
            break
    else:
        raise LogFormatError(f"{where}: expected 'name (unit)', got {text!r} (unbalanced '(')")
    unit = text[index + 1 : -1].strip()
    return text[:index].strip(), unit or "-", True


def _split_name(cell: str, where: str) -> tuple[str, str]:
    name, unit, _ = _split_cell(cell, where)
    return name, unit


def _match_columns(cells: list[str], columns: ColumnMap, path: str, line_no: int) -> dict[int, str]:
    """Cell index -> canonical name for every entry of the caller's column map."""
    keys = [" ".join(c.split()).casefold() for c in cells]
    names = []
    for c in cells:
        try:
            names.append(" ".join(_split_cell(c, "")[0].split()).casefold())
        except LogFormatError:
            names.append(None)
    placed: dict[int, str] = {}
    shown = ", ".join(repr(c) for c in cells)
    for canonical, (header, origin) in columns.items():
        want = " ".join(str(header).strip().strip('"').split()).casefold()
        hits = [i for i, k in enumerate(keys) if k == want] or [
            i for i, n in enumerate(names) if n == want
        ]
        if not hits:
            raise LogFormatError(
                f"{origin}: {path}:{line_no} has no column {header!r}: expected one of {shown}"
            )
        if len(hits) > 1:
            raise LogFormatError(
                f"{origin}: {header!r} matches {len(hits)} columns of {path}:{line_no} "
                f"({', '.join(repr(cells[i]) for i in hits)}): write the whole header cell"
            )
        if hits[0] in placed:
            raise LogFormatError(
                f"{origin}: column {header!r} is already mapped to '{placed[hits[0]]}'"
            )
        placed[hits[0]] = canonical
    return placed


def _sniff(line: str) -> str:
    counts = {d: line.count(d) for d in (",", ";", "\t")}
    delimiter = max(counts, key=lambda d: counts[d])
    return delimiter if counts[delimiter] else ","


def _read_header(
    line: str,
    path: str,
    line_no: int,
    *,
    delimiter: str | None = None,
    columns: ColumnMap | None = None,
    units: Mapping[str, tuple[str, str]] | None = None,
) -> tuple[list[_Field], str]:
    """Fields of the header `line` and its delimiter (sniffed unless given).

    `columns` maps canonical names onto header cells; `units` gives
    ``canonical -> (unit, origin)`` for cells written without a unit.
    """
    delimiter = delimiter or _sniff(line)
    cells = [c.strip().strip('"').strip() for c in line.split(delimiter)]
    if all(_NUMBER_RE.fullmatch(c) for c in cells):
        raise LogFormatError(
            f"{path}:{line_no}: no header line: expected column names such as "
            f"'time [s]', got numbers {line.strip()[:60]!r}"
        )
    mapped = _match_columns(cells, columns or {}, path, line_no)
    units = units or {}
    fields: list[_Field] = []
    seen: dict[str, int] = {}
    for number, cell in enumerate(cells, start=1):
        where = f"{path}:{line_no}: column {number}"
        raw_name, unit, explicit = _split_cell(cell, where)
        normal = _normal_name(raw_name)
        name = mapped.get(number - 1) or _ALIASES.get(normal, normal)
        if not name:
            raise LogFormatError(f"{where}: expected a column name, got {cell!r}")
        given = explicit
        if unit == "-" and not explicit and name in units:
            unit, given = units[name][0], True
        elif explicit and name in units and units[name][0] != unit:
            raise LogFormatError(
                f"{units[name][1]}: unit {units[name][0]!r} for '{name}' contradicts the "
                f"header {cell!r} of {path}:{line_no}"
            )
        pending = False
        if number - 1 not in mapped and normal == _AMBIGUOUS_FRICTION:
            if given and _is_dimensionless(unit):
                name = "friction_coefficient"
            elif not given:
                pending = True
        if name in seen:
            raise LogFormatError(
                f"{path}:{line_no}: column {number} {cell!r} duplicates "
                f"column {seen[name]} ('{name}')"
            )
        seen[name] = number
        expected = CANONICAL_COLUMNS.get(name)
        if expected and unit == "-" and not pending:
            raise LogFormatError(
                f"{path}:{line_no}: column '{name}': expected a unit of "
                f"{_dim_name(expected)} in brackets or parentheses, e.g. '{name} "
                f"[{_SI_UNITS[expected]}]', got no unit"
            )
        if pending or (expected is None and isinstance(_unit_info(unit), str)):
            scale, offset = 1.0, 0.0  # a column aotfit does not use, in a unit pint lacks: as is
        else:
            scale, offset = _resolve_unit(unit, expected, f"{path}:{line_no}: column '{name}'")
        fields.append(_Field(name, cell, unit, scale, offset, pending, name in CANONICAL_COLUMNS))
    return fields, delimiter


def _is_dimensionless(unit: str) -> bool:
    """True for ``-``, ``1``, an empty unit, or a unit such as ``%`` that pint reads as a number."""
    info = _unit_info(unit)
    return not isinstance(info, str) and info[2] == ""
