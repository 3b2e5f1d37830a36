"""Friction terms with an internal state: dahl and lugre (rate_state:
:mod:`aotfit.models.ratestate`).

States are integrated along the sample sequence with steps that are exact for
a velocity and a level held constant over the step (piecewise-constant input),
so no step-size limit applies:

- Dahl, with u = 1 - F/(L·s), s = sgn Δx, ξ = |Δx|:
  du/dξ = -(sigma0/L)·|u|^alpha·sgn u, solved in closed form
  (exponential for alpha = 1, power law otherwise).
- LuGre bristle state z: dz/dx = 1 - sigma0·z·s/L, so
  z -> z_ss + (z - z_ss)·exp(-sigma0·ξ/L) with z_ss = s·L/sigma0.
- Both states are then held within the contact's static limit (the Coulomb bound,
  see :mod:`aotfit.models.engine`).

The sliding increment of a step is the trapezoid Δx = (v_{k-1} + v_k)·Δt/2; when
the velocity changes sign inside the step it is split at the zero crossing of the
linear velocity and taken as two slips (forward, then back), so a reversal
between two samples still reverses the state. The level and the velocity are
taken at the end of the step. A test compares every
scheme with a fine ``solve_ivp`` integration.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aotfit.models.base import ParamSpec, Term

JIT = dict(cache=True, nogil=True, error_model="numpy")

#: default reference velocity v* of the rate-and-state law [m/s]; a fit takes the median
#: sliding speed of its data (:func:`aotfit.models.engine.reference_velocity`)
V_STAR = 1e-3


# --------------------------------------------------------------------------- dahl
@njit(**JIT)
def dahl_step(force: float, level: float, dx: float, sigma0: float, alpha: float) -> float:
    """Advance the Dahl force over a slip increment dx [m] at a constant level L [N].

    dF/dx = sigma0·|1 - F/(L·s)|^alpha·sgn(1 - F/(L·s)), s = sgn dx; sigma0 [N/m].
    """
    if dx == 0.0 or level <= 0.0:
        return force
    s = 1.0 if dx > 0.0 else -1.0
    ls = level * s
    u = 1.0 - force / ls
    xi = abs(dx) * sigma0 / level
    if u == 0.0:
        return force
    au = abs(u)
    if alpha == 1.0:
        au = au * math.exp(-xi)
    elif alpha < 1.0:
        w = au ** (1.0 - alpha) - (1.0 - alpha) * xi
        au = w ** (1.0 / (1.0 - alpha)) if w > 0.0 else 0.0
    else:
        w = au ** (1.0 - alpha) + (alpha - 1.0) * xi
        au = w ** (1.0 / (1.0 - alpha))
    u = au if u > 0.0 else -au
    return ls * (1.0 - u)


def _dahl_step_ref(force, level, dx, sigma0, alpha):
    if dx == 0 or level <= 0:
        return force
    s = np.sign(dx)
    u = 1.0 - force / (level * s)
    xi = abs(dx) * sigma0 / level
    if alpha == 1.0:
        u_new = u * np.exp(-xi)
    else:
        # separable ODE: d(|u|^(1-alpha))/dxi = -(1-alpha)
        if u == 0:
            mag = 0.0
        else:
            w = abs(u) ** (1 - alpha) - (1 - alpha) * xi
            mag = 0.0 if alpha < 1 and w <= 0 else w ** (1 / (1 - alpha))
        u_new = np.sign(u) * mag
    return level * s * (1 - u_new)


def _slips(ctx, k: int) -> tuple[float, ...]:
    """The slip of step k, in two parts when the velocity reverses inside the step."""
    after = ctx.dx_after[k]
    return (ctx.dx[k] - after, after) if after != 0 else (ctx.dx[k],)


def dahl_ref(level: np.ndarray, ctx, p: dict) -> np.ndarray:
    out = np.empty_like(level)
    for lo, hi in ctx.segments():
        force = ctx.start_state(lo, level[lo])
        out[lo] = force
        for k in range(lo + 1, hi):
            for slip in _slips(ctx, k):
                force = _dahl_step_ref(force, level[k], slip, p["sigma0"], p["alpha"])
            force = float(np.clip(force, -ctx.bound[k], ctx.bound[k]))
            out[k] = force
    return out


DAHL = Term(
    name="dahl",
    role="dynamics",
    params=(
        ParamSpec(
            "sigma0",
            "N/m",
            1e5,
            1e1,
            1e10,
            log=True,
            force_scaled=True,
            doc="pre-sliding stiffness at zero force",
        ),
        ParamSpec(
            "alpha",
            "-",
            1.0,
            0.0,
            3.0,
            doc="shape exponent of the hysteresis curve (0: a Jenkins spring-slider)",
        ),
    ),
    reference=dahl_ref,
    kernels={"step": dahl_step},
    builtin=True,
    summary="dF/dx = sigma0·|1 - F/(L·sgn v)|^alpha·sgn(1 - F/(L·sgn v))",
    needs="presliding",
    doc=(
        "Dahl model: pre-sliding hysteresis near each reversal; L/sigma0 is the"
        " pre-sliding distance."
    ),
)


# --------------------------------------------------------------------------- lugre
@njit(**JIT)
def lugre_step(z: float, level: float, dx: float, sigma0: float) -> float:
    """Exact LuGre bristle update over slip dx at a constant level.

    z -> z_ss + (z - z_ss)·e^(-sigma0·|dx|/L), z_ss = sgn(dx)·L/sigma0 [m].
    """
    if dx == 0.0 or level <= 0.0:
        return z
    s = 1.0 if dx > 0.0 else -1.0
    z_ss = s * level / sigma0
    return z_ss + (z - z_ss) * math.exp(-sigma0 * abs(dx) / level)


@njit(**JIT)
def lugre_force(z: float, v: float, level: float, sigma0: float, sigma1: float) -> float:
    """LuGre force sigma0·z + sigma1·dz/dt with dz/dt = v - sigma0·|v|·z/L [N]."""
    zdot = v - sigma0 * abs(v) * z / level if level > 0.0 else 0.0
    return sigma0 * z + sigma1 * zdot


def lugre_ref(level: np.ndarray, ctx, p: dict) -> np.ndarray:
    s0, s1 = p["sigma0"], p["sigma1"]
    out = np.empty_like(level)
    for lo, hi in ctx.segments():
        z = ctx.start_state(lo, level[lo]) / s0
        for k in range(lo, hi):
            if k > lo and level[k] > 0:
                for slip in _slips(ctx, k):
                    if slip != 0:
                        z_ss = np.sign(slip) * level[k] / s0
                        z = z_ss + (z - z_ss) * np.exp(-s0 * abs(slip) / level[k])
            if k > lo:
                z = float(np.clip(z, -ctx.bound[k] / s0, ctx.bound[k] / s0))
            zdot = ctx.v[k] - s0 * abs(ctx.v[k]) * z / level[k] if level[k] > 0 else 0.0
            out[k] = s0 * z + s1 * zdot
    return out


LUGRE = Term(
    name="lugre",
    role="dynamics",
    params=(
        ParamSpec(
            "sigma0",
            "N/m",
            1e5,
            1e1,
            1e10,
            log=True,
            force_scaled=True,
            doc="bristle stiffness",
        ),
        ParamSpec("sigma1", "N·s/m", 0.0, 0.0, 1e5, force_scaled=True, doc="bristle damping"),
    ),
    reference=lugre_ref,
    kernels={"step": lugre_step, "force": lugre_force},
    builtin=True,
    summary="dz/dt = v - sigma0·|v|·z/L, F = sigma0·z + sigma1·dz/dt",
    needs="presliding",
    doc="LuGre model: bristle deflection z with stiffness sigma0 and damping sigma1.",
)

#: the terms this module defines, registered by :mod:`aotfit.models.registry`
TERMS = (DAHL, LUGRE)
