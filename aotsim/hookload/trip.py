"""Hook loads of a trip, fast: the soft-string integration compiled, on prepared elements.

:func:`elements` lays out, once per bit depth, the elements the static model
integrates over (the nodes of ``numerics.ds`` plus every survey station and
section boundary; per element q, inclination, Δθ/Δs and wrapped Δφ/Δs, and
the curvature κ). :func:`hook_load` integrates them from the bit up with the
predictor–corrector step of :func:`aotsim.hookload.static.static_profile` (compiled
with numba, so a calibration can evaluate thousands of trips), and takes the
effects the string-scale diagnosis tests (:mod:`aotsim.hookload.calibrate`):

* ``weight``: a factor on the buoyant weight q (wrong pipe weight, a partly
  empty string);
* ``offset``: a constant added to the hook load (block weight, a load-cell zero);
* ``drag``: an axial fluid drag per length along the motion [N/m] (surge/swab:
  it resists the trip like friction, but over the whole string, not where the
  pipe touches the wall);
* ``joint``: extra contact per length c·|κ| [N] where the hole curves (tool
  joints carry the pipe's contact in a dogleg).

``sign`` is +1 pulling out (pick-up), −1 running in (slack-off, drilling), 0
rotating (no axial friction or drag).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

__all__ = ["Elements", "elements", "hook_load"]


@dataclass(frozen=True, eq=False)
class Elements:
    """Elements of one bit depth for the static integration (arrays per element)."""

    depth: float
    s: np.ndarray  # element ends [m], 0 the hook
    q: np.ndarray  # buoyant weight per length [N/m]
    cos: np.ndarray
    sin: np.ndarray
    bend: np.ndarray  # Δθ/Δs [rad/m]
    lat: np.ndarray  # Δφ/Δs·sin θ [rad/m]
    h: np.ndarray  # element length [m]
    on_node: np.ndarray  # indices of the case's nodes in s

    @property
    def kappa(self) -> np.ndarray:
        """Curvature per element [rad/m]."""
        return np.hypot(self.bend, self.lat)


def elements(case: Any, depth: float | None = None) -> Elements:
    """The elements of the static model with the bit at ``depth`` (default TD)."""
    wn, _sn = case.node_grid(depth)
    end = float(wn.s[-1])
    extra = np.r_[case.well.md, case.string.boundaries(end)]
    s = np.unique(np.r_[wn.s, extra[(extra > 0) & (extra < end)]])
    geo = case.well.at(s)
    inc = geo.inc
    ds = np.diff(s)
    q_el = np.diff(case.string.weight_integral(s, case.fluid.density, end)) / ds
    inc_el = 0.5 * (inc[1:] + inc[:-1])
    dazi = ((np.diff(geo.azi) + np.pi) % (2 * np.pi) - np.pi) / ds
    return Elements(
        depth=end,
        s=s,
        q=q_el,
        cos=np.cos(inc_el),
        sin=np.sin(inc_el),
        bend=np.diff(inc) / ds,
        lat=dazi * np.sin(inc_el),
        h=ds,
        on_node=np.searchsorted(s, wn.s),
    )


@njit(cache=True)
def _integrate(q, cos, sin, bend, lat, h, sign, mu, t_bit, k_sign, study, weight, drag, joint):
    t = t_bit
    for j in range(q.size - 1, -1, -1):
        w = weight * q[j]
        hj = h[j]
        gravity = w * cos[j] * hj
        extra = joint * math.sqrt(bend[j] * bend[j] + lat[j] * lat[j])
        if study:
            n1 = abs(w * sin[j]) + extra
            t = t + gravity + sign * (mu * n1 + drag) * hj
        else:
            wt = k_sign * w * sin[j]
            n0 = math.hypot(t * lat[j], t * bend[j] + wt) + extra
            t_mid = t + 0.5 * (gravity + sign * (mu * n0 + drag) * hj)
            n1 = math.hypot(t_mid * lat[j], t_mid * bend[j] + wt) + extra
            t = t + gravity + sign * (mu * n1 + drag) * hj
    return t


def hook_load(
    el: Elements,
    sign: float,
    mu: float,
    *,
    t_bit: float = 0.0,
    contact: str = "soft_string",
    weight: float = 1.0,
    offset: float = 0.0,
    drag: float = 0.0,
    joint: float = 0.0,
) -> float:
    """Hook load [N] of one trip state (see the module docstring for the effects)."""
    k_sign = -1.0 if contact == "soft_string" else 1.0
    t = _integrate(
        el.q,
        el.cos,
        el.sin,
        el.bend,
        el.lat,
        el.h,
        float(sign),
        float(mu),
        float(t_bit),
        k_sign,
        contact == "study",
        float(weight),
        float(drag),
        float(joint),
    )
    return float(t) + offset
