"""The text of a log file to a :class:`Log`: metadata, header, rows."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aotfit.errors import LogFormatError
from aotfit.logs.header import _Field, _read_header
from aotfit.logs.log import Log
from aotfit.logs.meta import _meta_from_raw, _read_meta_line
from aotfit.logs.names import _COEFFICIENT_BOUND, _MISSING, _NUMBER_RE
from aotfit.logs.options import ReadOptions
from aotfit.logs.rules import _check_required, _finish, _resolve_kind


def _parse(text: str, path: str, sha: str, options: ReadOptions) -> Log:
    kind = options.requested_kind
    text = text[1:] if text.startswith("\ufeff") else text
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if not any(line.strip() for line in lines):
        raise LogFormatError(f"{path}: empty file: expected metadata lines and a header")
    skip = options.profile.skip_lines if options.profile is not None else 0
    raw_meta: dict[str, tuple[str, str, int]] = {}
    header_index = None
    for index, line in enumerate(lines):
        if index < skip:
            continue
        stripped = line.strip()
        if not stripped or stripped.startswith("##"):
            continue
        if not stripped.startswith("#"):
            header_index = index
            break
        _read_meta_line(stripped[1:].strip(), path, index + 1, raw_meta)
    if header_index is None:
        raise LogFormatError(
            f"{path}:{len(lines)}: no header line: expected a line of column "
            "names such as 'time [s],velocity [mm/s],...' after the metadata"
        )
    header_line = header_index + 1
    fields, delimiter = _read_header(
        lines[header_index],
        path,
        header_line,
        delimiter=options.profile.delimiter if options.profile is not None else None,
        columns=options.column_map(),
        units=options.unit_map(),
    )
    meta, declared, meta_lines = _meta_from_raw(raw_meta, path)
    body = lines[header_index + 1 :]
    keep = [i for i, line in enumerate(body) if line.strip()]
    rows = [body[i] for i in keep]
    line_numbers = np.asarray(keep, dtype=np.int64) + header_line + 1
    table = _parse_rows(rows, line_numbers, fields, delimiter, path)
    fields = _settle_pending(fields, table, path, header_line)
    names = [f.name for f in fields]
    unplaced = [f.raw for f in fields if not f.placed]
    found = _resolve_kind(
        path, header_line, declared, kind, set(names), meta_lines.get("kind"), unplaced
    )
    _check_required(path, header_line, found, names, meta, unplaced)

    def cell(row: int, col: int) -> str:
        return rows[row].split(delimiter)[col].strip()

    bad_rows, bad_cols = np.nonzero(np.isinf(table))
    if bad_rows.size:
        r, c = bad_rows[0], bad_cols[0]
        raise LogFormatError(
            f"{path}:{line_numbers[r]}: column '{fields[c].name}': expected a "
            f"finite number, got {cell(r, c)!r}"
        )
    columns: dict[str, np.ndarray] = {}
    for c, field in enumerate(fields):
        values = np.ascontiguousarray(table[:, c])
        if field.scale != 1.0 or field.offset != 0.0:
            with np.errstate(over="ignore", invalid="ignore"):
                values = values * field.scale + field.offset
            bad = np.flatnonzero(np.isinf(values))
            if bad.size:
                raise LogFormatError(
                    f"{path}:{line_numbers[bad[0]]}: column '{field.name}': "
                    f"value {cell(bad[0], c)!r} [{field.unit}] is out of range "
                    "in SI"
                )
        columns[field.name] = values
    fields = _finish(
        path,
        found,
        columns,
        meta,
        sha,
        {f.name: f.unit for f in fields},
        lambda row: f"{path}:{line_numbers[row]}",
        cell,
        options,
        {f.name: f.raw for f in fields},
    )
    return Log._from_fields(fields)


def _settle_pending(
    fields: list[_Field], table: np.ndarray, path: str, header_line: int
) -> list[_Field]:
    """A unit-less ``friction`` column is the coefficient when all its values are below 2."""
    out = []
    for c, field in enumerate(fields):
        if not field.pending:
            out.append(field)
            continue
        values = table[:, c]
        finite = values[np.isfinite(values)]
        largest = float(np.max(np.abs(finite))) if finite.size else 0.0
        if largest >= _COEFFICIENT_BOUND:
            raise LogFormatError(
                f"{path}:{header_line}: column '{field.name}' ({field.raw!r}): expected a unit of "
                f"force in brackets or parentheses, e.g. 'Friction [N]', got no unit (its values "
                f"reach {largest:.4g}, too large for a friction coefficient)"
            )
        if any(f.name == "friction_coefficient" for f in fields):
            raise LogFormatError(
                f"{path}:{header_line}: column {c + 1} {field.raw!r} (a friction coefficient: "
                "no unit, values below 2) duplicates the column 'friction_coefficient'"
            )
        out.append(replace(field, name="friction_coefficient", unit="-", pending=False))
    return out


def _parse_rows(
    rows: list[str], line_numbers: np.ndarray, fields: list[_Field], delimiter: str, path: str
) -> np.ndarray:
    """Fast path with numpy's C reader; on any failure rescan to name the first bad cell."""
    width = len(fields)
    if rows:
        try:
            table = np.loadtxt(
                rows, delimiter=delimiter, comments=None, ndmin=2, dtype=np.float64, quotechar=None
            )
            if table.shape == (len(rows), width):
                return table
        except ValueError:
            pass
    table = np.empty((len(rows), width), dtype=np.float64)
    for r, row in enumerate(rows):
        if row.lstrip().startswith("#"):
            raise LogFormatError(
                f"{path}:{line_numbers[r]}: expected a data row, got a '#' line "
                "(metadata lines must come before the header)"
            )
        cells = row.split(delimiter)
        if len(cells) != width:
            shown = {"\t": "tab"}.get(delimiter, repr(delimiter))
            raise LogFormatError(
                f"{path}:{line_numbers[r]}: expected {width} cells separated by "
                f"{shown} (as in the header), got {len(cells)}"
            )
        for c, raw in enumerate(cells):
            cell = raw.strip()
            if cell.lower() in _MISSING:
                table[r, c] = np.nan
            elif _NUMBER_RE.fullmatch(cell):
                table[r, c] = float(cell)
            else:
                raise LogFormatError(
                    f"{path}:{line_numbers[r]}: column '{fields[c].name}': "
                    f"expected a number, got {cell[:40]!r}"
                )
    return table
