"""Tables of the log format: kinds, canonical columns, aliases, units per dimension.

Every name a log may use and the dimension each must carry are declared here,
as data; see the tables in ``docs/log-format.md``.
"""

from __future__ import annotations

import re

__all__ = ["CANONICAL_COLUMNS", "KINDS"]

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
    "stiffness": ("1 / [length]", "1/m"),
}

#: Header names accepted for canonical columns (after lower-casing, spaces and hyphens
#: to underscores). Only names whose meaning does not depend on the rig: ``Fx``,
#: ``Fy``, ``Fz`` are not here (which axis is normal depends on how the rig is
#: built; a profile's ``[columns]`` or ``--column`` places them).
_ALIASES: dict[str, str] = {
    "mu": "friction_coefficient",
    "µ": "friction_coefficient",
    "μ": "friction_coefficient",
    "cof": "friction_coefficient",
    "coef": "friction_coefficient",
    "coefficient_of_friction": "friction_coefficient",
    "disp": "displacement",
    "displ": "displacement",
    "slip": "displacement",
    "x": "position",
    "pos": "position",
    "t": "time",
    "v": "velocity",
    "vel": "velocity",
    "sliding_velocity": "velocity",
    "sliding_speed": "velocity",
    "fn": "normal_force",
    "normal": "normal_force",
    "load": "normal_force",
    "normal_load": "normal_force",
    "ff": "friction_force",
    "friction": "friction_force",
}

#: A column named like this (alias ``friction``) holds the coefficient when its unit
#: is dimensionless, or when it has no unit and every value is below this bound.
_AMBIGUOUS_FRICTION = "friction"
_COEFFICIENT_BOUND = 2.0

_SI_UNITS: dict[str, str] = {
    "[time]": "s",
    "[length]": "m",
    _SPEED: "m/s",
    _FORCE: "N",
    "1 / [time]": "Hz",
    "1 / [length]": "1/m",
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


def _normal_name(raw: str) -> str:
    """Lower case, quotes stripped, runs of spaces and hyphens as one underscore."""
    return re.sub(r"[\s\-]+", "_", raw.strip().strip('"').strip().lower())


def _canonical_name(raw: str) -> str:
    name = _normal_name(raw)
    return _ALIASES.get(name, name)
