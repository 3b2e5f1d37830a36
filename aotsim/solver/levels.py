"""The kinetic level laws μ(|v|) the kernels run, by code (``LEVEL_*``).

``LEVEL_COULOMB`` μ_c; ``LEVEL_STRIBECK1_FAST`` Stribeck δ = 1 by one fast exp
(:func:`aotfit.models.fast.stribeck1_mu_fast`); ``LEVEL_STRIBECK_TABLE`` any
other δ from the run's table (:mod:`aotsim.solver.stribeck_table`);
``LEVEL_STRIBECK`` the libm form (``fast=False``, or no table meets its bound).
:func:`_level_mu` is one node's level (a branch on the code: the hook node,
the exact dynamic sweep, the steady state); :func:`_mu_into` writes the level
of nodes 1..M into an array with one vectorised loop per law (the fast
dynamic sweeps, :mod:`aotsim.solver.dynamic_sweeps`). Which code a run gets:
:func:`aotsim.solver.kernels._level_code`.
"""

from __future__ import annotations

from numba import njit
from numba.core.compiler import Compiler

from aotfit.models.fast import stribeck1_mu_fast
from aotfit.models.static import stribeck_kernel
from aotsim.solver.stribeck_table import table_header, table_mu

__all__ = [
    "LEVEL_COULOMB",
    "LEVEL_STRIBECK1_FAST",
    "LEVEL_STRIBECK_TABLE",
    "LEVEL_STRIBECK",
]

LEVEL_COULOMB, LEVEL_STRIBECK1_FAST, LEVEL_STRIBECK_TABLE, LEVEL_STRIBECK = range(4)
JIT = dict(cache=True, nogil=True, error_model="numpy")
JIT_HOT = dict(JIT, fastmath={"contract"})


class _NoAliasCompiler(Compiler):
    """numba's pipeline with every array argument's data pointer marked ``noalias``."""

    def define_pipelines(self):
        self.state.flags.noalias = True
        return super().define_pipelines()


#: for node loops that gather from a table (the Stribeck table): without ``noalias``
#: LLVM cannot rule out that the loop's stores change the table, finds no runtime
#: check for a gather, and leaves the loop scalar (4.5 ns/node-update instead of
#: 1.3). The promise holds: the kernel's arrays are distinct (state._arrays).
JIT_NOALIAS = dict(JIT_HOT, pipeline_class=_NoAliasCompiler)


@njit(**JIT_HOT)
def _level_mu(level, speed, mu_c, mu_s, v_s, delta, tab):
    if level == LEVEL_COULOMB:
        return mu_c
    if level == LEVEL_STRIBECK1_FAST:
        return stribeck1_mu_fast(speed, mu_c, mu_s, v_s)
    if level == LEVEL_STRIBECK_TABLE:
        base, nt, sh, mask = table_header(tab)
        return table_mu(speed, tab, base, nt, sh, mask)
    return stribeck_kernel(speed, mu_c, mu_s, v_s, delta)


@njit(**JIT_NOALIAS)
def _mu_into(M, v, out, level, mu_c, mu_s, v_s, delta, tab):
    """out[i] = μ(|v[i]|) for nodes 1..M, one loop per level law."""
    if level == LEVEL_COULOMB:
        for i in range(1, M + 1):
            out[i] = mu_c
    elif level == LEVEL_STRIBECK1_FAST:
        for i in range(1, M + 1):
            out[i] = stribeck1_mu_fast(abs(v[i]), mu_c, mu_s, v_s)
    elif level == LEVEL_STRIBECK_TABLE:
        base, nt, sh, mask = table_header(tab)
        for i in range(1, M + 1):
            out[i] = table_mu(abs(v[i]), tab, base, nt, sh, mask)
    else:
        for i in range(1, M + 1):
            out[i] = stribeck_kernel(abs(v[i]), mu_c, mu_s, v_s, delta)
