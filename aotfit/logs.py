"""Read tribometer, shaker-rig and friction-curve CSV logs into SI arrays.

A log is a CSV file: ``# key: value`` metadata lines, one header line whose
names carry their unit in square brackets, then numeric rows. Everything is
converted to SI once, on reading; the rest of aotfit only sees :class:`Log`.
The file format, the alias table, the velocity differentiator and the sign
rule are described in ``docs/log-format.md``.

Every problem with the input raises :class:`aotfit.errors.LogFormatError`
with a message of the form ``path:LINE: column 'name': expected ..., got ...``.
"""

from __future__ import annotations

import hashlib
import io
import os
import re
import tokenize
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from aotfit.errors import LogFormatError

__all__ = [
    "CANONICAL_COLUMNS",
    "KINDS",
    "Log",
    "derive_velocity",
    "format_log",
    "parse_log_text",
    "read_log",
    "read_logs",
]

KINDS: tuple[str, ...] = ("tribometer", "shaker", "curve")

_FORCE = "[mass] * [length] / [time] ** 2"
_SPEED = "[length] / [time]"

#: Canonical column name -> pint dimensionality string ("" = dimensionless).
CANONICAL_COLUMNS: dict[str, str] = {
    "time": "[time]",
    "position": "[length]",
    "displacement": "[length]",
    "velocity": _SPEED,
    "normal_force": _FORCE,
    "friction_force": _FORCE,
    "friction_coefficient": "",
    "friction_coefficient_std": "",
    "stage": "",
    "n": "",
    "frequency": "1 / [time]",
    "amplitude": "[length]",
    "drive_velocity": _SPEED,
}

#: Metadata keys that hold a physical quantity (stored as an SI float).
_META_QUANTITIES: dict[str, tuple[str, str]] = {
    "normal_load": (_FORCE, "N"),
    "frequency": ("1 / [time]", "Hz"),
    "amplitude": ("[length]", "m"),
    "drive_velocity": (_SPEED, "m/s"),
}

#: Short header names accepted for canonical columns (after lower-casing).
_ALIASES: dict[str, str] = {
    "mu": "friction_coefficient",
    "cof": "friction_coefficient",
    "disp": "displacement",
    "slip": "displacement",
    "x": "position",
    "t": "time",
    "v": "velocity",
    "fn": "normal_force",
    "normal": "normal_force",
    "ff": "friction_force",
    "friction": "friction_force",
}

_SI_UNITS: dict[str, str] = {
    "[time]": "s",
    "[length]": "m",
    _SPEED: "m/s",
    _FORCE: "N",
    "1 / [time]": "Hz",
    "": "-",
}
_DIM_NAMES: dict[str, str] = {
    "[time]": "time",
    "[length]": "length",
    _SPEED: "velocity",
    _FORCE: "force",
    "1 / [time]": "frequency",
    "": "dimensionless",
}
_DISPLAY_UNITS: dict[str, str] = {
    "time": "s",
    "position": "mm",
    "displacement": "mm",
    "velocity": "mm/s",
    "normal_force": "N",
    "friction_force": "N",
}
_SIGNED = ("friction_force", "friction_coefficient")
_SIGN_TOL = 0.05  # a sign "counts" beyond 5 % of the largest magnitude
_UNIFORM_TOL = 0.01  # time steps within 1 % of the median step are uniform
_WINDOW_FRACTION = 0.05  # Savitzky-Golay window = 5 % of the shortest stroke
_WINDOW_MIN, _WINDOW_MAX = 5, 101
_MISSING = frozenset({"", "nan", "-nan", "+nan", "na", "n/a", "null"})
_NUMBER_RE = re.compile(
    r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:inf|infinity)", re.IGNORECASE
)
_NAME_RE = re.compile(r"(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\])?")
_UNIT_CHARS_RE = re.compile(r"[\w .*/^()%°µμΩ·-]+")
_DIMENSIONLESS = frozenset({"", "-", "1"})

_UREG: Any = None


def _ureg() -> Any:
    """Return the module's single pint UnitRegistry, creating it on first use."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


class _FrozenDict(dict):
    """A dict that refuses mutation but still pickles (unlike MappingProxyType)."""

    def _readonly(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("Log mappings are read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _readonly  # type: ignore

    def __reduce__(self) -> tuple[type, tuple[dict]]:
        return (type(self), (dict(self),))


@dataclass(frozen=True, eq=False, repr=False)
class Log:
    """One lab log in SI units.

    Attributes
    ----------
    path : str
        File path as given, or ``"<memory>"`` / ``"<string>"``.
    kind : str
        ``"tribometer"``, ``"shaker"`` or ``"curve"``.
    meta : Mapping[str, Any]
        Lower-case metadata keys; quantities as SI floats (``normal_load`` N,
        ``frequency`` Hz, ``amplitude`` m, ``drive_velocity`` m/s), ``replicate``
        an int when numeric, other values the stripped strings of the file.
    columns : Mapping[str, numpy.ndarray]
        Canonical column name -> read-only float64 array in SI, all one length.
    sha256 : str
        Hash of the raw file bytes (of the arrays for :meth:`from_arrays`).
    units : Mapping[str, str]
        Column name -> unit as written in the file (``"-"`` if dimensionless).
    velocity_derived : bool
        True when ``velocity`` was computed from position/displacement.
    dropped_rows : int
        Rows with missing values dropped because ``drop_nan=True``.
    """

    path: str
    kind: str
    meta: Mapping[str, Any]
    columns: Mapping[str, np.ndarray]
    sha256: str
    units: Mapping[str, str]
    velocity_derived: bool = False
    dropped_rows: int = 0

    def __repr__(self) -> str:
        return (
            f"Log(path={self.path!r}, kind={self.kind!r}, n_rows={self.n_rows}, "
            f"columns={list(self.columns)}, combo={self.combo!r})"
        )

    @property
    def n_rows(self) -> int:
        """Number of data rows."""
        return len(next(iter(self.columns.values()))) if self.columns else 0

    @property
    def t(self) -> np.ndarray:
        """Time [s]; for curve logs the row index as float."""
        if "time" in self.columns:
            return self.columns["time"]
        return np.arange(self.n_rows, dtype=np.float64)

    @property
    def v(self) -> np.ndarray:
        """Sliding velocity [m/s] (measured, or derived if ``velocity_derived``)."""
        return self.columns["velocity"]

    @property
    def x(self) -> np.ndarray | None:
        """Position or displacement [m], if the log has one."""
        return self.columns.get("position", self.columns.get("displacement"))

    @property
    def normal(self) -> np.ndarray | None:
        """Normal force [N]: the column, else ``normal_load`` broadcast, else None."""
        if "normal_force" in self.columns:
            return self.columns["normal_force"]
        if isinstance(self.meta.get("normal_load"), float):
            return np.full(self.n_rows, self.meta["normal_load"])
        return None

    @property
    def friction(self) -> np.ndarray | None:
        """Signed friction force [N], if the log has one."""
        return self.columns.get("friction_force")

    @property
    def mu(self) -> np.ndarray:
        """Friction coefficient: the column, else friction / normal (inf where normal is 0)."""
        if "friction_coefficient" in self.columns:
            return self.columns["friction_coefficient"]
        friction, normal = self.friction, self.normal
        if friction is None or normal is None:
            raise LogFormatError(f"{self.path}: no friction coefficient and no force/normal pair")
        with np.errstate(divide="ignore", invalid="ignore"):
            return friction / normal

    @property
    def stage(self) -> np.ndarray | None:
        """Stage number per row, if the log has one."""
        return self.columns.get("stage")

    def _text(self, key: str) -> str | None:
        value = self.meta.get(key)
        return str(value) if value not in (None, "") else None

    @property
    def steel(self) -> str | None:
        """Steel grade (metadata ``steel``)."""
        return self._text("steel")

    @property
    def fluid(self) -> str | None:
        """Fluid (metadata ``fluid``)."""
        return self._text("fluid")

    @property
    def rock(self) -> str | None:
        """Rock (metadata ``rock``)."""
        return self._text("rock")

    @property
    def replicate(self) -> int | None:
        """Replicate number, when the metadata holds an integer."""
        value = self.meta.get("replicate")
        return value if isinstance(value, int) else None

    @property
    def combo(self) -> str | None:
        """``"STEEL/FLUID/ROCK"`` when all three are known, else None."""
        parts = (self.steel, self.fluid, self.rock)
        return "/".join(parts) if all(parts) else None  # type: ignore[arg-type]

    def describe(self) -> dict[str, Any]:
        """Return a small JSON-ready summary of the log's provenance."""
        return {
            "path": self.path,
            "sha256": self.sha256,
            "kind": self.kind,
            "steel": self.steel,
            "fluid": self.fluid,
            "rock": self.rock,
            "replicate": self.replicate,
            "n_rows": self.n_rows,
        }

    @classmethod
    def from_arrays(
        cls,
        kind: str,
        columns: Mapping[str, Any],
        meta: Mapping[str, Any] | None = None,
        path: str = "<memory>",
        units: Mapping[str, str] | None = None,
        *,
        unsigned_force: bool = False,
        drop_nan: bool = False,
    ) -> Log:
        """Build a log from SI arrays, checking the same rules as the file reader.

        Parameters
        ----------
        kind : str
            ``"tribometer"``, ``"shaker"`` or ``"curve"``.
        columns : Mapping[str, array_like]
            Column name (canonical or alias) -> 1-D array in SI units.
        meta : Mapping[str, Any], optional
            Metadata; quantity keys must be plain numbers in SI.
        path : str
            Label used in error messages.
        units : Mapping[str, str], optional
            Unit strings to record; SI names by default.
        unsigned_force, drop_nan : bool
            As for :func:`read_log`.

        Returns
        -------
        Log

        Raises
        ------
        LogFormatError
            Unknown kind, missing required column, ragged or non-finite arrays,
            time not increasing, or an unsigned force (see :func:`read_log`).
        """
        arrays: dict[str, np.ndarray] = {}
        for raw_name, values in columns.items():
            name = _canonical_name(str(raw_name))
            if not name or re.search(r"[\[\],;\t#:\"\n]", name):
                raise LogFormatError(f"{path}: column {raw_name!r}: expected a plain name")
            if name in arrays:
                raise LogFormatError(f"{path}: column {raw_name!r} duplicates column {name!r}")
            try:
                array = np.array(values, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise LogFormatError(f"{path}: column {name!r}: expected numbers ({exc})") from None
            if array.ndim != 1:
                raise LogFormatError(
                    f"{path}: column {name!r}: expected a 1-D array, got shape {array.shape}"
                )
            arrays[name] = array
        if len({a.size for a in arrays.values()}) > 1:
            sizes = ", ".join(f"{k}={a.size}" for k, a in arrays.items())
            raise LogFormatError(f"{path}: expected columns of one length, got {sizes}")
        clean_meta = _meta_from_mapping(meta or {}, path)
        declared = clean_meta.pop("kind", None)
        found = _resolve_kind(path, None, declared, kind, set(arrays))
        _check_required(path, None, found, list(arrays), clean_meta)
        unit_strings = {name: _SI_UNITS[CANONICAL_COLUMNS.get(name, "")] for name in arrays}
        unit_strings.update(dict(units or {}))
        digest = hashlib.sha256()
        for name in sorted(arrays):
            digest.update(name.encode())
            digest.update(np.ascontiguousarray(arrays[name]).tobytes())
        return _finish(
            path,
            found,
            arrays,
            clean_meta,
            digest.hexdigest(),
            unit_strings,
            lambda row: f"{path}: row {row}",
            None,
            unsigned_force,
            drop_nan,
        )


# --------------------------------------------------------------------------- public readers


def read_log(
    path: str | os.PathLike[str],
    *,
    unsigned_force: bool = False,
    drop_nan: bool = False,
    kind: str | None = None,
) -> Log:
    """Read one log file.

    Parameters
    ----------
    path : str or os.PathLike
        CSV file, UTF-8 with or without BOM.
    unsigned_force : bool
        The file's friction force/coefficient is a magnitude: take its sign
        from the velocity (``F := |F| sgn v``). Without it, a log whose force
        never changes sign while its velocity does is refused.
    drop_nan : bool
        Drop rows with missing cells (counted in ``Log.dropped_rows``) instead
        of refusing them.
    kind : str, optional
        Expected kind; must agree with the file's ``# kind:`` if it has one.

    Returns
    -------
    Log

    Raises
    ------
    LogFormatError
        For any malformed content (the message names file, line and column).
    OSError
        If the file cannot be opened.
    """
    label = os.fspath(path)
    label = label if isinstance(label, str) else label.decode(errors="replace")
    with open(path, "rb") as handle:
        raw = handle.read()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise LogFormatError(
            f"{label}: expected UTF-8 text, got byte {raw[exc.start]:#04x} at offset {exc.start}"
        ) from None
    return _parse(
        text,
        label,
        hashlib.sha256(raw).hexdigest(),
        unsigned_force=unsigned_force,
        drop_nan=drop_nan,
        kind=kind,
    )


def read_logs(
    paths: Iterable[str | os.PathLike[str]] | str | os.PathLike[str], **kwargs: Any
) -> list[Log]:
    """Read several log files with the same options (see :func:`read_log`)."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    return [read_log(p, **kwargs) for p in paths]


def parse_log_text(
    text: str,
    path: str = "<string>",
    *,
    unsigned_force: bool = False,
    drop_nan: bool = False,
    kind: str | None = None,
) -> Log:
    """Parse the text of a log; same rules and options as :func:`read_log`.

    ``sha256`` is the hash of the UTF-8 encoding of `text`.
    """
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()
    return _parse(text, path, digest, unsigned_force=unsigned_force, drop_nan=drop_nan, kind=kind)


# --------------------------------------------------------------------------- parsing


@dataclass
class _Field:
    name: str  # canonical
    raw: str  # as written
    unit: str  # as written, "-" for dimensionless
    scale: float
    offset: float


def _canonical_name(raw: str) -> str:
    name = re.sub(r"[\s\-]+", "_", raw.strip().strip('"').strip().lower())
    return _ALIASES.get(name, name)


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


def _split_name(cell: str, where: str) -> tuple[str, str]:
    match = _NAME_RE.fullmatch(cell.strip())
    if match is None:
        raise LogFormatError(f"{where}: expected 'name [unit]', got {cell.strip()!r}")
    unit = (match.group("unit") or "").strip()
    return match.group("name"), unit if unit else "-"


def _parse(
    text: str, path: str, sha: str, *, unsigned_force: bool, drop_nan: bool, kind: str | None
) -> Log:
    if kind is not None and kind not in KINDS:
        raise LogFormatError(f"{path}: unknown kind {kind!r}: expected one of {', '.join(KINDS)}")
    text = text[1:] if text.startswith("\ufeff") else text
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if not any(line.strip() for line in lines):
        raise LogFormatError(f"{path}: empty file: expected metadata lines and a header")
    raw_meta: dict[str, tuple[str, str, int]] = {}
    header_index = None
    for index, line in enumerate(lines):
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
    fields, delimiter = _read_header(lines[header_index], path, header_line)
    meta, declared, meta_lines = _meta_from_raw(raw_meta, path)
    names = [f.name for f in fields]
    found = _resolve_kind(path, header_line, declared, kind, set(names), meta_lines.get("kind"))
    _check_required(path, header_line, found, names, meta)

    body = lines[header_index + 1 :]
    keep = [i for i, line in enumerate(body) if line.strip()]
    rows = [body[i] for i in keep]
    line_numbers = np.asarray(keep, dtype=np.int64) + header_line + 1
    table = _parse_rows(rows, line_numbers, fields, delimiter, path)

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
    return _finish(
        path,
        found,
        columns,
        meta,
        sha,
        {f.name: f.unit for f in fields},
        lambda row: f"{path}:{line_numbers[row]}",
        cell,
        unsigned_force,
        drop_nan,
    )


def _read_meta_line(body: str, path: str, line: int, raw_meta: dict) -> None:
    if not body:
        return
    key_part, colon, value = body.partition(":")
    where = f"{path}:{line}"
    if not colon or not key_part.strip():
        raise LogFormatError(
            f"{where}: malformed metadata line: expected '# key: value' "
            f"(or '## comment'), got {('#' + body)!r}"
        )
    name, unit = _split_name(key_part, f"{where}: metadata {key_part.strip()!r}")
    key = re.sub(r"[\s\-]+", "_", name.strip().lower())
    if not key:
        raise LogFormatError(f"{where}: malformed metadata line: empty key in {('#' + body)!r}")
    if key in raw_meta:
        raise LogFormatError(f"{where}: metadata '{key}' repeats line {raw_meta[key][2]}")
    raw_meta[key] = (value.strip(), unit, line)


def _meta_from_raw(
    raw_meta: dict[str, tuple[str, str, int]], path: str
) -> tuple[dict[str, Any], str | None, dict[str, int]]:
    meta: dict[str, Any] = {}
    declared = None
    lines = {key: line for key, (_, _, line) in raw_meta.items()}
    for key, (value, unit, line) in raw_meta.items():
        where = f"{path}:{line}: metadata '{key}'"
        if key == "kind":
            declared = value.lower()
            if declared not in KINDS:
                raise LogFormatError(
                    f"{where}: unknown kind {value!r}: expected one of {', '.join(KINDS)}"
                )
        elif key in _META_QUANTITIES:
            expected, si = _META_QUANTITIES[key]
            if not _NUMBER_RE.fullmatch(value) or not np.isfinite(float(value)):
                raise LogFormatError(f"{where}: expected a number in [{unit}], got {value!r}")
            if unit == "-":
                raise LogFormatError(
                    f"{where}: expected a unit in brackets, e.g. '# {key} [{si}]: {value}'"
                )
            scale, offset = _resolve_unit(unit, expected, where)
            meta[key] = float(value) * scale + offset
        elif key == "replicate":
            meta[key] = _maybe_int(value)
        elif unit != "-" and _NUMBER_RE.fullmatch(value):
            scale, offset = _resolve_unit(unit, None, where)
            meta[key] = float(value) * scale + offset
        else:
            meta[key] = value
    return meta, declared, lines


def _maybe_int(value: Any) -> Any:
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return int(value)
    text = str(value).strip()
    if re.fullmatch(r"[+-]?\d+", text):
        return int(text)
    if _NUMBER_RE.fullmatch(text) and float(text).is_integer():
        return int(float(text))
    return text


def _meta_from_mapping(meta: Mapping[str, Any], path: str) -> dict[str, Any]:
    clean: dict[str, Any] = {}
    for raw_key, value in meta.items():
        key = re.sub(r"[\s\-]+", "_", str(raw_key).strip().lower())
        if not key or re.search(r"[\[\]:\n#]", key):
            raise LogFormatError(f"{path}: metadata {raw_key!r}: expected a plain key")
        if value is None:
            continue
        if key in _META_QUANTITIES:
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float, np.number))
                or not np.isfinite(value)
            ):
                raise LogFormatError(
                    f"{path}: metadata '{key}': expected a number in "
                    f"{_META_QUANTITIES[key][1]}, got {value!r}"
                )
            clean[key] = float(value)
        elif key == "replicate":
            clean[key] = _maybe_int(value)
        elif key == "kind":
            clean[key] = str(value).strip().lower()
        elif isinstance(value, str):
            if "\n" in value or "\r" in value:
                raise LogFormatError(f"{path}: metadata '{key}': expected one line of text")
            clean[key] = value.strip()
        else:
            clean[key] = value
    return clean


def _read_header(line: str, path: str, line_no: int) -> tuple[list[_Field], str]:
    counts = {d: line.count(d) for d in (",", ";", "\t")}
    delimiter = max(counts, key=lambda d: counts[d])
    delimiter = delimiter if counts[delimiter] else ","
    cells = line.split(delimiter)
    if all(_NUMBER_RE.fullmatch(c.strip()) for c in cells):
        raise LogFormatError(
            f"{path}:{line_no}: no header line: expected column names such as "
            f"'time [s]', got numbers {line.strip()[:60]!r}"
        )
    fields: list[_Field] = []
    seen: dict[str, int] = {}
    for number, cell in enumerate(cells, start=1):
        where = f"{path}:{line_no}: column {number}"
        raw_name, unit = _split_name(cell.strip().strip('"'), where)
        name = _canonical_name(raw_name)
        if not name:
            raise LogFormatError(f"{where}: expected a column name, got {cell.strip()!r}")
        if name in seen:
            raise LogFormatError(
                f"{path}:{line_no}: column {number} {cell.strip()!r} duplicates "
                f"column {seen[name]} ('{name}')"
            )
        seen[name] = number
        expected = CANONICAL_COLUMNS.get(name)
        if expected and unit == "-":
            raise LogFormatError(
                f"{path}:{line_no}: column '{name}': expected a unit of "
                f"{_dim_name(expected)} in brackets, e.g. '{name} "
                f"[{_SI_UNITS[expected]}]', got no unit"
            )
        scale, offset = _resolve_unit(unit, expected, f"{path}:{line_no}: column '{name}'")
        fields.append(_Field(name, cell.strip(), unit, scale, offset))
    return fields, delimiter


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


# --------------------------------------------------------------------------- rules


def _infer_kind(names: set[str]) -> str | None:
    forces = {"friction_force", "friction_coefficient"} & names
    if "displacement" in names:
        return "shaker"
    if "time" in names and ({"position", "velocity"} & names) and forces:
        return "tribometer"
    if "time" not in names and "velocity" in names and "friction_coefficient" in names:
        return "curve"
    return None


def _resolve_kind(
    path: str,
    header_line: int | None,
    declared: str | None,
    requested: str | None,
    names: set[str],
    kind_line: int | None = None,
) -> str:
    if requested is not None and requested not in KINDS:
        raise LogFormatError(
            f"{path}: unknown kind {requested!r}: expected one of {', '.join(KINDS)}"
        )
    if declared is not None and declared not in KINDS:
        raise LogFormatError(
            f"{path}: unknown kind {declared!r}: expected one of {', '.join(KINDS)}"
        )
    if declared and requested and declared != requested:
        at = f"{path}:{kind_line}" if kind_line else path
        raise LogFormatError(
            f"{at}: conflicting kind: the log says {declared!r}, the caller asked for {requested!r}"
        )
    inferred = _infer_kind(names)
    chosen = requested or declared
    at = f"{path}:{header_line}" if header_line else path
    listed = ", ".join(sorted(names)) or "none"
    if chosen is None:
        if inferred is None:
            raise LogFormatError(
                f"{at}: cannot infer the kind from columns ({listed}): expected "
                "a '# kind: tribometer|shaker|curve' line"
            )
        return inferred
    if inferred is not None and inferred != chosen:
        raise LogFormatError(
            f"{at}: conflicting kind: kind is {chosen!r} but the columns "
            f"({listed}) look like a {inferred} log"
        )
    return chosen


def _check_required(
    path: str, header_line: int | None, kind: str, names: list[str], meta: Mapping[str, Any]
) -> None:
    have = set(names)
    need: list[tuple[str, ...]] = {
        "tribometer": [
            ("time",),
            ("velocity", "position"),
            ("friction_force", "friction_coefficient"),
        ],
        "shaker": [("time",), ("displacement",), ("friction_force",)],
        "curve": [("velocity",), ("friction_coefficient",)],
    }[kind]
    force_only = "friction_force" in have and "friction_coefficient" not in have
    if (
        (kind == "shaker" or force_only)
        and "normal_force" not in have
        and "normal_load" not in meta
    ):
        need.append(("normal_force", "normal_load (metadata)"))
    at = f"{path}:{header_line}" if header_line else path
    for options in need:
        if not have.intersection(options):
            wanted = " or ".join(f"'{o}'" for o in options)
            raise LogFormatError(
                f"{at}: {kind} log is missing required column {wanted}; "
                f"columns present: {', '.join(names) or 'none'}"
            )


def _velocity_reverses(v: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Masks of clearly forward and clearly backward samples, or None if `v` keeps its sign."""
    tol = _SIGN_TOL * float(np.max(np.abs(v))) if v.size else 0.0
    forward, backward = v > tol, v < -tol
    return (forward, backward) if tol > 0 and forward.any() and backward.any() else None


def _looks_unsigned(values: np.ndarray, v: np.ndarray) -> bool:
    """True if `values` keep one sign although `v` reverses.

    "Keeps one sign" means: no sample of the other sign at all, or the median
    over clearly forward samples has the same sign as the median over clearly
    backward ones (an unsigned magnitude with a little offset noise).
    """
    masks = _velocity_reverses(v)
    if masks is None or not np.any(values):
        return False
    if np.all(values >= 0) or np.all(values <= 0):
        return True
    return float(np.median(values[masks[0]])) * float(np.median(values[masks[1]])) > 0


def _finish(
    path: str,
    kind: str,
    columns: dict[str, np.ndarray],
    meta: dict[str, Any],
    sha: str,
    units: dict[str, str],
    where: Callable[[int], str],
    cell: Callable[[int, int], str] | None,
    unsigned_force: bool,
    drop_nan: bool,
) -> Log:
    """Apply the row rules shared by files and arrays, derive velocity, apply the sign rule.

    `where(row)` names a row in messages (``path:LINE`` or ``path: row N``);
    `cell(row, col)` returns the text of a cell when there is a file.
    """
    names = list(columns)
    table = np.column_stack([columns[n] for n in names]) if names else np.empty((0, 0))
    nan_rows, nan_cols = np.nonzero(np.isnan(table))
    dropped = 0
    if nan_rows.size and not drop_nan:
        r, c = nan_rows[0], nan_cols[0]
        got = cell(r, c) if cell else "nan"
        raise LogFormatError(
            f"{where(r)}: column '{names[c]}': expected a number, got missing "
            f"value {got!r}; pass drop_nan=True (--drop-nan) to drop such rows"
        )
    if nan_rows.size:
        keep = ~np.isnan(table).any(axis=1)
        dropped = int((~keep).sum())
        kept_index = np.flatnonzero(keep)
        base_where = where
        where = lambda row: base_where(int(kept_index[row]))  # noqa: E731
        columns = {n: columns[n][keep] for n in names}
    n_rows = len(next(iter(columns.values()))) if columns else 0
    if n_rows < 3:
        extra = f" after dropping {dropped} with missing values" if dropped else ""
        raise LogFormatError(f"{path}: expected at least 3 data rows, got {n_rows}{extra}")
    bad = [n for n in names if not np.all(np.isfinite(columns[n]))]
    if bad:
        row = int(np.flatnonzero(~np.isfinite(columns[bad[0]]))[0])
        raise LogFormatError(f"{where(row)}: column '{bad[0]}': expected a finite number")
    if "time" in columns:
        step = np.diff(columns["time"])
        back = np.flatnonzero(~(step > 0))
        if back.size:
            r = int(back[0]) + 1
            t = columns["time"]
            raise LogFormatError(
                f"{where(r)}: column 'time': expected strictly increasing time, "
                f"got {t[r]:.10g} s after {t[r - 1]:.10g} s"
            )
    derived = False
    if "velocity" not in columns:
        source = "position" if "position" in columns else "displacement"
        velocity = derive_velocity(columns["time"], columns[source])
        if not np.all(np.isfinite(velocity)):
            raise LogFormatError(
                f"{path}: column '{source}': velocity derived from it is not "
                "finite (values out of range)"
            )
        columns["velocity"] = velocity
        units = {**units, "velocity": "m/s"}
        derived = True
    v = columns["velocity"]
    for name in _SIGNED:
        if name not in columns:
            continue
        if unsigned_force:
            columns[name] = np.abs(columns[name]) * np.sign(v)
        elif _looks_unsigned(columns[name], v):
            raise LogFormatError(
                f"{path}: column '{name}': expected a force signed like the sliding velocity, but "
                f"it never changes sign while the velocity does; if the log records magnitudes, "
                f"pass unsigned_force=True (--unsigned-force) to take the sign from the velocity"
            )
    for array in columns.values():
        array.flags.writeable = False
    return Log(
        path=path,
        kind=kind,
        meta=_FrozenDict(meta),
        columns=_FrozenDict(columns),
        sha256=sha,
        units=_FrozenDict(units),
        velocity_derived=derived,
        dropped_rows=dropped,
    )


# --------------------------------------------------------------------------- velocity


def _shortest_stroke(x: np.ndarray) -> int:
    """Samples in the shortest run between direction reversals of `x`.

    Reversals are found with hysteresis: `x` must move back from its running
    extreme by ``max(8 sigma, 1 % of its range)``, sigma being a robust noise
    estimate from second differences. Partial strokes at either end are
    ignored when at least three strokes exist.
    """
    n = x.size
    span = float(np.ptp(x))
    if n < 3 or span == 0.0 or not np.isfinite(span):
        return n
    sigma = float(np.median(np.abs(np.diff(x, 2)))) / 0.6745 / np.sqrt(6.0)
    h = max(8.0 * sigma, 0.01 * span)
    turns = [0]
    direction = 0
    hi = lo = float(x[0])
    hi_i = lo_i = 0
    for i, xi in enumerate(x.tolist()):
        if xi > hi:
            hi, hi_i = xi, i
        if xi < lo:
            lo, lo_i = xi, i
        if direction >= 0 and hi - xi >= h:
            if direction > 0:
                turns.append(hi_i)
            direction, lo, lo_i = -1, xi, i
        elif direction <= 0 and xi - lo >= h:
            if direction < 0:
                turns.append(lo_i)
            direction, hi, hi_i = 1, xi, i
    turns.append(n - 1)
    strokes = np.diff(turns)
    strokes = strokes[1:-1] if strokes.size >= 3 else strokes
    strokes = strokes[strokes > 0]
    return int(strokes.min()) if strokes.size else n


def _window(x: np.ndarray) -> int:
    n = x.size
    w = int(round(_WINDOW_FRACTION * _shortest_stroke(x)))
    w = min(max(w | 1, _WINDOW_MIN), _WINDOW_MAX)
    return min(w, n if n % 2 else n - 1)


def _local_quadratic_slope(t: np.ndarray, x: np.ndarray, w: int) -> np.ndarray:
    """Slope at each sample of a least-squares quadratic through `w` neighbours in time."""
    n = t.size
    slope = np.empty(n)
    for first in range(0, n, 8192):  # chunks bound the (rows, w) temporaries
        centre = np.arange(first, min(first + 8192, n))
        index = np.clip(centre - w // 2, 0, n - w)[:, None] + np.arange(w)
        scale = t[index[:, -1]] - t[index[:, 0]]
        s = (t[index] - t[centre, None]) / scale[:, None]
        y = x[index] - x[centre, None]
        s2 = s * s
        m0, m1, m2 = float(w), s.sum(axis=1), s2.sum(axis=1)
        m3, m4 = (s2 * s).sum(axis=1), (s2 * s2).sum(axis=1)
        r0, r1, r2 = y.sum(axis=1), (y * s).sum(axis=1), (y * s2).sum(axis=1)
        det = m0 * (m2 * m4 - m3 * m3) - m1 * (m1 * m4 - m3 * m2) + m2 * (m1 * m3 - m2 * m2)
        num = m0 * (r1 * m4 - m3 * r2) - r0 * (m1 * m4 - m3 * m2) + m2 * (m1 * r2 - r1 * m2)
        slope[centre] = num / det / scale
    return slope


def derive_velocity(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Differentiate position `x` [m] over time `t` [s] with smoothing.

    The smoothing window is odd, 5 % of the shortest stroke (the samples
    between two direction reversals, see ``_shortest_stroke``), clipped to
    5..101 samples and to the record length. For a sinusoid that window biases
    the derivative by about ``(pi * 0.05 / 2) ** 2 / 10 < 0.1 %``; the upper
    clip keeps velocity steps between the stages of long one-way tests sharp.

    On a uniform grid (every step within 1 % of the median step) the
    derivative is a Savitzky-Golay first derivative (polyorder 2,
    ``mode="interp"``). On a non-uniform grid the same quadratic is fitted by
    least squares to the window's points at their actual times and its slope
    taken: smoothing in sample index and then calling :func:`numpy.gradient`
    turns timing jitter into velocity errors of the order of the jitter.

    Parameters
    ----------
    t : numpy.ndarray
        Strictly increasing times [s], at least 3.
    x : numpy.ndarray
        Position or displacement [m], same length.

    Returns
    -------
    numpy.ndarray
        Velocity [m/s].
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.ndim != 1 or t.shape != x.shape or t.size < 3:
        raise ValueError(f"expected two 1-D arrays of one length >= 3, got {t.shape}, {x.shape}")
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        step = np.diff(t)
        if not np.all(step > 0):
            raise ValueError("expected strictly increasing times")
        median = float(np.median(step))
        w = _window(x)
        if np.max(np.abs(step - median)) <= _UNIFORM_TOL * median:
            delta = (t[-1] - t[0]) / (t.size - 1)
            from scipy.signal import savgol_filter  # lazy: scipy.signal costs ~0.6 s to import

            return savgol_filter(x, w, min(2, w - 1), deriv=1, delta=delta, mode="interp")
        return _local_quadratic_slope(t, x, w)


# --------------------------------------------------------------------------- writing


def _display(unit: str, dims: str | None, name: str) -> tuple[float, float]:
    info = _unit_info(unit)
    if isinstance(info, str):
        raise ValueError(f"column '{name}': {info}")
    scale, offset, got = info
    if dims is not None and not _same_dims(got, dims):
        raise ValueError(f"column '{name}': unit {unit!r} is not of dimension {dims or '1'}")
    return scale, offset


def format_log(
    log: Log | None = None,
    *,
    kind: str | None = None,
    columns: Mapping[str, Any] | None = None,
    meta: Mapping[str, Any] | None = None,
    units: Mapping[str, str] | None = None,
    delimiter: str = ",",
    float_format: str = "%.10g",
) -> str:
    """Write the CSV text of a log (metadata lines, header with units, rows).

    Parameters
    ----------
    log : Log, optional
        The log to write; otherwise give `kind`, `columns` (SI) and `meta`.
    kind, columns, meta
        Used when `log` is None; `kind`/`meta` also override the log's.
    units : Mapping[str, str], optional
        Display unit per column. Defaults: time s, position/displacement mm,
        velocity mm/s, forces N, other canonical columns ``-``, other columns
        the unit they were read in.
    delimiter : str
        ``","``, ``";"`` or ``"\\t"``.
    float_format : str
        printf-style format of the numbers; ``%.10g`` round-trips to 1e-9.

    Returns
    -------
    str
        Text that :func:`parse_log_text` reads back to the same SI columns.
    """
    if delimiter not in (",", ";", "\t"):
        raise ValueError(f"expected delimiter ',', ';' or tab, got {delimiter!r}")
    if log is not None:
        kind = kind or log.kind
        columns = columns if columns is not None else log.columns
        meta = meta if meta is not None else log.meta
        written = dict(log.units)
    else:
        written = {}
    if kind not in KINDS or not columns:
        raise ValueError(f"expected a Log or kind in {KINDS} and columns, got kind={kind!r}")
    arrays = {_canonical_name(str(k)): np.asarray(v, dtype=np.float64) for k, v in columns.items()}
    out = [f"# kind: {kind}"]
    for key, value in (meta or {}).items():
        if value is None or key == "kind":
            continue
        if key in _META_QUANTITIES:
            out.append(f"# {key} [{_META_QUANTITIES[key][1]}]: {float(value)!r}")
        else:
            text = repr(value) if isinstance(value, float) else str(value)
            if "\n" in text or "\r" in text:
                raise ValueError(f"metadata '{key}': expected one line of text")
            out.append(f"# {key}: {text}")
    header, display = [], []
    for name, values in arrays.items():
        dims = CANONICAL_COLUMNS.get(name)
        unit = (units or {}).get(name) or _DISPLAY_UNITS.get(name)
        if unit is None:
            unit = written.get(name, "-") if dims is None else "-"
        scale, offset = _display(unit, dims, name)
        header.append(f"{name} [{unit if unit not in _DIMENSIONLESS else '-'}]")
        display.append((values - offset) / scale)
    out.append(delimiter.join(header))
    buffer = io.StringIO()
    np.savetxt(buffer, np.column_stack(display), fmt=float_format, delimiter=delimiter)
    return "\n".join(out) + "\n" + buffer.getvalue()
