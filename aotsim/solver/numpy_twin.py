"""Numpy twin of the kernel: the same scheme, vectorised over nodes, a Python time loop.

:func:`_numpy_steps` takes the arguments of :func:`aotsim.solver.kernels._kernel`
(the layout is described there) and follows the same operations, so the two
agree to round-off (``tests/aotsim/test_solver.py``, test 9). It is the
readable reference and the ``backend="numpy"`` of :func:`aotsim.solver.simulate`.
"""

from __future__ import annotations

import math

import numpy as np

from aotfit.models.fast import (
    dahl_step_np,
    lugre_force_np,
    lugre_step_np,
    stribeck1_mu_fast_np,
)
from aotfit.models.static import coulomb_ref, stribeck_ref
from aotsim.solver.dynamic_fast import (
    dahl1_step_fast_np,
    dahl_step_fast_np,
    lugre_force_fast_np,
    lugre_step_fast_np,
)
from aotsim.solver.kernels import (
    LEVEL_COULOMB,
    LEVEL_STRIBECK1_FAST,
    LEVEL_STRIBECK_TABLE,
    V_BLOWUP,
)
from aotsim.solver.stribeck_table import table_mu_np

__all__: list[str] = []


def _mu_np(
    level: int,
    speed: np.ndarray,
    mu_c: float,
    mu_s: float,
    v_s: float,
    delta: float,
    tab: np.ndarray,
) -> np.ndarray:
    p = {"mu_c": mu_c, "mu_s": mu_s, "v_s": v_s, "delta": delta}
    if level == LEVEL_COULOMB:
        return coulomb_ref(speed, p)
    if level == LEVEL_STRIBECK1_FAST:
        return stribeck1_mu_fast_np(speed, mu_c, mu_s, v_s)
    if level == LEVEL_STRIBECK_TABLE:
        return table_mu_np(speed, tab)
    return stribeck_ref(speed, p)


def _numpy_steps(
    Ua,
    Ub,
    v,
    fs,
    dv,
    g,
    k,
    a,
    b,
    ib,
    g0,
    nl,
    bn,
    s0n,
    s1n,
    tab,
    sc,
    ic,
    n0,
    nsteps,
    rec,
    facc,
    faacc,
    vaacc,
    uacc,
    vmin,
    vmax,
    acc,
    status,
):
    """Twin of :func:`~aotsim.solver.kernels._kernel`: vectorised over nodes, Python time loop.

    Friction levels come from the aotfit numpy references (``coulomb_ref``,
    ``stribeck_ref``) or, on the fast path, from the numpy twins of the
    vectorisable Stribeck forms (δ = 1: :func:`aotfit.models.fast.stribeck1_mu_fast_np`;
    other δ: :func:`aotsim.solver.stribeck_table.table_mu_np`, the same table);
    Dahl/LuGre states from the numpy twins of the fast forms
    (:mod:`aotsim.solver.dynamic_fast`) when the kernel runs them (``ic[2]``,
    ``fast=True``), else from the element-wise reference forms in
    :mod:`aotfit.models.fast`.
    """
    dt = sc[0]
    mu_c, mu_s, v_s, delta, alpha = sc[1], sc[2], sc[3], sc[4], sc[5]
    v_rop, u_hook0, wob0, k_rock, u_bit0 = sc[6], sc[7], sc[8], sc[9], sc[10]
    f0, omega, hook_load, c_hook, mu_rop, mu0 = sc[11], sc[12], sc[13], sc[14], sc[15], sc[16]
    fe_up, fe_dn, c_tool, m_up, m_dn, chk_up, chk_dn = sc[17:24]
    level, dyn, fast_dyn, hook_mode, tool, M = (int(x) for x in ic[:6])
    rec_every, win_start, win_end, check_every = (int(x) for x in ic[6:10])
    i0 = 0 if hook_mode == 1 else 1
    sl = slice(i0, M + 1)
    kleft = np.concatenate([[0.0], k[:-1]])
    U = Ua.copy()
    for n in range(n0, n0 + nsteps):
        t = n * dt
        fe = f0 * math.sin(omega * t)
        if hook_mode == 1:
            wob = max(wob0 + k_rock * (U[M + 1] - u_bit0 - v_rop * t), 0.0)
            hl = hook_load
            g[0] = g0[0] - hook_load
        else:
            wob = wob0
            hl = k[0] * (U[2] - U[1]) + g0[0] - c_hook * v_rop - mu_rop * nl[0]
        g[M] = g0[M] - wob
        if tool >= 0:
            vu0, vd0 = v[tool], v[tool + 1]
            damp = c_tool * (vd0 - vu0)
            spring = k[tool] * (U[tool + 2] - U[tool + 1]) + damp
            g[tool] = g0[tool] + fe_up * fe + damp
            g[tool + 1] = g0[tool + 1] + fe_dn * fe - damp
        uc = U[i0 + 1 : M + 2]
        force = k[sl] * (U[i0 + 2 : M + 3] - uc) - kleft[sl] * (uc - U[i0 : M + 1]) + g[sl]
        vo = v[sl].copy()
        mu = _mu_np(level, np.abs(vo), mu_c, mu_s, v_s, delta, tab)
        if dyn == 0:
            vt = a[sl] * vo + b[sl] * force
            avt = np.abs(vt)
            slip = np.maximum(avt - mu * bn[sl], 0.0)
            vn = np.copysign(slip, vt)
            vn = np.where(avt > mu0 * bn[sl], vn, 0.0)
            dv[sl] = vt - vn
        elif fast_dyn:
            # the fast forms of aotsim.solver.dynamic_fast, as the kernel's fast sweep
            lev = mu * nl[sl]
            with np.errstate(divide="ignore"):
                il = 1.0 / lev
            z = fs[sl].copy()
            f = z if dyn == 1 else lugre_force_fast_np(z, vo, lev, il, s0n[sl], s1n[sl])
            vn = a[sl] * vo + b[sl] * (force - f)
            dx = dt * vn
            if dyn == 2:
                fs[sl] = lugre_step_fast_np(z, lev, il, dx, s0n[sl])
            elif alpha == 1.0:
                fs[sl] = dahl1_step_fast_np(z, lev, dx, s0n[sl])
            else:
                fs[sl] = dahl_step_fast_np(z, lev, dx, s0n[sl], alpha)
            dv[sl] = b[sl] * f
        else:
            lev = mu * nl[sl]
            f = fs[sl].copy() if dyn == 1 else lugre_force_np(fs[sl], vo, lev, s0n[sl], s1n[sl])
            vn = a[sl] * vo + b[sl] * (force - f)
            if dyn == 1:
                fs[sl] = dahl_step_np(fs[sl], lev, dt * vn, s0n[sl], alpha)
            else:
                fs[sl] = lugre_step_np(fs[sl], lev, dt * vn, s0n[sl])
            dv[sl] = b[sl] * f
        v[sl] = vn
        Un = U.copy()
        Un[i0 + 1 : M + 2] = uc + dt * vn
        if hook_mode == 0:
            Un[1] = u_hook0 + v_rop * (t + dt)
            v[0] = v_rop
            dv[0] = mu_rop * nl[0] * b[0]
        if tool >= 0:
            # continuity at the tool: EA·∂U/∂s at each face (two links, extrapolated)
            # against the force the tool model passes on (kernels._tool_balance)
            t1 = k[tool - 1] * (U[tool + 1] - U[tool])
            ea_up = 1.5 * t1 - 0.5 * k[tool - 2] * (U[tool] - U[tool - 1]) if tool >= 2 else t1
            b1 = k[tool + 1] * (U[tool + 3] - U[tool + 2])
            ea_dn = (
                1.5 * b1 - 0.5 * k[tool + 2] * (U[tool + 4] - U[tool + 3]) if tool + 3 <= M else b1
            )
            a_u, a_d = (v[tool] - vu0) / dt, (v[tool + 1] - vd0) / dt
            r_up = abs(ea_up - (spring + chk_up * fe - m_up * a_u))
            r_dn = abs(ea_dn - (spring - chk_dn * fe + m_dn * a_d))
            acc[3] = max(acc[3], r_up, r_dn)
        if n % rec_every == 0 and n // rec_every < rec.shape[0]:
            row = n // rec_every
            rec[row, :6] = (t, hl, wob, U[M + 1], v[M], fe)
            if tool >= 0:
                rec[row, 6:11] = (
                    spring + fe_up * fe,
                    spring - fe_dn * fe,
                    k[tool - 1] * (U[tool + 1] - U[tool]),
                    k[tool + 1] * (U[tool + 3] - U[tool + 2]),
                    v[tool],
                )
            rec[row, 11] = (dv * ib).sum()
            rec[row, 12] = v[0]
        if win_start <= n < win_end:
            acc[0] += 1.0
            acc[1] += hl
            acc[2] += wob
            facc += dv * ib
            faacc += np.abs(dv * ib)
            vaacc += np.abs(v)
            uacc += U[1 : M + 2]
            np.minimum(vmin, v, out=vmin)
            np.maximum(vmax, v, out=vmax)
        if n % check_every == 0 or n == n0 + nsteps - 1:
            bad = ~(np.abs(v) < V_BLOWUP)
            if bad.any():
                i = int(np.argmax(bad))
                status[:] = (1 if np.isnan(v[i]) else 2, n, i)
                Ua[:] = Un
                return
        U = Un
    Ua[:] = U
