"""The case file's keys: for each table, every key with its unit, default and limits.

A key is a quantity (:func:`quantity`: SI unit, default, limits), a string
(:func:`text`: default, choices), an integer or a free table. ``REQUIRED`` as a
default marks a key the file must give. The checks that apply these rules are
in :mod:`aotsim.case.values`; ``docs/case-files.md`` lists them for users.
"""

from __future__ import annotations

import math
from typing import Any

from aotsim.case.settings import CONTACT_MODELS, WOB_INDICES
from aotsim.case.string import MODES
from aotsim.case.well import DEFAULT_HOLE_DIAMETER

#: default of a key the file must give
REQUIRED = object()


def quantity(
    unit: str,
    default: Any = REQUIRED,
    minimum: float | None = None,
    positive: bool = False,
    maximum: float | None = None,
) -> dict[str, Any]:
    return {
        "kind": "q",
        "unit": unit,
        "default": default,
        "min": minimum,
        "positive": positive,
        "max": maximum,
    }


def text(default: Any = REQUIRED, choices: tuple[str, ...] = ()) -> dict[str, Any]:
    return {"kind": "s", "default": default, "choices": choices}


WELL = {
    "survey": text(None),
    "hole_diameter": quantity("m", DEFAULT_HOLE_DIAMETER, positive=True),
    "kickoff_depth": quantity("m", None, positive=True),
    "build_rate": quantity("rad/m", None, positive=True, maximum=0.1),
    "target_inclination": quantity("rad", None, positive=True, maximum=math.pi),
    "total_depth": quantity("m", None, positive=True),
    "azimuth": quantity("rad", 0.0),
    "second_kickoff_depth": quantity("m", None, positive=True),
    "second_build_rate": quantity("rad/m", None, maximum=0.1),
    "second_target_inclination": quantity("rad", None, minimum=0.0, maximum=math.pi),
}
SECTION_KEYS = (
    "kickoff_depth",
    "build_rate",
    "target_inclination",
    "total_depth",
    "azimuth",
    "second_kickoff_depth",
    "second_build_rate",
    "second_target_inclination",
)
STRING_SECTION = {
    "name": text(""),
    "length": quantity("m", None, positive=True),
    "od": quantity("m", positive=True),
    "id": quantity("m", minimum=0.0),
    "linear_mass": quantity("kg/m", None, positive=True),
    "density": quantity("kg/m**3", None, positive=True),
    "youngs_modulus": quantity("Pa", 207e9, positive=True),
    "poisson_ratio": quantity("", 0.3),
}
TABLES: dict[str, dict[str, dict[str, Any]]] = {
    "fluid": {
        "density": quantity("kg/m**3", minimum=0.0),
        "viscosity": quantity("Pa*s", None, minimum=0.0),
        "shear_coefficient": quantity("Pa*s/m", None, minimum=0.0),
        "flow_velocity": quantity("m/s", 0.0),
    },
    "operation": {
        "mode": text("drilling", MODES),
        "rop": quantity("m/s", minimum=0.0),
        "wob": quantity("N", minimum=0.0),
    },
    "oscillator": {
        "distance_from_bit": quantity("m", minimum=0.0),
        "stiffness": quantity("N/m", positive=True),
        "force_amplitude": quantity("N", None, minimum=0.0),
        "frequency": quantity("Hz", None, positive=True),
        "excitation": text("pressure_pair", ("pressure_pair", "study")),
        "tool_mass": quantity("kg", 0.0, minimum=0.0),
        "damping": quantity("N*s/m", 0.0, minimum=0.0),
        "piston_area": quantity("m**2", None, positive=True),
        "rated_flow": quantity("m**3/s", None, positive=True),
        "rated_frequency": quantity("Hz", None, positive=True),
        "rated_pressure_drop": quantity("Pa", None, minimum=0.0),
        "rated_density": quantity("kg/m**3", None, positive=True),
        "tool_data": text("assumed", ("assumed", "known")),
    },
    "pump": {
        "flow_rate": quantity("m**3/s", positive=True),
    },
    "numerics": {
        "ds": quantity("m", 1.0, positive=True),
        "dt": quantity("s", None, positive=True),
        "cfl_safety": quantity("", 0.9, positive=True, maximum=1.0),
        "settle_time": quantity("s", 5.0, minimum=0.0),
        "averaging_cycles": {"kind": "i", "default": 10},
        "simulate_time": quantity("s", None, positive=True),
        "steady_tol": quantity("", 0.01, positive=True),
        "max_settle_time": quantity("s", 200.0, positive=True),
    },
    "wob": {
        "index": text("net", WOB_INDICES),
    },
    "friction": {
        "model": text("coulomb"),
        "contact": text("soft_string", CONTACT_MODELS),
        "params": {"kind": "t", "default": None},
    },
}
TOP = (
    "name",
    "well",
    "string",
    "fluid",
    "operation",
    "oscillator",
    "numerics",
    "friction",
    "fluids",
    "pump",
    "wob",
)
OPTIONAL_TABLES = ("numerics", "friction", "fluids", "pump", "wob")
PUMP_RATING = ("piston_area", "rated_flow", "rated_frequency", "rated_pressure_drop")
