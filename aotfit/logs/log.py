"""The :class:`Log` dataclass: one lab log in SI units."""

from __future__ import annotations

import hashlib
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aotfit.errors import LogFormatError
from aotfit.logs.frozen import _FrozenDict, _freeze
from aotfit.logs.meta import _meta_from_mapping
from aotfit.logs.names import _SI_UNITS, CANONICAL_COLUMNS, _canonical_name
from aotfit.logs.options import ReadOptions, _as_options
from aotfit.logs.rules import _check_required, _finish, _resolve_kind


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
    provenance : Mapping[str, Any]
        How the log was read (read-only, JSON-ready): ``profile`` (``{"path", "name"}``
        or None), ``columns`` (canonical name -> the header it was read from),
        ``sign`` (``{"mode", "flipped", "positive_work_share", "ambiguous", "column"}``,
        see ``docs/log-format.md``) and ``normal_force`` (``{"source": "column" |
        "metadata" | "option" | "none", "value_N": ...}``, the mean for a column).
    warnings : tuple of str
        What the reader did that the user must know (a flipped sign, an ignored
        option), one sentence each, without the path.
    """

    path: str
    kind: str
    meta: Mapping[str, Any]
    columns: Mapping[str, np.ndarray]
    sha256: str
    units: Mapping[str, str]
    velocity_derived: bool = False
    dropped_rows: int = 0
    provenance: Mapping[str, Any] = field(default_factory=_FrozenDict)
    warnings: tuple[str, ...] = ()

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
            "provenance": _plain(self.provenance),
            "warnings": list(self.warnings),
        }

    @classmethod
    def _from_fields(cls, fields: dict[str, Any]) -> Log:
        """Build a log from the fields :func:`~aotfit.logs.rules._finish` returns."""
        frozen = {k: _FrozenDict(fields[k]) for k in ("meta", "columns", "units")}
        frozen["provenance"] = _freeze(dict(fields.get("provenance") or {}))
        frozen["warnings"] = tuple(fields.get("warnings") or ())
        return cls(**{**fields, **frozen})

    @classmethod
    def from_arrays(
        cls,
        kind: str,
        columns: Mapping[str, Any],
        meta: Mapping[str, Any] | None = None,
        path: str = "<memory>",
        units: Mapping[str, str] | None = None,
        options: ReadOptions | None = None,
        *,
        unsigned_force: bool | None = None,
        drop_nan: bool | None = None,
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
        options : ReadOptions, optional
            As for :func:`read_log`: the sign rule, a known normal load, a profile's
            ``kind``/``sign``/``meta`` (its column map and units apply to files only).
        unsigned_force, drop_nan : bool
            As for :func:`read_log` (override `options`).

        Returns
        -------
        Log

        Raises
        ------
        LogFormatError
            Unknown kind, missing required column, ragged or non-finite arrays,
            time not increasing, or an unsigned force (see :func:`read_log`).
        """
        opts = _as_options(options, unsigned_force=unsigned_force, drop_nan=drop_nan)
        headers: dict[str, str] = {}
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
            headers[name] = str(raw_name)
        if len({a.size for a in arrays.values()}) > 1:
            sizes = ", ".join(f"{k}={a.size}" for k, a in arrays.items())
            raise LogFormatError(f"{path}: expected columns of one length, got {sizes}")
        clean_meta = _meta_from_mapping(meta or {}, path)
        declared = clean_meta.pop("kind", None)
        profile_kind = opts.requested_kind
        if profile_kind and kind != profile_kind:
            raise LogFormatError(
                f"{path}: conflicting kind: the caller asked for {kind!r}, the options for "
                f"{profile_kind!r}"
            )
        found = _resolve_kind(path, None, declared, kind, set(arrays))
        _check_required(path, None, found, list(arrays), clean_meta)
        unit_strings = {name: _SI_UNITS[CANONICAL_COLUMNS.get(name, "")] for name in arrays}
        unit_strings.update(dict(units or {}))
        digest = hashlib.sha256()
        for name in sorted(arrays):
            digest.update(name.encode())
            digest.update(np.ascontiguousarray(arrays[name]).tobytes())
        return cls._from_fields(
            _finish(
                path,
                found,
                arrays,
                clean_meta,
                digest.hexdigest(),
                unit_strings,
                lambda row: f"{path}: row {row}",
                None,
                opts,
                headers,
            )
        )


def _plain(value: Any) -> Any:
    """Read-only mappings and tuples back to plain dicts and lists (for JSON)."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value
