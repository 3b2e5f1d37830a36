"""Dahl and LuGre wall friction in branch-free, vectorisable form (the solver's fast path).

The reference updates (:func:`aotfit.models.dynamic.dahl_step`, ``lugre_step``,
``lugre_force``) branch on the input and call libm's ``exp``/``pow``; in the
node loop that keeps LLVM scalar (14 ns per node-update, 42× the bare stencil).
Here the same formulas are written with masked selects, one reciprocal of the
level shared by every division by it, and the fast elementary functions of
:mod:`aotfit.models.fast` (``fast_exp``: < 2e-9 relative; ``fast_log``: < 1e-9
absolute):

* Dahl, dF/dx = σ0·|1 − F/(L·s)|^α·sgn(1 − F/(L·s)), s = sgn dx, exact over the
  step's slip dx at the step's level L: with u = 1 − F/(L·s), ξ = |dx|·σ0/L,
  α = 1: |u| → |u|·e^(−ξ); α ≠ 1: |u| → (|u|^(1−α) − (1−α)·ξ)^(1/(1−α)) (0 where
  the base is ≤ 0, α < 1), the powers as exp((1−α)·ln|u|) and exp(ln w/(1−α));
  F → L·s·(1 − sgn(u)·|u|). Unchanged when dx = 0, L ≤ 0 or u = 0.
  Error against the reference: the fast exp's truncation raised to the power
  1/(1 − α) (``tests/aotsim/test_dynamic_fast.py``: < 5e-8·max(L, |F|) for
  α = 0.5 … 3, 2.8e-8 at α = 0.5; α = 1 and LuGre < 1e-8).
* LuGre, z → z_ss + (z − z_ss)·e^(−σ0·|dx|/L), z_ss = sgn(dx)·L/σ0; force
  σ0·z + σ1·(v − σ0·|v|·z/L) (σ1 term 0 where L ≤ 0).

Each has a numpy twin (``*_np``) with the same operations in the same order:
the solver's numpy reference uses them when the kernel does (``fast=True``), so
the two still agree to round-off (test 9).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aotfit.models.fast import _f64_as_i64, _i64_as_f64, fast_exp, fast_exp_neg, fast_exp_np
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
def fast_log_v(x: float) -> float:
    """ln x, the same value as :func:`aotfit.models.fast.fast_log`, vectorisable on AVX2.

    ``fast_log`` turns the exponent field into a float by an int64 → double
    conversion, which AVX2 lacks (LLVM does it lane by lane); here the field is
    OR-ed into the mantissa of 2^52 and 2^52 + 1023 subtracted, exact, so the
    result is bit for bit ``fast_log``'s (its numpy twin ``fast_log_np`` serves).
    Absolute error < 1e-9 for x > 0; x ≤ 1e-300 is treated as 1e-300.
    """
    x = x if x > _TINY else _TINY
    bits = _f64_as_i64(x)
    ef = _i64_as_f64((bits >> 52) | _TWO52_BITS) - (_TWO52 + 1023.0)
    m = _i64_as_f64((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)  # m in [1, 2)
    big = m > 2.0 * _SQRT_HALF
    m = m * 0.5 if big else m
    ef = ef + (1.0 if big else 0.0)
    u = (m - 1.0) / (m + 1.0)
    u2 = u * u
    s = u * (
        2.0
        + u2
        * (2.0 / 3.0 + u2 * (2.0 / 5.0 + u2 * (2.0 / 7.0 + u2 * (2.0 / 9.0 + u2 * (2.0 / 11.0)))))
    )
    return s + ef * _LN2_HI + ef * _LN2_LO


fast_log_v_np = _log_np


@njit(**_INLINE)
def dahl1_step_fast(force: float, level: float, il: float, dx: float, sigma0: float) -> float:
    """Dahl, α = 1: the force after slip ``dx`` at level ``level`` (``il`` = 1/level)."""
    s = math.copysign(1.0, dx)
    u = 1.0 - force * s * il
    un = u * fast_exp_neg(-(abs(dx) * sigma0 * il))
    res = level * s * (1.0 - un)
    keep = (dx == 0.0) | (not level > 0.0) | (u == 0.0)
    return force if keep else res


@njit(**_INLINE)
def dahl_step_fast(
    force: float, level: float, il: float, dx: float, sigma0: float, alpha: float
) -> float:
    """Dahl, any α ≠ 1: the force after slip ``dx`` at level ``level`` (``il`` = 1/level)."""
    e = 1.0 - alpha
    s = math.copysign(1.0, dx)
    u = 1.0 - force * s * il
    au = abs(u)
    w = fast_exp(e * fast_log_v(au)) - e * (abs(dx) * sigma0 * il)
    aun = fast_exp(fast_log_v(w) * (1.0 / e))
    aun = aun if w > 0.0 else 0.0
    res = level * s * (1.0 - math.copysign(aun, u))
    keep = (dx == 0.0) | (not level > 0.0) | (u == 0.0)
    return force if keep else res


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
    return z if keep else zn


# --------------------------------------------------------------------------- numpy twins
def _keep(dx, level):
    return (dx == 0.0) | ~(level > 0.0)


def dahl1_step_fast_np(force, level, il, dx, sigma0):
    """Numpy twin of :func:`dahl1_step_fast` (node arrays)."""
    with np.errstate(all="ignore"):
        s = np.copysign(1.0, dx)
        u = 1.0 - force * s * il
        un = u * fast_exp_np(-(np.abs(dx) * sigma0 * il))
        res = level * s * (1.0 - un)
    return np.where(_keep(dx, level) | (u == 0.0), force, res)


def dahl_step_fast_np(force, level, il, dx, sigma0, alpha: float):
    """Numpy twin of :func:`dahl_step_fast` (node arrays)."""
    e = 1.0 - alpha
    with np.errstate(all="ignore"):
        s = np.copysign(1.0, dx)
        u = 1.0 - force * s * il
        au = np.abs(u)
        w = fast_exp_np(e * _log_np(au)) - e * (np.abs(dx) * sigma0 * il)
        aun = np.where(w > 0.0, fast_exp_np(_log_np(w) * (1.0 / e)), 0.0)
        res = level * s * (1.0 - np.copysign(aun, u))
    return np.where(_keep(dx, level) | (u == 0.0), force, res)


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
    return np.where(_keep(dx, level), z, zn)
