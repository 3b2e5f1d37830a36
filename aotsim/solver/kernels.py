"""The numba kernels: how the wall friction of one node is stepped, and the time loop.

Start here to see one step of the scheme. Stick/slip update of node i with a
static friction law (:func:`~aotsim.solver.static_sweeps._node_static`),
``b = Δt / (m(1 + β))``, β = c·Δt/(2m)::

    v* = a·v + b·F                  trial velocity without friction
    if |v*| ≤ b·L_static: v = 0     stick: friction = m(1+β)v*/Δt, |·| ≤ L_static
    else: v = sgn(v*)·max(|v*| − b·L(|v_old|), 0)   slip, never through zero

with L = μ(|v_old|)·N·ℓ the kinetic level (μ by the sweep's level law, one
node loop each in :mod:`aotsim.solver.static_sweeps`: ``_sweep_coulomb``,
``_sweep_stribeck1_fast`` (δ = 1, one fast exp), ``_sweep_stribeck_table`` (any
other δ: the table of cubics of :mod:`aotsim.solver.stribeck_table`),
``_sweep_stribeck`` (libm, ``fast=False``)) and L_static = μ(0)·N·ℓ (``bn`` =
b·N·ℓ below). The friction applied is
recorded as ``(v* − v)/b``, so the mean friction and ΔWOB use the forces the
scheme actually applied. Dahl/LuGre nodes carry one state per node, advanced
exactly over the step's slip Δt·v⁺ (:mod:`aotsim.solver.dynamic_sweeps`: the
vectorised fast forms, or aotfit's ``dahl_step`` / ``lugre_step`` with
``fast=False``).

The leading nodes without wall contact (b·N·ℓ = 0, and for Dahl/LuGre no friction
state: the vertical hole above the kickoff, 5 033 of JHW-X's 9 202 nodes) carry no
friction; each call finds them once and steps them with
:func:`~aotsim.solver.static_sweeps._free` (v = v*, what the stick/slip update gives
there), and the law's sweep runs on array views after them (the exact Dahl/LuGre
sweep, ``fast=False``, still steps every node).

:func:`_kernel` advances a run by a number of steps (single thread,
``error_model="numpy"``, branch-light node loops that LLVM vectorises for the
static laws and, on the fast path, the dynamic ones). Its numpy twin is
:func:`aotsim.solver.numpy_twin._numpy_steps` (same arguments, same scheme);
``tests/aotsim/test_solver.py`` checks they agree to 1e-9 for every friction
model. The arguments are packed from a :class:`~aotsim.solver.problem.Problem`
by :func:`aotsim.solver.state._arrays`.

numba's on-disk cache (``cache=True``) is keyed on each function's own file,
while these kernels inline helpers from other files (``aotfit/models/fast.py``,
``levels.py``, ``static_sweeps.py``, ``dynamic_fast.py``, ``dynamic_sweeps.py``):
the package's first import (:mod:`aotsim.solver._stale_cache`, :func:`aotfit.jitcache.guard`) clears
the caches when any of those sources changed, else the kernel would run the old
helpers. The level codes (``LEVEL_*``, :mod:`aotsim.solver.levels`) are fixed integers.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from aotsim.solver.dynamic_sweeps import _sweep_dynamic, _sweep_dynamic_fast
from aotsim.solver.levels import (
    JIT,
    JIT_HOT,
    LEVEL_COULOMB,
    LEVEL_STRIBECK,
    LEVEL_STRIBECK1_FAST,
    LEVEL_STRIBECK_TABLE,
    _level_mu,
)
from aotsim.solver.static_sweeps import (
    _bare_coulomb,
    _bare_stribeck,
    _bare_stribeck1_fast,
    _bare_stribeck_table,
    _free,
    _free_window,
    _higher,
    _lower,
    _node_static,
    _sweep_coulomb,
    _sweep_stribeck,
    _sweep_stribeck1_fast,
    _sweep_stribeck_table,
)
from aotsim.solver.stribeck_table import stribeck_table
from aotsim.solver.tool_balance import _tool_balance

if TYPE_CHECKING:
    from aotsim.case.friction import WallFriction

__all__ = [
    "JIT",
    "JIT_HOT",
    "V_BLOWUP",
    "LEVEL_COULOMB",
    "LEVEL_STRIBECK1_FAST",
    "LEVEL_STRIBECK_TABLE",
    "LEVEL_STRIBECK",
    "_level_mu",
]

#: a node speed above this [m/s] is reported as a blow-up (steel yields near 30 m/s)
V_BLOWUP = 1.0e3

# Layout shared by the kernel and the numpy twin (n nodes, M = n - 1 the bit):
#   U, Un  padded displacements, node i at U[i + 1] (U[0], U[n + 1] stay 0)
#   v      node velocities (half steps), dv friction impulse of the step [m/s]
#          (friction force = dv / b; static laws write it on record steps and on a
#          call's last step only), fs Dahl force / LuGre z per node
#   k      link stiffness, k[i] joins nodes i and i + 1, k[M] = 0
#   a, b   velocity update v = a·v + b·force  (damping centred)
#   g      constant node force (weight + fluid drag of the flow); the excitation,
#          −WOB and −hook load are added to a working copy each step
#   bn     b·N·ℓ: the velocity change a unit friction coefficient cancels in a step
#   tab    the Stribeck table of the run (LEVEL_STRIBECK_TABLE), else a dummy
#   rec    recorded rows, one column per name of aotsim.solver.wob.RECORD_FIELDS (in order)
_NO_TABLE = np.zeros(12)


def _stribeck_table_or_none(wf: WallFriction) -> np.ndarray | None:
    try:
        return stribeck_table(wf.mu_c, wf.mu_s, wf.v_s, wf.delta)
    except ValueError:
        return None


def _level_code(wf: WallFriction, fast: bool) -> int:
    """Which level law the kernel runs (LEVEL_* constants).

    ``fast``: δ = 1 by one fast exp, any other δ by the table (the exact libm
    form where no table meets its error bound); else the libm form.
    """
    if wf.level_id == 0:
        return LEVEL_COULOMB
    if not fast:
        return LEVEL_STRIBECK
    if wf.delta == 1.0:
        return LEVEL_STRIBECK1_FAST
    return LEVEL_STRIBECK_TABLE if _stribeck_table_or_none(wf) is not None else LEVEL_STRIBECK


def _level_table(wf: WallFriction, fast: bool) -> np.ndarray:
    """The kernel's ``tab`` argument: the run's Stribeck table, or a dummy (a copy)."""
    if _level_code(wf, fast) == LEVEL_STRIBECK_TABLE:
        return np.array(_stribeck_table_or_none(wf))
    return _NO_TABLE.copy()


@njit(**JIT_HOT)
def _dot(x, y):
    """Σ x·y with 8 partial sums: a single running sum is one FMA latency (4 cycles)
    per node; strict IEEE order forbids LLVM to split it, so it is split here
    (2 vector accumulators; the numpy twin's pairwise sum agrees to round-off)."""
    n = x.shape[0]
    m = n - n % 8
    s = np.zeros(8)
    for j in range(0, m, 8):
        for q in range(8):
            s[q] += x[j + q] * y[j + q]
    tot = ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]))
    for j in range(m, n):
        tot += x[j] * y[j]
    return tot


@njit(**JIT_HOT)
def _kernel(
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
    """Advance ``nsteps`` steps from step ``n0``; state in place (``Ua`` holds U on return).

    ``sc``: dt, mu_c, mu_s, v_s, delta, alpha, v_rop, u_hook0, wob0, k_rock,
    u_bit0, F0, omega, hook_load, c_hook, mu_rop, mu0, then the tool: fe_up,
    fe_dn (share of F_e applied to the upper / lower face: study 1, 0;
    pressure pair −1, +1), c_tool (dashpot across the spring [N·s/m], explicit
    with the half-step velocities), m_up, m_dn (tool mass on each face [kg],
    for the balance check), chk_up, chk_dn (the reading the check assumes).
    ``ic``: level, dyn, fast_dyn (1: the fast Dahl/LuGre sweep), hook_mode, tool, M,
    rec_every, win_start, win_end, check_every.
    ``acc``: [steps averaged, Σ hook load, Σ WOB, largest misfit of the tool's
    continuity conditions (:func:`_tool_balance`)].
    ``status``: [code (0 ok, 1 non-finite, 2 blow-up), step, node].
    """
    dt = sc[0]
    mu_c, mu_s, v_s, delta, alpha = sc[1], sc[2], sc[3], sc[4], sc[5]
    v_rop, u_hook0, wob0, k_rock, u_bit0 = sc[6], sc[7], sc[8], sc[9], sc[10]
    f0, omega, hook_load, c_hook, mu_rop, mu0 = sc[11], sc[12], sc[13], sc[14], sc[15], sc[16]
    fe_up, fe_dn, c_tool = sc[17], sc[18], sc[19]
    m_up, m_dn, chk_up, chk_dn = sc[20], sc[21], sc[22], sc[23]
    level, dyn, fast_dyn, hook_mode, tool, M = ic[0], ic[1], ic[2], ic[3], ic[4], ic[5]
    rec_every, win_start, win_end, check_every = ic[6], ic[7], ic[8], ic[9]
    U = Ua
    Un = Ub
    # static laws: the leading nodes without contact (b·N·ℓ = 0) skip the friction
    # (static_sweeps._free); their impulse is 0
    # (the fast Dahl/LuGre sweep: also no friction state there)
    free = 0
    if dyn == 0:
        while free < M and bn[free + 1] == 0.0:
            free += 1
    elif fast_dyn:
        while free < M and bn[free + 1] == 0.0 and fs[free + 1] == 0.0:
            free += 1
    dv[1 : free + 1] = 0.0
    win = (ib, facc, faacc, vaacc, uacc, vmin, vmax)
    odd = False
    vu0 = vd0 = spring = 0.0
    for n in range(n0, n0 + nsteps):
        t = n * dt
        fe = f0 * math.sin(omega * t)
        if hook_mode == 1:
            wob = wob0 + k_rock * (U[M + 1] - u_bit0 - v_rop * t)
            wob = wob if wob > 0.0 else 0.0
            hl = hook_load
            g[0] = g0[0] - hook_load
        else:
            wob = wob0
            hl = k[0] * (U[2] - U[1]) + g0[0] - c_hook * v_rop - mu_rop * nl[0]
        g[M] = g0[M] - wob
        if tool >= 0:
            # the excitation on the faces (study: +F_e above; pressure pair: −F_e above,
            # +F_e below) and the tool's dashpot, explicit in the half-step velocities
            vu0 = v[tool]
            vd0 = v[tool + 1]
            damp = c_tool * (vd0 - vu0)
            spring = k[tool] * (U[tool + 2] - U[tool + 1]) + damp
            g[tool] = g0[tool] + fe_up * fe + damp
            g[tool + 1] = g0[tool + 1] + fe_dn * fe - damp
        in_win = n >= win_start and n < win_end
        # dv is read on a record step (friction total, the window sums below) and after
        # the call's last step (state); on other steps the static sweeps do not store it
        # and, in the window, accumulate the window sums themselves
        keep_dv = n % rec_every == 0 or n == n0 + nsteps - 1
        fused = in_win and dyn == 0 and not keep_dv
        if dyn == 0:
            if hook_mode == 1:
                _node_static(
                    0,
                    U,
                    Un,
                    v,
                    dv,
                    k,
                    a,
                    b,
                    g,
                    bn,
                    dt,
                    _level_mu(level, abs(v[0]), mu_c, mu_s, v_s, delta, tab),
                    mu0,
                )
            if free > 0:
                if fused:
                    _free_window(free, U, Un, v, k, a, b, g, dt, win)
                else:
                    _free(free, U, Un, v, k, a, b, g, dt)
            # the law's sweep on views that start after the contact-free nodes
            Uf, Unf, vf, dvf, kf, af, bf, gf = (
                U[free:],
                Un[free:],
                v[free:],
                dv[free:],
                k[free:],
                a[free:],
                b[free:],
                g[free:],
            )
            bnf, Mf = bn[free:], M - free
            wf = (
                ib[free:], facc[free:], faacc[free:], vaacc[free:], uacc[free:], vmin[free:],
                vmax[free:],
            )  # fmt: skip
            if not (keep_dv or in_win):
                if level == LEVEL_COULOMB:
                    _bare_coulomb(Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, mu_c, mu0)
                elif level == LEVEL_STRIBECK1_FAST:
                    _bare_stribeck1_fast(
                        Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, mu_c, mu_s, v_s, mu0
                    )
                elif level == LEVEL_STRIBECK_TABLE:
                    _bare_stribeck_table(Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, tab, mu0)
                else:
                    _bare_stribeck(
                        Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, mu_c, mu_s, v_s, delta, mu0
                    )
            elif level == LEVEL_COULOMB:
                _sweep_coulomb(Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, mu_c, mu0, fused, wf)
            elif level == LEVEL_STRIBECK1_FAST:
                _sweep_stribeck1_fast(
                    Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, mu_c, mu_s, v_s, mu0, fused, wf
                )
            elif level == LEVEL_STRIBECK_TABLE:
                _sweep_stribeck_table(
                    Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, tab, mu0, fused, wf
                )
            else:
                _sweep_stribeck(
                    Mf, Uf, Unf, vf, dvf, kf, af, bf, gf, bnf, dt, mu_c, mu_s, v_s, delta, mu0,
                    fused, wf,
                )  # fmt: skip
        elif fast_dyn:
            if free > 0:
                _free(free, U, Un, v, k, a, b, g, dt)
            _sweep_dynamic_fast(
                0 if hook_mode == 1 else 1, M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt,
                level, mu_c, mu_s, v_s, delta, alpha, dyn, tab, free,
            )  # fmt: skip
        else:
            _sweep_dynamic(
                0 if hook_mode == 1 else 1, M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt,
                level, mu_c, mu_s, v_s, delta, alpha, dyn, tab,
            )  # fmt: skip
        if hook_mode == 0:
            Un[1] = u_hook0 + v_rop * (t + dt)
            v[0] = v_rop
            dv[0] = mu_rop * nl[0] * b[0]
        if tool >= 0:
            res = _tool_balance(
                U, v, k, tool, M, dt, fe, spring, vu0, vd0, m_up, m_dn, chk_up, chk_dn
            )
            if res > acc[3]:
                acc[3] = res
        if n % rec_every == 0:
            row = n // rec_every
            if row < rec.shape[0]:
                rec[row, 0] = t
                rec[row, 1] = hl
                rec[row, 2] = wob
                rec[row, 3] = U[M + 1]
                rec[row, 4] = v[M]
                rec[row, 5] = fe
                if tool >= 0:
                    rec[row, 6] = spring + fe_up * fe
                    rec[row, 7] = spring - fe_dn * fe
                    rec[row, 8] = k[tool - 1] * (U[tool + 1] - U[tool])
                    rec[row, 9] = k[tool + 1] * (U[tool + 3] - U[tool + 2])
                    rec[row, 10] = v[tool]
                rec[row, 11] = _dot(dv, ib)
                rec[row, 12] = v[0]
        if in_win:
            acc[0] += 1.0
            acc[1] += hl
            acc[2] += wob
            # a fused sweep has accumulated nodes 1..M already
            for i in range(1 if fused else M + 1):
                fi = dv[i] * ib[i]
                facc[i] += fi
                faacc[i] += abs(fi)
                uacc[i] += U[i + 1]
                vi = v[i]
                vaacc[i] += abs(vi)
                vmin[i] = _lower(vi, vmin[i])
                vmax[i] = _higher(vi, vmax[i])
        if n % check_every == 0 or n == n0 + nsteps - 1:
            for i in range(M + 1):
                vi = v[i]
                if not (abs(vi) < V_BLOWUP):
                    status[0] = 1 if vi != vi else 2
                    status[1] = n
                    status[2] = i
                    if not odd:
                        Ua[:] = Un
                    return
        U, Un = Un, U
        odd = not odd
    if odd:
        Ua[:] = U
