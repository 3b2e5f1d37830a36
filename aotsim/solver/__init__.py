"""Explicit finite-difference solver for the axial motion of a drill string.

Equation (arc length s from the hook, U the axial displacement along +s)::

    ρA·U_tt = (EA·U_s)_s + q·cos θ − π·D_o·C·(U_t − v_0) − F_f(U_t, N)

Discretisation (see ``docs/solver.md`` for the whole derivation): lumped-mass
nodes, the oscillator node split into two faces joined by the tool spring;
central differences in time (leapfrog: U at whole steps, velocities at half
steps), the linear damping (fluid + viscous friction term) centred, i.e.
implicit in the half-step velocity, so it costs no stability; static friction
laws by a stick/slip update; Dahl/LuGre with one state per node
(:func:`aotfit.models.dynamic.dahl_step` / ``lugre_step``, exact over the
step's slip).

Where things live (each module imports only the ones above it):

=================  ==========================================================
``options.py``     :class:`SolverOptions`: numerics, mode, backend of a run
``chain.py``       :class:`Chain`: the string discretised into lumped nodes
                   (:func:`build_chain`, :func:`straight_chain`)
``kernels.py``     the numba kernels: how the wall friction of one node is
                   stepped (stick/slip, Dahl, LuGre) and the time loop
``numpy_twin.py``  the same scheme in numpy (``backend="numpy"``)
``problem.py``     :class:`Problem`: steady initial state, stability limit,
                   time step and window (:func:`make_problem`,
                   :func:`problem_from_case`)
``state.py``       a problem packed into the kernel's arrays (``_arrays``)
``steady_rule.py`` where the averaging window goes (steady rule or fixed)
``frontend.py``    :func:`simulate` a problem, :func:`run` a case
=================  ==========================================================

The result (:class:`aotsim.solver.wob.SimResult`, the names of the recorded signals
:data:`RECORD_FIELDS`) is built by :func:`aotsim.solver.wob.build_result`; the solver
imports :mod:`aotsim.solver.wob`, never the other way round.
"""

from __future__ import annotations

# kept importable as aotsim.solver.replace (tests and scripts use it on problems)
from dataclasses import replace  # noqa: F401

from aotsim.solver import _stale_cache  # noqa: F401  (first: before any kernel loads)

from aotsim.solver.chain import Chain, build_chain, straight_chain
from aotsim.solver.frontend import run, simulate
from aotsim.solver.kernels import V_BLOWUP, _kernel  # noqa: F401
from aotsim.solver.numpy_twin import _numpy_steps  # noqa: F401
from aotsim.solver.options import SolverOptions
from aotsim.solver.problem import (  # noqa: F401  (MODES: public, not in __all__)
    MODES,
    Drive,
    Problem,
    Steady,
    make_problem,
    problem_from_case,
    stability_limit,
    steady_state,
)
from aotsim.solver.state import _arrays, _State  # noqa: F401
from aotsim.solver.steady_rule import CREEP_TOL  # noqa: F401
from aotsim.solver.wob import RECORD_FIELDS

__all__ = [
    "SolverOptions",
    "Chain",
    "Drive",
    "Steady",
    "Problem",
    "build_chain",
    "straight_chain",
    "problem_from_case",
    "steady_state",
    "stability_limit",
    "make_problem",
    "simulate",
    "run",
    "RECORD_FIELDS",
    "V_BLOWUP",
]
