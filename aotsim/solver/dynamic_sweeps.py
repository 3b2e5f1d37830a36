"""Node loops of the dynamic wall-friction laws (Dahl, LuGre): one state per node.

Node i, with L = μ(|v_old|)·N·ℓ its level and F_f its friction::

    F_f = fs_i (Dahl: the state is the force) or σ0·z + σ1·ż (LuGre: fs_i = z)
    v = a·v_old + b·(F − F_f)          friction explicit, damping centred
    fs_i ← the law's exact update over the step's slip Δt·v at level L

:func:`_sweep_dynamic` is the reference form (``fast=False``): the aotfit
kernels :func:`aotfit.models.dynamic.dahl_step` / ``lugre_step`` (libm exp and
pow, branches), one loop for every law and node. :func:`_sweep_dynamic_fast`
(``fast=True``, the default) writes the levels of all nodes first
(:func:`aotsim.solver.levels._mu_into`, into the impulse array ``dv``, which
each node reads before it overwrites it), then runs branch-free loops with the
forms of :mod:`aotsim.solver.dynamic_fast`, so LLVM vectorises them: one loop
for Dahl α = 1 and one for LuGre; for Dahl α ≠ 1 five short loops
(:func:`_sweep_dahl_staged`: the node loop, then ln|u|, 1 − t, ln|u_new|, the
final exp), since one loop with the whole update is bound by the latency of
its chain. Node 0 (the free hook in force mode) is stepped on its own with the
same forms, so the loops start at the constant 1.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from aotfit.models.dynamic import dahl_step, lugre_force, lugre_step
from aotsim.solver.dynamic_fast import (
    dahl1_step_fast,
    dahl_ln_un,
    dahl_one_minus_t,
    dahl_prep,
    dahl_step_fast,
    exp_estrin,
    log_estrin,
    lugre_force_fast,
    lugre_step_fast,
)
from aotsim.solver.levels import JIT_HOT, _level_mu, _mu_into

__all__: list[str] = []


@njit(**JIT_HOT)
def _sweep_dynamic(
    i0, M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, level, mu_c, mu_s, v_s, delta, alpha,
    dyn, tab,
):  # fmt: skip
    """Nodes i0..M with Dahl (dyn 1) or LuGre (dyn 2) friction: the reference kernels."""
    for i in range(i0, M + 1):
        uc = U[i + 1]
        km = k[i - 1] if i > 0 else 0.0
        force = k[i] * (U[i + 2] - uc) - km * (uc - U[i]) + g[i]
        vo = v[i]
        lev = _level_mu(level, abs(vo), mu_c, mu_s, v_s, delta, tab) * nl[i]
        if dyn == 1:
            f = fs[i]
        else:
            f = lugre_force(fs[i], vo, lev, s0n[i], s1n[i])
        vn = a[i] * vo + b[i] * (force - f)
        if dyn == 1:
            fs[i] = dahl_step(fs[i], lev, dt * vn, s0n[i], alpha)
        else:
            fs[i] = lugre_step(fs[i], lev, dt * vn, s0n[i])
        dv[i] = b[i] * f
        v[i] = vn
        Un[i + 1] = uc + dt * vn


@njit(inline="always", **JIT_HOT)
def _dyn_node(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, dyn, mu):
    """One node of the fast sweep; ``dyn`` 1 Dahl α = 1, 3 Dahl α ≠ 1, 2 LuGre (a literal)."""
    uc = U[i + 1]
    # k[i - 1] at i = 0 is k[-1] = k[M] = 0 (the layout): no link above the hook
    force = k[i] * (U[i + 2] - uc) - k[i - 1] * (uc - U[i]) + g[i]
    vo = v[i]
    lev = mu * nl[i]
    il = 1.0 / lev
    z = fs[i]
    f = z if dyn != 2 else lugre_force_fast(z, vo, lev, il, s0n[i], s1n[i])
    vn = a[i] * vo + b[i] * (force - f)
    dx = dt * vn
    if dyn == 1:
        fs[i] = dahl1_step_fast(z, lev, il, dx, s0n[i])
    elif dyn == 3:
        fs[i] = dahl_step_fast(z, lev, il, dx, s0n[i], alpha)
    else:
        fs[i] = lugre_step_fast(z, lev, il, dx, s0n[i])
    dv[i] = b[i] * f
    v[i] = vn
    Un[i + 1] = uc + dt * vn


@njit(inline="always", **JIT_HOT)
def _dahl_node_prep(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, e, mu, sa, su, sx):
    """One node of the staged Dahl α ≠ 1 sweep: the stencil and :func:`dahl_prep`.

    Writes v, Un, dv as :func:`_dyn_node`, A into ``fs`` (its old value, the
    friction, is read first), B, |u| and e·ξ into the scratch rows.
    """
    uc = U[i + 1]
    force = k[i] * (U[i + 2] - uc) - k[i - 1] * (uc - U[i]) + g[i]
    lev = mu * nl[i]
    z = fs[i]
    vn = a[i] * v[i] + b[i] * (force - z)
    fs[i], sa[i], su[i], sx[i] = dahl_prep(z, lev, 1.0 / lev, dt * vn, s0n[i], e)
    dv[i] = b[i] * z
    v[i] = vn
    Un[i + 1] = uc + dt * vn


@njit(**JIT_HOT)
def _sweep_dahl_staged(M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, alpha):
    """Nodes 1..M with Dahl α ≠ 1, the levels in ``dv``: five short loops, not one long.

    One loop with the whole update (two logs, two exps) is bound by latency:
    its chain is too long for the core to overlap the next nodes' (15 ns per
    node-update). Split at :func:`dahl_prep`, ln|u|, 1 − t, ln|u_new| and the
    final exp, each loop is short enough to run at the throughput of the vector
    units; the intermediates go through three scratch rows (L2-resident).
    """
    e = 1.0 - alpha
    ie = 1.0 / e
    w = np.empty((3, M + 1))
    sa, su, sx = w[0], w[1], w[2]
    for i in range(1, M + 1):
        _dahl_node_prep(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, e, dv[i], sa, su, sx)
    for i in range(1, M + 1):
        su[i] = log_estrin(su[i])
    for i in range(1, M + 1):
        sx[i] = dahl_one_minus_t(su[i], sx[i], e)
    for i in range(1, M + 1):
        su[i] = dahl_ln_un(su[i], sx[i], ie)
    for i in range(1, M + 1):
        fs[i] = fs[i] + sa[i] * exp_estrin(su[i])


@njit(**JIT_HOT)
def _sweep_dynamic_fast(
    i0, M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, level, mu_c, mu_s, v_s, delta, alpha,
    dyn, tab,
):  # fmt: skip
    """Nodes i0..M with Dahl (dyn 1) or LuGre (dyn 2): levels first, then one loop per law."""
    mu_hook = _level_mu(level, abs(v[0]), mu_c, mu_s, v_s, delta, tab)
    _mu_into(M, v, dv, level, mu_c, mu_s, v_s, delta, tab)
    law = 2 if dyn == 2 else (1 if alpha == 1.0 else 3)
    if i0 == 0:
        if law == 1:
            _dyn_node(0, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 1, mu_hook)
        elif law == 3:
            _dyn_node(0, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 3, mu_hook)
        else:
            _dyn_node(0, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 2, mu_hook)
    # separate loops (the law a literal in each), each from the constant index 1
    if law == 1:
        for i in range(1, M + 1):
            _dyn_node(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 1, dv[i])
    elif law == 3:
        _sweep_dahl_staged(M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, alpha)
    else:
        for i in range(1, M + 1):
            _dyn_node(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 2, dv[i])
