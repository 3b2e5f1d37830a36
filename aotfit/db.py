"""SQLite parameter database: lab logs, fitted friction models and their export.

The database is one SQLite file (``aotfit.sqlite`` in the working folder by default)
with four tables: ``meta`` (key/value facts about the file), ``logs`` (one row per
distinct log file, deduplicated by SHA-256), ``fits`` (one row per fit) and
``fit_logs`` (which logs each fit used, in order). The layout, the transaction rules
and the export format are described in ``docs/database.md``.

Design points
-------------
* Every public method that writes runs in one transaction (``BEGIN IMMEDIATE`` ...
  ``COMMIT``); any exception rolls it back, so a bad log or a failed fit leaves the
  file exactly as it was. :meth:`Database.transaction` nests through savepoints.
* The file runs in WAL mode with a busy timeout, so several processes may write at
  once; writers queue on the write lock instead of failing.
* The file is marked with ``PRAGMA application_id`` (:data:`APPLICATION_ID`) and
  ``PRAGMA user_version`` (:data:`SCHEMA_VERSION`). Both are checked on open: a file
  from a newer aotkit, a tampered version or a file that is not an aotkit database
  raises :class:`~aotfit.errors.DatabaseError`.
* Structured values (parameters, covariance, metrics, options, metadata) are stored
  as JSON text written by :mod:`json` with ``allow_nan=True``: ``nan``, ``inf`` and
  ``-inf`` are kept as the tokens ``NaN``, ``Infinity`` and ``-Infinity``, so every
  float round-trips exactly (``None`` stays ``null`` and is never confused with
  ``nan``). The JSON export uses the same convention.
* All SQL is parameterised; no value is ever formatted into a statement.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import re
import sqlite3
from collections.abc import Iterator, Mapping, Sequence
from datetime import datetime, timezone
from typing import Any

from . import __version__
from .errors import DatabaseError

__all__ = [
    "APPLICATION_ID",
    "DEFAULT_DB",
    "EXPORT_FORMAT",
    "EXPORT_VERSION",
    "SCHEMA_VERSION",
    "Database",
    "combo_key",
    "load_parameter_sets",
    "parse_combo",
]

SCHEMA_VERSION: int = 1
"""Layout version written to ``PRAGMA user_version``; bump it with every schema change."""

APPLICATION_ID: int = 0x414F544B
"""``PRAGMA application_id`` of an aotkit database (the ASCII bytes ``AOTK``)."""

DEFAULT_DB = "aotfit.sqlite"
"""Default database file, relative to the working folder."""

EXPORT_FORMAT = "aotkit-parameter-sets"
"""Value of the ``format`` key of a JSON export document."""

EXPORT_VERSION = 1
"""Value of the ``version`` key of a JSON export document this module writes and reads."""

WILDCARD = "*"
"""Combination component that matches anything in a filter and stands for 'mixed' in a key."""

_TABLES = ("meta", "logs", "fits", "fit_logs")

_SCHEMA = (
    """CREATE TABLE meta (
        key   TEXT PRIMARY KEY,
        value TEXT NOT NULL
    )""",
    """CREATE TABLE logs (
        id          INTEGER PRIMARY KEY AUTOINCREMENT,
        sha256      TEXT    NOT NULL UNIQUE CHECK (length(sha256) = 64),
        path        TEXT    NOT NULL,
        kind        TEXT    NOT NULL,
        steel       TEXT,
        fluid       TEXT,
        rock        TEXT,
        replicate   INTEGER,
        n_rows      INTEGER,
        metadata    TEXT    NOT NULL DEFAULT '{}',
        imported_at TEXT    NOT NULL
    )""",
    """CREATE TABLE fits (
        id              INTEGER PRIMARY KEY AUTOINCREMENT,
        created_at      TEXT    NOT NULL,
        model           TEXT    NOT NULL,
        method          TEXT,
        seed            INTEGER,
        success         INTEGER CHECK (success IN (0, 1)),
        message         TEXT,
        target          TEXT,
        steel           TEXT,
        fluid           TEXT,
        rock            TEXT,
        params          TEXT    NOT NULL,
        covariance      TEXT    NOT NULL DEFAULT 'null',
        correlation     TEXT    NOT NULL DEFAULT 'null',
        metrics         TEXT    NOT NULL,
        warnings        TEXT    NOT NULL DEFAULT '[]',
        options         TEXT    NOT NULL DEFAULT '{}',
        elapsed_s       REAL,
        nfev            INTEGER,
        extra           TEXT    NOT NULL DEFAULT '{}',
        package_version TEXT    NOT NULL,
        source_fit_id   INTEGER,
        imported_at     TEXT
    )""",
    """CREATE TABLE fit_logs (
        fit_id   INTEGER NOT NULL REFERENCES fits(id) ON DELETE CASCADE,
        log_id   INTEGER NOT NULL REFERENCES logs(id),
        position INTEGER NOT NULL,
        PRIMARY KEY (fit_id, position),
        UNIQUE (fit_id, log_id)
    )""",
    "CREATE INDEX fits_combo ON fits (steel, fluid, rock, model, created_at)",
    "CREATE INDEX fit_logs_log ON fit_logs (log_id)",
)

# Keys of FitResult.to_dict() that have their own column (or, for "logs", the link table).
_FIT_KEYS = (
    "model",
    "method",
    "seed",
    "success",
    "message",
    "params",
    "covariance",
    "correlation",
    "metrics",
    "warnings",
    "target",
    "logs",
    "elapsed_s",
    "nfev",
    "options",
)
_REQUIRED_FIT_KEYS = ("model", "params", "metrics")
# Keys get_fit() adds to the stored fit dict; ignored when a fit dict is stored.
_ADDED_KEYS = (
    "id",
    "created_at",
    "package_version",
    "combo",
    "steel",
    "fluid",
    "rock",
    "source_fit_id",
)
_LOG_KEYS = ("path", "sha256", "kind", "steel", "fluid", "rock", "replicate", "n_rows")
_METRIC_ORDER = ("rmse", "nrmse", "r2", "aic", "bic", "n")
_SHA256 = re.compile(r"[0-9a-f]{64}")
_FIT_COLUMNS = (
    "id, created_at, model, method, seed, success, message, target, steel, fluid, rock, "
    "params, covariance, correlation, metrics, warnings, options, elapsed_s, nfev, extra, "
    "package_version, source_fit_id"
)


# --------------------------------------------------------------------------- helpers


def _now() -> str:
    """Return the current time as ISO-8601 UTC with microseconds."""
    return datetime.now(timezone.utc).isoformat(timespec="microseconds")


def _canonical_time(text: Any, where: str) -> str:
    """Check an ISO-8601 timestamp with a time zone and return it in the canonical UTC form."""
    if not isinstance(text, str):
        raise DatabaseError(f"{where}: expected an ISO-8601 timestamp string, got {text!r}")
    try:
        stamp = datetime.fromisoformat(text)
    except ValueError:
        raise DatabaseError(f"{where}: expected an ISO-8601 timestamp, got {text!r}") from None
    if stamp.tzinfo is None:
        raise DatabaseError(f"{where}: timestamp {text!r} has no time zone (expected UTC)")
    return stamp.astimezone(timezone.utc).isoformat(timespec="microseconds")


def _json_default(obj: Any) -> Any:
    """Turn numpy scalars and arrays (anything with ``tolist``/``item``) into plain values."""
    for attr in ("tolist", "item"):
        method = getattr(obj, attr, None)
        if callable(method):
            return method()
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable")


def _dumps(value: Any, where: str) -> str:
    """Serialise ``value`` to compact JSON (non-finite floats kept as NaN/Infinity)."""
    try:
        return json.dumps(value, allow_nan=True, default=_json_default, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise DatabaseError(f"{where}: not JSON-serialisable: {exc}") from None


def _loads(text: str | None) -> Any:
    """Parse JSON text stored by :func:`_dumps` (``None`` stays ``None``)."""
    return None if text is None else json.loads(text)


def _plain(value: Any, where: str) -> Any:
    """Deep-copy ``value`` into plain JSON types (dict, list, str, int, float, bool, None)."""
    return json.loads(_dumps(value, where))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _expect(cond: bool, where: str, expected: str, value: Any) -> None:
    if not cond:
        raise DatabaseError(f"{where}: expected {expected}, got {value!r}")


def _opt_str(value: Any, where: str) -> None:
    _expect(value is None or isinstance(value, str), where, "a string or None", value)


def _opt_int(value: Any, where: str) -> None:
    _expect(
        value is None or (isinstance(value, int) and not isinstance(value, bool)),
        where,
        "an integer or None",
        value,
    )


def _check_component(value: Any, where: str) -> None:
    """A steel/fluid/rock value: None or a clean string usable in a ``STEEL/FLUID/ROCK`` key."""
    if value is None:
        return
    _expect(isinstance(value, str), where, "a string or None", value)
    if not value.strip() or value != value.strip() or "/" in value or value == WILDCARD:
        raise DatabaseError(
            f"{where}: {value!r} cannot be part of a STEEL/FLUID/ROCK combination "
            f"(must be non-empty, without surrounding spaces, without '/', and not {WILDCARD!r})"
        )


def _check_matrix_block(block: Any, names: Sequence[str], where: str) -> None:
    """Validate a ``{"names": [...], "matrix": [[...]]}`` block (covariance or correlation)."""
    if block is None:
        return
    _expect(isinstance(block, dict), where, "a dict with 'names' and 'matrix', or None", block)
    bnames = block.get("names")
    matrix = block.get("matrix")
    _expect(
        isinstance(bnames, list) and all(isinstance(n, str) for n in bnames),
        f"{where}.names",
        "a list of parameter names",
        bnames,
    )
    unknown = [n for n in bnames if n not in names]
    if unknown:
        raise DatabaseError(f"{where}.names: {unknown} are not parameters of this fit")
    _expect(
        isinstance(matrix, list) and len(matrix) == len(bnames),
        f"{where}.matrix",
        f"a list of {len(bnames)} rows",
        matrix,
    )
    for i, row in enumerate(matrix):
        _expect(
            isinstance(row, list)
            and len(row) == len(bnames)
            and all(_is_number(x) or x is None for x in row),
            f"{where}.matrix[{i}]",
            f"a row of {len(bnames)} numbers",
            row,
        )


def _validate_log(desc: Any, where: str) -> dict[str, Any]:
    """Check a log description and return a normalised plain copy (sha256 lower-cased)."""
    _expect(isinstance(desc, Mapping), where, "a dict describing a log", desc)
    desc = dict(desc)
    if isinstance(desc.get("path"), os.PathLike):
        desc["path"] = os.fspath(desc["path"])
    log = _plain(desc, where)
    for key in ("path", "sha256", "kind"):
        if key not in log:
            raise DatabaseError(f"{where}: missing key {key!r}")
    _expect(
        isinstance(log["path"], str) and log["path"] != "",
        f"{where}.path",
        "a non-empty path string",
        log["path"],
    )
    sha = log["sha256"]
    _expect(
        isinstance(sha, str) and _SHA256.fullmatch(sha.lower()) is not None,
        f"{where}.sha256",
        "64 hexadecimal digits",
        sha,
    )
    log["sha256"] = sha.lower()
    _expect(
        isinstance(log["kind"], str) and log["kind"] != "",
        f"{where}.kind",
        "a non-empty string",
        log["kind"],
    )
    for key in ("steel", "fluid", "rock"):
        log.setdefault(key, None)
        _check_component(log[key], f"{where}.{key}")
    for key in ("replicate", "n_rows"):
        log.setdefault(key, None)
        _opt_int(log[key], f"{where}.{key}")
    log.setdefault("meta", {})
    _expect(isinstance(log["meta"], dict), f"{where}.meta", "a dict of metadata", log["meta"])
    return log


def _validate_fit(fit_dict: Any, where: str = "fit_dict") -> dict[str, Any]:
    """Check a ``FitResult.to_dict()`` mapping and return a normalised plain copy.

    Raises
    ------
    DatabaseError
        Naming the first key that is missing or has the wrong type.
    """
    _expect(isinstance(fit_dict, Mapping), where, "a dict from FitResult.to_dict()", fit_dict)
    missing = [k for k in _REQUIRED_FIT_KEYS if k not in fit_dict]
    if missing:
        raise DatabaseError(f"{where}: missing required key(s) {missing}")
    logs_in = fit_dict.get("logs") or []
    fit = _plain({k: v for k, v in fit_dict.items() if k != "logs" and k not in _ADDED_KEYS}, where)
    _expect(
        isinstance(fit["model"], str) and fit["model"].strip() != "",
        f"{where}.model",
        "a non-empty model spec string",
        fit["model"],
    )
    for key in ("method", "message", "target"):
        fit.setdefault(key, None)
        _opt_str(fit[key], f"{where}.{key}")
    for key in ("seed", "nfev"):
        fit.setdefault(key, None)
        _opt_int(fit[key], f"{where}.{key}")
    fit.setdefault("success", None)
    _expect(
        fit["success"] is None or isinstance(fit["success"], bool),
        f"{where}.success",
        "True, False or None",
        fit["success"],
    )
    fit.setdefault("elapsed_s", None)
    _expect(
        fit["elapsed_s"] is None or _is_number(fit["elapsed_s"]),
        f"{where}.elapsed_s",
        "a number or None",
        fit["elapsed_s"],
    )
    params = fit["params"]
    _expect(
        isinstance(params, dict) and len(params) > 0,
        f"{where}.params",
        "a non-empty dict of parameters",
        params,
    )
    for name, spec in params.items():
        pw = f"{where}.params[{name!r}]"
        _expect(isinstance(spec, dict), pw, "a dict with 'value' and 'stderr'", spec)
        if "value" not in spec:
            raise DatabaseError(f"{pw}: missing key 'value'")
        _expect(_is_number(spec["value"]), f"{pw}.value", "a number", spec["value"])
        _expect(
            spec.get("stderr") is None or _is_number(spec["stderr"]),
            f"{pw}.stderr",
            "a number or None",
            spec.get("stderr"),
        )
        _expect(
            spec.get("vary") is None or isinstance(spec["vary"], bool),
            f"{pw}.vary",
            "True or False",
            spec.get("vary"),
        )
        _opt_str(spec.get("unit"), f"{pw}.unit")
    fit.setdefault("covariance", None)
    fit.setdefault("correlation", None)
    _check_matrix_block(fit["covariance"], list(params), f"{where}.covariance")
    _check_matrix_block(fit["correlation"], list(params), f"{where}.correlation")
    metrics = fit["metrics"]
    _expect(isinstance(metrics, dict), f"{where}.metrics", "a dict of metrics", metrics)
    for name, value in metrics.items():
        _expect(
            value is None or _is_number(value),
            f"{where}.metrics[{name!r}]",
            "a number or None",
            value,
        )
    fit.setdefault("warnings", [])
    _expect(
        isinstance(fit["warnings"], list) and all(isinstance(w, str) for w in fit["warnings"]),
        f"{where}.warnings",
        "a list of strings",
        fit["warnings"],
    )
    fit.setdefault("options", {})
    _expect(isinstance(fit["options"], dict), f"{where}.options", "a dict", fit["options"])
    _expect(
        isinstance(logs_in, Sequence) and not isinstance(logs_in, str),
        f"{where}.logs",
        "a list of log descriptions",
        logs_in,
    )
    fit["logs"] = [_validate_log(d, f"{where}.logs[{i}]") for i, d in enumerate(logs_in)]
    shas = [d["sha256"] for d in fit["logs"]]
    if len(set(shas)) != len(shas):
        raise DatabaseError(f"{where}.logs: the same log (sha256) is listed twice")
    return fit


def _common(values: Sequence[str | None]) -> str | None:
    """The value shared by all entries, ``None`` if they differ or there are none."""
    first = values[0] if values else None
    return first if all(v == first for v in values) else None


def combo_key(steel: str | None, fluid: str | None, rock: str | None) -> str:
    """Return the ``STEEL/FLUID/ROCK`` key of a combination; ``None`` (mixed) becomes ``*``.

    Parameters
    ----------
    steel, fluid, rock
        Components of the combination; ``None`` where a fit's logs disagree.

    Returns
    -------
    str
        For example ``"G105/OBM/shale"`` or ``"G105/*/shale"``.
    """
    return "/".join(WILDCARD if c is None else c for c in (steel, fluid, rock))


def parse_combo(text: str) -> tuple[str, str, str]:
    """Split a ``STEEL/FLUID/ROCK`` combination into its three components.

    Parameters
    ----------
    text
        For example ``"G105/OBM/shale"``. Spaces around components are dropped. A
        component ``*`` is a wildcard when the combination is used as a filter.

    Returns
    -------
    tuple of str
        ``(steel, fluid, rock)``.

    Raises
    ------
    ValueError
        If ``text`` is not a string of three non-empty components separated by ``/``.

    Examples
    --------
    >>> parse_combo("G105/OBM/shale")
    ('G105', 'OBM', 'shale')
    """
    if not isinstance(text, str):
        raise ValueError(f"combination must be a string STEEL/FLUID/ROCK, got {text!r}")
    parts = [p.strip() for p in text.split("/")]
    if len(parts) != 3 or any(p == "" for p in parts):
        raise ValueError(
            f"combination {text!r} is not of the form STEEL/FLUID/ROCK "
            "(three non-empty names separated by '/', e.g. 'G105/OBM/shale'; '*' matches any)"
        )
    return parts[0], parts[1], parts[2]


def _combo_filter(combo: str | None) -> tuple[list[str], list[Any]]:
    """SQL conditions (fixed text) and their parameters for a combination filter."""
    if combo is None:
        return [], []
    clauses, args = [], []
    for column, value in zip(("steel", "fluid", "rock"), parse_combo(combo)):
        if value != WILDCARD:
            clauses.append(f"{column} = ?")  # column names come from the fixed tuple above
            args.append(value)
    return clauses, args


# ------------------------------------------------------------------- export document


def _check_export_document(doc: Any, source: str) -> list[dict[str, Any]]:
    """Validate a parsed JSON export document and return its sets.

    Raises
    ------
    DatabaseError
        Naming the source and the first offending key.
    """
    _expect(isinstance(doc, dict), source, "a JSON object (an aotkit parameter-set export)", doc)
    if doc.get("format") != EXPORT_FORMAT:
        raise DatabaseError(
            f"{source}: 'format' is {doc.get('format')!r}, expected {EXPORT_FORMAT!r}"
        )
    version = doc.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise DatabaseError(f"{source}: 'version' must be a positive integer, got {version!r}")
    if version > EXPORT_VERSION:
        raise DatabaseError(
            f"{source}: export format version {version} is newer than this aotkit "
            f"({__version__}) understands (version {EXPORT_VERSION}); upgrade aotkit"
        )
    sets = doc.get("sets")
    _expect(isinstance(sets, list), f"{source}: 'sets'", "a list", sets)
    for i, pset in enumerate(sets):
        where = f"{source}: sets[{i}]"
        _expect(isinstance(pset, dict), where, "a parameter-set object", pset)
        for key in (
            "combo",
            "steel",
            "fluid",
            "rock",
            "model",
            "params",
            "covariance",
            "metrics",
            "target",
            "provenance",
        ):
            if key not in pset:
                raise DatabaseError(f"{where}: missing key {key!r}")
        for key in ("steel", "fluid", "rock"):
            _check_component(pset[key], f"{where}.{key}")
        key = combo_key(pset["steel"], pset["fluid"], pset["rock"])
        if pset["combo"] != key:
            raise DatabaseError(
                f"{where}.combo: {pset['combo']!r} does not match steel/fluid/rock ({key!r})"
            )
        prov = pset["provenance"]
        _expect(isinstance(prov, dict), f"{where}.provenance", "an object", prov)
        for pkey in (
            "fit_id",
            "created_at",
            "method",
            "seed",
            "package_version",
            "logs",
            "warnings",
            "options",
        ):
            if pkey not in prov:
                raise DatabaseError(f"{where}.provenance: missing key {pkey!r}")
        fid = prov["fit_id"]
        _expect(
            isinstance(fid, int) and not isinstance(fid, bool) and fid >= 1,
            f"{where}.provenance.fit_id",
            "a positive integer",
            fid,
        )
        _canonical_time(prov["created_at"], f"{where}.provenance.created_at")
        _expect(
            isinstance(prov["package_version"], str),
            f"{where}.provenance.package_version",
            "a version string",
            prov["package_version"],
        )
        _expect(
            isinstance(prov.get("extra", {}), dict),
            f"{where}.provenance.extra",
            "an object",
            prov.get("extra"),
        )
        fit = _validate_fit(_set_to_fit_dict(pset), where)
        if fit["logs"]:
            derived = combo_key(
                *(_common([lg[k] for lg in fit["logs"]]) for k in ("steel", "fluid", "rock"))
            )
            if derived != key:
                raise DatabaseError(
                    f"{where}: combination {key!r} disagrees with its provenance logs ({derived!r})"
                )
    return sets


def _set_to_fit_dict(pset: Mapping[str, Any]) -> dict[str, Any]:
    """Rebuild a ``FitResult.to_dict()``-shaped mapping from an export set."""
    prov = pset["provenance"]
    fit: dict[str, Any] = dict(prov.get("extra") or {})
    fit.update(
        {
            "model": pset["model"],
            "method": prov.get("method"),
            "seed": prov.get("seed"),
            "success": prov.get("success"),
            "message": prov.get("message"),
            "params": pset["params"],
            "covariance": pset["covariance"],
            "correlation": pset.get("correlation"),
            "metrics": pset["metrics"],
            "warnings": prov.get("warnings"),
            "target": pset["target"],
            "logs": prov.get("logs"),
            "elapsed_s": prov.get("elapsed_s"),
            "nfev": prov.get("nfev"),
            "options": prov.get("options"),
        }
    )
    return fit


def _read_json_source(
    text_or_path: str | os.PathLike[str], *, is_path: bool = False
) -> tuple[Any, str]:
    """Parse an export given as JSON text or as a path; return ``(document, source name)``.

    A ``str`` whose first non-blank character is ``{`` or ``[`` is JSON text unless
    ``is_path`` is set; anything else is a path.
    """
    if (
        not is_path
        and isinstance(text_or_path, str)
        and text_or_path.lstrip().startswith(("{", "["))
    ):
        text, source = text_or_path, "<export text>"
    else:
        source = os.fspath(text_or_path)
        try:
            with open(source, encoding="utf-8") as fh:
                text = fh.read()
        except OSError as exc:
            raise DatabaseError(f"{source}: cannot read export file: {exc.strerror}") from None
    try:
        return json.loads(text), source
    except json.JSONDecodeError as exc:
        raise DatabaseError(
            f"{source}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from None


def _latest_per_combo(sets: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Pick the latest set per combination (by created_at, then fit id)."""
    best: dict[str, dict[str, Any]] = {}
    for pset in sets:
        prov = pset["provenance"]
        rank = (_canonical_time(prov["created_at"], "created_at"), prov["fit_id"])
        cur = best.get(pset["combo"])
        if cur is None or rank >= (
            _canonical_time(cur["provenance"]["created_at"], "created_at"),
            cur["provenance"]["fit_id"],
        ):
            best[pset["combo"]] = dict(pset)
    return {k: best[k] for k in sorted(best)}


def load_parameter_sets(
    path: str | os.PathLike[str], model: str | None = None
) -> dict[str, dict[str, Any]]:
    """Read a JSON export file into ``{"STEEL/FLUID/ROCK": parameter set}``.

    This is what the solver uses; it needs no database.

    Parameters
    ----------
    path
        A file written by :meth:`Database.export` (``fmt="json"``).
    model
        Keep only sets of this model spec.

    Returns
    -------
    dict
        One set per combination. If the file holds several sets for a combination
        (an ``all_fits`` export) the latest one (by ``created_at``, then fit id) wins.

    Raises
    ------
    DatabaseError
        If the file cannot be read or is not a valid export document.
    """
    doc, source = _read_json_source(path, is_path=True)
    sets = _check_export_document(doc, source)
    if model is not None:
        sets = [s for s in sets if s["model"] == model]
    return _latest_per_combo(sets)


# ------------------------------------------------------------------------ database


class Database:
    """An aotkit parameter database in one SQLite file.

    Parameters
    ----------
    path
        Database file; ``":memory:"`` gives a private in-memory database.
    create
        Create and initialise the file if it does not exist (or is an empty file).
        With ``create=False`` a missing file raises :class:`DatabaseError`.
    timeout
        Seconds to wait for another process's write lock before giving up.

    Raises
    ------
    DatabaseError
        If the file is not an SQLite file, is an SQLite file of some other program, or
        carries a schema version this aotkit does not know.

    Notes
    -----
    Use one :class:`Database` per process or thread. It is a context manager that
    closes the connection on exit. Writes run in transactions (:meth:`transaction`);
    reads see one consistent snapshot per call.

    Examples
    --------
    >>> with Database(":memory:") as db:
    ...     db.list_fits()
    []
    """

    def __init__(
        self,
        path: str | os.PathLike[str] = DEFAULT_DB,
        *,
        create: bool = True,
        timeout: float = 30.0,
    ) -> None:
        self.path = os.fspath(path)
        self._depth = 0
        self._conn: sqlite3.Connection | None = None
        memory = self.path == ":memory:"
        if not memory and not create and not os.path.exists(self.path):
            raise DatabaseError(f"no database at {self.path} (and create=False)")
        if not memory and os.path.isdir(self.path):
            raise DatabaseError(f"{self.path} is a folder, not a database file")
        try:
            conn = sqlite3.connect(self.path, timeout=timeout, isolation_level=None)
        except sqlite3.Error as exc:
            raise DatabaseError(f"cannot open database {self.path}: {exc}") from None
        self._conn = conn
        try:
            conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")  # int, not user text
            conn.execute("PRAGMA foreign_keys = ON")
            self._open(create=create, memory=memory)
        except BaseException:
            conn.close()
            self._conn = None
            raise

    # ---------------------------------------------------------------- opening

    def _header(self) -> tuple[int, int, list[str]]:
        """Return ``(application_id, user_version, table names)``, wrapping 'not a database'."""
        try:
            app_id = self._c.execute("PRAGMA application_id").fetchone()[0]
            version = self._c.execute("PRAGMA user_version").fetchone()[0]
            tables = [
                r[0]
                for r in self._c.execute(
                    "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name"
                )
            ]
        except sqlite3.DatabaseError as exc:
            raise DatabaseError(
                f"{self.path} is not an aotkit database (SQLite says: {exc})"
            ) from None
        return app_id, version, tables

    def _open(self, *, create: bool, memory: bool) -> None:
        app_id, version, tables = self._header()
        if app_id == 0 and not tables and version == 0:
            if not create:
                raise DatabaseError(
                    f"{self.path} is an empty SQLite file, not an aotkit database "
                    "(open it with create=True to initialise it)"
                )
            if not memory:
                self._set_wal()
            with self.transaction():
                app_id, version, tables = self._header()  # another process may have won
                if app_id == 0 and not tables and version == 0:
                    self._create_schema()
            app_id, version, tables = self._header()
        self._check(app_id, version, tables)  # before anything is written to the file
        if not memory:
            self._set_wal()

    def _check(self, app_id: int, version: int, tables: list[str]) -> None:
        if app_id != APPLICATION_ID:
            shown = ", ".join(t for t in tables if not t.startswith("sqlite_")) or "none"
            raise DatabaseError(
                f"{self.path} is an SQLite file but not an aotkit database "
                f"(application_id {app_id:#x}, expected {APPLICATION_ID:#x}; tables: {shown})"
            )
        if version > SCHEMA_VERSION:
            raise DatabaseError(
                f"{self.path} has schema version {version}, newer than this aotkit "
                f"({__version__}) supports (version {SCHEMA_VERSION}); upgrade aotkit"
            )
        if version != SCHEMA_VERSION:
            raise DatabaseError(
                f"{self.path} has unknown schema version {version} "
                f"(this aotkit reads version {SCHEMA_VERSION}); the file may be damaged"
            )
        missing = [t for t in _TABLES if t not in tables]
        if missing:
            raise DatabaseError(f"{self.path} is a damaged aotkit database: no table(s) {missing}")

    def _set_wal(self) -> None:
        try:
            mode = self._c.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        except sqlite3.Error as exc:
            raise DatabaseError(f"cannot switch {self.path} to WAL mode: {exc}") from None
        if str(mode).lower() != "wal":
            raise DatabaseError(f"cannot switch {self.path} to WAL mode (journal mode {mode!r})")

    def _create_schema(self) -> None:
        for statement in _SCHEMA:
            self._c.execute(statement)
        self._c.executemany(
            "INSERT INTO meta (key, value) VALUES (?, ?)",
            [
                ("schema_version", str(SCHEMA_VERSION)),
                ("created_at", _now()),
                ("created_by", f"aotkit {__version__}"),
            ],
        )
        # PRAGMA values cannot be bound as parameters; both are integer constants.
        self._c.execute(f"PRAGMA application_id = {int(APPLICATION_ID)}")
        self._c.execute(f"PRAGMA user_version = {int(SCHEMA_VERSION)}")

    # ---------------------------------------------------------- connection life

    @property
    def _c(self) -> sqlite3.Connection:
        if self._conn is None:
            raise DatabaseError(f"database {self.path} is closed")
        return self._conn

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._conn is None

    def close(self) -> None:
        """Close the connection (idempotent). An open transaction is rolled back."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def __enter__(self) -> Database:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Database({self.path!r}{', closed' if self.closed else ''})"

    # ------------------------------------------------------------ transactions

    @contextlib.contextmanager
    def transaction(self) -> Iterator[None]:
        """Run a block as one write transaction.

        The outermost ``with db.transaction():`` issues ``BEGIN IMMEDIATE`` (taking the
        write lock at once, waiting up to ``timeout`` for other writers) and ``COMMIT``
        at the end, or ``ROLLBACK`` if the block raises. A nested ``transaction()``
        becomes a ``SAVEPOINT``: if it raises, only its own changes are undone and the
        exception propagates; the outer transaction decides what is committed.

        Raises
        ------
        DatabaseError
            If the write lock cannot be obtained in time or the commit fails.
        """
        conn = self._c
        if self._depth > 0:
            name = f"aotfit_sp{self._depth}"  # fixed text + integer, never user input
            conn.execute(f"SAVEPOINT {name}")
            self._depth += 1
            try:
                yield
            except BaseException:
                conn.execute(f"ROLLBACK TO {name}")
                conn.execute(f"RELEASE {name}")
                raise
            else:
                conn.execute(f"RELEASE {name}")
            finally:
                self._depth -= 1
            return
        try:
            conn.execute("BEGIN IMMEDIATE")
        except sqlite3.Error as exc:
            raise DatabaseError(f"cannot start a write transaction on {self.path}: {exc}") from None
        self._depth = 1
        try:
            yield
        except BaseException:
            self._depth = 0
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            raise
        self._depth = 0
        try:
            conn.execute("COMMIT")
        except sqlite3.Error as exc:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            raise DatabaseError(f"commit to {self.path} failed, nothing written: {exc}") from None

    @contextlib.contextmanager
    def _snapshot(self) -> Iterator[sqlite3.Connection]:
        """Read inside one snapshot (a deferred transaction unless one is already open)."""
        conn = self._c
        if self._depth > 0:
            yield conn
            return
        conn.execute("BEGIN")
        self._depth = 1
        try:
            yield conn
        finally:
            self._depth = 0
            if conn.in_transaction:
                conn.execute("COMMIT")

    def _sql(self, sql: str, args: Sequence[Any] = ()) -> sqlite3.Cursor:
        """Execute one parameterised statement, turning SQLite errors into DatabaseError."""
        try:
            return self._c.execute(sql, tuple(args))
        except sqlite3.Error as exc:
            raise DatabaseError(f"{self.path}: {exc}") from exc

    # --------------------------------------------------------------------- logs

    def add_log(self, log_desc: Mapping[str, Any]) -> int:
        """Store a log description and return its id; a known sha256 returns the existing id.

        Parameters
        ----------
        log_desc
            ``{"path", "sha256", "kind", "steel", "fluid", "rock", "replicate", "n_rows",
            "meta"}``; ``steel``/``fluid``/``rock``/``replicate``/``n_rows`` may be
            ``None`` or absent, ``meta`` is a JSON-serialisable dict (default ``{}``).

        Returns
        -------
        int
            Id of the log row. When the sha256 is already stored nothing is changed: the
            first import of a file keeps its path and metadata.

        Raises
        ------
        DatabaseError
            If the description is malformed (the message names the key).
        """
        log = _validate_log(log_desc, "log_desc")
        with self.transaction():
            return self._insert_log(log)

    def _insert_log(self, log: Mapping[str, Any], imported_at: str | None = None) -> int:
        row = self._sql("SELECT id FROM logs WHERE sha256 = ?", (log["sha256"],)).fetchone()
        if row is not None:
            return int(row[0])
        cur = self._sql(
            "INSERT INTO logs (sha256, path, kind, steel, fluid, rock, replicate, n_rows, "
            "metadata, imported_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                log["sha256"],
                log["path"],
                log["kind"],
                log["steel"],
                log["fluid"],
                log["rock"],
                log["replicate"],
                log["n_rows"],
                _dumps(log["meta"], "meta"),
                imported_at or _now(),
            ),
        )
        return int(cur.lastrowid)

    def list_logs(self) -> list[dict[str, Any]]:
        """Return all logs, oldest first.

        Returns
        -------
        list of dict
            ``id, path, sha256, kind, steel, fluid, rock, replicate, n_rows, meta,
            imported_at, n_fits``.
        """
        with self._snapshot():
            rows = self._sql(
                "SELECT l.id, l.path, l.sha256, l.kind, l.steel, l.fluid, l.rock, l.replicate, "
                "l.n_rows, l.metadata, l.imported_at, "
                "(SELECT count(*) FROM fit_logs fl WHERE fl.log_id = l.id) "
                "FROM logs l ORDER BY l.id"
            ).fetchall()
        keys = (
            "id",
            "path",
            "sha256",
            "kind",
            "steel",
            "fluid",
            "rock",
            "replicate",
            "n_rows",
            "meta",
            "imported_at",
            "n_fits",
        )
        out = [dict(zip(keys, r)) for r in rows]
        for d in out:
            d["meta"] = _loads(d["meta"])
        return out

    def _logs_of_fit(self, fit_id: int) -> list[dict[str, Any]]:
        rows = self._sql(
            "SELECT l.path, l.sha256, l.kind, l.steel, l.fluid, l.rock, l.replicate, l.n_rows, "
            "l.metadata FROM fit_logs fl JOIN logs l ON l.id = fl.log_id "
            "WHERE fl.fit_id = ? ORDER BY fl.position",
            (fit_id,),
        ).fetchall()
        logs = []
        for r in rows:
            d = dict(zip(_LOG_KEYS, r[:8]))
            d["meta"] = _loads(r[8])
            logs.append(d)
        return logs

    # --------------------------------------------------------------------- fits

    def add_fit(self, fit_dict: Mapping[str, Any], log_ids: list[int] | None = None) -> int:
        """Store a fit and link it to its logs; return the new fit id.

        Parameters
        ----------
        fit_dict
            ``FitResult.to_dict()``. ``model``, ``params`` and ``metrics`` are required;
            the other keys default to ``None`` (or empty), unknown keys are kept.
        log_ids
            Ids of stored logs the fit used. ``None`` stores the logs listed in
            ``fit_dict["logs"]`` (deduplicated by sha256). If both are given they must
            name the same logs; the order of ``fit_dict["logs"]`` is kept.

        Returns
        -------
        int
            The fit id. The fit's combination is, per component, the value common to
            all its logs, ``None`` where they differ.

        Raises
        ------
        DatabaseError
            If ``fit_dict`` is malformed or a log id is unknown; nothing is written.
        """
        fit = _validate_fit(fit_dict)
        with self.transaction():
            return self._insert_fit(fit, log_ids)

    def record_fit(self, fit_dict: Mapping[str, Any], log_descs: list[Mapping[str, Any]]) -> int:
        """Store the logs and the fit in one transaction (the CLI's usual call).

        Parameters
        ----------
        fit_dict
            ``FitResult.to_dict()``.
        log_descs
            Full log descriptions (with ``meta``) of the logs the fit used.

        Returns
        -------
        int
            The new fit id.

        Raises
        ------
        DatabaseError
            If anything is malformed; the database is then left exactly as it was.
        """
        fit = _validate_fit(fit_dict)
        _expect(
            isinstance(log_descs, Sequence) and not isinstance(log_descs, str),
            "log_descs",
            "a list of log descriptions",
            log_descs,
        )
        logs = [_validate_log(d, f"log_descs[{i}]") for i, d in enumerate(log_descs)]
        with self.transaction():
            ids = [self._insert_log(lg) for lg in logs]
            return self._insert_fit(fit, ids)

    def _resolve_logs(self, fit: dict[str, Any], log_ids: list[int] | None) -> list[int]:
        """Ids of the fit's logs in link order (inserting ``fit["logs"]`` when no ids given)."""
        if log_ids is None:
            return [self._insert_log(lg) for lg in fit["logs"]]
        _expect(
            isinstance(log_ids, Sequence)
            and all(isinstance(i, int) and not isinstance(i, bool) for i in log_ids),
            "log_ids",
            "a list of integer log ids",
            log_ids,
        )
        if len(set(log_ids)) != len(log_ids):
            raise DatabaseError(f"log_ids: {list(log_ids)} lists a log twice")
        sha_of: dict[str, int] = {}
        for lid in log_ids:
            row = self._sql("SELECT sha256 FROM logs WHERE id = ?", (lid,)).fetchone()
            if row is None:
                raise DatabaseError(f"no log with id {lid} in {self.path}")
            sha_of[row[0]] = lid
        if not fit["logs"]:
            return list(log_ids)
        wanted = [lg["sha256"] for lg in fit["logs"]]
        if set(wanted) != set(sha_of):
            raise DatabaseError(
                "fit_dict['logs'] and the given logs differ (by sha256): "
                f"fit lists {sorted(set(wanted) - set(sha_of))[:3]} not given, "
                f"given {sorted(set(sha_of) - set(wanted))[:3]} not in the fit"
            )
        return [sha_of[s] for s in wanted]

    def _insert_fit(
        self,
        fit: dict[str, Any],
        log_ids: list[int] | None,
        *,
        created_at: str | None = None,
        package_version: str | None = None,
        source_fit_id: int | None = None,
        combo: tuple[str | None, str | None, str | None] | None = None,
    ) -> int:
        ids = self._resolve_logs(fit, log_ids)
        if combo is None:
            placeholders = ",".join("?" * len(ids))
            rows = (
                self._sql(
                    f"SELECT id, steel, fluid, rock FROM logs WHERE id IN ({placeholders})", ids
                ).fetchall()
                if ids
                else []
            )
            by_id = {r[0]: r[1:] for r in rows}
            combo = (
                _common([by_id[i][0] for i in ids]),
                _common([by_id[i][1] for i in ids]),
                _common([by_id[i][2] for i in ids]),
            )
        extra = {k: v for k, v in fit.items() if k not in _FIT_KEYS}
        cur = self._sql(
            "INSERT INTO fits (created_at, model, method, seed, success, message, target, "
            "steel, fluid, rock, params, covariance, correlation, metrics, warnings, options, "
            "elapsed_s, nfev, extra, package_version, source_fit_id, imported_at) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                created_at or _now(),
                fit["model"],
                fit["method"],
                fit["seed"],
                None if fit["success"] is None else int(fit["success"]),
                fit["message"],
                fit["target"],
                combo[0],
                combo[1],
                combo[2],
                _dumps(fit["params"], "params"),
                _dumps(fit["covariance"], "covariance"),
                _dumps(fit["correlation"], "correlation"),
                _dumps(fit["metrics"], "metrics"),
                _dumps(fit["warnings"], "warnings"),
                _dumps(fit["options"], "options"),
                fit["elapsed_s"],
                fit["nfev"],
                _dumps(extra, "extra"),
                package_version or __version__,
                source_fit_id,
                _now() if source_fit_id is not None else None,
            ),
        )
        fit_id = int(cur.lastrowid)
        self._c.executemany(
            "INSERT INTO fit_logs (fit_id, log_id, position) VALUES (?, ?, ?)",
            [(fit_id, lid, pos) for pos, lid in enumerate(ids)],
        )
        return fit_id

    def _row_to_fit(self, row: Sequence[Any], with_meta: bool = False) -> dict[str, Any]:
        """Rebuild the stored fit dict from a ``fits`` row (columns as in ``_FIT_COLUMNS``)."""
        (
            fid,
            created_at,
            model,
            method,
            seed,
            success,
            message,
            target,
            steel,
            fluid,
            rock,
            params,
            cov,
            corr,
            metrics,
            warnings,
            options,
            elapsed_s,
            nfev,
            extra,
            package_version,
            source_fit_id,
        ) = row
        logs = self._logs_of_fit(fid)
        if not with_meta:
            for lg in logs:
                del lg["meta"]
        fit: dict[str, Any] = dict(_loads(extra))
        fit.update(
            {
                "model": model,
                "method": method,
                "seed": seed,
                "success": None if success is None else bool(success),
                "message": message,
                "params": _loads(params),
                "covariance": _loads(cov),
                "correlation": _loads(corr),
                "metrics": _loads(metrics),
                "warnings": _loads(warnings),
                "target": target,
                "logs": logs,
                "elapsed_s": elapsed_s,
                "nfev": nfev,
                "options": _loads(options),
                "id": fid,
                "created_at": created_at,
                "package_version": package_version,
                "combo": combo_key(steel, fluid, rock),
                "steel": steel,
                "fluid": fluid,
                "rock": rock,
                "source_fit_id": source_fit_id,
            }
        )
        return fit

    def get_fit(self, fit_id: int) -> dict[str, Any]:
        """Return a stored fit.

        Parameters
        ----------
        fit_id
            Id as returned by :meth:`add_fit` / shown by :meth:`list_fits`.

        Returns
        -------
        dict
            The fit dict as stored (same keys as ``FitResult.to_dict()``; ``logs`` as
            stored in the database), plus ``id``, ``created_at``, ``package_version``,
            ``combo`` (``"STEEL/FLUID/ROCK"``), ``steel``, ``fluid``, ``rock`` and
            ``source_fit_id`` (the fit's id in the database it was imported from, or
            ``None``).

        Raises
        ------
        DatabaseError
            If there is no such fit.
        """
        if isinstance(fit_id, bool) or not isinstance(fit_id, int):
            raise DatabaseError(f"fit id must be an integer, got {fit_id!r}")
        with self._snapshot():
            row = self._sql(f"SELECT {_FIT_COLUMNS} FROM fits WHERE id = ?", (fit_id,)).fetchone()
            if row is None:
                raise DatabaseError(f"no fit with id {fit_id} in {self.path}")
            return self._row_to_fit(row)

    def _select_fits(self, combo: str | None, model: str | None) -> list[tuple[Any, ...]]:
        """``fits`` rows matching the filters, ordered by created_at then id."""
        clauses, args = _combo_filter(combo)
        if model is not None:
            clauses.append("model = ?")
            args.append(model)
        where = f" WHERE {' AND '.join(clauses)}" if clauses else ""
        return self._sql(
            f"SELECT {_FIT_COLUMNS} FROM fits{where} ORDER BY created_at, id", args
        ).fetchall()

    def list_fits(self, combo: str | None = None, model: str | None = None) -> list[dict[str, Any]]:
        """Return one summary row per fit, oldest first.

        Parameters
        ----------
        combo
            ``"STEEL/FLUID/ROCK"`` filter; a ``*`` component matches anything.
        model
            Keep only fits of this exact model spec.

        Returns
        -------
        list of dict
            ``id, created_at, steel, fluid, rock, combo, model, method, rmse, nrmse,
            n_logs, success``.

        Raises
        ------
        ValueError
            If ``combo`` is malformed.
        """
        clauses, args = _combo_filter(combo)
        if model is not None:
            clauses.append("f.model = ?")
            args.append(model)
        where = f" WHERE {' AND '.join(clauses)}" if clauses else ""
        with self._snapshot():
            rows = self._sql(
                "SELECT f.id, f.created_at, f.steel, f.fluid, f.rock, f.model, f.method, "
                "f.metrics, f.success, "
                "(SELECT count(*) FROM fit_logs fl WHERE fl.fit_id = f.id) "
                f"FROM fits f{where} ORDER BY f.created_at, f.id",
                args,
            ).fetchall()
        out = []
        for fid, created, steel, fluid, rock, mdl, method, metrics, success, n_logs in rows:
            m = _loads(metrics)
            out.append(
                {
                    "id": fid,
                    "created_at": created,
                    "steel": steel,
                    "fluid": fluid,
                    "rock": rock,
                    "combo": combo_key(steel, fluid, rock),
                    "model": mdl,
                    "method": method,
                    "rmse": m.get("rmse"),
                    "nrmse": m.get("nrmse"),
                    "n_logs": n_logs,
                    "success": None if success is None else bool(success),
                }
            )
        return out

    def _selected(
        self, combo: str | None, model: str | None, all_fits: bool
    ) -> list[dict[str, Any]]:
        """Fits chosen for export, sorted by combination, created_at, id."""
        with self._snapshot():
            fits = [self._row_to_fit(r, with_meta=True) for r in self._select_fits(combo, model)]
        if not all_fits:
            latest: dict[str, dict[str, Any]] = {}
            for fit in fits:  # ordered by (created_at, id): the last one per combo wins
                latest[fit["combo"]] = fit
            fits = list(latest.values())
        fits.sort(key=lambda f: (f["combo"], f["created_at"], f["id"]))
        return fits

    def latest_fits(
        self, combo: str | None = None, model: str | None = None
    ) -> dict[str, dict[str, Any]]:
        """Return the latest fit per combination.

        Parameters
        ----------
        combo
            ``"STEEL/FLUID/ROCK"`` filter; ``*`` components match anything.
        model
            Consider only fits of this model spec (the latest of that model).

        Returns
        -------
        dict
            ``{"STEEL/FLUID/ROCK": fit dict as from get_fit}``, keys sorted. "Latest" is
            the largest ``created_at``, ties broken by the larger id.
        """
        out = {}
        for fit in self._selected(combo, model, all_fits=False):
            for lg in fit["logs"]:
                del lg["meta"]
            out[fit["combo"]] = fit
        return out

    # ------------------------------------------------------------------- export

    @staticmethod
    def _fit_to_set(fit: Mapping[str, Any]) -> dict[str, Any]:
        provenance = {
            "fit_id": fit["source_fit_id"] if fit["source_fit_id"] is not None else fit["id"],
            "created_at": fit["created_at"],
            "method": fit["method"],
            "seed": fit["seed"],
            "package_version": fit["package_version"],
            "logs": fit["logs"],
            "warnings": fit["warnings"],
            "options": fit["options"],
            "success": fit["success"],
            "message": fit["message"],
            "nfev": fit["nfev"],
            "elapsed_s": fit["elapsed_s"],
            "extra": {k: v for k, v in fit.items() if k not in _FIT_KEYS and k not in _ADDED_KEYS},
        }
        return {
            "combo": fit["combo"],
            "steel": fit["steel"],
            "fluid": fit["fluid"],
            "rock": fit["rock"],
            "model": fit["model"],
            "params": fit["params"],
            "covariance": fit["covariance"],
            "correlation": fit["correlation"],
            "metrics": fit["metrics"],
            "target": fit["target"],
            "provenance": provenance,
        }

    def export(
        self,
        fmt: str = "json",
        combo: str | None = None,
        model: str | None = None,
        all_fits: bool = False,
    ) -> str:
        """Export fits as a JSON parameter-set document or as CSV.

        Parameters
        ----------
        fmt
            ``"json"`` (the parameter-set file the solver reads) or ``"csv"``.
        combo
            ``"STEEL/FLUID/ROCK"`` filter; ``*`` components match anything.
        model
            Consider only fits of this model spec.
        all_fits
            Export every matching fit instead of the latest per combination.

        Returns
        -------
        str
            JSON text (``indent=2``, sorted keys, ``NaN``/``Infinity`` for non-finite
            floats) or CSV text (one row per fit; columns ``id, steel, fluid, rock,
            model, created_at``, then ``NAME, NAME_stderr`` for the union of parameter
            names, then the union of metric names; blank where absent).

        Raises
        ------
        ValueError
            If ``fmt`` or ``combo`` is malformed.
        DatabaseError
            If a parameter name collides with another CSV column.
        """
        if fmt not in ("json", "csv"):
            raise ValueError(f"export format must be 'json' or 'csv', got {fmt!r}")
        fits = self._selected(combo, model, all_fits)
        if fmt == "json":
            doc = {
                "format": EXPORT_FORMAT,
                "version": EXPORT_VERSION,
                "sets": [self._fit_to_set(f) for f in fits],
            }
            return json.dumps(doc, indent=2, sort_keys=True, allow_nan=True) + "\n"
        return self._csv(fits)

    @staticmethod
    def _csv(fits: Sequence[Mapping[str, Any]]) -> str:
        base = ["id", "steel", "fluid", "rock", "model", "created_at"]
        pnames: list[str] = []
        mnames = [m for m in _METRIC_ORDER if any(m in f["metrics"] for f in fits)]
        for fit in fits:
            pnames += [p for p in fit["params"] if p not in pnames]
            mnames += [m for m in fit["metrics"] if m not in mnames]
        pcols = [c for p in pnames for c in (p, f"{p}_stderr")]
        header = base + pcols + mnames
        seen: set[str] = set()
        for col in header:
            if col in seen:
                raise DatabaseError(
                    f"CSV export: column {col!r} would appear twice "
                    "(a parameter is named like another column)"
                )
            seen.add(col)
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(header)
        for fit in fits:
            row: list[Any] = [
                fit["id"],
                fit["steel"],
                fit["fluid"],
                fit["rock"],
                fit["model"],
                fit["created_at"],
            ]
            for p in pnames:
                spec = fit["params"].get(p)
                row += [None, None] if spec is None else [spec["value"], spec.get("stderr")]
            row += [fit["metrics"].get(m) for m in mnames]
            writer.writerow(
                ["" if v is None else repr(v) if isinstance(v, float) else v for v in row]
            )
        return buf.getvalue()

    # ------------------------------------------------------------------- import

    def import_export(self, text_or_path: str | os.PathLike[str]) -> list[int]:
        """Import a JSON export document in one transaction.

        Parameters
        ----------
        text_or_path
            The document as JSON text (a string starting with ``{``) or a path to it.

        Returns
        -------
        list of int
            Fit id for each set, in document order. A set already in this database
            (same original fit id, ``created_at`` and model) is not stored again; its
            existing id is returned.

        Raises
        ------
        DatabaseError
            If the document is malformed (the message names the set and key); nothing
            is imported then.

        Notes
        -----
        ``created_at``, ``package_version`` and the original fit id are kept, so
        exporting an empty database after the import gives the identical document.
        Logs are deduplicated by sha256 as in :meth:`add_log`.
        """
        doc, source = _read_json_source(text_or_path)
        sets = _check_export_document(doc, source)
        ids = []
        with self.transaction():
            for i, pset in enumerate(sets):
                where = f"{source}: sets[{i}]"
                prov = pset["provenance"]
                created_at = _canonical_time(prov["created_at"], f"{where}.provenance.created_at")
                row = self._sql(
                    "SELECT id FROM fits WHERE created_at = ? AND model = ? "
                    "AND coalesce(source_fit_id, id) = ?",
                    (created_at, pset["model"], prov["fit_id"]),
                ).fetchone()
                if row is not None:
                    ids.append(int(row[0]))
                    continue
                fit = _validate_fit(_set_to_fit_dict(pset), where)
                log_ids = [self._insert_log(lg) for lg in fit["logs"]]
                ids.append(
                    self._insert_fit(
                        fit,
                        log_ids,
                        created_at=created_at,
                        package_version=prov["package_version"],
                        source_fit_id=prov["fit_id"],
                        combo=(pset["steel"], pset["fluid"], pset["rock"]),
                    )
                )
        return ids
