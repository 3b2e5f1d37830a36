"""The static-law node loops of the kernel: stick/slip of every node, one sweep per level law.

:func:`_node_static` is one node's step (see :mod:`aotsim.solver.kernels` for the
scheme and the array layout). Each level law (``LEVEL_*``,
:mod:`aotsim.solver.levels`) has a sweep with two loops, a plain one that stores
the friction impulse ``dv`` and one that accumulates the averaging window's sums
instead (``fused``, :func:`_accumulate`), and a ``_bare_*`` sweep for the steps
whose ``dv`` is not read. Sweeps start at node 1 (a constant lower bound lets
LLVM drop numba's negative-index wrap-around and vectorise); node 0 is the hook.
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from aotfit.models.fast import stribeck1_mu_fast
from aotfit.models.static import stribeck_kernel
from aotsim.solver.levels import JIT_HOT, JIT_NOALIAS
from aotsim.solver.stribeck_table import table_header, table_mu

__all__: list[str] = []


@njit(inline="always", **JIT_HOT)
def _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, store_dv=True):
    """Stick/slip update of node i (masked selects, no branches).

    Returns the friction impulse, the new velocity and the old displacement, so a
    sweep in the averaging window accumulates them from registers (:func:`_accumulate`)
    and need not store the impulse (``store_dv`` a literal: the test folds away).
    """
    uc = U[i + 1]
    force = k[i] * (U[i + 2] - uc) - k[i - 1] * (uc - U[i]) + g[i]
    vt = a[i] * v[i] + b[i] * force
    cap_k = mu * bn[i]
    cap_s = mu0 * bn[i]
    avt = abs(vt)
    slip = avt - cap_k
    slip = slip if slip > 0.0 else 0.0
    vn = math.copysign(slip, vt)  # one bit operation in SIMD (a compare + blend as a select)
    vn = vn if avt > cap_s else 0.0
    f = vt - vn
    if store_dv:
        dv[i] = f
    v[i] = vn
    Un[i + 1] = uc + dt * vn
    return f, vn, uc


def _frozen_select(builder, cmp, x, y):
    """LLVM IR of ``x if x <cmp> y else y`` (ordered compare: y if either is NaN), passed
    through ``freeze`` (which returns its operand unchanged; llvmlite's IRBuilder has no
    freeze method, hence the bare instruction)."""
    picked = builder.select(builder.fcmp_ordered(cmp, x, y), x, y)
    frozen = ir.Instruction(builder.block, picked.type, "freeze", [picked])
    builder._insert(frozen)
    return frozen


# Why the window's running min/max go through these and not through a conditional
# expression: ``m[i] = x if x < m[i] else m[i]`` stores a select of the value loaded from
# the same address, and LLVM's x86 backend turns the vectorised form into a masked store
# (``vmaskmovpd``), slow on this machine's AMD EPYC (Zen 3): a min and a max of 9 202
# nodes measured 1.0 ns/node that way, 0.35 ns with the freeze, which hides the select
# from that fold (the loop vectoriser passes it through: ``vminpd``/``vmaxpd`` and plain
# stores). The two masked stores cost the averaging window ≈ 2.5 ns/node-update.
@intrinsic
def _lower(typingctx, x, y):
    """``x if x < y else y``, bit for bit (the freeze: see above)."""

    def codegen(context, builder, signature, args):
        return _frozen_select(builder, "<", *args)

    return types.float64(types.float64, types.float64), codegen


@intrinsic
def _higher(typingctx, x, y):
    """``x if x > y else y``, bit for bit."""

    def codegen(context, builder, signature, args):
        return _frozen_select(builder, ">", *args)

    return types.float64(types.float64, types.float64), codegen


@njit(inline="always", **JIT_HOT)
def _accumulate(i, f, vn, uc, win):
    """Averaging-window sums of node i: friction, its magnitude, speed, displacement, velocity
    range.

    ``win`` = (ib, facc, faacc, vaacc, uacc, vmin, vmax). Done inside the sweep while f, vn, uc
    are in registers, and the impulse array dv is then not written (on JHW-X the
    arrays live in L2: a separate pass after the sweep, reading dv, U and v again,
    made the window steps 1.8 ns/node-update; fused 1.55).
    """
    ib, facc, faacc, vaacc, uacc, vmin, vmax = win
    fi = f * ib[i]
    facc[i] += fi
    faacc[i] += abs(fi)
    vaacc[i] += abs(vn)
    uacc[i] += uc
    vmin[i] = _lower(vn, vmin[i])  # not a conditional expression: see _lower
    vmax[i] = _higher(vn, vmax[i])


# One sweep per static level law, each with a plain loop (stores dv) and a loop
# that accumulates the averaging window instead (``fused``), so both vectorise: a
# test on the flag inside the loop would rely on LLVM unswitching it.
@njit(**JIT_HOT)
def _sweep_coulomb(M, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu0, fused, win):
    if fused:
        for i in range(1, M + 1):
            f, vn, uc = _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu0, False)
            _accumulate(i, f, vn, uc, win)
    else:
        for i in range(1, M + 1):
            _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu0)


@njit(**JIT_HOT)
def _sweep_stribeck1_fast(M, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu_s, v_s, mu0, fused, win):
    if fused:
        for i in range(1, M + 1):
            mu = stribeck1_mu_fast(abs(v[i]), mu_c, mu_s, v_s)
            f, vn, uc = _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, False)
            _accumulate(i, f, vn, uc, win)
    else:
        for i in range(1, M + 1):
            mu = stribeck1_mu_fast(abs(v[i]), mu_c, mu_s, v_s)
            _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0)


@njit(**JIT_NOALIAS)
def _sweep_stribeck_table(M, U, Un, v, dv, k, a, b, g, bn, dt, tab, mu0, fused, win):
    base, nt, sh, mask = table_header(tab)
    if fused:
        for i in range(1, M + 1):
            mu = table_mu(abs(v[i]), tab, base, nt, sh, mask)
            f, vn, uc = _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, False)
            _accumulate(i, f, vn, uc, win)
    else:
        for i in range(1, M + 1):
            mu = table_mu(abs(v[i]), tab, base, nt, sh, mask)
            _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0)


@njit(**JIT_HOT)
def _sweep_stribeck(M, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu_s, v_s, delta, mu0, fused, win):
    if fused:
        for i in range(1, M + 1):
            mu = stribeck_kernel(abs(v[i]), mu_c, mu_s, v_s, delta)
            f, vn, uc = _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, False)
            _accumulate(i, f, vn, uc, win)
    else:
        for i in range(1, M + 1):
            mu = stribeck_kernel(abs(v[i]), mu_c, mu_s, v_s, delta)
            _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0)


# ... and the steps outside the window whose dv is not read (neither a record nor a
# call's last step) run a sweep that does not store dv: a store stream less (8 bytes a
# node and its read for ownership). Separate functions, so that the loops above compile
# as before (a third loop in the same function cost the window's loop 2-8 %).
@njit(**JIT_HOT)
def _bare_coulomb(M, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu0):
    for i in range(1, M + 1):
        _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu0, False)


@njit(**JIT_HOT)
def _bare_stribeck1_fast(M, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu_s, v_s, mu0):
    for i in range(1, M + 1):
        mu = stribeck1_mu_fast(abs(v[i]), mu_c, mu_s, v_s)
        _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, False)


@njit(**JIT_NOALIAS)
def _bare_stribeck_table(M, U, Un, v, dv, k, a, b, g, bn, dt, tab, mu0):
    base, nt, sh, mask = table_header(tab)
    for i in range(1, M + 1):
        mu = table_mu(abs(v[i]), tab, base, nt, sh, mask)
        _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, False)


@njit(**JIT_HOT)
def _bare_stribeck(M, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu_s, v_s, delta, mu0):
    for i in range(1, M + 1):
        mu = stribeck_kernel(abs(v[i]), mu_c, mu_s, v_s, delta)
        _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, False)


# Nodes without wall contact (b·N·ℓ = 0: the vertical hole above the kickoff, 5 033 of
# JHW-X's 9 202 nodes) have no friction: _node_static gives v = v* there, bit for bit
# (but for the sign of a zero velocity). The kernel runs the leading run of such nodes
# through these loops, without the level law and the stick/slip selects, and starts the
# law's sweep after them (on array views, so its loop still starts at node 1).
@njit(inline="always", **JIT_HOT)
def _node_free(i, U, Un, v, k, a, b, g, dt):
    """Node i without contact: v = a·v + b·F, no friction; returns (v, old displacement)."""
    uc = U[i + 1]
    force = k[i] * (U[i + 2] - uc) - k[i - 1] * (uc - U[i]) + g[i]
    vn = a[i] * v[i] + b[i] * force
    v[i] = vn
    Un[i + 1] = uc + dt * vn
    return vn, uc


@njit(**JIT_HOT)
def _free(L, U, Un, v, k, a, b, g, dt):
    """Nodes 1..L without contact (their friction impulse dv stays 0: the kernel zeroes it)."""
    for i in range(1, L + 1):
        _node_free(i, U, Un, v, k, a, b, g, dt)


@njit(**JIT_HOT)
def _free_window(L, U, Un, v, k, a, b, g, dt, win):
    """:func:`_free` in the averaging window: displacement sums and velocity range
    (the friction sum of these nodes gains nothing)."""
    _ib, _facc, _faacc, vaacc, uacc, vmin, vmax = win
    for i in range(1, L + 1):
        vn, uc = _node_free(i, U, Un, v, k, a, b, g, dt)
        vaacc[i] += abs(vn)
        uacc[i] += uc
        vmin[i] = _lower(vn, vmin[i])
        vmax[i] = _higher(vn, vmax[i])
