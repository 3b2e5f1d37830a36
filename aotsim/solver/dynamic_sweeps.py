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
forms of :mod:`aotsim.solver.dynamic_fast`, so LLVM vectorises them, block by
block of nodes: the node loop, then only where the state changes one loop
(LuGre, :func:`_sweep_lugre_staged`; Dahl α = 1: the exp) or four (Dahl α ≠ 1,
:func:`_sweep_dahl_staged`: ln|u| and e·ξ, 1 − t, ln(1 − t)/e, the final exp;
one loop with the whole update is bound by the latency of its chain).
Node 0 (the free hook in force mode) is stepped on its own with the same
forms, so the loops start at the constant 1.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from aotfit.models.dynamic import dahl_step, lugre_force, lugre_step
from aotsim.solver.dynamic_fast import (
    dahl1_finish,
    dahl1_step_fast,
    dahl_ln_u_xi,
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
        fs[i] = dahl1_step_fast(z, lev, dx, s0n[i])
    elif dyn == 3:
        fs[i] = dahl_step_fast(z, lev, dx, s0n[i], alpha)
    else:
        fs[i] = lugre_step_fast(z, lev, il, dx, s0n[i])
    dv[i] = b[i] * f
    v[i] = vn
    Un[i + 1] = uc + dt * vn


#: nodes per block of the staged Dahl sweep (by measurement: 256 … 1024 alike)
_BLOCK = 512


@njit(**JIT_HOT)
def _dahl_block(j, n, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, e, ie, one, sc, su, sx):
    """Nodes j..j+n−1 of :func:`_sweep_dahl_staged` (the levels in ``dv``).

    The node loop: the stencil as :func:`_dyn_node` (v, Un, dv) and
    :func:`dahl_prep`, A into ``fs`` (its old value, the friction, read first)
    and C into ``sc``; then four loops over lo..hi only, the nodes whose force
    changes (C ≠ 0; elsewhere fs = A = F already: no contact, no slip, or F at
    the level): ln|u| and e·ξ (:func:`dahl_ln_u_xi`), 1 − t, ln(1 − t)/e and
    F = A + C·e^(ln(1 − t)/e); for α = 1 (``one``) one loop, F = A + C·e^(−ξ)
    (:func:`dahl1_finish`).
    """
    # views from index 0: with a constant start LLVM drops numba's negative-index
    # wrap-around and vectorises (a loop from i = j, or from lo, stays scalar)
    Uv, Unv, kv, gv = U[j : j + n + 2], Un[j + 1 : j + n + 1], k[j - 1 : j + n], g[j : j + n]
    vv, fv, dvv, av, bv = v[j : j + n], fs[j : j + n], dv[j : j + n], a[j : j + n], b[j : j + n]
    nlv = nl[j : j + n]
    lo, hi = n, -1
    for i in range(n):
        uc = Uv[i + 1]
        force = kv[i + 1] * (Uv[i + 2] - uc) - kv[i] * (uc - Uv[i]) + gv[i]
        z = fv[i]
        vn = av[i] * vv[i] + bv[i] * (force - z)
        fv[i], c = dahl_prep(z, dvv[i] * nlv[i], dt * vn)
        sc[i] = c
        dvv[i] = bv[i] * z
        vv[i] = vn
        Unv[i] = uc + dt * vn
        m = i if c != 0.0 else n
        lo = m if m < lo else lo
        m = i if c != 0.0 else -1
        hi = m if m > hi else hi
    fa, ca, la, xa = fs[j + lo : j + hi + 1], sc[lo : hi + 1], su[lo : hi + 1], sx[lo : hi + 1]
    va, s0a = v[j + lo : j + hi + 1], s0n[j + lo : j + hi + 1]
    if one:
        for i in range(hi + 1 - lo):
            fa[i] = dahl1_finish(fa[i], ca[i], dt * va[i], s0a[i])
        return
    for i in range(hi + 1 - lo):
        la[i], xa[i] = dahl_ln_u_xi(fa[i], ca[i], dt * va[i], s0a[i], e)
    for i in range(hi + 1 - lo):
        xa[i] = dahl_one_minus_t(la[i], xa[i], e)
    for i in range(hi + 1 - lo):
        la[i] = log_estrin(xa[i]) * ie
    for i in range(hi + 1 - lo):
        fa[i] = fa[i] + ca[i] * exp_estrin(la[i])


@njit(**JIT_HOT)
def _sweep_dahl_staged(M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, alpha):
    """Nodes 1..M with Dahl, the levels in ``dv``: short loops, not one long.

    α ≠ 1: one loop with the whole update (two logs, two exps) is bound by latency:
    its chain is too long for the core to overlap the next nodes' (15 ns per
    node-update). Split at :func:`dahl_prep`, ln|u|, 1 − t, ln(1 − t) and the
    final exp, each loop runs near the throughput of the vector units, and the
    four function loops run only over the nodes whose force changes, block by
    block (:func:`_dahl_block`, ``_BLOCK`` nodes; on JHW-X the vertical top,
    no normal force, and the stuck or saturated stretches drop out). The
    intermediates go through three scratch rows of a block (12 KB). α = 1: the
    node loop and one loop with the exp, over the changing nodes only.
    """
    one = alpha == 1.0
    e = 1.0 - alpha
    ie = 1.0 / e if not one else 0.0
    w = np.empty((3, _BLOCK))
    for j in range(1, M + 1, _BLOCK):
        n = min(_BLOCK, M + 1 - j)
        _dahl_block(j, n, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, e, ie, one, w[0], w[1], w[2])


@njit(**JIT_HOT)
def _lugre_block(j, n, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, sl):
    """Nodes j..j+n−1 of :func:`_sweep_lugre_staged` (the levels in ``dv``).

    The node loop: the stencil with the LuGre force (:func:`lugre_force_fast`),
    v, Un, dv, the level into ``sl``; z is left in ``fs``. Then one loop over
    lo..hi only, the nodes whose bristle moves (dx ≠ 0, L > 0), with
    :func:`lugre_step_fast` (views from index 0, as in :func:`_dahl_block`).
    """
    Uv, Unv, kv, gv = U[j : j + n + 2], Un[j + 1 : j + n + 1], k[j - 1 : j + n], g[j : j + n]
    vv, fv, dvv, av, bv = v[j : j + n], fs[j : j + n], dv[j : j + n], a[j : j + n], b[j : j + n]
    nlv, s0v, s1v = nl[j : j + n], s0n[j : j + n], s1n[j : j + n]
    lo, hi = n, -1
    for i in range(n):
        uc = Uv[i + 1]
        force = kv[i + 1] * (Uv[i + 2] - uc) - kv[i] * (uc - Uv[i]) + gv[i]
        vo = vv[i]
        lev = dvv[i] * nlv[i]
        f = lugre_force_fast(fv[i], vo, lev, 1.0 / lev, s0v[i], s1v[i])
        vn = av[i] * vo + bv[i] * (force - f)
        sl[i] = lev
        dvv[i] = bv[i] * f
        vv[i] = vn
        Unv[i] = uc + dt * vn
        moves = (dt * vn != 0.0) & (lev > 0.0)
        m = i if moves else n
        lo = m if m < lo else lo
        m = i if moves else -1
        hi = m if m > hi else hi
    za, la = fs[j + lo : j + hi + 1], sl[lo : hi + 1]
    va, s0a = v[j + lo : j + hi + 1], s0n[j + lo : j + hi + 1]
    for i in range(hi + 1 - lo):
        lev = la[i]
        za[i] = lugre_step_fast(za[i], lev, 1.0 / lev, dt * va[i], s0a[i])


@njit(**JIT_HOT)
def _sweep_lugre_staged(M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt):
    """Nodes 1..M with LuGre, the levels in ``dv``: the node loop, then the bristle update
    (two divisions and an exp) only where it moves, block by block (``_BLOCK`` nodes)."""
    w = np.empty(_BLOCK)
    for j in range(1, M + 1, _BLOCK):
        n = min(_BLOCK, M + 1 - j)
        _lugre_block(j, n, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, w)


@njit(**JIT_HOT)
def _sweep_dynamic_fast(
    i0, M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, level, mu_c, mu_s, v_s, delta, alpha,
    dyn, tab, free,
):  # fmt: skip
    """Nodes i0..M with Dahl (dyn 1) or LuGre (dyn 2): levels first, then one loop per law.

    Nodes 1..``free`` (no contact and no friction state: the kernel steps them with
    :func:`aotsim.solver.static_sweeps._free`) are left out: the levels and the
    law's loops run on views after them.
    """
    mu_hook = _level_mu(level, abs(v[0]), mu_c, mu_s, v_s, delta, tab)
    law = 2 if dyn == 2 else (1 if alpha == 1.0 else 3)
    if i0 == 0:
        if law == 1:
            _dyn_node(0, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 1, mu_hook)
        elif law == 3:
            _dyn_node(0, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 3, mu_hook)
        else:
            _dyn_node(0, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 2, mu_hook)
    f = free
    Uf, Unf, vf, fsf, dvf, kf, af, bf = U[f:], Un[f:], v[f:], fs[f:], dv[f:], k[f:], a[f:], b[f:]
    gf, nlf, s0f, s1f, Mf = g[f:], nl[f:], s0n[f:], s1n[f:], M - f
    _mu_into(Mf, vf, dvf, level, mu_c, mu_s, v_s, delta, tab)
    if law == 1 or law == 3:
        _sweep_dahl_staged(Mf, Uf, Unf, vf, fsf, dvf, kf, af, bf, gf, nlf, s0f, dt, alpha)
    else:
        _sweep_lugre_staged(Mf, Uf, Unf, vf, fsf, dvf, kf, af, bf, gf, nlf, s0f, s1f, dt)
