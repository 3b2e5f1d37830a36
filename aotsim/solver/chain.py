"""The discretised string: lumped nodes joined by links (:class:`Chain`).

* lumped-mass nodes on the grid of :meth:`aotsim.case.well.Well.nodes`; node i
  carries the half elements on both sides (mass m_i, length ℓ_i, loads over
  ℓ_i); element stiffness EA/Δs with EA of the element's midpoint;
* the oscillator node is split into an upper and a lower face joined by the
  tool spring K (:mod:`aotsim.case.oscillator`).

:func:`build_chain` discretises a case's well, string and fluid;
:func:`straight_chain` a uniform straight string for verification problems.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from aotsim.units import STANDARD_GRAVITY

__all__ = ["Chain", "build_chain", "straight_chain"]


@dataclass(frozen=True, eq=False)
class Chain:
    """The discretised string: lumped nodes joined by links (node 0 the hook).

    Per-node arrays (length n_nodes): ``s`` [m], ``mass`` [kg], ``length`` ℓ
    [m], ``k_left``/``k_right`` link stiffness to the neighbours [N/m] (0 at
    the ends), ``weight`` q·cos θ·ℓ [N], ``damping_fluid`` π·D_o·C·ℓ [N·s/m],
    ``q`` buoyant weight per length [N/m], ``inc``, ``dinc_ds``, ``dazi_ds``.
    ``tool`` is the upper tool face (−1: no tool), ``ds`` the spacing,
    ``steel_wave_speed`` √(E/ρ) of the steel (reported next to the chain's
    own limit). ``tool_mass`` is the tool's mass on the (upper, lower) face
    [kg] (already in ``mass``, and its buoyant weight in ``weight``/``q``),
    ``tool_damping`` the dashpot across the tool spring [N·s/m].
    """

    s: np.ndarray
    mass: np.ndarray
    length: np.ndarray
    k_left: np.ndarray
    k_right: np.ndarray
    weight: np.ndarray
    damping_fluid: np.ndarray
    q: np.ndarray
    inc: np.ndarray
    dinc_ds: np.ndarray
    dazi_ds: np.ndarray
    tool: int
    ds: float
    steel_wave_speed: float
    tool_mass: tuple[float, float] = (0.0, 0.0)
    tool_damping: float = 0.0
    # per link (n - 1; the tool spring takes the pipe above it), for the buckling check
    ei: np.ndarray | None = None  # bending stiffness E·I [N·m²]
    clearance: np.ndarray | None = None  # radial clearance (D_hole − OD)/2 [m]
    impedance: np.ndarray | None = None  # √(EA·ρA) [N·s/m]
    q_link: np.ndarray | None = None  # buoyant weight per length [N/m]

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.mass.shape[0])


def build_chain(
    well: Any,
    string: Any,
    fluid: Any,
    ds: float,
    length: float | None = None,
    tool_distance: float | None = None,
    tool_stiffness: float | None = None,
    tool_mass: float = 0.0,
    tool_damping: float = 0.0,
) -> Chain:
    """Lumped-node chain of the string in the well, with the tool split if given.

    Parameters
    ----------
    well : aotsim.case.well.Well
    string : aotsim.case.string.DrillString
        Sections from the bit up (the top section fills to the hook).
    fluid : aotsim.case.string.Fluid
    ds : float
        Largest node spacing [m].
    length : float, optional
        Bit depth [m]; default the well's total depth.
    tool_distance, tool_stiffness : float, optional
        Oscillator position above the bit [m] and spring K [N/m].
    tool_mass, tool_damping : float
        The tool's mass [kg], half on each face (its buoyant weight with the
        buoyancy factor of the pipe there), and the dashpot across the spring
        [N·s/m].
    """
    from aotsim.case.oscillator import tool_node

    L = well.total_depth if length is None else float(length)
    wn = well.nodes(ds, L)
    s = wn.s
    h = float(s[1] - s[0])
    mid = 0.5 * (s[1:] + s[:-1])
    sl = string.at(mid, fluid.density, L)
    c_link = fluid.shear_coefficient_at(sl.od, well.hole_diameter)
    nn = s.size
    zero = np.zeros(1)
    half = 0.5 * h
    # left / right half-element contributions of every node
    mL = np.concatenate([zero, sl.linear_mass * half])
    mR = np.concatenate([sl.linear_mass * half, zero])
    lL = np.concatenate([zero, np.full(nn - 1, half)])
    lR = np.concatenate([np.full(nn - 1, half), zero])
    qL = np.concatenate([zero, sl.q * half])
    qR = np.concatenate([sl.q * half, zero])
    cL = np.concatenate([zero, math.pi * sl.od * c_link * half])
    cR = np.concatenate([math.pi * sl.od * c_link * half, zero])
    kl = np.concatenate([zero, sl.ea / h])
    kr = np.concatenate([sl.ea / h, zero])
    inc, dinc, dazi = wn.inc, wn.dinc_ds, wn.dazi_ds
    links = {
        "ei": sl.ea / sl.area * math.pi / 64.0 * (sl.od**4 - sl.id**4),
        "clearance": 0.5 * (well.hole_diameter - sl.od),
        "impedance": np.sqrt(sl.ea * sl.linear_mass),
        "q_link": sl.q.copy(),
    }
    tool = -1
    if tool_distance is not None:
        j = tool_node(L, tool_distance, h, nn)
        tool = j

        def split(left, right, both=None):
            both = left + right if both is None else both
            return np.concatenate([both[:j], [left[j], right[j]], both[j + 1 :]])

        def dup(a):
            return np.concatenate([a[: j + 1], a[j:]])

        mass, ell, qw, cf = split(mL, mR), split(lL, lR), split(qL, qR), split(cL, cR)
        q_node = qw / ell
        if tool_mass:
            # half the tool on each face, buoyed like the pipe next to it (q / (g·m)): its
            # inertia and axial weight; its own wall contact is left out (docs/solver.md)
            bf = sl.q / (STANDARD_GRAVITY * sl.linear_mass)
            half_m = 0.5 * float(tool_mass)
            mass[j] += half_m
            mass[j + 1] += half_m
            qw[j] += half_m * STANDARD_GRAVITY * bf[j - 1]
            qw[j + 1] += half_m * STANDARD_GRAVITY * bf[j]
        kl2 = np.concatenate([kl[: j + 1], [tool_stiffness], kl[j + 1 :]])
        kr2 = np.concatenate([kr[:j], [tool_stiffness], kr[j:]])
        kl, kr = kl2, kr2
        s, inc, dinc, dazi = dup(s), dup(inc), dup(dinc), dup(dazi)
        links = {k: np.insert(v, j, v[j - 1]) for k, v in links.items()}
    else:
        mass, ell, qw, cf = mL + mR, lL + lR, qL + qR, cL + cR
        q_node = qw / ell
    steel = max(math.sqrt(sec.youngs_modulus / sec.density) for sec in string.sections)
    return Chain(
        s=s,
        mass=mass,
        length=ell,
        k_left=kl,
        k_right=kr,
        weight=qw * np.cos(inc),
        damping_fluid=cf,
        q=q_node,
        inc=inc,
        dinc_ds=dinc,
        dazi_ds=dazi,
        tool=tool,
        ds=h,
        steel_wave_speed=steel,
        tool_mass=(0.5 * tool_mass, 0.5 * tool_mass) if tool >= 0 else (0.0, 0.0),
        tool_damping=float(tool_damping) if tool >= 0 else 0.0,
        **links,
    )


def straight_chain(
    length: float,
    ds: float,
    *,
    inclination: float = 0.0,
    ea: float = 4.0e8,
    linear_mass: float = 30.0,
    q: float | None = None,
    od: float = 0.127,
    shear_coefficient: float = 0.0,
    tool_distance: float | None = None,
    tool_stiffness: float | None = None,
    steel_wave_speed: float | None = None,
    tool_mass: float = 0.0,
    tool_damping: float = 0.0,
) -> Chain:
    """Uniform straight string (constant inclination) for verification problems.

    ``q`` defaults to g·linear_mass (no buoyancy); ``steel_wave_speed``
    defaults to √(EA/m), the string's own wave speed.
    """
    from aotsim.case.string import DrillString, Fluid, Section
    from aotsim.case.well import Well

    area = math.pi / 4.0 * od**2
    rho = linear_mass / area
    c = math.sqrt(ea / linear_mass)
    e_mod = ea / area
    well = Well.from_stations([0.0, length], [inclination, inclination], [0.0, 0.0])
    sec = Section(
        length=length, od=od, id=0.0, linear_mass=linear_mass, youngs_modulus=e_mod, density=rho
    )
    fluid = Fluid(density=0.0, shear_coefficient=shear_coefficient)
    ch = build_chain(
        well,
        DrillString((sec,)),
        fluid,
        ds,
        length,
        tool_distance,
        tool_stiffness,
        tool_mass,
        tool_damping,
    )
    if q is not None:
        g_std = STANDARD_GRAVITY * linear_mass
        ch = replace(ch, weight=ch.weight * (q / g_std), q=ch.q * (q / g_std))
    return replace(ch, steel_wave_speed=c if steel_wave_speed is None else steel_wave_speed)
