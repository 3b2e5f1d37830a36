"""Benchmarks of the axial solver on the JHW-X case (issue 10): every figure of docs/performance.md.

    .venv/bin/python scripts/bench_solver.py kernel [--steps 5000] [--repeats 7] [--quick]
    .venv/bin/python scripts/bench_solver.py steady [--combos all] [--ref-time 400]
    .venv/bin/python scripts/bench_solver.py batch  [--scenarios 8] [--threads 2]

``kernel``: ns per node-update of the solver kernel for every friction law the
solver runs (Coulomb; Stribeck δ = 0.5 … 2 and the twelve bundled fits' values,
δ = 1 one row among them; with the averaging window on; Dahl at α = 1, 0.95, 2,
0.5 and the bundled Dahl fits' α ≈ 0.95; LuGre), the bare wave stencil (the
floor: no friction, no damping), the δ ≠ 1 form used before the table
(exp·log), the window's loop as it was before its running min/max went through
kernels._lower/_higher (masked stores) and the fast Dahl/LuGre sweep before the
staging (one loop per law, the kept state stored back: a masked store), all
kept here for the comparison, and the straightforward numpy time loop (the
solver's twin). All on JHW-X, 9 202 nodes, single thread, each from a vibrating
state (``--warmup`` steps after the excitation starts, so stick/slip is
included).

The machine is shared and noisy: the floor and the kernels are timed in turns,
round by round, on the same thread, and each is timed in **CPU time of the
thread** (``time.thread_time``), so time the thread spent descheduled by other
jobs does not count. Reported per row: the best time, its ratio to the best
floor, and the spread (lowest–highest) of the per-round ratios.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import replace

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from aotfit.models.fast import fast_exp, fast_exp_neg, stribeck_mu_fast  # noqa: E402
from aotsim.case import load_case  # noqa: E402
from aotsim.case.friction import WallFriction  # noqa: E402
from aotsim.solver.dynamic_fast import fast_log_v, lugre_force_fast  # noqa: E402
from aotsim.solver.kernels import JIT_HOT, _kernel  # noqa: E402
from aotsim.solver.static_sweeps import _node_static  # noqa: E402
from aotsim.solver.levels import JIT_NOALIAS, _mu_into  # noqa: E402
from aotsim.solver.numpy_twin import _numpy_steps  # noqa: E402
from aotsim.solver.problem import problem_from_case  # noqa: E402
from aotsim.solver.state import _arrays  # noqa: E402
from aotsim.solver.stribeck_table import table_header, table_mu  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE = os.path.join(ROOT, "datasets", "wells", "jhw-x.toml")

#: the stribeck fits ``make demo`` (seed 0) makes of the bundled tribometer logs:
#: combo -> (mu_c, mu_s, v_s [m/s], delta)
BUNDLED_STRIBECK = {
    "G105/OBM/limestone": (0.168582, 0.223068, 1.031612e-3, 1.114790),
    "G105/OBM/sandstone": (0.200174, 0.267331, 1.055973e-3, 1.088665),
    "G105/OBM/shale": (0.217466, 0.291342, 1.068480e-3, 1.084553),
    "G105/WBM/limestone": (0.244148, 0.309564, 0.744963e-3, 1.097379),
    "G105/WBM/sandstone": (0.305421, 0.389553, 0.752601e-3, 1.065981),
    "G105/WBM/shale": (0.276483, 0.351562, 0.751821e-3, 1.081269),
    "S135/OBM/limestone": (0.175778, 0.233105, 1.039359e-3, 1.107707),
    "S135/OBM/sandstone": (0.206378, 0.275727, 1.063370e-3, 1.095515),
    "S135/OBM/shale": (0.223325, 0.299678, 1.070262e-3, 1.077600),
    "S135/WBM/limestone": (0.254525, 0.323239, 0.744756e-3, 1.085188),
    "S135/WBM/sandstone": (0.315116, 0.401562, 0.758374e-3, 1.077775),
    "S135/WBM/shale": (0.286774, 0.364972, 0.752993e-3, 1.077526),
}
#: the coulomb+dahl fits of the bundled shaker logs: combo -> (mu_c, sigma0 per N [1/m], alpha)
BUNDLED_DAHL = {
    "G105/OBM/shale": (0.218129, 4519.53, 0.941400),
    "G105/WBM/sandstone": (0.306037, 4267.74, 0.952964),
    "S135/OBM/limestone": (0.178427, 4614.63, 0.956516),
}


def stribeck(delta: float, mu_c=0.2, mu_s=0.3, v_s=1e-3, model="stribeck", **kw) -> WallFriction:
    return WallFriction(
        model=model, mu_c=mu_c, mu_s=mu_s, v_s=v_s, delta=delta, source="bench", **kw
    )


def bundled_stribeck(combo: str) -> WallFriction:
    mu_c, mu_s, v_s, delta = BUNDLED_STRIBECK[combo]
    return stribeck(delta, mu_c, mu_s, v_s)


# --------------------------------------------------------------------------- kernel timings
@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _stencil(u, u_old, c2, nsteps):
    n = u.shape[0]
    for _ in range(nsteps):
        for i in range(1, n - 1):
            u_old[i] = 2.0 * u[i] - u_old[i] + c2 * (u[i + 1] - 2.0 * u[i] + u[i - 1])
        u, u_old = u_old, u
    return u[n // 2]


@njit(**JIT_HOT)
def _exp_log_sweeps(M, U, Un, v, dv, k, a, b, g, bn, dt, mu_c, mu_s, v_s, delta, mu0, nsteps):
    """The δ ≠ 1 node loop before the table (μ by fast exp(δ·fast log), 1 division), for
    the comparison only: the plain sweep, boundaries not applied (same work per node)."""
    for _ in range(nsteps):
        for i in range(1, M + 1):
            mu = stribeck_mu_fast(abs(v[i]), mu_c, mu_s, v_s, delta)
            _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0)
        U, Un = Un, U


@njit(**JIT_NOALIAS)
def _masked_window_sweeps(M, U, Un, v, dv, k, a, b, g, bn, dt, tab, mu0, win, nsteps):
    """The window's fused table loop as it was before kernels._lower/_higher: the running
    min/max by conditional expressions, which LLVM's x86 backend turns into masked stores
    (vmaskmovpd, slow on AMD Zen), for the comparison only: boundaries not applied."""
    ib, facc, faacc, vaacc, uacc, vmin, vmax = win
    base, nt, sh, mask = table_header(tab)
    for _ in range(nsteps):
        for i in range(1, M + 1):
            mu = table_mu(abs(v[i]), tab, base, nt, sh, mask)
            f, vn, uc = _node_static(i, U, Un, v, dv, k, a, b, g, bn, dt, mu, mu0, False)
            fi = f * ib[i]
            facc[i] += fi
            faacc[i] += abs(fi)
            vaacc[i] += abs(vn)
            uacc[i] += uc
            vmin[i] = vn if vn < vmin[i] else vmin[i]
            vmax[i] = vn if vn > vmax[i] else vmax[i]
        U, Un = Un, U


_INL = dict(JIT_HOT, inline="always")


@njit(**_INL)
def _dahl_step_one_loop(force, level, il, dx, sigma0, alpha):
    """The Dahl α ≠ 1 update of the fast sweep before the staging (for the comparison only):
    |u|^(1−α) − (1−α)ξ and its power 1/(1−α), two fast log/exp pairs in a row."""
    e = 1.0 - alpha
    s = math.copysign(1.0, dx)
    u = 1.0 - force * s * il
    w = fast_exp(e * fast_log_v(abs(u))) - e * (abs(dx) * sigma0 * il)
    aun = fast_exp(fast_log_v(w) * (1.0 / e))
    aun = aun if w > 0.0 else 0.0
    res = level * s * (1.0 - math.copysign(aun, u))
    keep = (dx == 0.0) | (not level > 0.0) | (u == 0.0)
    return force if keep else res


@njit(**_INL)
def _dahl1_step_one_loop(force, level, il, dx, sigma0):
    """Dahl α = 1 as before the + 0.0 (the kept force stored back: a masked store)."""
    s = math.copysign(1.0, dx)
    u = 1.0 - force * s * il
    res = level * s * (1.0 - u * fast_exp_neg(-(abs(dx) * sigma0 * il)))
    keep = (dx == 0.0) | (not level > 0.0) | (u == 0.0)
    return force if keep else res


@njit(**_INL)
def _lugre_step_one_loop(z, level, il, dx, sigma0):
    """LuGre bristle as before the + 0.0 (the kept state stored back: a masked store)."""
    zss = math.copysign(level, dx) / sigma0
    zn = zss + (z - zss) * fast_exp_neg(-(sigma0 * abs(dx) * il))
    keep = (dx == 0.0) | (not level > 0.0)
    return z if keep else zn


@njit(**JIT_HOT)
def _dyn_one_loop_sweeps(
    M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, level, mu_c, mu_s, v_s, delta, alpha, law,
    tab, nsteps,
):  # fmt: skip
    """The fast Dahl/LuGre sweep before this round (for the comparison only): levels, then one
    loop with the whole update per law (1 Dahl α = 1, 2 LuGre, 3 Dahl α ≠ 1), the kept state
    stored back; the plain sweep, boundaries not applied (the same work per node)."""
    for _ in range(nsteps):
        _mu_into(M, v, dv, level, mu_c, mu_s, v_s, delta, tab)
        if law == 1:
            for i in range(1, M + 1):
                _one_loop_node(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 1)
        elif law == 2:
            for i in range(1, M + 1):
                _one_loop_node(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 2)
        else:
            for i in range(1, M + 1):
                _one_loop_node(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, 3)
        U, Un = Un, U


@njit(**_INL)
def _one_loop_node(i, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt, alpha, law):
    uc = U[i + 1]
    force = k[i] * (U[i + 2] - uc) - k[i - 1] * (uc - U[i]) + g[i]
    vo = v[i]
    lev = dv[i] * nl[i]
    il = 1.0 / lev
    z = fs[i]
    f = z if law != 2 else lugre_force_fast(z, vo, lev, il, s0n[i], s1n[i])
    vn = a[i] * vo + b[i] * (force - f)
    dx = dt * vn
    if law == 1:
        fs[i] = _dahl1_step_one_loop(z, lev, il, dx, s0n[i])
    elif law == 3:
        fs[i] = _dahl_step_one_loop(z, lev, il, dx, s0n[i], alpha)
    else:
        fs[i] = _lugre_step_one_loop(z, lev, il, dx, s0n[i])
    dv[i] = b[i] * f
    v[i] = vn
    Un[i + 1] = uc + dt * vn


class KernelTimer:
    """Steps one problem with the kernel (or the twin); ``run(steps)`` -> ns/node-update."""

    def __init__(
        self,
        pb,
        backend: str = "numba",
        warmup: int = 0,
        fast_dyn: bool = True,
        lead_through_law: bool = False,
    ):
        self.pb = pb
        self.consts, self.sc, self.ic, self.st = _arrays(pb)
        self.ic[2] = int(fast_dyn and pb.fast)  # the fast Dahl/LuGre sweep
        if lead_through_law:
            # before: every node through the law's sweep (a contact of 1e-300 is a
            # friction of 1e-300 N, and no node is left out as contact-free)
            bn = self.consts[6]
            bn[bn == 0.0] = 1e-300
        self.fn = _kernel if backend == "numba" else _numpy_steps
        self.pos = 0
        self._step(2)  # compile / load
        if warmup:
            self._step(warmup)

    def _step(self, k: int) -> None:
        st = self.st
        self.fn(
            st.U,
            st.Ub,
            st.v,
            st.fs,
            st.dv,
            st.g,
            *self.consts,
            self.sc,
            self.ic,
            self.pos,
            k,
            st.rec,
            st.facc,
            st.faacc,
            st.vaacc,
            st.uacc,
            st.vmin,
            st.vmax,
            st.acc,
            st.status,
        )
        if st.status[0] != 0:
            raise RuntimeError(f"blow-up in the benchmark: {st.status}")
        self.pos += k

    def run(self, steps: int) -> float:
        t = time.thread_time()
        self._step(steps)
        return (time.thread_time() - t) / (steps * self.pb.chain.n) * 1e9

    def best(self, steps: int, chunks: int) -> float:
        """Best of ``chunks`` timings of ``steps // chunks`` steps (a short timing is more
        often not disturbed by another job evicting the caches)."""
        return min(self.run(max(steps // chunks, 1)) for _ in range(chunks))


class ExpLogTimer(KernelTimer):
    """The pre-table δ ≠ 1 node loop on the same (warmed-up) state."""

    def run(self, steps: int) -> float:
        st, (k, a, b, _, _, _, bn, *_), sc = self.st, self.consts, self.sc
        M = self.pb.chain.n - 1
        t = time.thread_time()
        _exp_log_sweeps(
            M,
            st.U,
            st.Ub,
            st.v,
            st.dv,
            k,
            a,
            b,
            st.g,
            bn,
            sc[0],
            sc[1],
            sc[2],
            sc[3],
            sc[4],
            sc[16],
            steps,
        )
        return (time.thread_time() - t) / (steps * self.pb.chain.n) * 1e9


class MaskedWindowTimer(KernelTimer):
    """The pre-freeze window loop (:func:`_masked_window_sweeps`) on the same state."""

    def run(self, steps: int) -> float:
        st, (k, a, b, ib, _, _, bn, _, _, tab), sc = self.st, self.consts, self.sc
        win = (ib, st.facc, st.faacc, st.vaacc, st.uacc, st.vmin, st.vmax)
        M = self.pb.chain.n - 1
        args = (M, st.U, st.Ub, st.v, st.dv, k, a, b, st.g, bn, sc[0], tab, sc[16], win)
        t = time.thread_time()
        _masked_window_sweeps(*args, steps)
        return (time.thread_time() - t) / (steps * self.pb.chain.n) * 1e9


class OneLoopTimer(KernelTimer):
    """The fast Dahl/LuGre sweep before this round (one loop per law) on the same state."""

    def run(self, steps: int) -> float:
        st, sc, ic = self.st, self.sc, self.ic
        k, a, b, _, _, nl, _, s0n, s1n, tab = self.consts
        M = self.pb.chain.n - 1
        law = 2 if ic[1] == 2 else (1 if sc[5] == 1.0 else 3)
        t = time.thread_time()
        _dyn_one_loop_sweeps(
            M, st.U, st.Ub, st.v, st.fs, st.dv, k, a, b, st.g, nl, s0n, s1n, sc[0], ic[0],
            sc[1], sc[2], sc[3], sc[4], sc[5], law, tab, steps,
        )  # fmt: skip
        return (time.thread_time() - t) / (steps * self.pb.chain.n) * 1e9


class StencilTimer:
    best = KernelTimer.best

    def __init__(self, n: int):
        self.n = n
        self.u = np.zeros(n)
        self.u[n // 2] = 1e-3
        _stencil(self.u.copy(), self.u.copy(), 0.81, 2)

    def run(self, steps: int) -> float:
        a, b = self.u.copy(), self.u.copy()
        t = time.thread_time()
        _stencil(a, b, 0.81, steps)
        return (time.thread_time() - t) / (steps * self.n) * 1e9


#: dynamic rows also timed through the reference sweep (``ic[2] = 0``), for the before/after
BEFORE_DYNAMIC = (
    "Stribeck(delta 1.4) + Dahl alpha = 0.95",
    "Stribeck(delta 1) + Dahl alpha = 1",
    "Stribeck(delta 1.4) + LuGre",
)
#: dynamic rows also timed with the fast sweep as it was before the staging (one loop per
#: law, the kept state stored back)
BEFORE_STAGED = (
    "Stribeck(delta 1.4) + Dahl alpha = 0.95",
    f"bundled Dahl fit G105/OBM/shale (alpha {BUNDLED_DAHL['G105/OBM/shale'][2]:.3f})",
    "Stribeck(delta 1) + Dahl alpha = 1",
    "Stribeck(delta 1.4) + LuGre",
)
_FIRST = next(iter(BUNDLED_STRIBECK))
#: rows also timed as before the contact-free lead (the vertical hole's 5 033 nodes
#: through the law's sweep)
BEFORE_LEAD = (
    "Coulomb mu = 0.25 (the case)",
    "Stribeck 0.2/0.3, v_s 1 mm/s, delta = 1",
    "Stribeck 0.2/0.3, v_s 1 mm/s, delta = 1.4",
    f"bundled fit {_FIRST} (delta {BUNDLED_STRIBECK[_FIRST][3]:.3f})",
    "Stribeck delta = 1.4, averaging window on",
    "Stribeck(delta 1.4) + Dahl alpha = 0.95",
    f"bundled Dahl fit G105/OBM/shale (alpha {BUNDLED_DAHL['G105/OBM/shale'][2]:.3f})",
    "Stribeck(delta 1.4) + LuGre",
)


def kernel_rows(case, quick: bool) -> list[tuple[str, str, WallFriction, bool]]:
    """(group, label, wall friction, averaging window on) of every timed row."""
    rows = [
        (
            "coulomb",
            "Coulomb mu = 0.25 (the case)",
            WallFriction(model="coulomb", mu_c=0.25, mu_s=0.25, source="bench"),
            False,
        )
    ]
    for d in (0.5, 1.0, 1.08, 1.4, 2.0):
        rows.append(
            ("stribeck", f"Stribeck 0.2/0.3, v_s 1 mm/s, delta = {d:g}", stribeck(d), False)
        )
    combos = list(BUNDLED_STRIBECK)[: 3 if quick else None]
    for c in combos:
        rows.append(
            (
                "bundled",
                f"bundled fit {c} (delta {BUNDLED_STRIBECK[c][3]:.3f})",
                bundled_stribeck(c),
                False,
            )
        )
    for d in (1.0, 1.4) if quick else (0.5, 1.0, 1.08, 1.4, 2.0):
        rows.append(("window", f"Stribeck delta = {d:g}, averaging window on", stribeck(d), True))
    rows.append(
        (
            "window",
            f"bundled fit {combos[0]}, averaging window on",
            bundled_stribeck(combos[0]),
            True,
        )
    )
    for alpha in (1.0, 0.95, 2.0, 0.5):
        rows.append(
            (
                "dynamic",
                f"Stribeck(delta 1.4) + Dahl alpha = {alpha:g}",
                stribeck(1.4, model="stribeck+dahl", sigma0_per_n=4.5e3, alpha=alpha),
                False,
            )
        )
    for c, (mu, s0, alpha) in list(BUNDLED_DAHL.items())[: 1 if quick else None]:
        rows.append(
            (
                "dynamic",
                f"bundled Dahl fit {c} (alpha {alpha:.3f})",
                WallFriction(
                    model="coulomb+dahl",
                    mu_c=mu,
                    mu_s=mu,
                    sigma0_per_n=s0,
                    alpha=alpha,
                    source="bench",
                ),
                False,
            )
        )
    rows.append(
        (
            "dynamic",
            "Stribeck(delta 1) + Dahl alpha = 1",
            stribeck(1.0, model="stribeck+dahl", sigma0_per_n=4.5e3),
            False,
        )
    )
    rows.append(
        (
            "dynamic",
            "Stribeck(delta 1.4) + LuGre",
            stribeck(1.4, model="stribeck+lugre", sigma0_per_n=4.5e3, sigma1_per_n=0.02),
            False,
        )
    )
    return rows


def cmd_kernel(a) -> None:
    case = load_case(CASE)
    rows = kernel_rows(case, a.quick)
    timers: dict[str, object] = {}
    meta: dict[str, tuple[str, str]] = {}
    n = None
    only = set(a.only.split(",")) if a.only else None
    rows = [r for r in rows if only is None or r[0] in only]
    for group, label, wf, win in rows:
        pb = problem_from_case(case, wf)
        pb = replace(pb, window=(0, 10**12) if win else (0, 0))
        n = pb.chain.n
        timers[label] = KernelTimer(pb, warmup=a.warmup)
        meta[label] = (group, "")
        if group == "dynamic" and label in BEFORE_DYNAMIC:
            # the same law through the reference sweep (libm exp/pow, branches): before
            before = f"before: {label}, reference sweep"
            timers[before] = KernelTimer(pb, warmup=a.warmup, fast_dyn=False)
            meta[before] = ("dynamic", "")
        if label in BEFORE_LEAD:
            before = f"before: {label}, no contact-free lead"
            timers[before] = KernelTimer(pb, warmup=a.warmup, lead_through_law=True)
            meta[before] = (group, "")
        if group == "dynamic" and label in BEFORE_STAGED:
            before = f"before: {label}, one loop"
            timers[before] = OneLoopTimer(pb, warmup=a.warmup)
            meta[before] = ("dynamic", "")
    pb14 = replace(problem_from_case(case, stribeck(1.4)), window=(0, 0))
    timers["before: delta = 1.4 by exp(delta*log)"] = ExpLogTimer(pb14, warmup=a.warmup)
    meta["before: delta = 1.4 by exp(delta*log)"] = ("stribeck", "")
    if only is None or "window" in only:
        c0 = list(BUNDLED_STRIBECK)[0]
        pbw = replace(problem_from_case(case, bundled_stribeck(c0)), window=(0, 10**12))
        label = "before: window on, bundled fit, masked stores"
        timers[label] = MaskedWindowTimer(pbw, warmup=a.warmup)
        meta[label] = ("window", "")
    timers["bare"] = StencilTimer(n)
    names = list(timers)
    best = dict.fromkeys(names, np.inf)
    ratios: dict[str, list[float]] = {k: [] for k in names}
    for _ in range(a.repeats):
        t_round = {}
        for k in names:
            t_round[k] = timers[k].best(a.steps, a.chunks)
            best[k] = min(best[k], t_round[k])
        for k in names:
            ratios[k].append(t_round[k] / t_round["bare"])
    fl = best["bare"]
    print(
        f"JHW-X: {n} nodes, dt = {pb14.dt:.4g} s; {a.steps // a.chunks} steps per timing "
        f"from a state "
        f"{a.warmup} steps ({a.warmup * pb14.dt:.1f} s) after the excitation started; "
        f"best of {a.chunks} timings in each of {a.repeats} interleaved rounds, thread CPU time"
    )
    print(f"{'':58s}{'ns/node-update':>15s}{'x bare':>8s}{'per-round x bare':>19s}")
    print(f"  {'bare wave stencil (floor)':56s}{fl:15.3f}{1.0:8.2f}")
    for group in ("coulomb", "stribeck", "bundled", "window", "dynamic"):
        for k in names:
            if meta.get(k, ("",))[0] != group:
                continue
            r = ratios[k]
            print(f"  {k:56s}{best[k]:15.3f}{best[k] / fl:8.2f}{min(r):10.2f} – {max(r):5.2f}")
    if not a.quick and only is None:
        twin = KernelTimer(pb14, "numpy")
        ns_np = min(twin.run(a.numpy_steps) for _ in range(2))
        print(
            f"  {'numpy time loop (the twin), delta = 1.4':56s}{ns_np:15.1f}"
            f"{ns_np / fl:8.1f}  ({ns_np / best[names[4]]:.0f}x the kernel)"
        )
    b = [
        best[k] / fl
        for k in names
        if meta.get(k, ("",))[0] in ("stribeck", "bundled") and not k.startswith("before")
    ]
    w = [
        best[k] / fl
        for k in names
        if meta.get(k, ("",))[0] == "window" and not k.startswith("before")
    ]
    dy = [
        best[k] / fl
        for k in names
        if meta.get(k, ("",))[0] == "dynamic" and not k.startswith("before")
    ]
    b, w, dy = b or [np.nan], w or [np.nan], dy or [np.nan]
    print(
        f"targets: stribeck any delta <= 4x: worst {max(b):.2f}x "
        f"({'met' if max(b) <= 4 else 'NOT met'}); averaging on <= 5x: worst {max(w):.2f}x "
        f"({'met' if max(w) <= 5 else 'NOT met'}); Dahl/LuGre <= 10x: worst {max(dy):.2f}x "
        f"({'met' if max(dy) <= 10 else 'NOT met'})"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd")
    k = sub.add_parser("kernel", help="ns/node-update per friction law, ratio to the floor")
    k.add_argument("--steps", type=int, default=4000, help="steps per variant and round")
    k.add_argument("--chunks", type=int, default=10, help="timings per variant and round")
    k.add_argument("--warmup", type=int, default=20000)
    k.add_argument("--repeats", type=int, default=7)
    k.add_argument("--numpy-steps", type=int, default=200)
    k.add_argument("--quick", action="store_true", help="fewer rows (3 bundled fits)")
    k.add_argument(
        "--only", help="comma list of row groups: coulomb,stribeck,bundled,window,dynamic"
    )
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0].startswith("-"):
        argv = ["kernel", *argv]
    a = ap.parse_args(argv)
    {"kernel": cmd_kernel}[a.cmd](a)


if __name__ == "__main__":
    main()
