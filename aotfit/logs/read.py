"""Public readers: files and strings to :class:`Log` objects."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable

from aotfit.errors import LogFormatError
from aotfit.logs.log import Log
from aotfit.logs.options import ReadOptions, _as_options
from aotfit.logs.parse import _parse


def read_log(
    path: str | os.PathLike[str],
    options: ReadOptions | None = None,
    *,
    unsigned_force: bool | None = None,
    drop_nan: bool | None = None,
    kind: str | None = None,
) -> Log:
    """Read one log file.

    Parameters
    ----------
    path : str or os.PathLike
        CSV file, UTF-8 with or without BOM.
    options : ReadOptions, optional
        Profile, column map, sign rule, known normal load, ... (defaults: none,
        ``force_sign="auto"``). The keywords below override its fields.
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
        With ``Log.provenance`` (profile, columns used, sign decision, normal
        force source) and ``Log.warnings``.

    Raises
    ------
    LogFormatError
        For any malformed content (the message names file, line and column).
    OSError
        If the file cannot be opened.
    """
    opts = _as_options(options, unsigned_force=unsigned_force, drop_nan=drop_nan, kind=kind)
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
    return _parse(text, label, hashlib.sha256(raw).hexdigest(), opts)


def read_logs(
    paths: Iterable[str | os.PathLike[str]] | str | os.PathLike[str],
    options: ReadOptions | None = None,
    **kwargs: bool | str | None,
) -> list[Log]:
    """Read several log files with the same options (see :func:`read_log`)."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    opts = _as_options(options, **kwargs)
    return [read_log(p, opts) for p in paths]


def parse_log_text(
    text: str,
    path: str = "<string>",
    options: ReadOptions | None = None,
    *,
    unsigned_force: bool | None = None,
    drop_nan: bool | None = None,
    kind: str | None = None,
) -> Log:
    """Parse the text of a log; same rules and options as :func:`read_log`.

    ``sha256`` is the hash of the UTF-8 encoding of `text`.
    """
    opts = _as_options(options, unsigned_force=unsigned_force, drop_nan=drop_nan, kind=kind)
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()
    return _parse(text, path, digest, opts)
