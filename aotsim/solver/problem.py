"""A run's :class:`Problem`: steady initial state, stable time step, averaging window.

* :func:`steady_state` – the steady sliding state at ROP (U_tt = 0 of the
  discrete equations, integrated from the bit up): the initial condition and
  the "before" friction profile of ΔWOB;
* :func:`stability_limit` – the largest stable explicit step and what sets it
  (:mod:`aotsim.solver.stability`: the chain's highest mode);
* :func:`make_problem` – both of them, the time step and the averaging window
  for a :class:`~aotsim.solver.chain.Chain`, a wall friction and a
  :class:`Drive`;
* :func:`problem_from_case` – the same from a case file's tables and
  :class:`~aotsim.solver.options.SolverOptions`.

Everything in a :class:`Problem` is plain arrays and scalars; the kernel's
arguments are packed from it by :func:`aotsim.solver.state._arrays`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

import numpy as np

from aotsim.errors import CaseError, UnstableStepError
from aotsim.case.friction import WallFriction, from_case_friction, from_parameter_set
from aotsim.case.oscillator import EXCITATIONS
from aotsim.solver.chain import Chain, build_chain
from aotsim.solver.kernels import _level_code, _level_mu, _level_table
from aotsim.solver.options import SolverOptions
from aotsim.solver.stability import stability_limit

__all__ = [
    "Drive",
    "Steady",
    "Problem",
    "MODES",
    "steady_state",
    "stability_limit",
    "make_problem",
    "problem_from_case",
]

MODES = ("displacement", "force")


@dataclass(frozen=True)
class Drive:
    """Operating conditions: ROP, WOB, excitation, fluid flow, boundary mode.

    ``excitation`` is where F_e = F_0·sin(2πft) acts at the tool
    (:data:`aotsim.case.oscillator.EXCITATIONS`): ``"pressure_pair"`` −F_e on the
    upper face and +F_e on the lower one, ``"study"`` +F_e on the upper face.
    """

    v_rop: float
    wob: float
    force_amplitude: float = 0.0
    frequency: float = 16.0
    excitation: str = "pressure_pair"
    flow_velocity: float = 0.0
    mode: str = "displacement"
    rock_stiffness: float = 5.0e7
    hook_load: float | None = None  # force mode: held hook load [N]; None = steady value


@dataclass(frozen=True, eq=False)
class Steady:
    """Steady sliding state at ROP (U_tt = 0): the initial condition and the 'before' profile.

    ``u`` node displacements [m] (hook at 0), ``friction`` per node [N] (along −s
    positive), ``normal`` contact force per length [N/m], ``normal_node`` N·ℓ [N],
    ``tension`` per link [N], ``hookload`` [N], ``state`` Dahl force / LuGre z.
    """

    u: np.ndarray
    friction: np.ndarray
    normal: np.ndarray
    normal_node: np.ndarray
    tension: np.ndarray
    hookload: float
    state: np.ndarray
    mu: float


@dataclass(frozen=True, eq=False)
class Problem:
    """Everything one run needs, in plain arrays and scalars."""

    chain: Chain
    friction: WallFriction
    drive: Drive
    steady: Steady
    damping: np.ndarray  # total linear damping per node [N·s/m]
    sigma0_node: np.ndarray  # pre-sliding stiffness per node [N/m]
    sigma1_node: np.ndarray  # LuGre damping per node [N·s/m]
    dt: float
    dt_max: float
    limit: str
    n_steps: int
    window: tuple[int, int]  # [start, end) steps averaged
    record_every: int
    fast: bool = True
    check_every: int = 64
    contact: str = "soft_string"
    meta: dict = field(default_factory=dict)
    steady_tol: float | None = None  # None: fixed window; else run until steady
    max_settle_time: float = 200.0  # [s] cap of the steady rule
    steady_rule: str = "extrapolate"  # or "window" (steady_rule.RULES)
    update_contact: bool = True  # contact force from each block's mean tension
    index: str = "net"  # the ΔWOB reading SimResult.delta_wob reports (case [wob] index)


def _mu_at(speed: float, wf: WallFriction, fast: bool) -> float:
    """Level coefficient at a speed, with the function the kernel uses."""
    code, tab = _level_code(wf, fast), _level_table(wf, fast)
    return float(_level_mu(code, speed, wf.mu_c, wf.mu_s, wf.v_s, wf.delta, tab))


def steady_state(
    chain: Chain, wf: WallFriction, drive: Drive, contact: str = "soft_string", fast: bool = True
) -> Steady:
    """Steady sliding at ROP: the discrete U_tt = 0 solution, integrated from the bit up.

    Node balance T_right − T_left + g − c·v − f = 0 with T_right = −WOB at the
    bit; the contact force of node i uses the tension just below it (the link
    towards the bit). Friction f = mu(v_rop)·N·ℓ opposes the downward sliding
    (zero when v_rop = 0). The contact forces found here start the run (the steady
    rule then follows the mean tension, :mod:`aotsim.solver.contact`).
    """
    from aotsim.hookload.static import contact_force

    n = chain.n
    v = drive.v_rop
    mu = _mu_at(abs(v), wf, fast)
    sgn = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
    g = chain.weight + chain.damping_fluid * drive.flow_velocity
    c = chain.damping_fluid + wf.c_v_per_n * 0.0  # c_v part added below once N is known
    tension = np.zeros(n - 1)
    normal = np.zeros(n)
    fric = np.zeros(n)
    t_right = -drive.wob
    hook = 0.0
    for i in range(n - 1, -1, -1):
        nrm = float(
            contact_force(
                t_right, chain.q[i], chain.inc[i], chain.dinc_ds[i], chain.dazi_ds[i], contact
            )
        )
        normal[i] = nrm
        nl = nrm * chain.length[i]
        fric[i] = sgn * mu * nl
        ci = c[i] + wf.c_v_per_n * nl
        t_left = t_right + g[i] - ci * v - fric[i]
        if i > 0:
            tension[i - 1] = t_left
        else:
            hook = t_left
        t_right = t_left
    u = np.zeros(n)
    u[1:] = np.cumsum(tension / chain.k_right[:-1])
    nnode = normal * chain.length
    if wf.dynamics_id == 1:
        state = fric.copy()
    elif wf.dynamics_id == 2:
        s0 = wf.sigma0_per_n * nnode
        state = np.where(s0 > 0, fric / np.where(s0 > 0, s0, 1.0), 0.0)
    else:
        state = np.zeros(n)
    return Steady(
        u=u,
        friction=fric,
        normal=normal,
        normal_node=nnode,
        tension=tension,
        hookload=hook,
        state=state,
        mu=mu,
    )


def make_problem(
    chain: Chain,
    wf: WallFriction,
    drive: Drive,
    *,
    dt: float | None = None,
    cfl_safety: float = 0.9,
    settle_time: float = 5.0,
    averaging_cycles: int = 10,
    simulate_time: float | None = None,
    contact: str = "soft_string",
    records_per_period: int = 32,
    fast: bool = True,
    check_every: int = 64,
    meta: dict | None = None,
    steady_tol: float | None = None,
    max_settle_time: float = 200.0,
    update_contact: bool = True,
    steady_rule: str = "extrapolate",
    index: str = "net",
) -> Problem:
    """Steady state, stability check, time step and averaging window for a chain.

    The time step: ``dt`` if given (above the limit → :class:`UnstableStepError`),
    else ``cfl_safety`` × limit rounded down so one excitation period is a
    whole number of steps P. Averaging window: from the first period boundary
    at or after ``settle_time``, ``averaging_cycles`` periods (P steps each);
    with a given ``dt`` P = round(1/(f·dt)). With ``steady_tol`` the window
    is moved later until the run is steady (:func:`aotsim.solver.simulate`); ``window`` and
    ``n_steps`` are then the earliest ones.
    """
    if steady_tol is not None and not steady_tol > 0:
        raise CaseError(f"steady_tol must be > 0 or None, got {steady_tol!r}", key="steady_tol")
    if steady_rule not in ("extrapolate", "window"):
        raise CaseError(
            f"steady_rule must be 'extrapolate' or 'window', got {steady_rule!r}",
            key="steady_rule",
        )
    if drive.mode not in MODES:
        raise CaseError(f"mode must be one of {MODES}, got {drive.mode!r}", key="mode")
    if drive.excitation not in EXCITATIONS:
        raise CaseError(
            f"excitation must be one of {', '.join(EXCITATIONS)}, got {drive.excitation!r}",
            key="oscillator.excitation",
        )
    steady = steady_state(chain, wf, drive, contact, fast)
    dt_max, limit = stability_limit(chain, wf, steady.normal_node, drive)
    period = 1.0 / drive.frequency
    if dt is not None:
        if not dt > 0:
            raise CaseError(f"dt must be > 0, got {dt!r}", key="numerics.dt")
        if dt > dt_max:
            raise UnstableStepError(
                f"numerics.dt = {dt:.6g} s is above the stability limit {dt_max:.6g} s of the "
                f"explicit scheme, set by the {limit}; remove dt to get a stable default "
                f"({cfl_safety:g} of the limit)",
                dt=dt,
                dt_max=dt_max,
            )
        per = max(1, int(round(period / dt)))
    else:
        if not 0 < cfl_safety <= 1:
            raise CaseError(
                f"cfl_safety must be in (0, 1], got {cfl_safety!r}", key="numerics.cfl_safety"
            )
        per = int(math.ceil(period / (cfl_safety * dt_max) - 1e-9))
        dt = period / per
    start = int(math.ceil(settle_time / period - 1e-9)) * per
    end = start + int(averaging_cycles) * per
    n_steps = end
    if simulate_time is not None:
        n_steps = max(end, int(math.ceil(simulate_time / dt - 1e-9)))
    rec_every = max(1, per // max(1, records_per_period))
    nl = steady.normal_node
    damping = chain.damping_fluid + wf.c_v_per_n * nl
    return Problem(
        chain=chain,
        friction=wf,
        drive=drive,
        steady=steady,
        damping=damping,
        sigma0_node=wf.sigma0_per_n * nl,
        sigma1_node=wf.sigma1_per_n * nl,
        dt=dt,
        dt_max=dt_max,
        limit=limit,
        n_steps=n_steps,
        window=(start, end),
        record_every=rec_every,
        fast=fast,
        check_every=check_every,
        contact=contact,
        meta=dict(meta or {}),
        steady_tol=steady_tol,
        max_settle_time=max(float(max_settle_time), start * dt),
        update_contact=update_contact,
        steady_rule=steady_rule,
        index=index,
    )


# --------------------------------------------------------------------------- from a case
def _numerics(case: Any, opts: SolverOptions) -> dict[str, Any]:
    num = case.numerics
    out = {}
    for k in ("ds", "dt", "cfl_safety", "settle_time", "averaging_cycles", "simulate_time"):
        val = getattr(opts, k)
        out[k] = val if val is not None else getattr(num, k, None)
    return out


def _drive_from_case(case: Any, opts: SolverOptions) -> Drive:
    op, osc, fl = case.operation, case.oscillator, case.fluid
    return Drive(
        v_rop=op.rop,
        wob=op.wob,
        force_amplitude=osc.force_amplitude,
        frequency=osc.frequency,
        excitation=osc.excitation,
        flow_velocity=fl.flow_velocity,
        mode=opts.mode,
        rock_stiffness=opts.rock_stiffness,
    )


def problem_from_case(
    case: Any,
    params: Mapping[str, Any] | WallFriction | None = None,
    options: SolverOptions | None = None,
    **kw: Any,
) -> Problem:
    """Build the :class:`Problem` of a case (see :func:`aotsim.solver.run` for the arguments)."""
    opts = replace(options or SolverOptions(), **kw)
    if isinstance(params, WallFriction):
        wf = params
    elif params is None:
        wf = from_case_friction(case.friction)
    else:
        wf = from_parameter_set(params)
    num = _numerics(case, opts)
    contact = opts.contact or getattr(case.friction, "contact", "soft_string")
    osc = case.oscillator
    try:
        chain = build_chain(
            case.well,
            case.string,
            case.fluid,
            num["ds"],
            tool_distance=osc.distance_from_bit,
            tool_stiffness=osc.stiffness,
            tool_mass=osc.tool_mass,
            tool_damping=osc.damping,
        )
    except ValueError as exc:
        raise CaseError(str(exc), key="oscillator.distance_from_bit", file=case.path) from None
    return make_problem(
        chain,
        wf,
        _drive_from_case(case, opts),
        dt=num["dt"],
        cfl_safety=num["cfl_safety"],
        settle_time=num["settle_time"],
        averaging_cycles=num["averaging_cycles"],
        simulate_time=num["simulate_time"],
        contact=contact,
        records_per_period=opts.records_per_period,
        fast=opts.fast,
        check_every=opts.check_every,
        meta={"case": case.name},
        steady_tol=(
            getattr(case.numerics, "steady_tol", 0.01)
            if opts.steady_tol == "case"
            else opts.steady_tol
        ),
        max_settle_time=(
            getattr(case.numerics, "max_settle_time", 200.0)
            if opts.max_settle_time is None
            else opts.max_settle_time
        ),
        update_contact=opts.update_contact,
        steady_rule=opts.steady_rule,
        index=getattr(case, "wob_index", "net"),
    )
