"""The string model: a case file (TOML with unit strings) read into a frozen :class:`Case`.

Layout (every key, unit and default: ``docs/case-files.md``)::

    name = "JHW-X"
    [well]        survey = "x.csv"  |  kickoff_depth, build_rate, target_inclination,
                  total_depth, azimuth, second_*; hole_diameter
    [[string.sections]]   from the bit up: name, length, od, id, linear_mass | density,
                  youngs_modulus, poisson_ratio
    [fluid]       density, viscosity | shear_coefficient, flow_velocity
    [operation]   mode, rop, wob
    [oscillator]  distance_from_bit, stiffness, force_amplitude, frequency, excitation,
                  tool_mass, damping; piston_area, rated_* (with a pump)
    [pump]        flow_rate (optional: sets the oscillator's frequency and force)
    [numerics]    ds, dt, cfl_safety, settle_time, averaging_cycles, simulate_time
    [friction]    model, contact, params = { mu_c = 0.25 }

Values are bare numbers in SI (m, s, kg, N, Pa, rad) or strings with units
parsed by pint (``"14.25 m/h"``, ``"5 deg/(30 m)"``). Every problem raises
:class:`~aotsim.errors.CaseError` naming the file and the dotted key.

The reading is split along its seams: :mod:`~aotsim.case.keys` (every key with
its unit and default), :mod:`~aotsim.case.values` (checking a table against its
keys), :mod:`~aotsim.case.parts` (well, sections, oscillator drive, fluids) and
:mod:`~aotsim.case.build` (the :class:`Case` and its overrides). The string
model itself is :mod:`~aotsim.case.well`, :mod:`~aotsim.case.string`,
:mod:`~aotsim.case.oscillator` and :mod:`~aotsim.case.friction` (wall friction
from a lab parameter set).
"""

from aotsim.case.build import PURPOSES, Case, build_case, load_case
from aotsim.case.settings import CONTACT_MODELS, Friction, Numerics

__all__ = [
    "Numerics",
    "Friction",
    "Case",
    "load_case",
    "build_case",
    "CONTACT_MODELS",
    "PURPOSES",
]
