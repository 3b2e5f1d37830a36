"""The axial oscillation tool as a double node in the discretised string.

The study's continuity conditions at the tool (arc length s_t = L − distance)::

    F_u = EA·∂U_u/∂s      (axial force of the pipe just above the tool)
    F_d = EA·∂U_d/∂s      (axial force of the pipe just below the tool)
    F_d = K·(U_d − U_u)   (the tool's spring carries the lower force)
    F_u − F_d = F_e(t)    (the excitation F_e = F_0·sin(2πf·t) acts on the tool)

How they are read here: the tool is massless; it has an *upper face* with
displacement U_u and a *lower face* with U_d. The spring K joins the two faces,
and the hydraulic excitation F_e is an external force on the tool (the mud
pressure pulse acting on its piston area) that adds to the force transmitted
to the pipe above. So the pipe above is pulled by F_u = K·(U_d − U_u) + F_e and
the pipe below by F_d = K·(U_d − U_u); F_e > 0 pulls the upper string towards
the bit.

Discretisation: the grid node nearest to s_t is split into two nodes at the
same s, the upper face (index ``tool``) and the lower face (``tool + 1``). Each
face carries the half element on its side (mass ρA·Δs/2, loads over Δs/2), so
the tool itself stays massless. The link between the faces is the spring K;
the excitation enters the upper face's force balance as +F_e. Hence
F_u − F_d = F_e holds exactly at every step (the kernel checks it and
:attr:`~aotsim.wob.SimResult.tool_balance_residual` reports the largest
deviation), and F_u = EA·∂U_u/∂s holds up to the inertia and distributed load
of the half element, which vanish as Δs → 0.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["tool_node", "excitation", "split_tool"]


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
