"""Where the averaging window goes: the steady rule (default) or the fixed window.

Fixed window (``Problem.steady_tol`` None): ``averaging_cycles`` whole periods
from the first period boundary at or after ``settle_time``
(:func:`fixed_window`); verification problems use it.

Steady rule (:func:`steady_window`, ``steady_tol`` set): after ``settle_time``
the run goes on in blocks of ``averaging_cycles`` periods. Friction relief
makes the lower string creep ahead of the hook until the string has stretched
to the new mean tension; while it creeps, its mean sliding speed differs from
ROP and ΔWOB is not yet the steady one. The window is the last span of whole
blocks covering two round trips of a wave (4 × the slowest transit hook →
bit); per block the rule records the span's ΔWOB_k and the bit's creep r_k =
(mean bit velocity − ROP)/ROP (zero when steady). Two ways to stop:

* the plain test (:func:`plain_settled`): |r_k| ≤ :data:`CREEP_TOL`, the
  secant drift (ΔWOB_k − ΔWOB_j)·r_k/(r_j − r_k) against the span at half the
  elapsed time j within steady_tol·max(|ΔWOB_k|, 1e-3·friction total), and
  ΔWOB moved by no more than that over the last span (without this the secant
  reads a creep crossing zero, 1–2 s into the relief, as steady: JHW-X WBM
  fits stopped at 11–12 s up to 7 % high);
* the creep estimate (``steady_rule="extrapolate"``, the default;
  :func:`creep_estimate`): the window means after the start transient are
  fitted with c + a·exp(−t/τ) and the run stops once that estimate is
  trustworthy (fit residual, agreement of successive estimates, creep within
  :data:`EXTRA_CREEP_MAX`, see :func:`steady_window`); the window's sums are
  extrapolated along the fitted exponential. On JHW-X this ends 9 of the 13
  bundled runs at 15–19.4 s instead of 25–40 s.

At ``max_settle_time`` it stops anyway and ``state.steady["settled"]`` is
False. ``steady_rule="window"`` uses the plain test only (reference runs).

Both take the run's :class:`~aotsim.solver.state._State` and an
``advance(to)`` callable that steps it to step ``to`` (made by
:func:`aotsim.solver.simulate`), and leave the window sums, ``window``,
``n_steps`` and ``steady`` (settled, creep, drift, history) in the state.
Details and the physics check: ``docs/solver.md``, ``docs/validation.md``.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from aotsim.solver.problem import Problem
from aotsim.solver.state import _State

__all__ = [
    "CREEP_TOL",
    "RULES",
    "creep_fit",
    "creep_estimate",
    "plain_settled",
    "fixed_window",
    "steady_window",
]

#: steady rule: largest creep of the bit over the window, relative to ROP
CREEP_TOL = 0.1
#: the steady rules: "extrapolate" (the creep mode's end estimated, then the
#: plain test as a fall-back) and "window" (the plain test only: the reference)
RULES = ("extrapolate", "window")
#: creep fit: window means of the first FIT_SKIP spans after the first window are
#: left out (the start transient: the bit overshoots and the creep changes sign)
FIT_SKIP = 0.5
#: ... and an estimate needs FIT_MIN spans of window means
FIT_MIN = 1.0
#: the fitted time constant at most TAU_MAX × the stretch fitted (else it is a trend)
TAU_MAX = 2.0
#: two estimates AGREE_LAG blocks apart must agree to steady_tol × AGREE
AGREE = 0.5
AGREE_LAG = 2
#: the extrapolation may move ΔWOB by at most this fraction
STEP_MAX = 0.05
#: ... and the fit's rms residual must be below RMS_MAX × steady_tol × ΔWOB: window
#: means that are not one exponential (JHW-X, S135/WBM/sandstone: a plateau of the
#: creep, rms 0.16–0.3 % against ≤ 0.03 % for the others) are not extrapolated
RMS_MAX = 0.1
#: ... and the bit's creep within EXTRA_CREEP_MAX of ROP: further out the window means
#: of the high-friction fits are not yet one exponential (JHW-X WBM shale fits: the
#: estimate is 1.1–1.3 % high at |r| = 0.45–0.5, within 0.7 % once |r| ≤ 0.4)
EXTRA_CREEP_MAX = 0.4


def creep_fit(t: np.ndarray, d: np.ndarray) -> tuple[float, float, float, float]:
    """Least-squares d ≈ c + a·exp(−(t − t_last)/τ); returns (c, a, τ, rms residual).

    τ from a grid (variable projection: for each τ, c and a are linear), from
    1/50 to 4 × the stretch t_last − t_first, geometric.
    """
    t = np.asarray(t, float)
    d = np.asarray(d, float)
    length = float(t[-1] - t[0])
    taus = np.geomspace(length / 50.0, 4.0 * length, 200)
    e = np.exp(-(t[None, :] - t[-1]) / taus[:, None])  # (taus, points)
    n = t.size
    se, see = e.sum(1), (e * e).sum(1)
    sd, sed = d.sum(), e @ d
    det = n * see - se * se
    det = np.where(det > 0, det, np.inf)
    a = (n * sed - se * sd) / det
    c = (sd - a * se) / n
    res = ((d[None, :] - c[:, None] - a[:, None] * e) ** 2).sum(1)
    i = int(np.argmin(res))
    return float(c[i]), float(a[i]), float(taus[i]), math.sqrt(max(float(res[i]), 0.0) / n)


def creep_estimate(hist: Sequence[tuple], nspan: int, block_t: float) -> dict | None:
    """The steady ΔWOB estimated from the creep of the window means, or None.

    ``hist`` holds (t_end, ΔWOB, creep) per window of ``nspan`` blocks of
    ``block_t`` seconds, one per block. The window means after the start
    transient (:data:`FIT_SKIP`) are fitted with an exponential
    (:func:`creep_fit`); with q = exp(−span/τ) the creep still to come from the
    last window k is w·(ΔWOB_k − ΔWOB_j), w = q/(1 − q), j the window one span
    before k (so every per-node sum of the window extrapolates the same way).
    Returns {"value", "tau", "weight", "fitted" (the fit's c), "rms" (its
    residual)} or None while the stretch is
    shorter than :data:`FIT_MIN` spans or τ is not below :data:`TAU_MAX` × it.
    """
    k = len(hist) - 1
    skip = int(round(FIT_SKIP * nspan))
    first = skip
    if k - nspan < 0 or (k - first) < FIT_MIN * nspan:
        return None
    t = np.array([h[0] for h in hist[first:]])
    d = np.array([h[1] for h in hist[first:]])
    c, a, tau, rms = creep_fit(t, d)
    if not tau <= TAU_MAX * (t[-1] - t[0]):
        return None
    q = math.exp(-nspan * block_t / tau)
    w = q / (1.0 - q)
    dk, dj = hist[k][1], hist[k - nspan][1]
    return {"value": dk + w * (dk - dj), "tau": tau, "weight": w, "fitted": c, "rms": rms}


def plain_settled(hist: Sequence[tuple], nspan: int, tol: float) -> tuple[bool, float]:
    """The plain test on the last window: (steady?, drift estimate).

    Steady: the bit's creep |r_k| ≤ :data:`CREEP_TOL`, the secant drift
    (ΔWOB_k − ΔWOB_j)·r_k/(r_j − r_k) against the window at half the elapsed
    time j within ``tol`` (absolute, N), and ΔWOB changed by at most ``tol``
    over the last span (the secant alone reads a creep crossing zero as steady).
    """
    t_k, dwob, creep = hist[-1]
    t_half = 0.5 * t_k
    j = min(range(len(hist)), key=lambda i: abs(hist[i][0] - t_half))
    _, dj, rj = hist[j]
    if j == len(hist) - 1:
        drift = math.inf
    elif rj != creep:
        drift = (dwob - dj) * creep / (rj - creep)
    else:
        drift = 0.0 if creep == 0.0 else math.inf
    moved = abs(dwob - hist[-1 - nspan][1]) if len(hist) > nspan else math.inf
    ok = abs(creep) <= CREEP_TOL and abs(drift) <= tol and moved <= tol
    return ok, drift


def _v_ref(pb: Problem) -> float:
    """Speed the creep is relative to: |ROP|, or 1 mm/s at ROP 0."""
    dr = pb.drive
    return abs(dr.v_rop) if dr.v_rop != 0 else 1e-3


def fixed_window(pb: Problem, s: _State, advance: Callable[[int], None]) -> None:
    """Run through ``pb.window`` to ``pb.n_steps``; the creep over the window is reported."""
    n = pb.chain.n
    dr = pb.drive
    v_ref = _v_ref(pb)
    start, end = pb.window
    advance(start)
    u_bit0 = s.U[n]
    advance(end)
    creep = ((s.U[n] - u_bit0) / ((end - start) * pb.dt) - dr.v_rop) / v_ref
    advance(pb.n_steps)
    s.steady = {"settled": None, "creep": creep, "drift": math.nan, "history": ()}


def steady_window(
    pb: Problem,
    s: _State,
    ic: np.ndarray,
    advance: Callable[[int], None],
    on_block: Callable[[_State], None] | None = None,
) -> None:
    """Run block by block until the window is steady (or ``pb.max_settle_time``).

    ``ic`` is the kernel's integer parameter vector; its window bounds
    (``ic[7]``, ``ic[8]``) are moved to each block before it is run.
    ``on_block(state)`` is called after each block with that block's sums in
    the state (the contact-force update, :mod:`aotsim.solver.contact`).

    ``pb.steady_rule`` "extrapolate": after each block the plain test
    (:func:`plain_settled`), then the creep estimate (:func:`creep_estimate`):
    it stops the run when it moves ΔWOB by at most :data:`STEP_MAX`, agrees
    with the estimate :data:`AGREE_LAG` blocks before to ``steady_tol`` ×
    :data:`AGREE`, the fit's rms residual is below ``steady_tol`` ×
    :data:`RMS_MAX` and the bit's creep is within :data:`EXTRA_CREEP_MAX` (else
    the window rule goes on); the window's sums are then extrapolated by the same weight
    (S_k + w·(S_k − S_j) for the friction, displacement, hook-load and WOB sums;
    the velocity range is the last window's). "window": the plain test only.
    """
    n = pb.chain.n
    dr = pb.drive
    v_ref = _v_ref(pb)
    start, end = pb.window
    block = end - start
    f_pre = pb.steady.friction
    scale_min = 1e-3 * float(np.abs(f_pre).sum())
    nmax = max(end, int(math.ceil(pb.max_settle_time / pb.dt - 1e-9)) + block)
    ch = pb.chain
    # slowest transit hook -> bit (tool spring skipped); the window spans two round trips
    lin = 0.5 * (ch.mass[1:] + ch.mass[:-1]) / ch.ds
    kk = ch.k_right[:-1]
    link = np.ones(kk.size, bool)
    if ch.tool >= 0:
        link[ch.tool] = False
    transit = float(np.sum(ch.ds * np.sqrt(lin[link] / (kk[link] * ch.ds))))
    nspan = max(1, int(math.ceil(4.0 * transit / (block * pb.dt) - 1e-9)))
    extrapolate = getattr(pb, "steady_rule", "extrapolate") == "extrapolate"
    advance(start)
    # per block: (t_end, u_bit_start, facc, uacc, vmin, vmax, acc, faacc, vaacc)
    blocks: list[tuple] = []
    hist: list[tuple[float, float, float]] = []  # per window: (t_end, ΔWOB, creep)
    estimates: dict[int, dict] = {}
    settled, drift, chosen = False, math.inf, None
    while True:
        ic[7], ic[8] = start, start + block
        s.facc[:] = 0.0
        s.faacc[:] = 0.0
        s.vaacc[:] = 0.0
        s.uacc[:] = 0.0
        s.vmin[:] = np.inf
        s.vmax[:] = -np.inf
        s.acc[:3] = 0.0
        u_bit0 = s.U[n]
        advance(start + block)
        blocks.append(
            (
                (start + block) * pb.dt,
                u_bit0,
                s.facc.copy(),
                s.uacc.copy(),
                s.vmin.copy(),
                s.vmax.copy(),
                s.acc[:3].copy(),
                s.faacc.copy(),
                s.vaacc.copy(),
            )
        )
        if on_block is not None:
            on_block(s)
        if len(blocks) > 2 * nspan:
            blocks.pop(0)
        if len(blocks) >= nspan:
            win = blocks[-nspan:]
            span_t = nspan * block * pb.dt
            facc = sum(b[2] for b in win)
            nw = sum(b[6][0] for b in win)
            dwob = float(np.sum(f_pre - facc / nw))
            creep = ((s.U[n] - win[0][1]) / span_t - dr.v_rop) / v_ref
            hist.append(((start + block) * pb.dt, dwob, creep))
            tol = pb.steady_tol * max(abs(dwob), scale_min)
            settled, drift = plain_settled(hist, nspan, tol)
            if not settled and extrapolate:
                est = creep_estimate(hist, nspan, block * pb.dt)
                prev = estimates.get(len(hist) - 1 - AGREE_LAG)
                if est is not None:
                    estimates[len(hist) - 1] = est
                    value = est["value"]
                    if (
                        prev is not None
                        and abs(value - dwob) <= STEP_MAX * abs(value)
                        and abs(value - prev["value"]) <= AGREE * tol
                        and est["rms"] <= RMS_MAX * tol
                        and abs(creep) <= EXTRA_CREEP_MAX
                    ):
                        settled, chosen, drift = True, est, value - dwob
        if settled or start + 2 * block > nmax:
            break
        start += block
    # the averaging window: the last nspan blocks (whole periods, two round trips)
    win = blocks[-nspan:]
    sums = [sum(b[i] for b in win) for i in (2, 3, 6, 7, 8)]
    if chosen is not None:
        # the creep still to come, by the fitted weight: S_k + w·(S_k − S_j)
        w = chosen["weight"]
        before = [sum(b[i] for b in blocks[-2 * nspan : -nspan]) for i in (2, 3, 6, 7, 8)]
        sums = [sk + w * (sk - sj) for sk, sj in zip(sums, before)]
        sums[2][0] = sum(b[6][0] for b in win)  # the step count is not extrapolated
    s.facc[:], s.uacc[:], s.acc[:3], s.faacc[:], s.vaacc[:] = sums
    s.vmin[:] = np.min([b[4] for b in win], axis=0)
    s.vmax[:] = np.max([b[5] for b in win], axis=0)
    s.window = (start + block - len(win) * block, start + block)
    s.n_steps = start + block
    s.steady = {
        **s.steady,
        "settled": settled,
        "creep": hist[-1][2] if hist else math.nan,
        "drift": drift,
        "history": tuple(hist),
        "rule": "window" if chosen is None else "extrapolated",
        "delta_wob_window": hist[-1][1] if hist else math.nan,
        "tau": math.nan if chosen is None else chosen["tau"],
    }
