"""Rate-and-state friction: the Dieterich (aging) and Ruina (slip) laws, alone or through a
spring-slider, with an optional second state variable and linear slip hardening.

Variables (SI): slip velocity v [m/s], reference velocity v* [m/s] (the fit's ``v_star``),
state θ [s], characteristic slip distances D_c, D_c2 [m], rig stiffness k [1/m] (friction
coefficient per metre of load-point travel), slip-hardening rate h [1/m]. In logarithms::

    λ = ln(v/v*),   ψ = ln(v*·θ/D_c),   ψ2 = ln(v*·θ2/D_c2)
    Δμ = a·λ + b·ψ + b2·ψ2 + h·δ           (δ: slip since the log's start)

    aging (Dieterich):  dθ/dt = 1 − v·θ/D_c      →  dψ/dt = (v*/D_c)·(e^−ψ − e^λ)
    slip  (Ruina):      dθ/dt = −(v·θ/D_c)·ln(v·θ/D_c)  →  dψ/dt = −(v/D_c)·(λ + ψ)

At steady state ψ = ψ2 = −λ, so Δμ_ss = (a − b − b2)·ln(v/v*) (+ h·δ).

**Without coupling** the log's velocity is the slip velocity. The state advances over a
sample step at the step's speed held constant, in closed form: aging
θ → θ·e^−r + Δt·(1 − e^−r)/r, slip law (λ + ψ) → (λ + ψ)·e^−r, r = |v|·Δt/D_c.

**With coupling** (a one-degree-of-freedom spring-slider) the log's velocity is the load
point's, v_lp, and the slip velocity follows from the elastic rig::

    dμ/dt = k·(v_lp − v)   ⇒   dλ/dt = (k·(v_lp − v) − h·v − b·dψ/dt − b2·dψ2/dt) / a

The system (λ, ψ, ψ2) is stiff when D_c is small or k·v/a large (rates v/D_c and k·v/a
reach 1e3–1e6 /s within a sample step). It is integrated with the two-stage Rosenbrock
method ROS2 (Verwer et al. 1999, γ = 1 + 1/√2, L-stable, second order for any Jacobian)
with the exact 3×3 Jacobian and adaptive sub-steps inside each sample step: the error
estimate is the difference to the embedded linearly implicit Euler solution, kept below
:data:`ATOL` in λ and ψ (the error estimate is that of the first-order solution: the
second-order one kept is far closer; the test against Radau bounds it). v_lp is the
sample step's mean, Δx/Δt. The slip δ is the trapezoid of v over the sub-steps. A step
that needs more than :data:`MAX_SUBSTEPS` sub-steps, or whose slip velocity leaves
e^±60·v*, returns NaN (the fit then sees an infinite error for those parameters), and
so does the rest of the log at no further cost: unstable sliding (k below (b − a)/D_c,
stick-slip) is no velocity-step test to fit.

Initial state: steady sliding at the first sample's speed (floored at the velocity
resolution). Each law has one definition here: numba kernels used by the fused model
(:mod:`aotfit.models.engine`) and a numpy reference (:func:`rate_state_ref`) written for
reading; a test checks them equal.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aotfit.models.base import ParamSpec, Term

JIT = dict(cache=True, nogil=True, error_model="numpy")

AGING, SLIP = 1, 2
#: ROS2's γ
GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
#: sub-step error tolerance on λ and ψ (absolute, logarithmic units)
ATOL = 1e-4
#: sub-steps allowed per sample step before the evaluation gives up (NaN)
MAX_SUBSTEPS = 5000
#: |λ| beyond this (v outside e^±60 v*) is a diverged integration
LAMBDA_MAX = 60.0
#: the direct effect a is floored here in the coupled equations (they divide by a)
A_FLOOR = 1e-6


# --------------------------------------------------------------------------- state laws
@njit(**JIT)
def psi_rate(law: int, lam: float, psi: float, c: float) -> tuple[float, float, float]:
    """dψ/dt and its derivatives ∂/∂λ, ∂/∂ψ; c = v*/D_c [1/s]."""
    e = math.exp(lam)
    if law == AGING:
        ep = math.exp(-psi)
        return c * (ep - e), -c * e, -c * ep
    s = lam + psi
    return -c * e * s, -c * e * (s + 1.0), -c * e


@njit(**JIT)
def psi_step(
    law: int, psi: float, lam: float, speed: float, dt: float, d_c: float, v_star: float
) -> float:
    """Closed-form state step at a constant slip speed (uncoupled); returns the new ψ."""
    r = speed * dt / d_c
    if law == AGING:
        theta = d_c / v_star * math.exp(psi)
        if r < 1e-12:
            theta = theta + dt
        else:
            e = math.exp(-r)
            theta = theta * e + dt * (1.0 - e) / r
        return math.log(v_star * theta / d_c)
    return -lam + (psi + lam) * math.exp(-r)


# --------------------------------------------------------------------------- coupled system
@njit(**JIT)
def _rhs(y, vlp, law, a, b, d_c, b2, d_c2, k, h, v_star, f, jac):
    """Right-hand side f(y) and Jacobian of (λ, ψ, ψ2) for the spring-slider."""
    lam, psi, psi2 = y[0], y[1], y[2]
    v = v_star * math.exp(lam)
    g1, g1l, g1p = psi_rate(law, lam, psi, v_star / d_c)
    g2, g2l, g2p = psi_rate(law, lam, psi2, v_star / d_c2)
    f[0] = (k * (vlp - v) - h * v - b * g1 - b2 * g2) / a
    f[1] = g1
    f[2] = g2
    jac[0, 0] = (-(k + h) * v - b * g1l - b2 * g2l) / a
    jac[0, 1] = -b * g1p / a
    jac[0, 2] = -b2 * g2p / a
    jac[1, 0] = g1l
    jac[1, 1] = g1p
    jac[1, 2] = 0.0
    jac[2, 0] = g2l
    jac[2, 1] = 0.0
    jac[2, 2] = g2p


@njit(**JIT)
def _solve3(m, r, out):
    """Solve the 3×3 system m·out = r by Gaussian elimination with partial pivoting."""
    a = m.copy()
    x = r.copy()
    for col in range(3):
        piv = col
        for row in range(col + 1, 3):
            if abs(a[row, col]) > abs(a[piv, col]):
                piv = row
        if piv != col:
            for j in range(3):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
            x[col], x[piv] = x[piv], x[col]
        for row in range(col + 1, 3):
            fac = a[row, col] / a[col, col]
            for j in range(col, 3):
                a[row, j] -= fac * a[col, j]
            x[row] -= fac * x[col]
    for row in range(2, -1, -1):
        s = x[row]
        for j in range(row + 1, 3):
            s -= a[row, j] * out[j]
        out[row] = s / a[row, row]


@njit(**JIT)
def coupled_step(y, dt, vlp, law, a, b, d_c, b2, d_c2, k, h, v_star, sub):
    """Advance (λ, ψ, ψ2) in ``y`` over one sample step of the spring-slider (ROS2).

    ``sub[0]`` carries the sub-step length between calls. Returns the slip of the step
    [m], NaN when the integration failed (the state is then NaN too).
    """
    a = a if a > A_FLOOR else A_FLOOR
    if not (abs(y[0]) < LAMBDA_MAX and abs(y[1]) < 1e6 and abs(y[2]) < 1e6):
        y[0] = y[1] = y[2] = math.nan  # diverged before: stays so, at no cost
        return math.nan
    f0 = np.empty(3)
    f1 = np.empty(3)
    k1 = np.empty(3)
    k2 = np.empty(3)
    y1 = np.empty(3)
    jac = np.empty((3, 3))
    jac1 = np.empty((3, 3))
    mat = np.empty((3, 3))
    t = 0.0
    slip = 0.0
    tau = sub[0] if sub[0] > 0.0 else dt
    count = 0
    while t < dt * (1.0 - 1e-12):
        if count >= MAX_SUBSTEPS:
            y[0] = y[1] = y[2] = math.nan
            return math.nan
        count += 1
        tau = min(tau, dt - t)
        _rhs(y, vlp, law, a, b, d_c, b2, d_c2, k, h, v_star, f0, jac)
        for i in range(3):
            for j in range(3):
                mat[i, j] = (1.0 if i == j else 0.0) - GAMMA * tau * jac[i, j]
        _solve3(mat, f0, k1)
        for i in range(3):
            y1[i] = y[i] + tau * k1[i]
        if not abs(y1[0]) < LAMBDA_MAX:
            tau *= 0.25
            continue
        _rhs(y1, vlp, law, a, b, d_c, b2, d_c2, k, h, v_star, f1, jac1)
        for i in range(3):
            f1[i] -= 2.0 * k1[i]
        _solve3(mat, f1, k2)
        err = 0.0
        for i in range(3):
            e = abs(0.5 * tau * (k1[i] + k2[i])) / ATOL
            err = e if e > err else err
        if not err == err:  # NaN
            tau *= 0.25
            continue
        if err <= 1.0:
            lam_old = y[0]
            for i in range(3):
                y[i] += tau * (1.5 * k1[i] + 0.5 * k2[i])
            slip += 0.5 * tau * v_star * (math.exp(lam_old) + math.exp(y[0]))
            t += tau
        fac = 0.9 / math.sqrt(err) if err > 0.0 else 5.0
        tau *= min(5.0, max(0.2, fac))
    sub[0] = tau
    return slip


# --------------------------------------------------------------------------- numpy reference
def _psi_rate_np(law, lam, psi, c):
    e = np.exp(lam)
    if law == AGING:
        return c * (np.exp(-psi) - e), np.array([-c * e, -c * np.exp(-psi)])
    return -c * e * (lam + psi), np.array([-c * e * (lam + psi + 1.0), -c * e])


def _coupled_step_np(y, dt, vlp, law, p, sub):
    """ROS2 sub-stepping of the spring-slider, written for reading (see module docstring)."""
    a = max(p["a"], A_FLOOR)
    if not (abs(y[0]) < LAMBDA_MAX and abs(y[1]) < 1e6 and abs(y[2]) < 1e6):
        y[:] = np.nan
        return np.nan
    b, d_c, b2, d_c2, k, h, v_star = (p[n] for n in ("b", "d_c", "b2", "d_c2", "k", "h", "v_star"))

    def rhs(state):
        lam, psi, psi2 = state
        v = v_star * np.exp(lam)
        g1, dg1 = _psi_rate_np(law, lam, psi, v_star / d_c)
        g2, dg2 = _psi_rate_np(law, lam, psi2, v_star / d_c2)
        f = np.array([(k * (vlp - v) - h * v - b * g1 - b2 * g2) / a, g1, g2])
        jac = np.array(
            [
                [(-(k + h) * v - b * dg1[0] - b2 * dg2[0]) / a, -b * dg1[1] / a, -b2 * dg2[1] / a],
                [dg1[0], dg1[1], 0.0],
                [dg2[0], 0.0, dg2[1]],
            ]
        )
        return f, jac

    t, slip, count = 0.0, 0.0, 0
    tau = sub[0] if sub[0] > 0 else dt
    while t < dt * (1 - 1e-12):
        if count >= MAX_SUBSTEPS:
            y[:] = np.nan
            return np.nan
        count += 1
        tau = min(tau, dt - t)
        f0, jac = rhs(y)
        mat = np.eye(3) - GAMMA * tau * jac
        k1 = np.linalg.solve(mat, f0)
        y1 = y + tau * k1
        if not abs(y1[0]) < LAMBDA_MAX:
            tau *= 0.25
            continue
        k2 = np.linalg.solve(mat, rhs(y1)[0] - 2.0 * k1)
        err = float(np.max(np.abs(0.5 * tau * (k1 + k2)))) / ATOL
        if np.isnan(err):
            tau *= 0.25
            continue
        if err <= 1.0:
            y_new = y + tau * (1.5 * k1 + 0.5 * k2)
            slip += 0.5 * tau * v_star * (np.exp(y[0]) + np.exp(y_new[0]))
            y[:] = y_new
            t += tau
        tau *= min(5.0, max(0.2, 0.9 / np.sqrt(err) if err > 0 else 5.0))
    sub[0] = tau
    return slip


def rate_state_ref(mu: np.ndarray, ctx, p: dict, law: int) -> np.ndarray:
    """Numpy reference: mu + Δμ of the rate-and-state law ``law`` (see the module docstring).

    ``p`` holds a, b, d_c and, when their terms are in the model, b2, d_c2 (``state2``),
    h_slip (``slip_hardening``) and k_rig (``rig_stiffness``); without k_rig the log's
    stiffness ``ctx.stiffness`` (0: no coupling).
    """
    q = {
        "a": p["a"],
        "b": p["b"],
        "d_c": p["d_c"],
        "b2": p.get("b2", 0.0),
        "d_c2": p.get("d_c2", 1.0),
        "h": p.get("h_slip", 0.0),
        "k": p.get("k_rig", ctx.stiffness),
        "v_star": ctx.v_star,
    }
    speed = np.maximum(ctx.speed, ctx.v_eps)
    out = np.array(mu, dtype=float)
    lam_all = np.log(speed / q["v_star"])
    if ctx.steady:
        return out + (q["a"] - q["b"] - q["b2"]) * lam_all
    for lo, hi in ctx.segments():
        lam = lam_all[lo]
        y = np.array([lam, -lam, -lam])
        slip, sub = 0.0, np.zeros(1)
        for i in range(lo, hi):
            if i > lo and q["k"] > 0.0:
                vlp = abs(ctx.dx[i]) / ctx.dt[i] if ctx.dt[i] > 0 else 0.0
                slip += _coupled_step_np(y, ctx.dt[i], vlp, law, q, sub) if ctx.dt[i] > 0 else 0.0
            elif i > lo:
                y[0] = lam_all[i]
                y[1] = psi_step(law, y[1], y[0], speed[i], ctx.dt[i], q["d_c"], q["v_star"])
                y[2] = psi_step(law, y[2], y[0], speed[i], ctx.dt[i], q["d_c2"], q["v_star"])
                slip += abs(ctx.dx[i])
            out[i] += q["a"] * y[0] + q["b"] * y[1] + q["b2"] * y[2] + q["h"] * slip
    return out


# --------------------------------------------------------------------------- terms
def _identity(mu: np.ndarray, ctx, p: dict) -> np.ndarray:
    """The companion terms' parameters are read by the rate-and-state term itself."""
    return np.asarray(mu, dtype=float)


_A = ParamSpec("a", "-", 0.01, 0.0, 0.1, level_scaled=True, doc="direct-effect coefficient")
_B = ParamSpec(
    "b",
    "-",
    0.01,
    -0.1,
    0.1,
    level_scaled=True,
    doc="evolution-effect coefficient (negative for some clay gouges)",
)
_DC = ParamSpec("d_c", "m", 1e-5, 1e-8, 1e-2, log=True, doc="characteristic slip distance")

RATE_STATE = Term(
    name="rate_state",
    role="modifier",
    stage="mu",
    params=(_A, _B, _DC),
    reference=lambda mu, ctx, p: rate_state_ref(mu, ctx, p, AGING),
    kernels={"psi_step": psi_step, "coupled_step": coupled_step},
    builtin=True,
    summary="mu -> mu + a·ln(v/v*) + b·ln(v*·θ/d_c), dθ/dt = 1 - |v|θ/d_c (aging law)",
    needs="transients",
    doc=(
        "Rate-and-state friction, Dieterich aging law: the transient after a velocity step"
        " (through the rig's stiffness when the log gives one, see docs/models.md)."
    ),
)
RATE_STATE_SLIP = Term(
    name="rate_state_slip",
    role="modifier",
    stage="mu",
    params=(_A, _B, _DC),
    reference=lambda mu, ctx, p: rate_state_ref(mu, ctx, p, SLIP),
    kernels={"psi_step": psi_step, "coupled_step": coupled_step},
    builtin=True,
    summary="mu -> mu + a·ln(v/v*) + b·ln(v*·θ/d_c), dθ/dt = -(|v|θ/d_c)·ln(|v|θ/d_c) (slip law)",
    needs="transients",
    doc="Rate-and-state friction, Ruina slip law (symmetric response to steps up and down).",
)
STATE2 = Term(
    name="state2",
    role="modifier",
    stage="mu",
    params=(
        ParamSpec("b2", "-", 0.0, -0.1, 0.1, level_scaled=True, doc="second evolution coefficient"),
        ParamSpec("d_c2", "m", 1e-4, 1e-8, 1e-1, log=True, doc="second slip distance"),
    ),
    reference=_identity,
    builtin=True,
    summary="mu -> mu + b2·ln(v*·θ2/d_c2), θ2 under the same law as θ",
    needs="rate_state",
    doc="A second state variable of the rate-and-state law (two evolution distances).",
)
RIG_STIFFNESS = Term(
    name="rig_stiffness",
    role="modifier",
    stage="mu",
    params=(
        ParamSpec(
            "k_rig",
            "1/m",
            1e4,
            1e2,
            1e6,
            log=True,
            doc="rig stiffness: friction coefficient per metre of load-point travel",
        ),
    ),
    reference=_identity,
    builtin=True,
    summary="dmu/dt = k_rig·(v_lp - v): the log's velocity is the load point's",
    needs="rate_state",
    doc="Fit the spring-slider coupling's stiffness (a given stiffness is then its start).",
)
SLIP_HARDENING = Term(
    name="slip_hardening",
    role="modifier",
    stage="mu",
    params=(ParamSpec("h_slip", "1/m", 0.0, -1e3, 1e3, doc="friction change per metre of slip"),),
    reference=_identity,
    builtin=True,
    summary="mu -> mu + h_slip·slip (linear detrend of slip hardening or weakening)",
    needs="rate_state",
    doc="Linear slip hardening (or weakening), detrended as rock-friction labs do.",
)

#: the terms this module defines, registered by :mod:`aotfit.models.registry`
TERMS = (RATE_STATE, RATE_STATE_SLIP, STATE2, RIG_STIFFNESS, SLIP_HARDENING)
#: terms that only make sense beside one of the two rate-and-state laws
COMPANIONS = ("state2", "rig_stiffness", "slip_hardening")
LAWS = {"rate_state": AGING, "rate_state_slip": SLIP}
