"""How to read logs: :class:`ReadOptions`, the one object the readers and the CLI share."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from aotfit.errors import LogFormatError
from aotfit.logs.frozen import _FrozenDict
from aotfit.logs.names import _FORCE, CANONICAL_COLUMNS, KINDS
from aotfit.logs.profiles import SIGN_MODES, Profile, load_profile
from aotfit.logs.units import _parse_quantity


@dataclass(frozen=True)
class ReadOptions:
    """Options of :func:`~aotfit.logs.read_log` (and of every CLI command that reads logs).

    Parameters
    ----------
    profile : Profile, str or os.PathLike, optional
        A rig profile, or the path of its TOML file (read at construction).
    columns : Mapping[str, str] or iterable of ``"canonical=Header"``, optional
        Canonical column name -> header cell, on top of the profile's ``[columns]``
        (``--column``).
    force_sign : {"auto", "as-is", "flip"}, optional
        Sign rule of the friction force; None takes the profile's, else ``auto``.
    normal_load : float or str, optional
        A known constant normal force: N as a number, or a string with a unit
        (``"5 N"``, ``"500 gf"``). Used when the log has no ``normal_force`` column;
        it replaces the log's ``normal_load`` metadata.
    unsigned_force : bool
        The force column holds magnitudes: take its sign from the velocity.
    drop_nan : bool
        Drop rows with missing cells instead of refusing them.
    kind : str, optional
        Expected kind; must agree with the log's ``# kind:`` and the profile's.
    velocity_window : int or str, optional
        Window of the velocity derived from position, replacing the rule of
        :mod:`aotfit.logs.velocity` (``--velocity-window``): a sample count (``31``,
        ``"31"``) or a time with its unit (``"2 s"``, ``"500 ms"``). Stored as
        ``(samples, None)`` or ``(None, seconds)``.
    """

    profile: Profile | None = None
    columns: Mapping[str, str] = field(default_factory=_FrozenDict)
    force_sign: str | None = None
    normal_load: float | None = None
    unsigned_force: bool = False
    drop_nan: bool = False
    kind: str | None = None
    velocity_window: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity_window", _parse_window(self.velocity_window))
        profile = self.profile
        if profile is not None and not isinstance(profile, Profile):
            profile = load_profile(profile)
        object.__setattr__(self, "profile", profile)
        object.__setattr__(self, "columns", _FrozenDict(_column_pairs(self.columns)))
        if self.force_sign is not None and self.force_sign not in SIGN_MODES:
            raise LogFormatError(
                f"force_sign (--force-sign): expected one of {', '.join(SIGN_MODES)}, "
                f"got {self.force_sign!r}"
            )
        if self.kind is not None and self.kind not in KINDS:
            raise LogFormatError(
                f"kind: unknown kind {self.kind!r}: expected one of {', '.join(KINDS)}"
            )
        load = self.normal_load
        if isinstance(load, str):
            load = _parse_quantity(load, _FORCE, "normal_load (--normal-load)")
        if load is not None:
            if isinstance(load, bool) or not isinstance(load, (int, float)) or not load > 0:
                raise LogFormatError(
                    f"normal_load (--normal-load): expected a positive force, got {load!r}"
                )
            load = float(load)
            if load == float("inf"):
                raise LogFormatError("normal_load (--normal-load): expected a finite force")
        object.__setattr__(self, "normal_load", load)
        if self.unsigned_force and self.sign_mode == "flip":
            raise LogFormatError(
                "unsigned_force (--unsigned-force) takes the sign from the velocity: "
                "it cannot be combined with force_sign 'flip' (--force-sign flip)"
            )

    @property
    def sign_mode(self) -> str:
        """The sign rule in force: the option, else the profile's, else ``auto``."""
        if self.force_sign is not None:
            return self.force_sign
        return self.profile.sign if self.profile is not None else "auto"

    @property
    def requested_kind(self) -> str | None:
        """The kind asked for: the option, else the profile's (they must agree)."""
        profile_kind = self.profile.kind if self.profile is not None else None
        if self.kind and profile_kind and self.kind != profile_kind:
            raise LogFormatError(
                f"{self.profile.path}: key 'kind': the profile says {profile_kind!r}, "  # type: ignore[union-attr]
                f"the caller asked for {self.kind!r}"
            )
        return self.kind or profile_kind

    def column_map(self) -> dict[str, tuple[str, str]]:
        """Canonical -> (header, origin of the mapping); ``--column`` wins over the profile."""
        out: dict[str, tuple[str, str]] = {}
        if self.profile is not None:
            for key, header in self.profile.columns.items():
                out[key] = (header, f"{self.profile.path}: key 'columns.{key}'")
        for key, header in self.columns.items():
            out[key] = (header, f"--column {key}={header!r}")
        return out

    def unit_map(self) -> dict[str, tuple[str, str]]:
        """Canonical -> (unit, origin) for headers written without a unit (the profile's)."""
        if self.profile is None:
            return {}
        return {
            key: (unit, f"{self.profile.path}: key 'units.{key}'")
            for key, unit in self.profile.units.items()
        }

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (the profile as its path and name)."""
        return {
            "profile": None
            if self.profile is None
            else {"path": self.profile.path, "name": self.profile.name},
            "columns": dict(self.columns),
            "force_sign": self.sign_mode,
            "normal_load_N": self.normal_load,
            "unsigned_force": self.unsigned_force,
            "drop_nan": self.drop_nan,
            "kind": self.kind,
            "velocity_window": None
            if self.velocity_window is None
            else {"samples": self.velocity_window[0], "seconds": self.velocity_window[1]},
        }


def _parse_window(value: Any) -> tuple[int | None, float | None] | None:
    """``--velocity-window``: a sample count (>= 3) or a positive time with its unit."""
    where = "velocity_window (--velocity-window)"
    if value is None or isinstance(value, tuple):
        return value
    if isinstance(value, bool):
        raise LogFormatError(f"{where}: expected a sample count or a time, got {value!r}")
    text = str(value).strip()
    if isinstance(value, int) or text.isdigit():
        count = int(text)
        if count < 3:
            raise LogFormatError(f"{where}: expected at least 3 samples, got {count}")
        return count, None
    from aotfit.logs.names import _SI_UNITS

    time_dim = next(k for k, v in _SI_UNITS.items() if v == "s")
    seconds = _parse_quantity(text, time_dim, where)
    if not seconds > 0:
        raise LogFormatError(f"{where}: expected a positive time, got {value!r}")
    return None, seconds


def _column_pairs(columns: Mapping[str, str] | Iterable[str] | None) -> dict[str, str]:
    """``canonical -> header`` from a mapping or from ``"canonical=Header"`` strings."""
    if not columns:
        return {}
    if isinstance(columns, Mapping):
        items = [(str(k), v) for k, v in columns.items()]
    else:
        items = []
        for entry in columns:
            key, eq, header = str(entry).partition("=")
            if not eq:
                raise LogFormatError(
                    f"--column {entry!r}: expected CANONICAL=HEADER, e.g. friction_force='Fx (N)'"
                )
            items.append((key, header))
    out: dict[str, str] = {}
    for key, header in items:
        key = key.strip()
        header = str(header).strip().strip("'\"").strip()
        if key not in CANONICAL_COLUMNS:
            raise LogFormatError(
                f"--column {key}={header!r}: expected a canonical column name "
                f"({', '.join(CANONICAL_COLUMNS)}) before '='"
            )
        if not header:
            raise LogFormatError(f"--column {key}=: expected the header cell after '='")
        out[key] = header
    return out


def _as_options(options: ReadOptions | None, **overrides: Any) -> ReadOptions:
    """`options` (or the defaults) with the keyword arguments that are not None applied."""
    import dataclasses

    base = options if options is not None else ReadOptions()
    changes = {k: v for k, v in overrides.items() if v is not None}
    return dataclasses.replace(base, **changes) if changes else base


__all__ = ["ReadOptions"]
