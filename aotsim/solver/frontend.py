"""Front end: :func:`run` a case, :func:`simulate` a problem.

``run(case, params, options)`` builds the problem
(:func:`~aotsim.solver.problem.problem_from_case`), simulates it and
post-processes the result (:func:`aotsim.solver.wob.build_result`).
``simulate(problem, backend)`` packs the problem's arrays
(:mod:`aotsim.solver.state`), steps them in chunks with the numba kernel
(:mod:`aotsim.solver.kernels`) or its numpy twin
(:mod:`aotsim.solver.numpy_twin`), checks every chunk for a blow-up, and lets
the averaging rule (:mod:`aotsim.solver.steady_rule`) decide how far to run.
"""

from __future__ import annotations

import time as _time
from dataclasses import replace
from typing import Any, Callable, Mapping

import numpy as np

from aotsim.errors import SimulationError
from aotsim.case.friction import WallFriction
from aotsim.solver.contact import contact_updater
from aotsim.solver.kernels import V_BLOWUP, _kernel
from aotsim.solver.numpy_twin import _numpy_steps
from aotsim.solver.options import SolverOptions
from aotsim.solver.problem import Problem, problem_from_case
from aotsim.solver.state import _arrays, _State
from aotsim.solver.steady_rule import fixed_window, steady_window
from aotsim.solver.wob import SimResult, build_result

__all__ = ["simulate", "run"]


def simulate(
    pb: Problem,
    backend: str = "numba",
    progress: Callable[[int], None] | None = None,
    chunk: int = 2000,
    u0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    observer: Callable[[Any], None] | None = None,
) -> tuple[_State, float]:
    """Run the problem; returns the final state arrays and the wall-clock time [s].

    ``u0``/``v0`` replace the steady initial displacements / velocities (for
    verification runs); ``observer(state)`` is called after every chunk of
    ``chunk`` steps (``state.U[1:-1]`` displacements, ``state.v`` velocities).

    Averaging rule (:mod:`aotsim.solver.steady_rule`): with ``pb.steady_tol``
    set, after ``settle_time`` the run goes on in blocks of
    ``averaging_cycles`` periods until the bit no longer creeps ahead of ROP and
    the estimated remaining drift of ΔWOB is below ``steady_tol`` × ΔWOB; that
    span is the averaging window. At ``max_settle_time`` it stops anyway and
    ``state.steady["settled"]`` is False. ``pb.steady_tol`` None: the fixed
    window ``pb.window``.

    Raises
    ------
    SimulationError
        On a non-finite or exploding node velocity (step and node named).
    """
    if backend not in ("numba", "numpy"):
        raise ValueError(f"backend must be 'numba' or 'numpy', got {backend!r}")
    consts, sc, ic, s = _arrays(pb)
    if u0 is not None:
        s.U[1 : pb.chain.n + 1] = u0
        s.Ub[:] = s.U
    if v0 is not None:
        s.v[:] = v0
    step = _kernel if backend == "numba" else _numpy_steps
    t0 = _time.perf_counter()
    pos = [0]

    def advance(to: int) -> None:
        while pos[0] < to:
            k = min(chunk, to - pos[0])
            step(
                s.U,
                s.Ub,
                s.v,
                s.fs,
                s.dv,
                s.g,
                *consts,
                sc,
                ic,
                pos[0],
                k,
                s.rec,
                s.facc,
                s.faacc,
                s.vaacc,
                s.uacc,
                s.vmin,
                s.vmax,
                s.acc,
                s.status,
            )
            if s.status[0] != 0:
                what = (
                    "non-finite (NaN) velocity"
                    if s.status[0] == 1
                    else (f"node speed above {V_BLOWUP:g} m/s (blow-up)")
                )
                raise SimulationError(
                    f"{what}; check dt, the friction parameters and the loads",
                    step=int(s.status[1]),
                    node=int(s.status[2]),
                    time=float(s.status[1]) * pb.dt,
                )
            pos[0] += k
            if observer is not None:
                observer(s)
            if progress is not None:
                progress(k)

    if pb.steady_tol is None:
        fixed_window(pb, s, advance)
    else:
        steady_window(pb, s, ic, advance, contact_updater(pb, consts))
    return s, _time.perf_counter() - t0


def run(
    case: Any,
    params: Mapping[str, Any] | WallFriction | None = None,
    options: SolverOptions | None = None,
    *,
    progress: Callable[[int], None] | None = None,
    **kw: Any,
) -> SimResult:
    """Simulate a case and return a :class:`~aotsim.solver.wob.SimResult`.

    Parameters
    ----------
    case : aotsim.case.Case
    params : mapping or WallFriction, optional
        An aotfit parameter set ``{"model": ..., "params": {...}, ...}`` (lab
        values, carried to the wall by :mod:`aotsim.case.friction`), or a ready
        :class:`WallFriction`; default the case's ``[friction]`` table.
    options : SolverOptions, optional
        Overrides of the case's numerics and the run mode; keyword arguments
        override single fields (``run(case, mode="force")``).
    progress : callable, optional
        Called with the number of steps done after each chunk.
    """
    pb = problem_from_case(case, params, options, **kw)
    backend = replace(options or SolverOptions(), **kw).backend
    state, elapsed = simulate(pb, backend, progress)
    return build_result(pb, state, elapsed)
