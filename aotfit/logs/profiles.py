"""Rig profiles: a small TOML file that maps a vendor export onto the log format.

A lab writes one per rig, once::

    name = "UMT reciprocating, 2 N cell"
    kind = "tribometer"            # tribometer | shaker | curve
    sign = "auto"                  # as-is | flip | auto (default auto)
    delimiter = ","                # optional: "," ";" "\\t" (or "tab"); sniffed otherwise
    skip_lines = 0                 # optional: lines before the header (or metadata) to skip

    [columns]                      # canonical name = header cell as in the file
    friction_force = "Fx (N)"
    normal_force = "Fz (N)"
    position = "Displ(microns)"

    [units]                        # canonical name = unit, for headers written without one
    time = "s"

    [meta]                         # as '# key: value' lines would give them
    normal_load = "5 N"            # quantities as strings with their unit
    steel = "52100"

    [bounds]                       # fit bounds for this rig's materials, as --bound
    mu_c = "0.001:4"               # NAME = "LOW:HIGH" (an elastomer: μ up to ~3)

:func:`load_profile` reads and checks it; every problem raises
:class:`aotfit.errors.ProfileError` naming the file, the key and what was expected.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aotfit.errors import ProfileError
from aotfit.logs.frozen import _FrozenDict
from aotfit.logs.names import _META_QUANTITIES, CANONICAL_COLUMNS, KINDS
from aotfit.logs.units import _parse_quantity, _resolve_unit

SIGN_MODES: tuple[str, ...] = ("auto", "as-is", "flip")
_DELIMITERS = {",": ",", ";": ";", "\t": "\t", "tab": "\t"}
_KEYS = (
    "name",
    "description",
    "kind",
    "sign",
    "delimiter",
    "skip_lines",
    "columns",
    "units",
    "meta",
    "bounds",
)


@dataclass(frozen=True)
class Profile:
    """A rig profile as read from its TOML file (see the module docstring).

    Attributes
    ----------
    path : str
        The file it was read from.
    name : str
        ``name`` in the file, else the file's stem.
    kind : str or None
        ``tribometer``, ``shaker`` or ``curve``; None leaves it to the log.
    sign : str
        ``auto``, ``as-is`` or ``flip`` (see ``docs/log-format.md``, *Sign rule*).
    delimiter : str or None
        Cell delimiter; None sniffs it from the header line.
    skip_lines : int
        Lines at the top of the file to skip (a vendor's preamble).
    columns : Mapping[str, str]
        Canonical column name -> header cell as written in the file.
    units : Mapping[str, str]
        Canonical column name -> unit for header cells written without one.
    meta : Mapping[str, Any]
        Metadata as the log's ``# key: value`` lines would give it (quantities as
        SI floats: ``normal_load`` in N, ...); the log's own lines win.
    description : str or None
        Free text.
    bounds : Mapping[str, str]
        Fit bounds for the rig's materials, parameter name -> ``"LOW:HIGH"`` (as
        ``--bound NAME=LOW:HIGH``, which wins over them).
    """

    path: str
    name: str
    kind: str | None = None
    sign: str = "auto"
    delimiter: str | None = None
    skip_lines: int = 0
    columns: Mapping[str, str] = field(default_factory=_FrozenDict)
    units: Mapping[str, str] = field(default_factory=_FrozenDict)
    meta: Mapping[str, Any] = field(default_factory=_FrozenDict)
    description: str | None = None
    bounds: Mapping[str, str] = field(default_factory=_FrozenDict)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict of every field."""
        return {
            "path": self.path,
            "name": self.name,
            "kind": self.kind,
            "sign": self.sign,
            "delimiter": self.delimiter,
            "skip_lines": self.skip_lines,
            "columns": dict(self.columns),
            "units": dict(self.units),
            "meta": dict(self.meta),
            "description": self.description,
            "bounds": dict(self.bounds),
        }


def load_profile(path: str | os.PathLike[str]) -> Profile:
    """Read and check a rig profile.

    Parameters
    ----------
    path : str or os.PathLike
        TOML file.

    Returns
    -------
    Profile

    Raises
    ------
    ProfileError
        The file cannot be read, is not TOML, or has an unknown key or a value of
        the wrong type, unit or choice; the message names file, key and what was
        expected.
    """
    label = os.fspath(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ProfileError(f"{label}: cannot read the profile: {exc.strerror or exc}") from None
    try:
        doc = tomllib.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError as exc:
        raise ProfileError(
            f"{label}: expected UTF-8 text, got byte at offset {exc.start}"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{label}: not valid TOML: {exc}") from None
    unknown = [k for k in doc if k not in _KEYS]
    if unknown:
        raise ProfileError(
            f"{label}: unknown key {unknown[0]!r}: expected one of {', '.join(_KEYS)}"
        )
    return Profile(
        path=label,
        name=_text(doc, "name", label) or Path(label).stem,
        kind=_choice(doc, "kind", KINDS, label),
        sign=_choice(doc, "sign", SIGN_MODES, label) or "auto",
        delimiter=_delimiter(doc, label),
        skip_lines=_skip_lines(doc, label),
        columns=_FrozenDict(_columns(doc, label)),
        units=_FrozenDict(_units(doc, label)),
        meta=_FrozenDict(_meta(doc, label)),
        description=_text(doc, "description", label),
        bounds=_FrozenDict(_bounds(doc, label)),
    )


def _bounds(doc: Mapping[str, Any], label: str) -> dict[str, str]:
    """``[bounds]``: parameter name -> "LOW:HIGH" (names and units are checked when a
    command fits, :func:`aotfit.identify.bounds.parse_bound`, as for ``--bound``)."""
    out = {}
    for key, value in _table(doc, "bounds", label).items():
        if not isinstance(value, str) or value.count(":") != 1:
            raise _fail(label, f"bounds.{key}", "a string 'LOW:HIGH', e.g. '0.001:4'", value)
        out[str(key)] = value.strip()
    return out


def _fail(label: str, key: str, expected: str, got: Any) -> ProfileError:
    return ProfileError(f"{label}: key {key!r}: expected {expected}, got {got!r}")


def _text(doc: Mapping[str, Any], key: str, label: str) -> str | None:
    value = doc.get(key)
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise _fail(label, key, "a non-empty string", value)
    return value.strip()


def _choice(doc: Mapping[str, Any], key: str, options: tuple[str, ...], label: str) -> str | None:
    value = doc.get(key)
    if value is None:
        return None
    text = value.strip().lower() if isinstance(value, str) else value
    if text not in options:
        raise _fail(label, key, "one of " + ", ".join(repr(o) for o in options), value)
    return text


def _delimiter(doc: Mapping[str, Any], label: str) -> str | None:
    value = doc.get("delimiter")
    if value is None:
        return None
    key = value.lower() if isinstance(value, str) and value.lower() == "tab" else value
    if not isinstance(key, str) or key not in _DELIMITERS:
        raise _fail(label, "delimiter", "',', ';', '\\t' or 'tab'", value)
    return _DELIMITERS[key]


def _skip_lines(doc: Mapping[str, Any], label: str) -> int:
    value = doc.get("skip_lines", 0)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise _fail(label, "skip_lines", "a whole number >= 0", value)
    return value


def _table(doc: Mapping[str, Any], key: str, label: str) -> Mapping[str, Any]:
    value = doc.get(key, {})
    if not isinstance(value, dict):
        raise _fail(label, key, f"a table [{key}]", value)
    return value


def _canonical_key(key: str, table: str, label: str) -> None:
    if key not in CANONICAL_COLUMNS:
        raise ProfileError(
            f"{label}: key '{table}.{key}': expected a canonical column name "
            f"({', '.join(CANONICAL_COLUMNS)})"
        )


def _columns(doc: Mapping[str, Any], label: str) -> dict[str, str]:
    out: dict[str, str] = {}
    headers: dict[str, str] = {}
    for key, value in _table(doc, "columns", label).items():
        _canonical_key(key, "columns", label)
        if not isinstance(value, str) or not value.strip():
            raise _fail(
                label, f"columns.{key}", "the header cell as a string, e.g. 'Fx (N)'", value
            )
        folded = " ".join(value.split()).casefold()
        if folded in headers:
            raise ProfileError(
                f"{label}: key 'columns.{key}': header {value!r} is already mapped by "
                f"'columns.{headers[folded]}'"
            )
        headers[folded] = key
        out[key] = value.strip()
    return out


def _units(doc: Mapping[str, Any], label: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for key, value in _table(doc, "units", label).items():
        _canonical_key(key, "units", label)
        if not isinstance(value, str) or not value.strip():
            raise _fail(label, f"units.{key}", "a unit string, e.g. 'mm'", value)
        try:
            _resolve_unit(value.strip(), CANONICAL_COLUMNS[key], f"{label}: key 'units.{key}'")
        except ProfileError:
            raise
        except ValueError as exc:
            raise ProfileError(str(exc)) from None
        out[key] = value.strip()
    return out


def _meta(doc: Mapping[str, Any], label: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in _table(doc, "meta", label).items():
        where = f"{label}: key 'meta.{key}'"
        norm = "_".join(key.strip().lower().replace("-", " ").split())
        if norm == "kind":
            raise ProfileError(f"{where}: expected the kind as the top-level key 'kind'")
        if norm in _META_QUANTITIES:
            dims, si = _META_QUANTITIES[norm]
            if not isinstance(value, str):
                raise _fail(label, f"meta.{key}", f"a quantity with its unit, e.g. '5 {si}'", value)
            try:
                out[norm] = _parse_quantity(value, dims, where)
            except ProfileError:
                raise
            except ValueError as exc:
                raise ProfileError(str(exc)) from None
        elif isinstance(value, (str, int, float)) and not isinstance(value, bool):
            out[norm] = value.strip() if isinstance(value, str) else value
        else:
            raise _fail(label, f"meta.{key}", "a string or a number", value)
    return out
