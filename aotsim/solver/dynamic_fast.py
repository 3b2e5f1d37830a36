"""Dahl and LuGre wall friction in branch-free, vectorisable form (the solver's fast path).

The reference updates (:func:`aotfit.models.dynamic.dahl_step`, ``lugre_step``,
``lugre_force``) branch on the input and call libm's ``exp``/``pow``; in the
node loop that keeps LLVM scalar (14 ns per node-update, 42× the bare stencil).
Here the same formulas are written with masked selects, one reciprocal of the
level shared by every division by it, and fast elementary functions
(:mod:`aotfit.models.fast`'s ``fast_exp``, < 7.1e-9 relative, ``fast_log``,
< 1e-9 absolute, and their Estrin forms here, :func:`exp_estrin`,
:func:`log_estrin`: the same values to round-off, shorter dependency chains):

* Dahl, dF/dx = σ0·|1 − F/(L·s)|^α·sgn(1 − F/(L·s)), s = sgn dx, exact over the
  step's slip dx at the step's level L: with u = 1 − F/(L·s), ξ = |dx|·σ0/L,
  α = 1: |u| → |u|·e^(−ξ); α ≠ 1: |u| → (|u|^(1−α) − (1−α)·ξ)^(1/(1−α)) (0 where
  the base is ≤ 0, α < 1), F → L·s·(1 − sgn(u)·|u|); unchanged when dx = 0,
  L ≤ 0 or u = 0. For α ≠ 1 (e = 1 − α) the power is taken as
  |u_new| = |u|·(1 − t)^(1/e), t = e·ξ·|u|^(−e), so F → L·s + (F − L·s)·(1 − t)^(1/e)
  with |u| = |F − L·s|/L: the error of the fast exp in |u|^(−e) then enters t,
  scaled by t/(1 − t), not the result scaled by 1/e (20 at α = 0.95), as it did
  in the form exp(ln(|u|^e − e·ξ)/e); 1 − t ≤ 0 (α < 1) gives (1 − t)^(1/e)
  ≈ 1e-304, i.e. F = L·s. The force is kept where F = L·s exactly (the
  reference: where 1 − F/(L·s) rounds to 0; the two differ within an ulp of
  L). The steps are separate functions (:func:`dahl_prep`,
  :func:`dahl_ln_u_xi`, :func:`dahl_one_minus_t`), each a node loop of the
  staged sweep (:mod:`aotsim.solver.dynamic_sweeps`); :func:`dahl_step_fast`
  chains them.
  Error against the reference (``tests/aotsim/test_dynamic_fast.py``):
  < 1e-8·max(L, |F|) for α = 0.048 … 3 (the final exp's truncation); α = 1 and
  LuGre < 1e-8.
* LuGre, z → z_ss + (z − z_ss)·e^(−σ0·|dx|/L), z_ss = sgn(dx)·L/σ0; force
  σ0·z + σ1·(v − σ0·|v|·z/L) (σ1 term 0 where L ≤ 0).

Where a law keeps its state (dx = 0, L ≤ 0, u = 0) the kept value is returned
as ``F + 0.0``: the node loop stores the result where it read F, and a select
between the loaded value and the new one, stored back, is turned by LLVM into a
masked store (``vmaskmovpd``), microcoded on AMD Zen (≈ 1.3 ns per
node-update on the staged Dahl sweep, ≈ 0.6 on the α = 1 and LuGre loops);
the + 0.0 (which only turns −0.0 into +0.0) makes it a plain store.

Each has a numpy twin (``*_np``) with the same operations in the same order:
the solver's numpy reference uses them when the kernel does (``fast=True``), so
the two still agree to round-off (test 9).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aotfit.models.fast import (
    _C2,
    _C3,
    _C4,
    _C5,
    _C6,
    _C7,
    _LOG2E,
    _ROUND_MAGIC_BIASED,
    _X_CLAMP,
    _f64_as_i64,
    _i64_as_f64,
    fast_exp_neg,
    fast_exp_np,
)
from aotfit.models.fast import fast_log_np as _log_np

_TINY = 1e-300
_SQRT_HALF = 0.7071067811865476
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
#: 2^52 as float bits: OR-ing a small integer into the low mantissa bits of 2^52 and
#: subtracting 2^52 converts it to float exactly (AVX2 has no int64 -> double)
_TWO52_BITS = 0x4330000000000000
_TWO52 = 4503599627370496.0

__all__ = [
    "fast_log_v",
    "fast_log_v_np",
    "exp_estrin",
    "exp_estrin_np",
    "log_estrin",
    "log_estrin_np",
    "dahl_prep",
    "dahl_ln_u_xi",
    "dahl_one_minus_t",
    "dahl1_finish",
    "dahl1_step_fast",
    "dahl_step_fast",
    "lugre_force_fast",
    "lugre_step_fast",
    "dahl1_step_fast_np",
    "dahl_step_fast_np",
    "lugre_force_fast_np",
    "lugre_step_fast_np",
]

_INLINE = dict(cache=True, nogil=True, error_model="numpy", inline="always", fastmath={"contract"})


@njit(**_INLINE)
def _log_split(x: float):
    """(ef, u) with x = 2^ef·m, m in [√½, √2), u = (m − 1)/(m + 1): ln x = ef·ln 2 + 2·atanh u.

    The exponent field becomes a float by OR-ing it into the mantissa of 2^52 and
    subtracting 2^52 + 1023, exact (AVX2 has no int64 → double). x ≤ 1e-300 (and
    NaN) is treated as 1e-300.
    """
    x = x if x > _TINY else _TINY
    bits = _f64_as_i64(x)
    ef = _i64_as_f64((bits >> 52) | _TWO52_BITS) - (_TWO52 + 1023.0)
    m = _i64_as_f64((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)  # m in [1, 2)
    big = m > 2.0 * _SQRT_HALF
    m = m * 0.5 if big else m
    ef = ef + (1.0 if big else 0.0)
    return ef, (m - 1.0) / (m + 1.0)


@njit(**_INLINE)
def fast_log_v(x: float) -> float:
    """ln x, the same value as :func:`aotfit.models.fast.fast_log`, vectorisable on AVX2.

    ``fast_log`` turns the exponent field into a float by an int64 → double
    conversion, which AVX2 lacks (LLVM does it lane by lane); here the field is
    OR-ed into the mantissa of 2^52 and 2^52 + 1023 subtracted, exact, so the
    result is bit for bit ``fast_log``'s (its numpy twin ``fast_log_np`` serves).
    Absolute error < 1e-9 for x > 0; x ≤ 1e-300 is treated as 1e-300.
    """
    ef, u = _log_split(x)
    u2 = u * u
    s = u * (
        2.0
        + u2
        * (2.0 / 3.0 + u2 * (2.0 / 5.0 + u2 * (2.0 / 7.0 + u2 * (2.0 / 9.0 + u2 * (2.0 / 11.0)))))
    )
    return s + ef * _LN2_HI + ef * _LN2_LO


fast_log_v_np = _log_np


@njit(**_INLINE)
def dahl1_finish(a: float, c: float, dx: float, sigma0: float) -> float:
    """Dahl α = 1 from :func:`dahl_prep`'s (A, C): F = A + C·e^(−ξ), ξ = |dx|·σ0/|A|."""
    return a + c * fast_exp_neg(-(abs(dx) * sigma0 * (1.0 / abs(a))))


@njit(**_INLINE)
def dahl1_step_fast(force: float, level: float, dx: float, sigma0: float) -> float:
    """Dahl, α = 1: the force after slip ``dx`` at level ``level``.

    F → L·s·(1 − u·e^(−ξ)) = L·s + (F − L·s)·e^(−ξ): :func:`dahl_prep` and
    :func:`dahl1_finish` (the staged sweep's node loop and its one function loop).
    """
    a, c = dahl_prep(force, level, dx)
    return dahl1_finish(a, c, dx, sigma0)


@njit(**_INLINE)
def exp_estrin(x: float) -> float:
    """e^x, :func:`aotfit.models.fast.fast_exp`'s reduction and polynomial in Estrin's scheme.

    The same clamp to [-700, 700], the same Cody-Waite reduction and the same
    degree-7 Taylor polynomial (relative error < 7.1e-9), evaluated as
    (1 + r + r²(c2 + c3·r)) + r⁴·((c4 + c5·r) + r²(c6 + c7·r)): three dependent
    multiply-adds after r instead of Horner's seven, so the short node loops of
    the staged Dahl sweep keep more nodes in flight. Differs from ``fast_exp`` by
    round-off only (the order of the operations).
    """
    x = x if x > -_X_CLAMP else -_X_CLAMP
    x = x if x < _X_CLAMP else _X_CLAMP
    y = x * _LOG2E + _ROUND_MAGIC_BIASED
    n = y - _ROUND_MAGIC_BIASED
    r = (x - n * _LN2_HI) - n * _LN2_LO
    r2 = r * r
    q0 = (1.0 + r) + r2 * (_C2 + r * _C3)
    q1 = (_C4 + r * _C5) + r2 * (_C6 + r * _C7)
    return (q0 + (r2 * r2) * q1) * _i64_as_f64(_f64_as_i64(y) << 52)


@njit(**_INLINE)
def log_estrin(x: float) -> float:
    """ln x, :func:`fast_log_v` with the series in u² by Estrin's scheme (round-off apart).

    Absolute error < 1e-9 for x > 0 (the series' truncation, < 2e-11, and
    round-off); x ≤ 1e-300 and NaN are treated as 1e-300.
    """
    ef, u = _log_split(x)
    u2 = u * u
    u4 = u2 * u2
    q0 = 2.0 + u2 * (2.0 / 3.0)
    q1 = 2.0 / 5.0 + u2 * (2.0 / 7.0)
    q2 = 2.0 / 9.0 + u2 * (2.0 / 11.0)
    return u * (q0 + u4 * (q1 + u4 * q2)) + ef * _LN2_HI + ef * _LN2_LO


@njit(**_INLINE)
def dahl_prep(force: float, level: float, dx: float):
    """Dahl α ≠ 1, the node loop's part: (A, C) with the new force A + C·(1 − t)^(1/e).

    A = L·s, C = F − L·s (= −L·s·u); where the force is kept (dx = 0, L ≤ 0,
    F = L·s) A = F and C = 0, so the later stages need no mask. No division:
    the reciprocal of the level is taken by :func:`dahl_ln_u_xi`, only where C ≠ 0
    in the staged sweep.
    """
    ls = level * math.copysign(1.0, dx)
    keep = (dx == 0.0) | (not level > 0.0) | (force == ls)
    a = (force + 0.0) if keep else ls  # + 0.0: no masked store (see the module doc)
    c = 0.0 if keep else force - ls
    return a, c


@njit(**_INLINE)
def dahl_ln_u_xi(a: float, c: float, dx: float, sigma0: float, e: float):
    """Dahl α ≠ 1: (ln|u|, e·ξ) from A and C, |u| = |C|/L, ξ = |dx|·σ0/L, L = |A|."""
    il = 1.0 / abs(a)
    return log_estrin(abs(c) * il), e * (abs(dx) * sigma0 * il)


@njit(**_INLINE)
def dahl_one_minus_t(lnu: float, ex: float, e: float) -> float:
    """Dahl α ≠ 1: 1 − t, t = e·ξ·|u|^(−e), from ln|u| and e·ξ."""
    return 1.0 - ex * exp_estrin(-e * lnu)


@njit(**_INLINE)
def dahl_step_fast(force: float, level: float, dx: float, sigma0: float, alpha: float) -> float:
    """Dahl, any α ≠ 1: the force after slip ``dx`` at level ``level``.

    The stages of the sweep in one function: :func:`dahl_prep`,
    :func:`dahl_ln_u_xi`, :func:`dahl_one_minus_t`, F = A + C·e^(ln(1 − t)/e).
    """
    e = 1.0 - alpha
    a, c = dahl_prep(force, level, dx)
    lnu, ex = dahl_ln_u_xi(a, c, dx, sigma0, e)
    omt = dahl_one_minus_t(lnu, ex, e)
    return a + c * exp_estrin(log_estrin(omt) * (1.0 / e))


@njit(**_INLINE)
def lugre_force_fast(z: float, v: float, level: float, il: float, sigma0: float, sigma1: float):
    """LuGre force σ0·z + σ1·ż, ż = v − σ0·|v|·z/L (0 where L ≤ 0)."""
    zdot = v - sigma0 * abs(v) * z * il
    zdot = zdot if level > 0.0 else 0.0
    return sigma0 * z + sigma1 * zdot


@njit(**_INLINE)
def lugre_step_fast(z: float, level: float, il: float, dx: float, sigma0: float) -> float:
    """LuGre bristle after slip ``dx`` at level ``level`` (``il`` = 1/level)."""
    zss = math.copysign(level, dx) / sigma0
    zn = zss + (z - zss) * fast_exp_neg(-(sigma0 * abs(dx) * il))
    keep = (dx == 0.0) | (not level > 0.0)
    return (z + 0.0) if keep else zn  # + 0.0: no masked store (see the module doc)


# --------------------------------------------------------------------------- numpy twins
def _keep(dx, level):
    return (dx == 0.0) | ~(level > 0.0)


def dahl1_step_fast_np(force, level, dx, sigma0):
    """Numpy twin of :func:`dahl1_step_fast` (node arrays)."""
    with np.errstate(all="ignore"):
        ls = level * np.copysign(1.0, dx)
        keep = _keep(dx, level) | (force == ls)
        a = np.where(keep, force + 0.0, ls)
        c = np.where(keep, 0.0, force - ls)
        # kept nodes: A (the kernel's clamp turns the 0·∞ of a node without contact,
        # L = σ0 = 0, into a finite exponent, numpy's propagates the NaN)
        return np.where(
            c == 0.0, a, a + c * fast_exp_np(-(np.abs(dx) * sigma0 * (1.0 / np.abs(a))))
        )


def exp_estrin_np(x):
    """Numpy twin of :func:`exp_estrin`."""
    x = np.minimum(np.maximum(np.asarray(x, dtype=float), -_X_CLAMP), _X_CLAMP)
    y = np.asarray(x * _LOG2E + _ROUND_MAGIC_BIASED, dtype=float)
    n = y - _ROUND_MAGIC_BIASED
    r = (x - n * _LN2_HI) - n * _LN2_LO
    r2 = r * r
    q0 = (1.0 + r) + r2 * (_C2 + r * _C3)
    q1 = (_C4 + r * _C5) + r2 * (_C6 + r * _C7)
    return (q0 + (r2 * r2) * q1) * (y.view(np.int64) << 52).view(np.float64)


def log_estrin_np(x):
    """Numpy twin of :func:`log_estrin`."""
    x = np.asarray(x, dtype=float)
    x = np.where(x > _TINY, x, _TINY)
    bits = x.view(np.int64)
    ef = ((bits >> 52) | _TWO52_BITS).view(np.float64) - (_TWO52 + 1023.0)
    m = ((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000).view(np.float64)
    big = m > 2.0 * _SQRT_HALF
    m = np.where(big, m * 0.5, m)
    ef = ef + np.where(big, 1.0, 0.0)
    u = (m - 1.0) / (m + 1.0)
    u2 = u * u
    u4 = u2 * u2
    q0 = 2.0 + u2 * (2.0 / 3.0)
    q1 = 2.0 / 5.0 + u2 * (2.0 / 7.0)
    q2 = 2.0 / 9.0 + u2 * (2.0 / 11.0)
    return u * (q0 + u4 * (q1 + u4 * q2)) + ef * _LN2_HI + ef * _LN2_LO


def dahl_step_fast_np(force, level, dx, sigma0, alpha: float):
    """Numpy twin of :func:`dahl_step_fast` (node arrays), stage by stage."""
    e = 1.0 - alpha
    with np.errstate(all="ignore"):
        ls = level * np.copysign(1.0, dx)
        keep = _keep(dx, level) | (force == ls)
        a = np.where(keep, force + 0.0, ls)
        c = np.where(keep, 0.0, force - ls)
        il = 1.0 / np.abs(a)
        lnu = log_estrin_np(np.abs(c) * il)
        omt = 1.0 - (e * (np.abs(dx) * sigma0 * il)) * exp_estrin_np(-e * lnu)
        return a + c * exp_estrin_np(log_estrin_np(omt) * (1.0 / e))


def lugre_force_fast_np(z, v, level, il, sigma0, sigma1):
    """Numpy twin of :func:`lugre_force_fast` (node arrays)."""
    with np.errstate(all="ignore"):
        zdot = np.where(level > 0.0, v - sigma0 * np.abs(v) * z * il, 0.0)
    return sigma0 * z + sigma1 * zdot


def lugre_step_fast_np(z, level, il, dx, sigma0):
    """Numpy twin of :func:`lugre_step_fast` (node arrays)."""
    with np.errstate(all="ignore"):
        zss = np.copysign(level, dx) / sigma0
        zn = zss + (z - zss) * fast_exp_np(-(sigma0 * np.abs(dx) * il))
    return np.where(_keep(dx, level), z + 0.0, zn)
