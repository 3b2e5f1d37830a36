"""Evaluation of a composed friction model on a sample sequence.

For every sample k of every segment (one segment per log; states restart at a
segment's first sample, and t is the time since that sample)::

    speed  = |v_k|
    mu     = level(speed) [+ d_mu·exp(-t/tau)] [+ a·λ + b·ψ (+ b2·ψ2 + h·slip)]
             (rate-and-state, alone or through the rig: aotfit.models.ratestate)
    Neff   = |N_k|  or  N_ref·(|N_k|/N_ref)^beta
    Neff   = Neff / |N_k|       (per_normal: a friction coefficient with the load known)
    d      = v/sqrt(v² + v_eps²) (static model)   or   sgn v (dynamic model)
    L      = mu·Neff·(1 + k_asym·d)·(1 + e_g)        e_g: replicate deviation of the sample's log
    F      = L·d   |   Dahl step of F over Δx_k   |   sigma0·z + sigma1·dz/dt (LuGre)
    F      = F + c_v·v + f0

Initial state of the dynamics at a segment's first sample: the segment's
*start force* F_0 when it is known (for a fit, the measured force of that
sample: a log that starts from rest starts at F ≈ 0), the additive terms
subtracted and the result clipped to ±L; the sliding level L·sgn v when it is
not (NaN, the default). Dahl starts at that force, LuGre at z = F_0/sigma0.
Rate-and-state starts at its steady state for the first sample's speed.

Coulomb bound of the state: the contact cannot transmit more friction than its
static limit L_static = L·max(1, mu_level(0)/mu_level(|v|)) (mu_level the level
term alone: mu_s/mu(v) for Stribeck, 1 for Coulomb). After every step the Dahl
force is clipped to ±BOUND_MARGIN·L_static and the LuGre deflection to
±BOUND_MARGIN·L_static/sigma0. The dynamics never reach the bound while the
level is steady or falls only with speed (the 2 % margin keeps it out of their
way); it bites when the level drops faster than the pre-sliding distance can
follow: the normal load removed during sliding, or a shape exponent alpha < 1
whose state would otherwise carry the old force on.

``v_eps`` is the velocity resolution of the data (see
:func:`velocity_resolution`): the sign of a static model is smoothed over no
more than the velocity scale the data can resolve. In *steady* mode (curve logs
and per-stage means) the dynamics are at their steady state, F = L·sgn v and
θ = d_c/|v|.

Two implementations exist: the fused numba kernel :func:`forward` (and
:func:`sse_batch`, parallel over PSO particles), and
:func:`aotfit.models.reference.forward_reference`,
which chains the numpy references of the terms. They agree to round-off; a
contract test checks it for every term.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit, prange

from aotfit.models.dynamic import V_STAR, dahl_step, lugre_force, lugre_step
from aotfit.models.ratestate import coupled_step, psi_step
from aotfit.models.static import (
    asymmetry_kernel,
    drift_kernel,
    load_exponent_kernel,
    smooth_sign,
    stribeck_kernel,
)

#: the state bound is this multiple of the static level L_static (see the module docstring)
BOUND_MARGIN = 1.02

# slots of the parameter index table
SLOTS = (
    "mu_c",
    "mu_s",
    "v_s",
    "delta",
    "k_asym",
    "d_mu",
    "tau",
    "beta",
    "a",
    "b",
    "d_c",
    "sigma0",
    "alpha",
    "sigma1",
    "c_v",
    "f0",
    "b2",
    "d_c2",
    "h_slip",
    "k_rig",
    "rep_1",
)
(
    MU_C,
    MU_S,
    V_S,
    DELTA,
    K_ASYM,
    D_MU,
    TAU,
    BETA,
    A,
    B,
    D_C,
    SIGMA0,
    ALPHA,
    SIGMA1,
    C_V,
    F0,
    B2,
    D_C2,
    H_SLIP,
    K_RIG,
    REP,
) = range(len(SLOTS))
# entries of the plan vector (P_REPL holds the number of replicate groups, 0 without the
# term; P_RS the rate-and-state law, 1 aging, 2 slip, see aotfit.models.ratestate)
(
    P_LEVEL,
    P_ASYM,
    P_DRIFT,
    P_LOAD,
    P_RS,
    P_DYN,
    P_VISC,
    P_OFFSET,
    P_STEADY,
    P_REPL,
    P_RS2,
    P_HARD,
    P_SPRING,
    P_PER_NORMAL,
) = range(14)
N_PLAN = 14
LEVEL_IDS = {"coulomb": 0, "stribeck": 1}
DYN_IDS = {"dahl": 1, "lugre": 2}
FLAG_TERMS = {
    "asymmetry": P_ASYM,
    "drift": P_DRIFT,
    "load_exponent": P_LOAD,
    "rate_state": P_RS,
    "state2": P_RS2,
    "slip_hardening": P_HARD,
    "rig_stiffness": P_SPRING,
    "viscous": P_VISC,
    "offset": P_OFFSET,
}


@dataclass(frozen=True, eq=False)
class Series:
    """Input of a model evaluation (SI arrays of equal length).

    Attributes
    ----------
    t : time since the segment's first sample [s]
    dt : time step to the previous sample, 0 at a segment's first sample [s]
    v : sliding velocity [m/s]
    dx : slip increment of the step, trapezoid (v_{k-1}+v_k)·dt/2 [m]
    dx_after : the part of ``dx`` after a reversal inside the step (0 without one) [m]:
        with v linear over the step, the slip before the zero crossing is
        v_{k-1}·τ/2 and after it v_k·(dt−τ)/2, τ = dt·v_{k-1}/(v_{k-1}−v_k); dynamic
        terms take the two parts as two steps, so a reversal between two samples
        still reverses the state (coarse tribometer sampling)
    normal : normal force [N] (ones for coefficient targets)
    starts : segment boundaries, ``starts[i]:starts[i+1]`` (last entry = length)
    v_eps : velocity resolution used to smooth a static model's sign [m/s]
    n_ref : reference normal force of ``load_exponent`` [N]
    steady : evaluate the steady state (curves, per-stage means)
    group : replicate group (log index) of every sample (default: the segment index)
    f_start : start force of every segment [N] (NaN: start at the sliding level), the
        initial state of the dynamics (see the module docstring)
    per_normal : the target is a friction coefficient and ``normal`` the known normal
        force: the model predicts F/N, i.e. the level term's mu times
        (N/N_ref)^(beta − 1) under ``load_exponent`` (exactly mu without it), plus the
        additive terms per newton, as for any coefficient target. Curve logs and
        coefficient-only tribometer logs that carry a normal force are fitted so.
    v_star : reference velocity of rate-and-state [m/s] (:func:`reference_velocity`)
    stiffness : rig stiffness k [1/m] of the spring-slider coupling of rate-and-state, 0
        when the logs give none (``v`` is then the slip velocity)
    """

    t: np.ndarray
    dt: np.ndarray
    v: np.ndarray
    dx: np.ndarray
    normal: np.ndarray
    starts: np.ndarray
    v_eps: float
    n_ref: float = 1.0
    steady: bool = False
    dx_after: np.ndarray | None = None
    group: np.ndarray | None = None
    f_start: np.ndarray | None = None
    per_normal: bool = False
    v_star: float = V_STAR
    stiffness: float = 0.0

    def __post_init__(self) -> None:
        if self.dx_after is None:
            object.__setattr__(self, "dx_after", np.zeros_like(self.dx))
        if self.group is None:
            seg = np.repeat(np.arange(len(self.starts) - 1), np.diff(self.starts))
            object.__setattr__(self, "group", seg.astype(np.int64))
        if self.f_start is None:
            object.__setattr__(self, "f_start", np.full(len(self.starts) - 1, np.nan))

    @property
    def n_groups(self) -> int:
        """Number of replicate groups (logs) the samples come from."""
        return int(self.group.max()) + 1 if len(self.group) else 0

    def with_start_forces(self, y: np.ndarray) -> "Series":
        """This series with every segment starting at the force ``y`` of its first sample."""
        return replace(self, f_start=np.asarray(y, dtype=float)[self.starts[:-1]].copy())

    @classmethod
    def from_segments(
        cls,
        segments,
        *,
        v_eps: float | None = None,
        n_ref: float | None = None,
        steady: bool = False,
        f_start=None,
        per_normal: bool = False,
        stiffness: float = 0.0,
    ) -> "Series":
        """Build from ``[(t, v, normal), ...]``, one tuple per log (one segment and one
        replicate group each); ``f_start`` gives the segments' start forces, ``stiffness``
        the rig's [1/m] (0: none)."""
        ts, dts, vs, dxs, dxas, ns, starts = [], [], [], [], [], [], [0]
        for t, v, normal in segments:
            t = np.asarray(t, dtype=float)
            v = np.asarray(v, dtype=float)
            t_rel = t - t[0]
            dt = np.diff(t_rel, prepend=t_rel[0])
            dx = np.zeros_like(v)
            dx[1:] = 0.5 * (v[1:] + v[:-1]) * dt[1:]
            dxa = np.zeros_like(v)
            va, vb = v[:-1], v[1:]
            cross = np.flatnonzero(va * vb < 0) + 1
            tau = dt[cross] * v[cross - 1] / (v[cross - 1] - v[cross])
            dxa[cross] = 0.5 * v[cross] * (dt[cross] - tau)
            dx[cross] = 0.5 * v[cross - 1] * tau + dxa[cross]
            dxas.append(dxa)
            ts.append(t_rel)
            dts.append(dt)
            vs.append(v)
            dxs.append(dx)
            ns.append(np.broadcast_to(np.asarray(normal, dtype=float), v.shape).copy())
            starts.append(starts[-1] + len(v))
        v_all = np.concatenate(vs)
        n_all = np.concatenate(ns)
        if v_eps is None:
            v_eps = velocity_resolution(v_all)
        if n_ref is None:
            nz = np.abs(n_all[n_all != 0])
            n_ref = float(np.median(nz)) if nz.size else 1.0
        return cls(
            np.concatenate(ts),
            np.concatenate(dts),
            v_all,
            np.concatenate(dxs),
            n_all,
            np.asarray(starts, dtype=np.int64),
            float(v_eps),
            float(n_ref),
            steady,
            np.concatenate(dxas),
            None,
            None if f_start is None else np.asarray(f_start, dtype=float),
            bool(per_normal),
            reference_velocity(v_all, float(v_eps)),
            float(stiffness),
        )

    def __len__(self) -> int:
        return len(self.v)

    def kernel_arrays(self) -> tuple:
        """The arguments :func:`forward` and :func:`sse_batch` take after the parameters."""
        consts = np.array([self.v_eps, self.n_ref, self.v_star, self.stiffness])
        return (
            self.t,
            self.dt,
            self.v,
            self.dx,
            self.dx_after,
            self.normal,
            self.starts,
            self.group,
            self.f_start,
            consts,
        )

    def segments(self):
        """Yield ``(lo, hi)`` index pairs of the segments."""
        for i in range(len(self.starts) - 1):
            yield int(self.starts[i]), int(self.starts[i + 1])

    def subset(self, mask: np.ndarray) -> "Series":
        """Samples where ``mask`` holds, cut into new segments at every gap.

        Used for cross-validation folds (whole stages or cycles held out): a
        state restarts after every removed block, as it would in a fresh test.
        Replicate groups are kept; a new segment's start force is unknown (NaN)
        unless the caller sets it (:meth:`with_start_forces`), and a segment that
        starts where one started before keeps its start force.
        """
        idx = np.flatnonzero(mask)
        seg_of = np.searchsorted(self.starts, idx, side="right") - 1
        brk = np.flatnonzero((np.diff(idx) != 1) | (np.diff(seg_of) != 0)) + 1
        starts = np.concatenate([[0], brk, [len(idx)]]).astype(np.int64)
        t = self.t[idx].copy()
        dt = self.dt[idx].copy()
        dx = self.dx[idx].copy()
        dxa = self.dx_after[idx].copy()
        for lo in starts[:-1]:  # t keeps the test time (drift depends on it)
            dt[lo] = 0.0
            dx[lo] = 0.0
            dxa[lo] = 0.0
        f_start = np.full(len(starts) - 1, np.nan)
        old = {int(lo): f for lo, f in zip(self.starts[:-1], self.f_start)}
        for j, lo in enumerate(starts[:-1]):
            f_start[j] = old.get(int(idx[lo]), np.nan)
        return Series(
            t,
            dt,
            self.v[idx].copy(),
            dx,
            self.normal[idx].copy(),
            starts,
            self.v_eps,
            self.n_ref,
            self.steady,
            dxa,
            self.group[idx].copy(),
            f_start,
            self.per_normal,
            self.v_star,
            self.stiffness,
        )


def velocity_resolution(v: np.ndarray) -> float:
    """Velocity scale the data resolve [m/s], used to smooth a static model's sign.

    The rule: the larger of (i) the sample-to-sample noise of v, estimated
    robustly from second differences (σ ≈ 1.4826·MAD(Δ²v)/√6 for white noise),
    and (ii) 1e-4 of the largest speed (the resolution of a typical 16-bit
    velocity channel), never below 1e-9 m/s.
    """
    v = np.asarray(v, dtype=float)
    vmax = float(np.max(np.abs(v))) if v.size else 0.0
    noise = 0.0
    if v.size > 4:
        d2 = np.diff(v, 2)
        noise = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / np.sqrt(6.0)
    return max(noise, 1e-4 * vmax, 1e-9)


def reference_velocity(v: np.ndarray, v_eps: float) -> float:
    """Reference velocity v* of rate-and-state [m/s]: the median sliding speed, 2 digits.

    mu_c is then the friction at a speed the data hold (mu0 at v0, as labs report it),
    not an extrapolation to a fixed 1 mm/s that would correlate it with a and b.
    """
    speed = np.abs(np.asarray(v, dtype=float))
    speed = speed[speed > v_eps]
    if speed.size == 0:
        return V_STAR
    return float(f"{float(np.median(speed)):.2g}")


@njit(cache=True, nogil=True, error_model="numpy")
def _start_state(fs, add, level, d):
    """Initial dynamic force of a segment: the start force less the additive terms, within ±L."""
    if np.isnan(fs):
        return level * d
    f = fs - add
    return min(max(f, -level), level)


@njit(cache=True, nogil=True, error_model="numpy")
def _rate_state_mu(plan, ix, p, k, lo, speed, dt, dx, v_eps, v_star, k_given, steady, rs):
    """Δμ of rate-and-state at sample ``k``; ``rs`` carries (λ, ψ, ψ2, slip, sub-step)."""
    law = plan[P_RS]
    a, b, d_c = p[ix[A]], p[ix[B]], p[ix[D_C]]
    b2 = p[ix[B2]] if plan[P_RS2] == 1 else 0.0
    d_c2 = p[ix[D_C2]] if plan[P_RS2] == 1 else 1.0
    h = p[ix[H_SLIP]] if plan[P_HARD] == 1 else 0.0
    stiff = p[ix[K_RIG]] if plan[P_SPRING] == 1 else k_given
    sp = speed if speed > v_eps else v_eps
    lam = math.log(sp / v_star)
    if steady:
        return (a - b - b2) * lam
    if k == lo:
        rs[0], rs[1], rs[2], rs[3], rs[4] = lam, -lam, -lam, 0.0, 0.0
    elif stiff > 0.0:
        if dt > 0.0:
            y = rs[0:3]
            rs[3] += coupled_step(
                y, dt, abs(dx) / dt, law, a, b, d_c, b2, d_c2, stiff, h, v_star, rs[4:5]
            )
    else:
        rs[0] = lam
        rs[1] = psi_step(law, rs[1], lam, sp, dt, d_c, v_star)
        rs[2] = psi_step(law, rs[2], lam, sp, dt, d_c2, v_star)
        rs[3] += abs(dx)
    return a * rs[0] + b * rs[1] + b2 * rs[2] + h * rs[3]


@njit(cache=True, nogil=True, error_model="numpy")
def forward(plan, ix, p, t, dt, v, dx, dxa, normal, starts, group, f_start, consts, out):
    """Fused numba evaluation of a built-in model; writes the friction force into ``out``."""
    v_eps = consts[0]
    n_ref = consts[1]
    v_star = consts[2]
    k_given = consts[3]
    level_id = plan[P_LEVEL]
    dyn = plan[P_DYN]
    steady = plan[P_STEADY] == 1
    n_rep = plan[P_REPL]
    rep0 = ix[REP]
    rep_last = 0.0
    for g in range(n_rep - 1):
        rep_last -= p[rep0 + g]
    mu_c = p[ix[MU_C]]
    nseg = starts.shape[0] - 1
    for sgi in range(nseg):
        lo = starts[sgi]
        hi = starts[sgi + 1]
        rs = np.zeros(5)  # rate-and-state: λ, ψ, ψ2, slip, sub-step
        force = 0.0
        z = 0.0
        for k in range(lo, hi):
            vk = v[k]
            speed = abs(vk)
            if level_id == 1:
                mu = stribeck_kernel(speed, mu_c, p[ix[MU_S]], p[ix[V_S]], p[ix[DELTA]])
                peak = p[ix[MU_S]] / mu if mu > 0.0 and p[ix[MU_S]] > mu else 1.0
            else:
                mu = mu_c
                peak = 1.0
            if plan[P_DRIFT] == 1:
                mu += drift_kernel(t[k], p[ix[D_MU]], p[ix[TAU]])
            if plan[P_RS] != 0:
                mu += _rate_state_mu(
                    plan, ix, p, k, lo, speed, dt[k], dx[k], v_eps, v_star, k_given, steady, rs
                )
            if plan[P_LOAD] == 1:
                neff = load_exponent_kernel(normal[k], p[ix[BETA]], n_ref)
            else:
                neff = abs(normal[k])
            if plan[P_PER_NORMAL] == 1:
                an = abs(normal[k])
                neff = neff / an if an > 0.0 else 1.0
            if dyn == 0 and not steady:
                d = smooth_sign(vk, v_eps)
            else:
                d = 1.0 if vk > 0.0 else (-1.0 if vk < 0.0 else 0.0)
            level = mu * neff
            if plan[P_ASYM] == 1:
                level *= asymmetry_kernel(d, p[ix[K_ASYM]])
            if n_rep > 1:
                gk = group[k]
                level *= 1.0 + (p[rep0 + gk] if gk < n_rep - 1 else rep_last)
            add = 0.0
            if plan[P_VISC] == 1:
                add += p[ix[C_V]] * vk
            if plan[P_OFFSET] == 1:
                add += p[ix[F0]]
            if dyn == 0 or steady:
                f = level * d
            elif dyn == 1:
                if k == lo:
                    force = _start_state(f_start[sgi], add, level, d)
                else:
                    if dxa[k] != 0.0:  # a reversal inside the step: two slips
                        force = dahl_step(force, level, dx[k] - dxa[k], p[ix[SIGMA0]], p[ix[ALPHA]])
                        force = dahl_step(force, level, dxa[k], p[ix[SIGMA0]], p[ix[ALPHA]])
                    else:
                        force = dahl_step(force, level, dx[k], p[ix[SIGMA0]], p[ix[ALPHA]])
                    bound = BOUND_MARGIN * abs(level) * peak
                    force = min(max(force, -bound), bound)
                f = force
            else:
                s0 = p[ix[SIGMA0]]
                if k == lo:
                    z = _start_state(f_start[sgi], add, level, d) / s0
                else:
                    if dxa[k] != 0.0:
                        z = lugre_step(z, level, dx[k] - dxa[k], s0)
                        z = lugre_step(z, level, dxa[k], s0)
                    else:
                        z = lugre_step(z, level, dx[k], s0)
                    zb = BOUND_MARGIN * abs(level) * peak / s0
                    z = min(max(z, -zb), zb)
                f = lugre_force(z, vk, level, s0, p[ix[SIGMA1]])
            out[k] = f + add


def _sse_rows(plan, ix, P, t, dt, v, dx, dxa, normal, starts, group, f_start, consts, y, w, out):
    n = v.shape[0]
    for i in prange(P.shape[0]):
        buf = np.empty(n)
        forward(plan, ix, P[i], t, dt, v, dx, dxa, normal, starts, group, f_start, consts, buf)
        s = 0.0
        for k in range(n):
            r = w[k] * (buf[k] - y[k])
            s += r * r
        out[i] = s if np.isfinite(s) else np.inf


#: Weighted sum of squared residuals for every row (particle) of ``P`` (inf when not
#: finite), threads over rows. Loading the threaded kernel costs ~0.7 s per process, so
#: small batches use the serial twin :data:`sse_batch_serial`.
sse_batch = njit(cache=True, parallel=True, error_model="numpy")(_sse_rows)
sse_batch_serial = njit(cache=True, error_model="numpy")(_sse_rows)
#: below this many sample evaluations per call the serial kernel is used
PARALLEL_MIN_WORK = 2_000_000
