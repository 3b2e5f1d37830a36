"""The mutable arrays of a run, packed from a :class:`~aotsim.solver.problem.Problem`.

:func:`_arrays` lays a problem out in the arguments of
:func:`aotsim.solver.kernels._kernel` and its numpy twin (the layout is
described in :mod:`aotsim.solver.kernels`): the constant per-node arrays, the
scalar and integer parameter vectors ``sc``/``ic``, and a :class:`_State`
holding what the steps advance in place (displacements, velocities, friction
states, records and the averaging-window sums).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aotsim.case.oscillator import excitation_shares
from aotsim.solver.kernels import _level_code, _level_table
from aotsim.solver.problem import Problem
from aotsim.solver.wob import RECORD_FIELDS

__all__: list[str] = []

_NREC = len(RECORD_FIELDS)


@dataclass
class _State:
    """Mutable arrays of a run (advanced in chunks)."""

    U: np.ndarray
    Ub: np.ndarray
    v: np.ndarray
    fs: np.ndarray
    dv: np.ndarray
    g: np.ndarray
    rec: np.ndarray
    facc: np.ndarray
    faacc: np.ndarray
    vaacc: np.ndarray
    uacc: np.ndarray
    vmin: np.ndarray
    vmax: np.ndarray
    acc: np.ndarray
    status: np.ndarray
    window: tuple[int, int] = (0, 0)
    n_steps: int = 0
    steady: dict = field(default_factory=dict)


def _arrays(pb: Problem) -> tuple[tuple, np.ndarray, np.ndarray, _State]:
    ch, wf, dr, st = pb.chain, pb.friction, pb.drive, pb.steady
    n = ch.n
    dt = pb.dt
    beta = pb.damping * dt / (2.0 * ch.mass)
    a = (1.0 - beta) / (1.0 + beta)
    b = dt / (ch.mass * (1.0 + beta))
    ib = 1.0 / b
    g0 = ch.weight + ch.damping_fluid * dr.flow_velocity
    nl = st.normal_node
    consts = (
        ch.k_right.copy(),
        a,
        b,
        ib,
        g0,
        nl,
        b * nl,
        pb.sigma0_node,
        pb.sigma1_node,
        _level_table(wf, pb.fast),
    )
    mu0 = wf.static_coefficient
    hook_mode = 1 if dr.mode == "force" else 0
    fe_up, fe_dn = excitation_shares(dr.excitation)
    sc = np.array(
        [
            dt,
            wf.mu_c,
            wf.mu_s,
            wf.v_s,
            wf.delta,
            wf.alpha,
            dr.v_rop,
            st.u[0],
            dr.wob,
            dr.rock_stiffness,
            st.u[-1],
            dr.force_amplitude,
            2.0 * math.pi * dr.frequency,
            st.hookload if dr.hook_load is None else dr.hook_load,
            pb.damping[0],
            st.mu,
            mu0,
            fe_up,
            fe_dn,
            ch.tool_damping,
            ch.tool_mass[0],
            ch.tool_mass[1],
            fe_up,  # the balance check assumes the reading that is applied
            fe_dn,
        ]
    )
    ic = np.array(
        [
            _level_code(wf, pb.fast),
            wf.dynamics_id,
            1 if pb.fast else 0,  # the fast Dahl/LuGre sweep (aotsim.solver.dynamic_sweeps)
            hook_mode,
            ch.tool,
            n - 1,
            pb.record_every,
            pb.window[0],
            pb.window[1],
            pb.check_every,
        ],
        dtype=np.int64,
    )
    U = np.zeros(n + 2)
    U[1 : n + 1] = st.u
    nmax = pb.n_steps
    if pb.steady_tol is not None:
        per = min(pb.window[1] - pb.window[0], pb.n_steps)
        nmax = max(nmax, int(math.ceil(pb.max_settle_time / dt - 1e-9)) + 2 * per)
    nrec = (nmax - 1) // pb.record_every + 1
    rec = np.full((nrec, _NREC), np.nan)
    state = _State(
        U=U,
        Ub=U.copy(),
        v=np.full(n, dr.v_rop),
        fs=st.state.copy(),
        dv=st.friction * b,
        g=g0.copy(),
        rec=rec,
        facc=np.zeros(n),
        faacc=np.zeros(n),
        vaacc=np.zeros(n),
        uacc=np.zeros(n),
        vmin=np.full(n, np.inf),
        vmax=np.full(n, -np.inf),
        acc=np.zeros(4),
        status=np.zeros(3, dtype=np.int64),
        window=pb.window,
        n_steps=pb.n_steps,
    )
    return consts, sc, ic, state
