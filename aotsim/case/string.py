"""Drill string, drilling fluid, operation and oscillator data.

The string is an elastic rod along the well path. Arc length ``s`` runs from
the hook (s = 0) to the bit (s = L). Sections are listed **from the bit up**:
the first section sits at the bottom, the last one (drill pipe by convention)
reaches the hook. When the listed lengths do not add up to L, the top section
is extended or shortened so that it does (:meth:`DrillString.fitted`); a node
exactly on a section boundary takes the lower (bit-side) section.

Buoyancy: with the same mud inside and outside an open-ended pipe, the mud
displaced per length is the steel volume ``m / ρ_s`` (``m`` the linear mass
including tool joints, ``ρ_s`` the steel density), so the buoyant weight per
length is

.. math:: q = g\\,(m - ρ_f\\, m / ρ_s) = g\\, m\\, (1 - ρ_f / ρ_s)   \\quad [N/m],

the usual buoyancy factor ``BF = 1 - ρ_f/ρ_s`` (welleng's ``buoyancy_factor``).
The axial stiffness is ``EA`` with the pipe-body area ``A = π(OD² - ID²)/4``;
the inertia per length is ``m`` (no added fluid mass).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aotsim.units import STANDARD_GRAVITY

__all__ = [
    "STEEL_DENSITY",
    "Section",
    "StringNodes",
    "DrillString",
    "Fluid",
    "Operation",
    "Oscillator",
    "Pump",
    "MODES",
]

#: Steel density [kg/m³] assumed for buoyancy when a section gives none.
STEEL_DENSITY: float = 7850.0
#: Operating modes known to the hook-load model and the solver.
MODES: tuple[str, ...] = ("drilling", "trip_in", "trip_out")

FloatArray = NDArray[np.float64]


def _positive(name: str, value: float, allow_zero: bool = False) -> None:
    ok = value >= 0 if allow_zero else value > 0
    if not (math.isfinite(value) and ok):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")


@dataclass(frozen=True)
class Section:
    """One string section (pipe, heavy-weight pipe or collars).

    Attributes
    ----------
    length : float
        Length [m].
    od, id : float
        Outer and inner diameter [m] of the pipe body.
    linear_mass : float
        Mass per length in air [kg/m], tool joints included.
    youngs_modulus : float
        Young's modulus E [Pa].
    poisson_ratio : float
        Poisson's ratio ν [-] (kept for the solver; unused by the hook load).
    density : float
        Steel density ρ_s [kg/m³] for the displaced volume ``linear_mass / density``.
    name : str
        Label.
    """

    length: float
    od: float
    id: float
    linear_mass: float
    youngs_modulus: float
    poisson_ratio: float = 0.3
    density: float = STEEL_DENSITY
    name: str = ""

    def __post_init__(self) -> None:
        for k in ("length", "od", "linear_mass", "youngs_modulus", "density"):
            _positive(k, getattr(self, k))
        _positive("id", self.id, allow_zero=True)
        if self.id >= self.od:
            raise ValueError(f"id ({self.id:g} m) must be smaller than od ({self.od:g} m)")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError(f"poisson_ratio must be in (-1, 0.5), got {self.poisson_ratio!r}")

    @classmethod
    def from_density(
        cls,
        *,
        length: float,
        od: float,
        id: float,
        density: float,
        youngs_modulus: float,
        **kw: Any,
    ) -> Section:
        """Section whose linear mass is ``density · A`` (plain pipe body, no tool joints)."""
        area = math.pi / 4.0 * (od**2 - id**2)
        return cls(
            length=length,
            od=od,
            id=id,
            linear_mass=density * area,
            youngs_modulus=youngs_modulus,
            density=density,
            **kw,
        )

    @property
    def area(self) -> float:
        """Pipe-body steel area A = π(OD² − ID²)/4 [m²]."""
        return math.pi / 4.0 * (self.od**2 - self.id**2)

    @property
    def ea(self) -> float:
        """Axial stiffness EA [N]."""
        return self.youngs_modulus * self.area

    def buoyant_weight(self, fluid_density: float) -> float:
        """Buoyant weight per length q = g·m·(1 − ρ_f/ρ_s) [N/m]."""
        return STANDARD_GRAVITY * self.linear_mass * (1.0 - fluid_density / self.density)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict, SI units."""
        return asdict(self)


@dataclass(frozen=True, eq=False)
class StringNodes:
    """String properties on a node grid (s = 0 hook, s = L bit).

    Attributes
    ----------
    s : numpy.ndarray
        Arc length [m].
    section : numpy.ndarray of int
        Index into ``DrillString.sections`` (0 = bottom section).
    od, id, area : numpy.ndarray
        Diameters [m] and pipe-body area [m²].
    linear_mass : numpy.ndarray
        Mass per length ρA [kg/m].
    ea : numpy.ndarray
        Axial stiffness EA [N].
    q : numpy.ndarray
        Buoyant weight per length [N/m] in the fluid density given to ``at``.
    wave_speed : numpy.ndarray
        Axial wave speed c = √(EA/ρA) [m/s].
    """

    s: FloatArray
    section: NDArray[np.int64]
    od: FloatArray
    id: FloatArray
    area: FloatArray
    linear_mass: FloatArray
    ea: FloatArray
    q: FloatArray
    wave_speed: FloatArray

    @property
    def rho_a(self) -> FloatArray:
        """Alias of ``linear_mass`` (ρA) [kg/m]."""
        return self.linear_mass

    def to_dict(self) -> dict[str, list[float]]:
        """Plain-list dict of all arrays."""
        return {k: getattr(self, k).tolist() for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class DrillString:
    """Sections listed from the bit up; the last one reaches the hook.

    Attributes
    ----------
    sections : tuple of Section
        ``sections[0]`` is at the bit.
    """

    sections: tuple[Section, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "sections", tuple(self.sections))
        if not self.sections:
            raise ValueError("a drill string needs at least one section")

    @property
    def total_length(self) -> float:
        """Sum of the section lengths [m]."""
        return float(sum(sec.length for sec in self.sections))

    @property
    def bottom_length(self) -> float:
        """Length of all sections below the top one [m]."""
        return float(sum(sec.length for sec in self.sections[:-1]))

    def fitted(self, length: float) -> DrillString:
        """The string with its bit at arc length ``length`` from the hook.

        The top section is extended or shortened so the lengths add up to
        ``length``. If ``length`` is shorter than the sections below the top,
        sections are dropped from the top and the highest remaining one is cut.
        """
        _positive("length", length)
        kept: list[Section] = []
        remaining = float(length)
        for k, sec in enumerate(self.sections):
            last = k == len(self.sections) - 1
            take = remaining if last else min(sec.length, remaining)
            if take <= 0:
                break
            kept.append(sec if take == sec.length else _with_length(sec, take))
            remaining -= take
        return DrillString(tuple(kept))

    def section_index(self, s: ArrayLike, length: float | None = None) -> NDArray[np.int64]:
        """Section index at arc length ``s`` for a string of ``length`` (default total)."""
        total = self.total_length if length is None else float(length)
        x = total - np.asarray(s, dtype=float)  # distance from the bit
        edges = np.cumsum([sec.length for sec in self.sections[:-1]])
        return np.searchsorted(edges, x, side="left").astype(np.int64)

    def boundaries(self, length: float | None = None) -> FloatArray:
        """Arc lengths [m] of the section boundaries inside ``[0, length]``, top to bottom."""
        total = self.total_length if length is None else float(length)
        edges = total - np.cumsum([sec.length for sec in self.sections[:-1]])[::-1]
        return edges[(edges > 0) & (edges < total)]

    def weight_integral(
        self, s: ArrayLike, fluid_density: float, length: float | None = None
    ) -> FloatArray:
        """Buoyant weight [N] of the string between the hook and arc length ``s``: ∫₀ˢ q ds'.

        Exact for the piecewise-constant ``q`` (element weights across a
        section boundary are split by length).
        """
        total = self.total_length if length is None else float(length)
        knots = np.r_[0.0, self.boundaries(total), total]
        q = self.at(0.5 * (knots[1:] + knots[:-1]), fluid_density, total).q
        cum = np.r_[0.0, np.cumsum(q * np.diff(knots))]
        return np.interp(np.asarray(s, dtype=float), knots, cum)

    def at(
        self, s: ArrayLike, fluid_density: float = 0.0, length: float | None = None
    ) -> StringNodes:
        """Properties at arc lengths ``s`` measured from the hook.

        Parameters
        ----------
        s : array_like
            Arc lengths [m], 0 at the hook.
        fluid_density : float
            Mud density ρ_f [kg/m³] for the buoyant weight ``q``.
        length : float, optional
            Arc length of the bit [m]; default :attr:`total_length`. Beyond the
            listed sections the top section continues up to the hook.
        """
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        idx = self.section_index(s_arr, length)

        def pick(f: Any) -> FloatArray:
            return np.array([f(sec) for sec in self.sections], dtype=float)[idx]

        ea, mass = pick(lambda c: c.ea), pick(lambda c: c.linear_mass)
        return StringNodes(
            s=s_arr,
            section=idx,
            od=pick(lambda c: c.od),
            id=pick(lambda c: c.id),
            area=pick(lambda c: c.area),
            linear_mass=mass,
            ea=ea,
            q=pick(lambda c: c.buoyant_weight(fluid_density)),
            wave_speed=np.sqrt(ea / mass),
        )

    def to_dict(self) -> dict[str, Any]:
        """``{"sections": [...]}`` from the bit up, SI units."""
        return {"sections": [sec.to_dict() for sec in self.sections]}


def _with_length(sec: Section, length: float) -> Section:
    data = asdict(sec)
    data["length"] = length
    return Section(**data)


@dataclass(frozen=True)
class Fluid:
    """Drilling fluid.

    Attributes
    ----------
    density : float
        ρ_f [kg/m³].
    viscosity : float or None
        Dynamic (plastic) viscosity μ [Pa·s].
    shear_coefficient : float or None
        C [Pa·s/m]: wall shear stress per sliding velocity, τ = C·(v − v_0).
        When given it overrides the Couette estimate from ``viscosity``.
    flow_velocity : float
        v_0 [m/s], mean annular mud velocity along +s (towards the bit).
        Returns flowing up the annulus while circulating are **negative**.
    """

    density: float
    viscosity: float | None = None
    shear_coefficient: float | None = None
    flow_velocity: float = 0.0

    def __post_init__(self) -> None:
        _positive("density", self.density, allow_zero=True)
        if self.viscosity is None and self.shear_coefficient is None:
            raise ValueError("give viscosity or shear_coefficient")
        for k in ("viscosity", "shear_coefficient"):
            if getattr(self, k) is not None:
                _positive(k, getattr(self, k), allow_zero=True)

    def shear_coefficient_at(self, od: ArrayLike, hole_diameter: float) -> FloatArray:
        """C per node [Pa·s/m].

        Couette flow in the annular gap h = (D_hole − OD)/2 gives τ = μ·v/h, so
        C = μ/h unless ``shear_coefficient`` is set.
        """
        od_arr = np.asarray(od, dtype=float)
        if self.shear_coefficient is not None:
            return np.full(od_arr.shape, float(self.shear_coefficient))
        gap = (hole_diameter - od_arr) / 2.0
        if np.any(gap <= 0):
            raise ValueError(f"string OD reaches the hole diameter {hole_diameter:g} m")
        return float(self.viscosity) / gap  # type: ignore[arg-type]

    def to_dict(self) -> dict[str, Any]:
        """Plain dict, SI units."""
        return asdict(self)


@dataclass(frozen=True)
class Operation:
    """What the rig does.

    Attributes
    ----------
    rop : float
        Rate of penetration (or tripping speed) [m/s], ≥ 0.
    wob : float
        Static weight on bit [N], ≥ 0 (compression at the bit, T_bit = −WOB).
    mode : str
        One of ``MODES``: "drilling", "trip_in", "trip_out".
    """

    rop: float
    wob: float
    mode: str = "drilling"

    def __post_init__(self) -> None:
        _positive("rop", self.rop, allow_zero=True)
        _positive("wob", self.wob, allow_zero=True)
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain dict, SI units."""
        return asdict(self)


@dataclass(frozen=True)
class Oscillator:
    """Axial oscillation tool: a shock-tool spring with a harmonic excitation.

    Attributes
    ----------
    distance_from_bit : float
        Tool position above the bit [m]; node at s = L − distance_from_bit.
    stiffness : float
        Tool spring stiffness K [N/m].
    force_amplitude : float
        F_0 [N] of the excitation F(t) = F_0 sin(2π f t) (with a pump: ΔP·A).
    frequency : float
        f [Hz] (with a pump: from the flow rate).
    excitation : str
        Where F_e acts (:data:`aotsim.case.oscillator.EXCITATIONS`):
        ``"pressure_pair"`` (an equal and opposite pair across the spring, the
        default) or ``"study"`` (+F_e on the upper face).
    tool_mass : float
        Mass of the tool [kg], half on each face.
    damping : float
        Dashpot across the spring [N·s/m].
    piston_area : float or None
        Pump-open area A of the shock-tool piston [m²] (F_0 = ΔP·A with a pump).
    rated_flow, rated_frequency, rated_pressure_drop, rated_density : float or None
        The tool's rating: frequency and pressure-drop amplitude at a flow
        rate (and the mud density of the rating; default the case's mud).
    tool_data : {"assumed", "known"}
        Where stiffness, tool mass and damping come from. ``"assumed"`` (the
        default): the model-form band runs the spring rate across
        :data:`aotsim.field.band.TOOL_SPRINGS`; ``"known"`` (the tool's data
        sheet): it does not.
    """

    distance_from_bit: float
    stiffness: float
    force_amplitude: float
    frequency: float
    excitation: str = "pressure_pair"
    tool_mass: float = 0.0
    damping: float = 0.0
    piston_area: float | None = None
    rated_flow: float | None = None
    rated_frequency: float | None = None
    rated_pressure_drop: float | None = None
    rated_density: float | None = None
    tool_data: str = "assumed"

    def __post_init__(self) -> None:
        from aotsim.case.oscillator import EXCITATIONS

        _positive("distance_from_bit", self.distance_from_bit, allow_zero=True)
        _positive("stiffness", self.stiffness)
        _positive("force_amplitude", self.force_amplitude, allow_zero=True)
        _positive("frequency", self.frequency)
        _positive("tool_mass", self.tool_mass, allow_zero=True)
        _positive("damping", self.damping, allow_zero=True)
        if self.tool_data not in ("assumed", "known"):
            raise ValueError(f"tool_data must be 'assumed' or 'known', got {self.tool_data!r}")
        if self.excitation not in EXCITATIONS:
            raise ValueError(
                f"excitation must be one of {', '.join(EXCITATIONS)}, got {self.excitation!r}"
            )

    @property
    def angular_frequency(self) -> float:
        """ω = 2πf [rad/s]."""
        return 2.0 * math.pi * self.frequency

    @property
    def period(self) -> float:
        """1/f [s]."""
        return 1.0 / self.frequency

    def position(self, length: float) -> float:
        """Arc length of the tool [m] in a string of bit depth ``length``."""
        return float(length) - self.distance_from_bit

    def force(self, t: ArrayLike) -> Any:
        """Excitation F_0 sin(ωt) [N] at times ``t`` [s]."""
        return self.force_amplitude * np.sin(self.angular_frequency * np.asarray(t, dtype=float))

    def to_dict(self) -> dict[str, Any]:
        """Plain dict, SI units."""
        return asdict(self)


@dataclass(frozen=True)
class Pump:
    """Mud pumps: the flow rate through the string, which drives the oscillator.

    Attributes
    ----------
    flow_rate : float
        Q [m³/s]; with the tool's rating it sets the frequency and the
        pressure-drop amplitude (:func:`aotsim.case.oscillator.pump_excitation`).
    """

    flow_rate: float

    def __post_init__(self) -> None:
        _positive("flow_rate", self.flow_rate)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict, SI units."""
        return asdict(self)
