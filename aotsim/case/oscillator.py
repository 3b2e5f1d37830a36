"""The axial oscillation tool as a double node in the discretised string.

The study's continuity conditions at the tool (arc length s_t = L − distance)::

    F_u = EA·∂U_u/∂s      (axial force of the pipe just above the tool)
    F_d = EA·∂U_d/∂s      (axial force of the pipe just below the tool)
    F_d = K·(U_d − U_u)   (the tool's spring carries the lower force)
    F_u − F_d = F_e(t)    (the excitation F_e = F_0·sin(2πf·t) acts on the tool)

The tool has an *upper face* (displacement U_u, joined to the pipe above) and
a *lower face* (U_d, joined to the pipe below), linked by the shock-tool
spring K (and a dashpot c across it). Where the excitation acts is a choice
the four equations leave open; ``[oscillator] excitation`` names it:

``"pressure_pair"`` (default)
    The pressure pulse ΔP(t) of the valve acts on the shock tool's piston
    (pump-open area A): it pushes the two faces apart, −F_e on the upper face
    and +F_e on the lower one, F_e = ΔP(t)·A. The pair is internal to the
    string, so its momentum changes only through the wall, the hook and the
    bit. Read against the study: the force is continuous across the massless
    tool, F_u = F_d, and the excitation sits in the tool's constitutive law,
    F_u = F_d = K·(U_d − U_u) + c·(U̇_d − U̇_u) − F_e. This is how a
    hydraulic oscillator with a shock tool works: the pulse strokes the
    mandrel against the spring; a stiff tool (K → ∞) shorts the pair and
    passes almost nothing on.
``"study"``
    The study's F_u − F_d = F_e taken literally: an external force +F_e on the
    upper face, none on the lower one; the pipe above is pulled by
    F_u = K·gap + F_e, the pipe below by F_d = K·gap. Physically, a net force
    on the string at the tool whose reaction is outside the string (the
    pressure on the valve's restriction, balanced by the mud column); kept to
    reproduce the study.

Tool mass and damping: ``tool_mass`` is split equally between the two faces
(mandrel above the spring, housing below); ``damping`` is a dashpot across
the spring. With mass, the continuity conditions carry the faces' inertia:
above F_u = spring + s_u·F_e − m_u·a_u, below F_d = spring − s_d·F_e + m_d·a_d
(s_u, s_d the shares of :data:`EXCITATIONS`).

Discretisation: the grid node nearest to s_t is split into two nodes at the
same s, the upper face (index ``tool``) and the lower face (``tool + 1``). Each
face carries the half element on its side (mass ρA·Δs/2, loads over Δs/2)
and half the tool mass. The link between the faces is the spring K; the
excitation and the dashpot enter the two faces' force balances.

Balance check (:func:`aotsim.solver.kernels._tool_balance`, every step):
EA·∂U/∂s at each face, from the displacement field (the two link forces on
that side extrapolated to the face, second order), against the force the tool
model passes on; the largest misfit is
:attr:`~aotsim.solver.wob.SimResult.tool_balance_residual`. It vanishes with Δs
(O(Δs²) plus the friction of a node) and fails by about F_0 when the
excitation applied is not the reading checked.

Pump (optional ``[pump]`` table, :func:`pump_excitation`): a flow rate Q gives
the frequency and the pressure-drop amplitude through the tool's rating,
f = f_r·Q/Q_r (the valve is turned by a positive-displacement power section,
whose speed is proportional to the flow) and ΔP = ΔP_r·(ρ/ρ_r)·(Q/Q_r)²
(the valve is an orifice), F_0 = ΔP·A.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "EXCITATIONS",
    "excitation_shares",
    "pump_excitation",
    "tool_node",
    "excitation",
    "split_tool",
]

#: reading -> (share of F_e on the upper face, share on the lower face), +s towards the bit
EXCITATIONS: dict[str, tuple[float, float]] = {
    "pressure_pair": (-1.0, 1.0),
    "study": (1.0, 0.0),
}


def excitation_shares(reading: str) -> tuple[float, float]:
    """(upper, lower) share of F_e for an excitation reading (:data:`EXCITATIONS`)."""
    try:
        return EXCITATIONS[reading]
    except KeyError:
        raise ValueError(
            f"excitation must be one of {', '.join(EXCITATIONS)}, got {reading!r}"
        ) from None


def pump_excitation(
    flow_rate: float,
    mud_density: float,
    *,
    rated_flow: float,
    rated_frequency: float,
    rated_pressure_drop: float,
    piston_area: float,
    rated_density: float | None = None,
) -> tuple[float, float, float]:
    """Frequency [Hz], pressure-drop amplitude [Pa] and force amplitude [N] at a flow rate.

    f = f_r·Q/Q_r, ΔP = ΔP_r·(ρ/ρ_r)·(Q/Q_r)², F_0 = ΔP·A (``rated_density``
    defaults to ``mud_density``: a rating given for the mud in use).
    """
    rho_r = mud_density if rated_density is None else rated_density
    ratio = flow_rate / rated_flow
    dp = rated_pressure_drop * (mud_density / rho_r if rho_r > 0 else 1.0) * ratio**2
    return rated_frequency * ratio, dp, dp * piston_area


def tool_node(length: float, distance_from_bit: float, ds: float, n_nodes: int) -> int:
    """Index of the grid node that becomes the tool (nearest to L − distance).

    Raises
    ------
    ValueError
        If the tool would sit on the hook or the bit node.
    """
    j = int(round((length - distance_from_bit) / ds))
    if not 1 <= j <= n_nodes - 2:
        raise ValueError(
            f"oscillator at {distance_from_bit:g} m from the bit falls on node {j} of "
            f"0..{n_nodes - 1}; it must be strictly between the hook and the bit"
        )
    return j


def excitation(t: float | np.ndarray, force_amplitude: float, frequency: float):
    """F_e(t) = F_0·sin(2πf·t) [N]."""
    return force_amplitude * np.sin(2.0 * math.pi * frequency * np.asarray(t, dtype=float))


def split_tool(
    arrays: dict[str, np.ndarray], j: int, halves: dict[str, tuple[float, float]]
) -> dict[str, np.ndarray]:
    """Duplicate node ``j`` of every per-node array; ``halves`` gives the two faces' values.

    ``arrays`` maps a name to a per-node array; for a name in ``halves`` the
    upper and lower face take the given values (e.g. half masses), other
    arrays copy node j's value to both faces.
    """
    out = {}
    for name, arr in arrays.items():
        a = np.asarray(arr, dtype=float)
        up, lo = halves.get(name, (a[j], a[j]))
        out[name] = np.concatenate([a[:j], [up, lo], a[j + 1 :]])
    return out
